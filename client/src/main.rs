//! mlemp-client: run scenes locally, validate them (and, later, submit them to a server).

mod bench;
mod interp_study;
mod run;
mod rundir;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "mlemp-client",
    version,
    about = "MLEMP flow simulations: run scenes locally and inspect the results",
    after_help = "Examples:\n  mlemp-client run cases/cavity.json --out runs/cavity\n  mlemp-client run cases/cavity-re100.json --set grid.nx=32 --set grid.ny=32 --out runs/c32\n  mlemp-client validate cases/step-re100.json"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene in this process and write its run directory.
    Run(run::RunArgs),
    /// Time a scene to its stop criterion (median of repeated runs, CPU seconds) beside its error.
    Bench(bench::BenchArgs),
    /// The seed's interpolation study: L2 error, observed order and fallback fraction per scheme.
    InterpStudy(interp_study::InterpStudyArgs),
    /// Check a scene and print every error with its JSON pointer.
    Validate {
        /// Scene file (JSON).
        scene: PathBuf,
        /// Override a scene value: `--set grid.nx=32` (dotted path, JSON value).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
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
    }
}
