//! The worker side of a shared queue ([`crate::store::SharedQueue`], PostgreSQL): claiming
//! jobs with a lease, renewing the leases by heartbeat, and taking over a job whose worker
//! stopped (it resumes from its last checkpoint, as after a restart: see `recovery`).
//!
//! Retries: a job whose worker vanished (an infrastructure failure) is claimed again once its
//! lease has expired and a backoff has passed, `retry_backoff * 2^(attempts - 1)` after the
//! lease ran out, at most [`MAX_ATTEMPTS`] claims in all; after that it fails with reason
//! `internal`. A job that ended (succeeded, failed as diverged or invalid, cancelled) is final
//! and never claimed again, so deterministic failures are not retried.
//!
//! Database outages: a failing claim or heartbeat is logged and retried with a backoff that
//! doubles up to [`MAX_BACKOFF`]; running jobs go on meanwhile (their checkpoints are skipped,
//! their final result is held until the database is back: `finish`).

use super::finish::{job_done, synthetic_result};
use super::live::Live;
use super::recovery::requeue_interrupted;
use super::{JobManager, lock};
use crate::record::JobStatus;
use crate::store::{Claim, SharedQueue, StoreError};
use crate::time::now_ms;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::{Duration, Instant};

/// Claims of one job before it fails instead of being taken over again.
pub const MAX_ATTEMPTS: u32 = 5;
/// Longest wait between retries of a failing claim, heartbeat or final write.
pub const MAX_BACKOFF: Duration = Duration::from_secs(5);

/// Lease settings of a node on a shared queue.
#[derive(Debug, Clone, Copy)]
pub struct LeaseConfig {
    /// How long a claim or heartbeat holds a job: another worker takes it over this long after
    /// the last heartbeat. Default: 15 s.
    pub lease: Duration,
    /// Heartbeat period (renews every lease this node holds). Default: lease / 3.
    pub heartbeat: Duration,
    /// How often an idle worker polls for claimable jobs. Default: 200 ms.
    pub poll: Duration,
    /// Base of the retry backoff after a lost lease: the k-th takeover of a job waits
    /// `retry_backoff * 2^(k - 1)` past the lease's end. Default: lease / 10.
    pub retry_backoff: Duration,
}

impl LeaseConfig {
    /// Settings for a lease of `lease` (heartbeat every third of it, poll every 200 ms or
    /// lease / 5, whichever is shorter, retry backoff lease / 10).
    pub fn with_lease(lease: Duration) -> LeaseConfig {
        LeaseConfig {
            lease,
            heartbeat: lease / 3,
            poll: (lease / 5).min(Duration::from_millis(200)),
            retry_backoff: lease / 10,
        }
    }
}

/// The next wait of a doubling backoff, at most [`MAX_BACKOFF`].
pub(super) fn next_backoff(d: Duration) -> Duration {
    (d * 2).min(MAX_BACKOFF)
}

impl Default for LeaseConfig {
    fn default() -> Self {
        LeaseConfig::with_lease(Duration::from_secs(15))
    }
}

/// Next job for a worker on a shared queue (polls; returns None once the manager stops).
pub(super) fn next(mgr: &JobManager, q: &dyn SharedQueue) -> Option<Arc<Live>> {
    let mut wait = mgr.lease.poll;
    loop {
        if lock(&mgr.inner).stopping {
            return None;
        }
        match q.claim(mgr.lease.lease, mgr.lease.retry_backoff) {
            Ok(Some(c)) => {
                wait = mgr.lease.poll;
                match adopt(mgr, c) {
                    Ok(Some(l)) => return Some(l),
                    Ok(None) => continue,
                    Err(e) => tracing::warn!(error = %e, "claimed job could not be started"),
                }
            }
            Ok(None) => wait = mgr.lease.poll,
            Err(e) => {
                tracing::warn!(error = %e, retry_in_ms = wait.as_millis() as u64, "claiming a job failed; retrying");
                wait = next_backoff(wait);
            }
        }
        let g = lock(&mgr.inner);
        if g.stopping {
            return None;
        }
        let _ = mgr.cv.wait_timeout(g, wait);
    }
}

/// Take a claimed job into this node: a job whose previous worker stopped is re-queued from its
/// checkpoint; one claimed too often fails; None when it was finished here instead of run.
fn adopt(mgr: &JobManager, c: Claim) -> Result<Option<Arc<Live>>, StoreError> {
    let mut job = c.job;
    if job.status == JobStatus::Running {
        requeue_interrupted(mgr.store.as_ref(), &mut job, now_ms())?;
        mgr.store.put_job(&job)?;
    }
    tracing::info!(job = %job.id, attempt = c.attempts, takeover = c.lease_expired, "claimed");
    let live = Live::relayed(job, Some(mgr.store.clone()));
    lock(&mgr.inner).live.insert(live.id.clone(), live.clone());
    if c.cancel_requested {
        live.cancel.cancel();
        live.set_state(|j| j.cancel_requested = true);
    }
    if c.attempts > MAX_ATTEMPTS {
        let job = live.job();
        let scene = mgr.load_scene(&job.id)?;
        let result = synthetic_result(
            &job,
            mlemp_core::Status::Failed,
            Some(mlemp_core::Reason::Internal),
            &format!("given up after {MAX_ATTEMPTS} claims: the workers running it kept stopping"),
        );
        let done = job_done(&job, &result, JobStatus::Failed);
        if let Err(e) = mgr.finish(&live, done, &scene, &result, &[], None) {
            lock(&mgr.inner).live.remove(&live.id);
            return Err(e);
        }
        return Ok(None);
    }
    Ok(Some(live))
}

/// The heartbeat loop: renew the leases of the jobs this node runs every `heartbeat`; a job
/// whose lease was lost is interrupted (its writes would be refused), a cancellation requested
/// on any node cancels it; report this node's step counter. A failing heartbeat (database
/// down) is retried sooner, every `heartbeat / 4`, until it works. Returns when `hb_stop` is
/// set.
pub(super) fn heartbeat(mgr: Arc<JobManager>) {
    let Some(q) = mgr.store.shared() else { return };
    let mut last = Instant::now();
    let mut period = mgr.lease.heartbeat;
    let mut failing = false;
    while !mgr.hb_stop.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(20).min(mgr.lease.heartbeat));
        if last.elapsed() < period {
            continue;
        }
        last = Instant::now();
        let live: Vec<Arc<Live>> = lock(&mgr.inner).live.values().cloned().collect();
        let ids: Vec<String> = live.iter().map(|l| l.id.clone()).collect();
        let held = q
            .heartbeat(&ids, mgr.lease.lease)
            .and_then(|h| q.report_node(mgr.steps.load(Ordering::Relaxed)).map(|()| h));
        let held = match held {
            Ok(h) => {
                if failing {
                    tracing::info!("heartbeat works again");
                }
                failing = false;
                period = mgr.lease.heartbeat;
                h
            }
            Err(e) => {
                if !failing {
                    tracing::warn!(error = %e, "heartbeat failed; retrying");
                }
                failing = true;
                period = mgr.lease.heartbeat / 4;
                continue;
            }
        };
        for l in &live {
            match held.iter().find(|h| h.id == l.id) {
                None => {
                    tracing::warn!(job = %l.id, "lease lost: stopping the job here");
                    l.interrupt.store(true, Ordering::SeqCst);
                }
                Some(h) if h.cancel_requested && !l.cancel.is_cancelled() => {
                    l.cancel.cancel();
                    l.set_state(|j| j.cancel_requested = true);
                }
                Some(_) => {}
            }
        }
    }
}
