//! result.json: the outcome, last record, probes and metrics of a finished run.

use crate::output::diagnostics::{Diagnostics, Reason, Status, StopCause};
use crate::output::fields::ProbeResult;
use crate::output::point_series::PointSeries;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The result.json of a run directory (DESIGN section 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    /// How the run ended.
    pub status: Status,
    /// Why it did not succeed (None when it did).
    pub reason: Option<Reason>,
    /// Stop cause of a successful run.
    pub stopped_by: Option<StopCause>,
    /// Human-readable detail of the outcome.
    pub message: String,
    /// Steps taken in total.
    pub steps: u64,
    /// Simulated time at the end, T.
    pub t: f64,
    /// Wall-clock seconds spent in `run` (resumed runs included).
    pub wall_s: f64,
    /// Process CPU seconds, filled in by the caller (core cannot measure it portably).
    pub cpu_s: Option<f64>,
    /// Version of mlemp-core that produced the run.
    pub version: String,
    /// The last diagnostics record (None when no step was taken).
    pub last: Option<Diagnostics>,
    /// Line probes of the final fields, by probe name.
    pub probes: BTreeMap<String, ProbeResult>,
    /// Metrics against the scene's references, by name.
    pub metrics: BTreeMap<String, f64>,
    /// Point-probe time series (`output.points`; also points.csv). Default: null.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<PointSeries>,
}
