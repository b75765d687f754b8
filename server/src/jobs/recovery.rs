//! Recovery of a job whose run was interrupted (server restart, or a worker whose lease
//! expired): it goes back to `queued` and resumes from its last checkpoint, or from the start
//! when it has none, recorded in `restarts` and `restart`.

use crate::record::{JobRecord, JobStatus, Progress, RestartFrom, RestartInfo};
use crate::store::{Store, StoreError};

/// Turn the record of an interrupted (`running`) job into a queued one that resumes from its
/// checkpoint (or from the start), at time `now` (ms since the epoch). The caller stores it.
///
/// # Errors
/// The checkpoint cannot be looked up.
pub(super) fn requeue_interrupted(
    store: &dyn Store,
    job: &mut JobRecord,
    now: u64,
) -> Result<(), StoreError> {
    let cp = store.get_checkpoint(&job.id)?.is_some();
    let from = if cp {
        RestartFrom::Checkpoint
    } else {
        RestartFrom::Start
    };
    let at = if cp {
        job.checkpoint_progress.unwrap_or_default()
    } else {
        Progress {
            t_end: job.progress.t_end,
            ..Progress::default()
        }
    };
    job.status = JobStatus::Queued;
    job.restarts += 1;
    job.restart = Some(RestartInfo {
        from,
        step: at.step,
        at_ms: now,
    });
    job.progress = at;
    job.started_ms = None;
    tracing::info!(job = %job.id, from = ?from, step = at.step, "resuming interrupted job");
    Ok(())
}
