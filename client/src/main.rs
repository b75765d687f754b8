//! mlemp-client: run scenes locally, validate them, submit them to a server, plot and compare
//! run directories, and run parameter studies.

mod commands;
mod follow;
mod help;
mod http;
mod plot;
mod rundir;
mod study;
mod wire;

use clap::{Parser, Subcommand};
use commands::{
    IdArgs, bench, cancel, compare, completions, delete, fields, interp_study, list,
    plot as plot_cmd, result, run, status, study as study_cmd, submit, validate, watch,
};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "mlemp-client",
    version,
    about = "MLEMP flow simulations: run scenes locally and inspect the results",
    after_help = "Examples:\n  mlemp-client run cases/cavity.json --out runs/cavity\n  mlemp-client run cases/cavity-re100.json --set grid.nx=32 --set grid.ny=32 --out runs/c32\n  mlemp-client validate cases/couette-re100.json\n  mlemp-client completions bash > ~/.local/share/bash-completion/completions/mlemp-client\n\nEvery command has examples in its own --help (mlemp-client help run)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene in this process and write its run directory.
    #[command(after_help = help::RUN)]
    Run(run::RunArgs),
    /// Time a scene to its stop criterion (median of repeated runs, CPU seconds) beside its error.
    #[command(after_help = help::BENCH)]
    Bench(bench::BenchArgs),
    /// The seed's interpolation study: L2 error, observed order and fallback fraction per scheme.
    #[command(after_help = help::INTERP_STUDY)]
    InterpStudy(interp_study::InterpStudyArgs),
    /// Check a scene and print every error with its JSON pointer.
    #[command(after_help = help::VALIDATE)]
    Validate(validate::ValidateArgs),
    /// Validate a scene locally, submit it to a server and print the job id; with --wait follow
    /// it and download its run directory.
    #[command(after_help = help::SUBMIT)]
    Submit(submit::SubmitArgs),
    /// Follow a job's progress until it ends.
    #[command(after_help = help::with_exit_codes(help::WATCH))]
    Watch(watch::WatchArgs),
    /// Show one job.
    #[command(after_help = help::with_exit_codes(help::STATUS))]
    Status(IdArgs),
    /// List jobs, newest first.
    #[command(after_help = help::with_exit_codes(help::LIST))]
    List(list::ListArgs),
    /// Cancel a job (idempotent; a finished job is left as it is).
    #[command(after_help = help::with_exit_codes(help::CANCEL))]
    Cancel(IdArgs),
    /// Remove a finished job and its files from the server (a running job: cancel it first).
    #[command(after_help = help::with_exit_codes(help::DELETE))]
    Delete(IdArgs),
    /// Download a job's fields as JSON, NumPy .npy or legacy VTK.
    #[command(after_help = help::with_exit_codes(help::FIELDS))]
    Fields(fields::FieldsArgs),
    /// Show a finished job's result.json (status, metrics, probes).
    #[command(after_help = help::with_exit_codes(help::RESULT))]
    Result(IdArgs),
    /// Compare a run directory's error metrics with a tolerance (exit 1 beyond it).
    #[command(after_help = help::COMPARE)]
    Compare(compare::CompareArgs),
    /// Plot a run directory: speed heat map with velocity arrows and the probe profiles
    /// (against Ghia et al. 1982 for cavity runs) as a PNG.
    #[command(after_help = help::PLOT)]
    Plot(plot_cmd::PlotArgs),
    /// Run a parameter study (every variant of a study file, locally or on a server): error,
    /// CPU seconds, steps and peak memory per variant as study.csv, study.json and a Pareto plot.
    #[command(after_help = help::STUDY)]
    Study(study_cmd::StudyArgs),
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish) to stdout.
    #[command(after_help = help::COMPLETIONS)]
    Completions(completions::CompletionsArgs),
}

/// Local commands that only write to stdout/stderr and files: with the default SIGPIPE action
/// they end quietly when the reader goes away (`mlemp-client run ... | head`) instead of
/// panicking on a broken pipe. Commands that talk to a server keep Rust's ignored SIGPIPE (a
/// closed socket is an error to report, not a signal).
fn restore_sigpipe() {
    #[cfg(unix)]
    // SAFETY: called once at start-up, before any thread exists; SIG_DFL is a valid action.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if matches!(
        cli.command,
        Command::Run(_)
            | Command::Bench(_)
            | Command::InterpStudy(_)
            | Command::Validate(_)
            | Command::Compare(_)
            | Command::Plot(_)
    ) {
        restore_sigpipe();
    }
    match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Bench(args) => bench::bench(&args),
        Command::InterpStudy(args) => interp_study::run(&args),
        Command::Validate(a) => validate::validate(&a),
        Command::Submit(a) => submit::submit(&a),
        Command::Watch(a) => watch::watch(&a),
        Command::Status(a) => status::status(&a),
        Command::List(a) => list::list(&a),
        Command::Cancel(a) => cancel::cancel(&a),
        Command::Delete(a) => delete::delete(&a),
        Command::Fields(a) => fields::fields(&a),
        Command::Result(a) => result::result(&a),
        Command::Compare(a) => compare::compare(&a),
        Command::Plot(a) => plot_cmd::plot(&a),
        Command::Study(a) => study_cmd::study(&a),
        Command::Completions(a) => completions::completions::<Cli>(&a),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;
    use clap_complete::Shell;

    #[test]
    fn the_command_line_definition_is_consistent() {
        Cli::command().debug_assert();
    }

    #[test]
    fn every_subcommand_has_examples_in_its_help() {
        let cmd = Cli::command();
        let mut n = 0;
        for sub in cmd.get_subcommands() {
            let text = sub
                .get_after_help()
                .map(ToString::to_string)
                .unwrap_or_default();
            assert!(
                text.contains("Examples:\n  mlemp-client "),
                "`{}` --help has no examples",
                sub.get_name()
            );
            assert!(
                text.contains(&format!("mlemp-client {}", sub.get_name())),
                "`{}` examples do not run `{}`",
                sub.get_name(),
                sub.get_name()
            );
            n += 1;
        }
        assert!(n >= 14, "{n} subcommands");
    }

    #[test]
    fn completion_scripts_name_every_subcommand() {
        let names: Vec<String> = Cli::command()
            .get_subcommands()
            .map(|c| c.get_name().to_string())
            .collect();
        for shell in [
            Shell::Bash,
            Shell::Zsh,
            Shell::Fish,
            Shell::PowerShell,
            Shell::Elvish,
        ] {
            let script = completions::completion_script(shell, &mut Cli::command());
            let text = String::from_utf8(script).expect("utf-8 script");
            assert!(text.len() > 1000, "{shell}: {} bytes", text.len());
            for n in &names {
                assert!(text.contains(n.as_str()), "{shell} script lacks `{n}`");
            }
            if shell == Shell::Bash {
                // bash dispatches on "<bin>,<subcommand>)" for every subcommand
                for n in &names {
                    let case = format!("mlemp__client,{n})");
                    assert!(text.contains(&case), "bash script lacks the case {case}");
                }
            }
        }
    }
}
