//! `mlemp-client validate SCENE`: check a scene and print every error with its JSON pointer.

use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct ValidateArgs {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// Override a scene value: `--set grid.nx=32` (dotted path, JSON value).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
}

/// Exit 0 with a one-line summary, or 2 with every error.
pub fn validate(a: &ValidateArgs) -> ExitCode {
    match super::run::load_scene(&a.scene, &a.set) {
        Ok(s) => {
            println!(
                "{}: ok ({}x{} cells, {} particles per cell)",
                a.scene.display(),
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
    }
}
