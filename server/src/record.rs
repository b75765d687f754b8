//! The stored job record and its API view (`mlemp_api::Job`, with progress, ETA and links),
//! shared by `jobs` and `store` (so neither imports the other). State machine: queued ->
//! running -> succeeded | failed | cancelled (a running job interrupted by a crash or shutdown
//! goes back to queued with `restart` set).

pub use mlemp_api::{
    Event, Job, JobLinks, JobReason, JobStatus, ProgressView, RestartFrom, RestartView,
};
use mlemp_core::{Diagnostics, StopCause};
use serde::{Deserialize, Serialize};

/// The last restart of a job whose run was interrupted (crash or shutdown).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RestartInfo {
    /// What the run resumed from.
    pub from: RestartFrom,
    /// Step it resumed at (0 from the start).
    pub step: u64,
    /// When the server picked it up again, unix ms.
    pub at_ms: u64,
}

/// How far a job is.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Progress {
    /// Steps done.
    pub step: u64,
    /// Simulated time reached, T.
    pub t: f64,
    /// `stop.t_end` of the scene, T.
    pub t_end: f64,
    /// t / t_end in [0, 1].
    pub fraction: f64,
}

/// A job as stored (times in unix milliseconds).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    /// Job id.
    pub id: String,
    /// Job name.
    pub name: String,
    /// Current status.
    pub status: JobStatus,
    /// Why it did not succeed (None otherwise).
    pub reason: Option<JobReason>,
    /// Stop cause of a successful run.
    pub stopped_by: Option<StopCause>,
    /// Human-readable detail of the outcome.
    pub message: Option<String>,
    /// When it was submitted, unix ms.
    pub created_ms: u64,
    /// When it started running, unix ms.
    pub started_ms: Option<u64>,
    /// When it finished, unix ms.
    pub finished_ms: Option<u64>,
    /// How far it is.
    pub progress: Progress,
    /// The last diagnostics record.
    pub last: Option<Diagnostics>,
    /// True once a cancellation was asked for.
    pub cancel_requested: bool,
    /// How many times the run was restarted after an interruption.
    pub restarts: u32,
    /// The last restart, if any.
    pub restart: Option<RestartInfo>,
    /// The `Idempotency-Key` it was submitted with.
    pub idempotency_key: Option<String>,
    /// Step and fraction at which the current run began (non-zero after a restart; for the ETA).
    #[serde(default)]
    pub run_start_step: u64,
    /// Progress fraction at which the current run began.
    #[serde(default)]
    pub run_start_fraction: f64,
    /// Progress at the last checkpoint (where a restart resumes).
    #[serde(default)]
    pub checkpoint_progress: Option<Progress>,
    /// A stored value of this job failed its checksum (its outputs answer 410).
    #[serde(default)]
    pub damaged: bool,
}

impl JobRecord {
    /// The API view; `now_ms` for the ETA.
    pub fn view(&self, now_ms: u64) -> Job {
        let p = self.progress;
        let eta_s = match (self.status, self.started_ms) {
            (JobStatus::Running, Some(start)) => {
                let el = now_ms.saturating_sub(start) as f64 / 1000.0;
                let df = p.fraction - self.run_start_fraction;
                let steps = p.step.saturating_sub(self.run_start_step);
                (steps >= 10 && el >= 0.5 && df > 0.0).then(|| el * (1.0 - p.fraction) / df)
            }
            (s, _) if s.is_final() => Some(0.0),
            _ => None,
        };
        let base = format!("/v1/jobs/{}", self.id);
        Job {
            id: self.id.clone(),
            name: self.name.clone(),
            status: self.status,
            reason: self.reason,
            stopped_by: self.stopped_by,
            message: self.message.clone(),
            created_at: crate::time::rfc3339(self.created_ms),
            started_at: self.started_ms.map(crate::time::rfc3339),
            finished_at: self.finished_ms.map(crate::time::rfc3339),
            progress: ProgressView {
                step: p.step,
                t: p.t,
                t_end: p.t_end,
                fraction: p.fraction,
                eta_s,
            },
            last: self.last,
            cancel_requested: self.cancel_requested,
            damaged: self.damaged,
            restarts: self.restarts,
            restart: self.restart.map(|r| RestartView {
                from: r.from,
                step: r.step,
                at: crate::time::rfc3339(r.at_ms),
            }),
            links: JobLinks {
                events: format!("{base}/events"),
                fields: format!("{base}/fields"),
                particles: format!("{base}/particles"),
                result: format!("{base}/result"),
                probes: format!("{base}/probes"),
                files: format!("{base}/files"),
                self_: base,
            },
        }
    }
}
