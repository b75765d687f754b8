//! What a run records: diagnostics cadence, probes, time averaging, references.

use serde::{Deserialize, Serialize};

/// A line probe sampling `n` points from `from` to `to` (L).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Probe name (key in result.json `probes`).
    pub name: String,
    /// Start point [x, y], L.
    pub from: [f64; 2],
    /// End point [x, y], L.
    pub to: [f64; 2],
    /// Number of sample points.
    pub n: usize,
}

/// A point probe: p, u and v at `at` every reported step (points.csv columns `p_{name}`,
/// `u_{name}`, `v_{name}`; a point within 1.5 cells of a solid is evaluated at itself, one on
/// or inside a solid at its nearest surface point: the pressure next to cut-cell solids by the
/// least-squares quadratic through the cells' pressures within 2.5 cells, everything else by
/// linear extrapolation along the surface normal from two fluid samples, 1.5 and 3 cells out).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct PointProbe {
    /// Point name: letters, digits and `_` (it names the columns), unique.
    pub name: String,
    /// Position [x, y], L (inside the domain).
    pub at: [f64; 2],
}

/// A published or analytic reference the run is compared against (metrics in result.json).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Reference {
    /// Ghia, Ghia & Shin (1982) cavity tables; `re` in {100, 400, 1000}.
    Ghia1982 {
        /// Reynolds number of the table (100, 400 or 1000).
        re: u32,
    },
    /// Plane Couette start-up series (lid = top wall speed, gap = domain height).
    Couette,
    /// Plane Poiseuille start-up series (body force in x, walls at y = 0 and y = height; with a
    /// free-slip top, the lower half of the channel of height 2 height).
    Poiseuille,
    /// Open Couette channel (linear inflow profile, moving top wall, outflow): the steady
    /// profile `U y / H` over the middle third and the first and last tenth of the channel.
    CouetteOpen,
    /// Open Poiseuille channel (parabolic inflow, outflow): the steady parabola with
    /// `u_max = 1.5 U_mean`, compared like `couette_open`.
    PoiseuilleOpen,
    /// Developing channel flow from a uniform inflow: development length (centreline reaching
    /// 0.99 x 1.5 U_mean) against Durst et al. (2005), and the outlet profile.
    Channel,
    /// Backward-facing step (a solid block at the lower left corner, or an inflow span above a
    /// wall on the left side): reattachment length x1/S where the bottom-wall shear changes
    /// sign, against the 2-D references at `re` = U_mean 2h / nu when tabulated (100, 389).
    BackwardFacingStep {
        /// Re = U_mean 2h / nu selecting the tabulated reference (none: no comparison).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        re: Option<f64>,
    },
    /// DFG flow around a cylinder (Schäfer & Turek 1996): `cd`, `cl` (needs `output.forces`)
    /// and `delta_p` = p(0.15, 0.2) - p(0.25, 0.2), each with `_ref` and `_rel_err` from
    /// `reference/data/cylinder_dfg.csv`.
    DfgCylinder {
        /// `2d1` (Re 20, steady) or `2d2` (Re 100, periodic).
        case: DfgCase,
    },
}

/// Reference length and velocity of the force coefficients `c = 2 F / (rho U^2 L)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Forces {
    /// Reference length L (e.g. the cylinder diameter), L (> 0).
    pub length: f64,
    /// Reference velocity U (e.g. the mean inflow speed), L/T (> 0).
    pub velocity: f64,
}

/// The DFG benchmark case (Schäfer & Turek 1996).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
pub enum DfgCase {
    /// 2D-1: Re 20, steady.
    #[serde(rename = "2d1")]
    Steady,
    /// 2D-2: Re 100, periodic: Strouhal number, force extremes over the last period and
    /// delta_p half a period after the lift maximum, from the force history.
    #[serde(rename = "2d2")]
    Periodic,
}

/// Output control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Report a diagnostics record every `every` steps. Default: 50.
    pub every: u64,
    /// Line probes. Default: none.
    pub probes: Vec<Probe>,
    /// Point probes, sampled every reported step into points.csv. Default: none.
    pub points: Vec<PointProbe>,
    /// When set, the fields written are the mean over consecutive windows of this length (T),
    /// the last complete one at the end; steady state is judged on the window means. Default: null.
    pub average_over: Option<f64>,
    /// Reference to compute error metrics against. Default: null.
    pub reference: Option<Reference>,
    /// Reference length and velocity of the force coefficients `cd`, `cl` (diagnostics);
    /// drag and lift are recorded whenever solids block cells. Default: null.
    pub forces: Option<Forces>,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            every: 50,
            probes: Vec::new(),
            points: Vec::new(),
            average_over: None,
            reference: None,
            forces: None,
        }
    }
}
