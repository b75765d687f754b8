//! How a job ends: its final record from the run result, the run-directory files stored with
//! it, and the announcement to subscribers.

use super::codec::to_msgpack;
use super::live::Live;
use super::{FIELDS_BIN, JobManager, PARTICLES_BIN, lock};
use crate::record::{JobReason, JobRecord, JobStatus};
use crate::store::StoreError;
use crate::time::now_ms;
use mlemp_core::particles::Particles;
use mlemp_core::{Diagnostics, Fields, RunResult, Scene, simulation::VERSION};
use std::collections::BTreeMap;

impl JobManager {
    /// Store a finished job (files + final record, checkpoint dropped), then announce it.
    pub(super) fn finish(
        &self,
        live: &Live,
        job: JobRecord,
        scene: &Scene,
        result: &RunResult,
        records: &[Diagnostics],
        out: Option<(&Fields, &Particles)>,
    ) -> Result<(), StoreError> {
        let mut files: Vec<(String, Vec<u8>)> = match out {
            Some((fields, particles)) => {
                let mut f: Vec<(String, Vec<u8>)> =
                    mlemp_core::output::run_directory(scene, result, records, fields)
                        .into_iter()
                        .map(|(n, b)| (n.to_string(), b))
                        .collect();
                f.push((FIELDS_BIN.into(), to_msgpack(fields)?));
                f.push((PARTICLES_BIN.into(), to_msgpack(particles)?));
                f
            }
            None => vec![
                (
                    "scene.json".into(),
                    serde_json::to_string_pretty(scene)
                        .unwrap_or_default()
                        .into_bytes(),
                ),
                (
                    "result.json".into(),
                    serde_json::to_string_pretty(result)
                        .unwrap_or_default()
                        .into_bytes(),
                ),
                (
                    "diagnostics.csv".into(),
                    mlemp_core::output::diagnostics_csv(records).into_bytes(),
                ),
            ],
        };
        files.sort_by(|a, b| a.0.cmp(&b.0));
        self.store_final(&job, &files)?;
        lock(&self.inner).live.remove(&live.id);
        if let (Some(start), Some(end)) = (job.started_ms, job.finished_ms) {
            let mut st = lock(&self.stats);
            st.jobs += 1;
            st.total_s += end.saturating_sub(start) as f64 / 1000.0;
        }
        live.set_state(|j| *j = job.clone());
        live.snapshot_ready.notify_waiters();
        tracing::info!(job = %job.id, status = ?job.status, reason = ?job.reason, steps = job.progress.step, "job finished");
        if let Err(e) = self.prune() {
            tracing::warn!(error = %e, "pruning finished jobs failed");
        }
        Ok(())
    }
}

impl JobManager {
    /// Store a final result; while the database is unavailable, hold it and retry with a
    /// doubling backoff (the job's lease may expire meanwhile: then another worker resumes it
    /// from its checkpoint and this write is refused). Gives up when the manager stops.
    fn store_final(&self, job: &JobRecord, files: &[(String, Vec<u8>)]) -> Result<(), StoreError> {
        let mut wait = std::time::Duration::from_millis(50);
        loop {
            match self.store.finish_job(job, files) {
                Err(e) if e.is_unavailable() && !lock(&self.inner).stopping => {
                    tracing::warn!(job = %job.id, error = %e, retry_in_ms = wait.as_millis() as u64, "storing the result failed; holding it");
                    std::thread::sleep(wait);
                    wait = super::shared::next_backoff(wait);
                }
                r => return r,
            }
        }
    }
}

/// A result.json for a job that ended without a simulation to ask (cancelled while queued,
/// setup failure, solver panic).
pub(super) fn synthetic_result(
    job: &JobRecord,
    status: mlemp_core::Status,
    reason: Option<mlemp_core::Reason>,
    message: &str,
) -> RunResult {
    RunResult {
        status,
        reason,
        stopped_by: None,
        message: message.into(),
        steps: job.progress.step,
        t: job.progress.t,
        wall_s: 0.0,
        cpu_s: None,
        version: VERSION.into(),
        last: job.last,
        probes: BTreeMap::new(),
        metrics: BTreeMap::new(),
        points: None,
    }
}

/// The final record of a job from its result.
pub(super) fn job_done(job: &JobRecord, result: &RunResult, status: JobStatus) -> JobRecord {
    let mut j = job.clone();
    j.status = status;
    j.reason = result.reason.map(JobReason::from);
    j.stopped_by = result.stopped_by;
    j.message = Some(result.message.clone());
    j.finished_ms = Some(now_ms());
    j.progress.step = result.steps;
    j.progress.t = result.t;
    if j.progress.t_end > 0.0 {
        j.progress.fraction = (result.t / j.progress.t_end).clamp(0.0, 1.0);
    }
    j.last = result.last.or(j.last);
    j.cancel_requested = false;
    j
}
