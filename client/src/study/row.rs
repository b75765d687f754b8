//! What one variant measured: its outcome, the metrics of its result.json and the study's
//! scalar error, its cost.

use super::plan::Study;
use super::variants::Variant;
use crate::commands::compare::is_max_error;
use crate::http::{self, wire_name};
use crate::wire;
use mlemp_api::{Reason, RunResult, Status};
use std::collections::BTreeMap;
use std::path::Path;

/// How a variant ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    Succeeded,
    Diverged,
    Failed,
    Cancelled,
}

impl Outcome {
    /// The name in study.csv and study.json.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Succeeded => "succeeded",
            Outcome::Diverged => "diverged",
            Outcome::Failed => "failed",
            Outcome::Cancelled => "cancelled",
        }
    }
}

/// What one variant measured.
#[derive(Debug, Clone)]
pub struct Row {
    pub id: String,
    pub picks: Vec<usize>,
    pub label: String,
    pub scheme: String,
    pub resolution: String,
    pub status: Outcome,
    /// The typed reason of a failure (`diverged`, `deadline_exceeded`, `crashed`, ...).
    pub reason: Option<String>,
    pub message: String,
    /// Max of the primary metrics (NaN when there is none or the run failed).
    pub error: f64,
    pub metrics: BTreeMap<String, f64>,
    pub cpu_s: Option<f64>,
    pub wall_s: Option<f64>,
    pub steps: Option<u64>,
    pub t: Option<f64>,
    pub peak_rss_mib: Option<f64>,
    /// The server's job id (with --server).
    pub job: Option<String>,
}

/// The study's scalar error: the largest primary metric (maximum errors, not the
/// `_instantaneous` copies); NaN when there is none or one is not finite.
pub fn primary_error(metrics: &BTreeMap<String, f64>) -> f64 {
    let prim: Vec<f64> = metrics
        .iter()
        .filter(|(k, _)| is_max_error(k) && !k.ends_with("_instantaneous"))
        .map(|(_, v)| *v)
        .collect();
    if prim.is_empty() || prim.iter().any(|v| !v.is_finite()) {
        f64::NAN
    } else {
        prim.into_iter().fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Fill a row from a run directory's result.json.
pub fn from_result(row: &mut Row, result: &RunResult) {
    row.status = match (result.status, result.reason) {
        (Status::Succeeded, _) => Outcome::Succeeded,
        (Status::Cancelled, _) => Outcome::Cancelled,
        (_, Some(Reason::Diverged)) => Outcome::Diverged,
        _ => Outcome::Failed,
    };
    row.reason = result.reason.map(|x| wire_name(&x));
    row.message = http::clean(&result.message);
    row.steps = Some(result.steps);
    row.t = Some(result.t);
    row.metrics = result.metrics.clone();
    row.error = if row.status == Outcome::Succeeded {
        primary_error(&row.metrics)
    } else {
        f64::NAN
    };
}

/// The result.json of run directory `dir`, if it reads.
pub fn read_result(dir: &Path) -> Option<RunResult> {
    let text = std::fs::read_to_string(dir.join("result.json")).ok()?;
    wire::from_str(&text).ok()
}

/// A row of variant `v` before it ran (failed, no measurements).
pub fn blank_row(study: &Study, v: &Variant) -> Row {
    Row {
        id: v.id.clone(),
        picks: v.picks.clone(),
        label: study.label(&v.picks),
        scheme: study.scheme(&v.picks),
        resolution: study.resolution(&v.picks),
        status: Outcome::Failed,
        reason: None,
        message: String::new(),
        error: f64::NAN,
        metrics: BTreeMap::new(),
        cpu_s: None,
        wall_s: None,
        steps: None,
        t: None,
        peak_rss_mib: None,
        job: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primary_error_is_the_largest_maximum_error() {
        let m: BTreeMap<String, f64> = [
            ("ghia_u_max_abs", 0.02),
            ("ghia_v_max_abs", 0.03),
            ("ghia_u_rms", 0.5),
            ("ghia_v_max_abs_instantaneous", 0.9),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        assert_eq!(primary_error(&m), 0.03);
        let c: BTreeMap<String, f64> = [("couette_max_err_over_u".to_string(), 0.004)].into();
        assert_eq!(primary_error(&c), 0.004);
        assert!(primary_error(&BTreeMap::new()).is_nan());
    }
}
