//! Job resources: the stored record, its API view (with progress, ETA and links) and the
//! websocket events. State machine: queued -> running -> succeeded | failed | cancelled
//! (a running job interrupted by a crash or shutdown goes back to queued with `restart` set).

use mlemp_core::{Diagnostics, Reason, StopCause};
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// Job status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    Queued,
    Running,
    Succeeded,
    Failed,
    Cancelled,
}

impl JobStatus {
    /// True for succeeded, failed and cancelled.
    pub fn is_final(self) -> bool {
        matches!(
            self,
            JobStatus::Succeeded | JobStatus::Failed | JobStatus::Cancelled
        )
    }

    /// Parse a query-string value.
    pub fn parse(s: &str) -> Option<JobStatus> {
        Some(match s {
            "queued" => JobStatus::Queued,
            "running" => JobStatus::Running,
            "succeeded" => JobStatus::Succeeded,
            "failed" => JobStatus::Failed,
            "cancelled" => JobStatus::Cancelled,
            _ => return None,
        })
    }
}

/// Why a job did not succeed (stable snake_case codes; the core's `Reason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum JobReason {
    /// Non-finite or exploding values.
    Diverged,
    /// `stop.wall_time_s` reached.
    DeadlineExceeded,
    /// Cancelled by a client.
    Cancelled,
    /// The scene cannot be run by this build.
    Unsupported,
    /// A server or solver bug (e.g. a caught solver panic); details are in the server log.
    Internal,
}

impl From<Reason> for JobReason {
    fn from(r: Reason) -> Self {
        match r {
            Reason::Diverged => JobReason::Diverged,
            Reason::DeadlineExceeded => JobReason::DeadlineExceeded,
            Reason::Cancelled => JobReason::Cancelled,
            Reason::Unsupported => JobReason::Unsupported,
            Reason::Internal => JobReason::Internal,
        }
    }
}

/// Where a restarted job resumed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RestartFrom {
    /// From its last checkpoint.
    Checkpoint,
    /// From the beginning (no checkpoint had been written).
    Start,
}

/// The last restart of a job whose run was interrupted (crash or shutdown).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RestartInfo {
    pub from: RestartFrom,
    /// Step it resumed at (0 from the start).
    pub step: u64,
    /// When the server picked it up again, unix ms.
    pub at_ms: u64,
}

/// How far a job is.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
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
    pub id: String,
    pub name: String,
    pub status: JobStatus,
    pub reason: Option<JobReason>,
    pub stopped_by: Option<StopCause>,
    pub message: Option<String>,
    pub created_ms: u64,
    pub started_ms: Option<u64>,
    pub finished_ms: Option<u64>,
    pub progress: Progress,
    pub last: Option<Diagnostics>,
    pub cancel_requested: bool,
    pub restarts: u32,
    pub restart: Option<RestartInfo>,
    pub idempotency_key: Option<String>,
    /// Step and fraction at which the current run began (non-zero after a restart; for the ETA).
    #[serde(default)]
    pub run_start_step: u64,
    #[serde(default)]
    pub run_start_fraction: f64,
    /// Progress at the last checkpoint (where a restart resumes).
    #[serde(default)]
    pub checkpoint_progress: Option<Progress>,
}

/// Progress with an ETA, as served.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, ToSchema)]
pub struct ProgressView {
    pub step: u64,
    /// Simulated time reached, T.
    pub t: f64,
    /// `stop.t_end`, T.
    pub t_end: f64,
    /// t / t_end in [0, 1].
    pub fraction: f64,
    /// Estimated seconds left (running jobs after a warm-up of 10 steps and 0.5 s).
    pub eta_s: Option<f64>,
}

/// Links of a job.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct JobLinks {
    #[serde(rename = "self")]
    pub self_: String,
    pub events: String,
    pub fields: String,
    pub particles: String,
    pub result: String,
    pub probes: String,
    pub files: String,
}

/// Restart information as served.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct RestartView {
    pub from: RestartFrom,
    pub step: u64,
    /// RFC 3339.
    pub at: String,
}

/// The per-step diagnostics record (DESIGN section 4; `mlemp_core::Diagnostics`), for the
/// OpenAPI document only: a test checks that its field names match the core's record.
#[derive(Debug, Clone, Serialize, ToSchema)]
#[schema(as = Diagnostics)]
pub struct DiagnosticsDoc {
    pub step: u64,
    pub t: f64,
    pub dt: f64,
    pub kinetic_energy: f64,
    pub div_grid_max: f64,
    pub div_particle_max: f64,
    pub steady_residual: f64,
    pub cfl: f64,
    pub particles: u64,
    pub empty_cells: u64,
    pub eps_fallback_fraction: Option<f64>,
    pub ms_viscous: f64,
    pub ms_p2g: f64,
    pub ms_pressure: f64,
    pub ms_g2p: f64,
    pub ms_particles: f64,
    pub flux_in: Option<f64>,
    pub flux_out: Option<f64>,
    pub particle_volume: f64,
}

/// Why a successful run stopped (`mlemp_core::StopCause`), for the OpenAPI document.
#[derive(Debug, Clone, Copy, Serialize, ToSchema)]
#[serde(rename_all = "snake_case")]
#[schema(as = StopCause)]
pub enum StopCauseDoc {
    EndTime,
    Steady,
    MaxSteps,
}

/// A job resource.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct Job {
    pub id: String,
    /// The scene's `name`.
    pub name: String,
    pub status: JobStatus,
    /// Set for failed and cancelled jobs.
    pub reason: Option<JobReason>,
    /// Set for succeeded jobs.
    #[schema(value_type = Option<StopCauseDoc>)]
    pub stopped_by: Option<StopCause>,
    /// Human-readable outcome.
    pub message: Option<String>,
    /// RFC 3339 times.
    pub created_at: String,
    pub started_at: Option<String>,
    pub finished_at: Option<String>,
    pub progress: ProgressView,
    /// The last diagnostics record.
    #[schema(value_type = Option<DiagnosticsDoc>)]
    pub last: Option<Diagnostics>,
    /// A cancel was requested and has not taken effect yet (running jobs).
    pub cancel_requested: bool,
    /// How often the run was interrupted and resumed.
    pub restarts: u32,
    pub restart: Option<RestartView>,
    pub links: JobLinks,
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

/// A websocket event (JSON text frames, `type` tag).
#[derive(Debug, Clone, Serialize, ToSchema)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// Sent first, and again after the subscriber fell behind (`resync: true`): the job and its
    /// recent diagnostics records (oldest first).
    Snapshot {
        job: Job,
        #[schema(value_type = Vec<DiagnosticsDoc>)]
        recent: Vec<Diagnostics>,
        resync: bool,
    },
    /// One live diagnostics record.
    Record {
        #[schema(value_type = DiagnosticsDoc)]
        record: Diagnostics,
    },
    /// A state change; the last one of a socket is final (succeeded, failed or cancelled),
    /// after which the server closes the socket normally.
    State { job: Job },
}
