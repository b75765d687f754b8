//! mlemp-client: run scenes locally, validate them, submit them to a server, plot and compare
//! run directories, and run parameter studies.

mod bench;
mod centre_field;
mod compare;
mod fields_cmd;
mod help;
mod http;
mod interp_study;
mod jobs;
mod plot;
mod run;
mod rundir;
mod streamlines;
mod study;
mod submit;
mod watch;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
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
    Validate {
        /// Scene file (JSON).
        scene: PathBuf,
        /// Override a scene value: `--set grid.nx=32` (dotted path, JSON value).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Validate a scene locally, submit it to a server and print the job id; with --wait follow
    /// it and download its run directory.
    #[command(after_help = SUBMIT_HELP)]
    Submit(submit::SubmitArgs),
    /// Follow a job's progress until it ends.
    #[command(after_help = help::with_exit_codes(help::WATCH))]
    Watch(jobs::WatchArgs),
    /// Show one job.
    #[command(after_help = help::with_exit_codes(help::STATUS))]
    Status(jobs::IdArgs),
    /// List jobs, newest first.
    #[command(after_help = help::with_exit_codes(help::LIST))]
    List(jobs::ListArgs),
    /// Cancel a job (idempotent; a finished job is left as it is).
    #[command(after_help = help::with_exit_codes(help::CANCEL))]
    Cancel(jobs::IdArgs),
    /// Download a job's fields as JSON, NumPy .npy or legacy VTK.
    #[command(after_help = help::with_exit_codes(help::FIELDS))]
    Fields(fields_cmd::FieldsArgs),
    /// Show a finished job's result.json (status, metrics, probes).
    #[command(after_help = help::with_exit_codes(help::RESULT))]
    Result(jobs::IdArgs),
    /// Compare a run directory's error metrics with a tolerance (exit 1 beyond it).
    #[command(after_help = help::COMPARE)]
    Compare(compare::CompareArgs),
    /// Plot a run directory: speed heat map with velocity arrows and the probe profiles
    /// (against Ghia et al. 1982 for cavity runs) as a PNG.
    #[command(after_help = help::PLOT)]
    Plot(plot::PlotArgs),
    /// Run a parameter study (every variant of a study file, locally or on a server): error,
    /// CPU seconds, steps and peak memory per variant as study.csv, study.json and a Pareto plot.
    #[command(after_help = help::STUDY)]
    Study(study::StudyArgs),
    /// Print a shell completion script (bash, zsh, fish, powershell, elvish) to stdout.
    #[command(after_help = help::COMPLETIONS)]
    Completions(help::CompletionsArgs),
}

const SUBMIT_HELP: &str = "Examples:
  mlemp-client submit cases/cavity-re100.json
  mlemp-client submit cases/cavity-re100.json --set grid.nx=32 --set grid.ny=32 --wait --out runs/c32
  MLEMP_SERVER=http://host:8080 MLEMP_TOKEN=secret mlemp-client submit cases/couette-re100.json --wait

Ctrl-C while waiting asks (on a terminal) whether to cancel the job; --cancel-on-interrupt
cancels without asking; on a non-terminal the job is left running (exit 130).

Exit codes:
  0    the job succeeded (or, without --wait, was accepted)
  1    the job failed (diverged, deadline exceeded, unsupported, internal)
  2    invalid scene (checked locally, or 422 from the server)
  3    the job was cancelled
  4    the server could not be reached
  5    401/403: missing or wrong token (--token / MLEMP_TOKEN)
  6    other errors: queue full, bad response, I/O
  130  interrupted (Ctrl-C); the job keeps running on the server";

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
            | Command::Validate { .. }
            | Command::Compare(_)
            | Command::Plot(_)
    ) {
        restore_sigpipe();
    }
    match cli.command {
        Command::Run(args) => run::run(&args),
        Command::Bench(args) => bench::bench(&args),
        Command::InterpStudy(args) => interp_study::run(&args),
        Command::Validate { scene, set } => match run::load_scene(&scene, &set) {
            Ok(s) => {
                println!(
                    "{}: ok ({}x{} cells, {} particles per cell)",
                    scene.display(),
                    s.grid.nx,
                    s.grid.ny,
                    s.particles.per_cell
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprint!("{e}");
                ExitCode::from(2)
            }
        },
        Command::Submit(a) => submit::submit(&a),
        Command::Watch(a) => jobs::watch(&a),
        Command::Status(a) => jobs::status(&a),
        Command::List(a) => jobs::list(&a),
        Command::Cancel(a) => jobs::cancel(&a),
        Command::Fields(a) => fields_cmd::fields(&a),
        Command::Result(a) => jobs::result(&a),
        Command::Compare(a) => compare::compare(&a),
        Command::Plot(a) => plot::plot(&a),
        Command::Study(a) => study::study(&a),
        Command::Completions(a) => help::completions::<Cli>(&a),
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
            let script = help::completion_script(shell, &mut Cli::command());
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
