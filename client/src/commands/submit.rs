//! `mlemp-client submit SCENE`: validate locally, POST /v1/jobs, print the job id; with
//! `--wait` follow the job and download its run directory.

use crate::follow::{self, OnInterrupt, Outcome};
use crate::http::{self, Api, ApiError, ServerArgs, code};
use clap::Args;
use mlemp_api::JobStatus;
use mlemp_core::scene::apply_override;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Args)]
pub struct SubmitArgs {
    /// Scene file (JSON).
    pub scene: PathBuf,
    /// Override a scene value: `--set grid.nx=32` (dotted path, JSON value). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    pub set: Vec<String>,
    /// Follow the job until it ends (progress on stderr / plain lines on a non-terminal),
    /// then download its run directory into --out.
    #[arg(long)]
    pub wait: bool,
    /// Run directory to download into with --wait. Default: runs/<job id>.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// On Ctrl-C while waiting, cancel the job (and wait until it is cancelled) without asking.
    #[arg(long)]
    pub cancel_on_interrupt: bool,
    /// Print only the job id (and errors).
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub srv: ServerArgs,
}

/// The scene as JSON with the overrides applied (what `run` parses).
fn scene_value(path: &Path, set: &[String]) -> Result<Value, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("cannot read {}: {e}\n", path.display()))?;
    let mut v: Value = serde_json::from_str(&text)
        .map_err(|e| format!("{}: invalid JSON: {e}\n", path.display()))?;
    for a in set {
        apply_override(&mut v, a).map_err(|e| format!("{e}\n"))?;
    }
    Ok(v)
}

pub fn submit(args: &SubmitArgs) -> ExitCode {
    // the same loader (and the same error text, with pointers) as `run` and `validate`
    if let Err(e) = super::run::load_scene(&args.scene, &args.set) {
        eprint!("{e}");
        return ExitCode::from(code::INVALID);
    }
    let value = match scene_value(&args.scene, &args.set) {
        Ok(v) => v,
        Err(e) => {
            eprint!("{e}");
            return ExitCode::from(code::INVALID);
        }
    };
    let rt = match http::runtime() {
        Ok(r) => r,
        Err(e) => return e.report(&args.srv.server),
    };
    match rt.block_on(go(args, &value)) {
        Ok(c) => c,
        Err(e) => e.report(&args.srv.server),
    }
}

async fn go(args: &SubmitArgs, value: &Value) -> Result<ExitCode, ApiError> {
    let api = Api::new(&args.srv)?;
    let job = api.submit(value).await?;
    let id = job.id.clone();
    if id.is_empty() {
        return Err(ApiError::Other(
            "the server answered without a job id".into(),
        ));
    }
    if args.quiet || !args.wait {
        println!("{id}");
    } else {
        println!("submitted job {id} ({})", http::clean(&job.name));
    }
    if !args.wait {
        return Ok(ExitCode::SUCCESS);
    }
    let on_int = if args.cancel_on_interrupt {
        OnInterrupt::Cancel
    } else {
        OnInterrupt::Ask
    };
    finish(&api, &id, on_int, args.out.as_deref(), args.quiet).await
}

/// Follow `id` to its end, download its run directory, and turn its status into an exit code.
pub async fn finish(
    api: &Api,
    id: &str,
    on_int: OnInterrupt,
    out: Option<&Path>,
    quiet: bool,
) -> Result<ExitCode, ApiError> {
    let job = match follow::follow(api, id, on_int, quiet).await? {
        Outcome::Final(j) => j,
        Outcome::Detached => return Ok(ExitCode::from(code::INTERRUPTED)),
    };
    let summary = follow::summary(&job);
    if job.status == JobStatus::Succeeded {
        if !quiet {
            println!("{summary}");
        }
    } else {
        eprintln!("{summary}");
    }
    let default = PathBuf::from("runs").join(id);
    let dir = out.unwrap_or(&default);
    match follow::download(api, id, dir).await {
        Ok(files) if files.is_empty() => {
            if !quiet {
                println!("no run directory to download");
            }
        }
        Ok(files) => {
            if !quiet {
                println!("{} files -> {}", files.len(), dir.display());
            }
        }
        // a failed or cancelled job may have no files: its status decides the exit code
        Err(e) if job.status != JobStatus::Succeeded => {
            if !quiet {
                eprintln!("(no run directory downloaded: {})", e.message());
            }
        }
        Err(e) => return Err(e),
    }
    Ok(ExitCode::from(http::status_code(&job)))
}
