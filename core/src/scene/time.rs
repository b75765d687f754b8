//! Time-step control and stop criteria.

use serde::{Deserialize, Serialize};

/// Time-step control: a fixed `dt`, or adaptive from `cfl` and the viscous limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct TimeSpec {
    /// Fixed step, T. When set, `cfl` is only used for diagnostics. Default: null (adaptive).
    pub dt: Option<f64>,
    /// Courant number target for the adaptive step: dt = cfl h / |u|max, and with the explicit
    /// viscous schemes also at most half their stability limit (0.5 h^2 / (4 nu) for `grid`).
    /// Default: 0.5.
    pub cfl: f64,
}

impl Default for TimeSpec {
    fn default() -> Self {
        TimeSpec { dt: None, cfl: 0.5 }
    }
}

/// Stop criteria; the first one met ends the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Stop {
    /// End time, T. Default: 30.
    pub t_end: f64,
    /// Steady-state tolerance on `steady_residual` (max |du_g| / dt, L/T^2; with
    /// `output.average_over` the change of consecutive window means per unit time). Default: null.
    pub steady_tol: Option<f64>,
    /// Step limit. Default: 200000.
    pub max_steps: u64,
    /// Wall-clock limit, s; reaching it fails the run as `deadline_exceeded`. Default: null.
    pub wall_time_s: Option<f64>,
}

impl Default for Stop {
    fn default() -> Self {
        Stop {
            t_end: 30.0,
            steady_tol: None,
            max_steps: 200_000,
            wall_time_s: None,
        }
    }
}
