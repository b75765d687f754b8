//! `mlemp-client watch ID`: follow a job's progress until it ends.

use super::block;
use crate::follow::{self, OnInterrupt, Outcome};
use crate::http::{self, ServerArgs, code};
use clap::Args;
use mlemp_api::JobStatus;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub struct WatchArgs {
    /// Job id.
    pub id: String,
    /// Also download the run directory into this directory when the job ends.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// On Ctrl-C, cancel the job (and wait until it is cancelled) instead of only stopping
    /// watching.
    #[arg(long)]
    pub cancel_on_interrupt: bool,
    /// No progress output.
    #[arg(long, short)]
    pub quiet: bool,
    #[command(flatten)]
    pub srv: ServerArgs,
}

/// The job's final status as the exit code (130 when interrupted).
pub fn watch(a: &WatchArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let on_int = if a.cancel_on_interrupt {
            OnInterrupt::Cancel
        } else {
            OnInterrupt::Detach
        };
        match &a.out {
            Some(out) => super::submit::finish(&api, &a.id, on_int, Some(out), a.quiet).await,
            None => match follow::follow(&api, &a.id, on_int, a.quiet).await? {
                Outcome::Final(job) => {
                    let line = follow::summary(&job);
                    if job.status == JobStatus::Succeeded {
                        println!("{line}");
                    } else {
                        eprintln!("{line}");
                    }
                    Ok(ExitCode::from(http::status_code(&job)))
                }
                Outcome::Detached => Ok(ExitCode::from(code::INTERRUPTED)),
            },
        }
    })
}
