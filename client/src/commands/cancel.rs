//! `mlemp-client cancel ID`: cancel a job (idempotent; a finished job is left as it is).

use super::{IdArgs, block, print_json};
use crate::http::{clean, status_name};
use mlemp_api::JobStatus;
use std::process::ExitCode;

/// Cancel job `a.id`; exit 0 whether it was running, queued or already finished.
pub fn cancel(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        let job = api.cancel(&a.id).await?;
        if a.json {
            print_json(&job);
        } else {
            let note = match job.status {
                JobStatus::Cancelled => "cancelled",
                JobStatus::Running => "cancel requested (stops before its next step)",
                _ => "already finished: left as it is",
            };
            println!("job {} {}: {note}", clean(&job.id), status_name(job.status));
        }
        Ok(ExitCode::SUCCESS)
    })
}
