//! result.json: the outcome, last record, probes and metrics of a finished run.

use crate::output::diagnostics::{Diagnostics, Reason, Status, StopCause};
use crate::output::fields::ProbeResult;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The result.json of a run directory (DESIGN section 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunResult {
    pub status: Status,
    pub reason: Option<Reason>,
    pub stopped_by: Option<StopCause>,
    pub message: String,
    pub steps: u64,
    pub t: f64,
    pub wall_s: f64,
    /// Process CPU seconds, filled in by the caller (core cannot measure it portably).
    pub cpu_s: Option<f64>,
    pub version: String,
    pub last: Option<Diagnostics>,
    pub probes: BTreeMap<String, ProbeResult>,
    pub metrics: BTreeMap<String, f64>,
}
