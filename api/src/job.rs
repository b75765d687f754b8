//! The job resource as served (`GET /v1/jobs/{id}`), its status and reason codes, and the
//! websocket events (`GET /v1/jobs/{id}/events`). State machine: queued -> running ->
//! succeeded | failed | cancelled (a running job interrupted by a crash or shutdown goes back
//! to queued and counts a restart).

use mlemp_core::{Diagnostics, Reason, StopCause};
use serde::{Deserialize, Serialize};

/// Job status.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Accepted, waiting for a worker.
    Queued,
    /// A worker is stepping it.
    Running,
    /// Reached a stop criterion (`stopped_by`).
    Succeeded,
    /// Stopped with a `reason` (diverged, deadline, unsupported, internal).
    Failed,
    /// Cancelled by a client.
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum RestartFrom {
    /// From its last checkpoint.
    Checkpoint,
    /// From the beginning (no checkpoint had been written).
    Start,
}

/// Progress with an ETA, as served.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ProgressView {
    /// Steps done.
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobLinks {
    /// This job (`/v1/jobs/{id}`).
    #[serde(rename = "self")]
    pub self_: String,
    /// The websocket of live events.
    pub events: String,
    /// Cell-centred fields (json, npy, vtk).
    pub fields: String,
    /// Particle positions and velocities.
    pub particles: String,
    /// `result.json` of the run directory.
    pub result: String,
    /// Line probes.
    pub probes: String,
    /// The run-directory file list.
    pub files: String,
}

/// Restart information as served.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct RestartView {
    /// Checkpoint or start.
    pub from: RestartFrom,
    /// Step it resumed at.
    pub step: u64,
    /// RFC 3339.
    pub at: String,
}

/// A job resource.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct Job {
    /// Server-assigned id.
    pub id: String,
    /// The scene's `name`.
    pub name: String,
    /// Where it is in the state machine.
    pub status: JobStatus,
    /// Set for failed and cancelled jobs.
    pub reason: Option<JobReason>,
    /// Set for succeeded jobs.
    pub stopped_by: Option<StopCause>,
    /// Human-readable outcome.
    pub message: Option<String>,
    /// When it was accepted, RFC 3339.
    pub created_at: String,
    /// When its current run began, RFC 3339.
    pub started_at: Option<String>,
    /// When it ended, RFC 3339.
    pub finished_at: Option<String>,
    /// Steps, simulated time and ETA.
    pub progress: ProgressView,
    /// The last diagnostics record.
    pub last: Option<Diagnostics>,
    /// A cancel was requested and has not taken effect yet (running jobs).
    pub cancel_requested: bool,
    /// A stored file or record of this job failed its checksum: its outputs answer 410
    /// `corrupt_result` instead of wrong bytes.
    #[serde(default)]
    pub damaged: bool,
    /// How often the run was interrupted and resumed.
    pub restarts: u32,
    /// The last restart, if any.
    pub restart: Option<RestartView>,
    /// Related resources.
    pub links: JobLinks,
}

/// A websocket event (JSON text frames, `type` tag).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum Event {
    /// Sent first, and again after the subscriber fell behind (`resync: true`): the job and its
    /// recent diagnostics records (oldest first).
    Snapshot {
        /// The job now.
        job: Job,
        /// Recent diagnostics records, oldest first.
        recent: Vec<Diagnostics>,
        /// True when sent again after the subscriber fell behind.
        resync: bool,
    },
    /// One live diagnostics record.
    Record {
        /// The record.
        record: Diagnostics,
    },
    /// A state change; the last one of a socket is final (succeeded, failed or cancelled),
    /// after which the server closes the socket normally.
    State {
        /// The job after the change.
        job: Job,
    },
}

/// A page of jobs (`GET /v1/jobs`), newest first.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct JobPage {
    /// The jobs of this page.
    pub jobs: Vec<Job>,
    /// URL of the next page, if any.
    pub next: Option<String>,
}

/// The run directory of a finished job (`GET /v1/jobs/{id}/files`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct FileList {
    /// File names, each at `{links.files}/{name}`.
    pub files: Vec<String>,
}
