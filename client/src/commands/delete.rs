//! `mlemp-client delete ID`: remove a finished job and its files from the server.

use super::{IdArgs, block, print_json};
use crate::http::{ApiError, Deleted, clean, code, status_name};
use std::process::ExitCode;

/// 0 when the job is gone; a queued or running job (409) is explained and exits 6.
pub fn delete(a: &IdArgs) -> ExitCode {
    block(&a.srv, |api| async move {
        match api.delete(&a.id).await {
            Ok(Deleted::Removed) => {
                if a.json {
                    print_json(&serde_json::json!({"id": a.id, "deleted": true}));
                } else {
                    println!("job {} deleted", clean(&a.id));
                }
                Ok(ExitCode::SUCCESS)
            }
            Ok(Deleted::KeptByOldServer(job)) => {
                eprintln!(
                    "error: this server predates DELETE = remove: job {} is still there (now {}; \
                     a running job was cancelled instead), and so are its files",
                    clean(&job.id),
                    status_name(job.status)
                );
                Ok(ExitCode::from(code::OTHER))
            }
            Err(ApiError::Status(409, c, d)) => {
                eprintln!("error: 409 {}: {}", clean(&c), clean(&d));
                eprintln!(
                    "  (job {} has not finished: cancel it first with `mlemp-client cancel {}`, \
                     then delete it)",
                    clean(&a.id),
                    clean(&a.id)
                );
                Ok(ExitCode::from(code::OTHER))
            }
            Err(e) => Err(e),
        }
    })
}
