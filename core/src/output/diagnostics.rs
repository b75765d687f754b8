//! Per-step diagnostics record (DESIGN section 4; field names are a contract) and the run outcome.

use serde::{Deserialize, Serialize};

/// One diagnostics record. CSV header, websocket records and result.json `last` use these names.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
pub struct Diagnostics {
    /// Step number (1 for the first step).
    pub step: u64,
    /// Time after the step, T.
    pub t: f64,
    /// Step size, T.
    pub dt: f64,
    /// 0.5 rho sum |u|^2 dA over the faces, M L^2/T^2 per unit depth.
    pub kinetic_energy: f64,
    /// max |div u_g| over fluid cells after the projection, 1/T.
    pub div_grid_max: f64,
    /// max |div| of the velocity field the particles are moved with (the G2P interpolant of the
    /// grid field, sampled at 4 points per cell), 1/T: the mass-preservation measure.
    /// NaN (JSON null) on steps where it was not computed.
    #[serde(deserialize_with = "f64_or_nan")]
    #[cfg_attr(feature = "utoipa", schema(value_type = Option<f64>))]
    pub div_particle_max: f64,
    /// max |u_g^{n+1} - u_g^n| / dt, L/T^2 (window means per unit time with `average_over`;
    /// NaN (JSON null) before two windows are complete).
    #[serde(deserialize_with = "f64_or_nan")]
    #[cfg_attr(feature = "utoipa", schema(value_type = Option<f64>))]
    pub steady_residual: f64,
    /// dt max|u| / h.
    pub cfl: f64,
    /// Number of particles after particle management.
    pub particles: u64,
    /// Fluid cells that had no particle before reseeding.
    pub empty_cells: u64,
    /// Fraction of RBF stencils that fell back from the eps policy (null when no eps policy is used).
    pub eps_fallback_fraction: Option<f64>,
    /// Wall-clock time of the viscous phase this step, ms.
    pub ms_viscous: f64,
    /// Wall-clock time of the particle-to-grid transfer this step, ms.
    pub ms_p2g: f64,
    /// Wall-clock time of the pressure projection this step, ms.
    pub ms_pressure: f64,
    /// Wall-clock time of the grid-to-particle transfer this step, ms.
    pub ms_g2p: f64,
    /// Wall-clock time of advection and particle management this step, ms.
    pub ms_particles: f64,
    /// Volume flux in through the inflows, L^2/T (null without open boundaries).
    #[serde(default)]
    pub flux_in: Option<f64>,
    /// Volume flux out through the outflows after the projection, L^2/T (null without).
    #[serde(default)]
    pub flux_out: Option<f64>,
    /// Particle volume `N l0^2` over the fluid area (1 for the initial lattice): the
    /// particle-side mass balance.
    #[serde(default)]
    pub particle_volume: f64,
    /// Force of the fluid on the solids along x (sum over the solids), M L/T^2 per unit depth
    /// ([`crate::output::forces`]; null without solid cells).
    #[serde(default)]
    pub drag: Option<f64>,
    /// Force of the fluid on the solids along y (sum over the solids), M L/T^2 per unit depth
    /// (null without solid cells).
    #[serde(default)]
    pub lift: Option<f64>,
    /// Drag coefficient `2 drag / (rho U^2 L)` with `output.forces` (null without).
    #[serde(default)]
    pub cd: Option<f64>,
    /// Lift coefficient `2 lift / (rho U^2 L)` with `output.forces` (null without).
    #[serde(default)]
    pub cl: Option<f64>,
}

/// Read a number, or `null` as NaN (serde_json writes non-finite floats as null).
fn f64_or_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

impl Diagnostics {
    /// CSV header line (no newline).
    pub const CSV_HEADER: &'static str = "step,t,dt,kinetic_energy,div_grid_max,div_particle_max,steady_residual,cfl,particles,empty_cells,eps_fallback_fraction,ms_viscous,ms_p2g,ms_pressure,ms_g2p,ms_particles,flux_in,flux_out,particle_volume,drag,lift,cd,cl";

    /// This record as one CSV line (no newline); a missing eps fraction is an empty cell.
    pub fn csv_row(&self) -> String {
        let eps = self
            .eps_fallback_fraction
            .map(|f| format!("{f}"))
            .unwrap_or_default();
        let opt = |x: Option<f64>| x.map(|f| format!("{f}")).unwrap_or_default();
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{},{},{}",
            self.step,
            self.t,
            self.dt,
            self.kinetic_energy,
            self.div_grid_max,
            self.div_particle_max,
            self.steady_residual,
            self.cfl,
            self.particles,
            self.empty_cells,
            eps,
            self.ms_viscous,
            self.ms_p2g,
            self.ms_pressure,
            self.ms_g2p,
            self.ms_particles,
            opt(self.flux_in),
            opt(self.flux_out),
            self.particle_volume,
            opt(self.drag),
            opt(self.lift),
            opt(self.cd),
            opt(self.cl)
        )
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The run reached its stop condition.
    Succeeded,
    /// The run stopped on an error; see [`Reason`].
    Failed,
    /// The run was cancelled by the caller.
    Cancelled,
}

/// Why a run did not succeed (typed, stable snake_case codes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Reason {
    /// Non-finite or exploding values.
    Diverged,
    /// `stop.wall_time_s` reached.
    DeadlineExceeded,
    /// Cancelled by the caller.
    Cancelled,
    /// The scene cannot be run by this build.
    Unsupported,
    /// A bug (e.g. a solver panic caught by the server).
    Internal,
}

/// Why a successful run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum StopCause {
    /// `stop.t_end` reached.
    EndTime,
    /// The steady residual fell below its tolerance.
    Steady,
    /// `stop.max_steps` reached.
    MaxSteps,
}

/// The outcome of `Simulation::run`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// How the run ended.
    pub status: Status,
    /// Why it did not succeed (None when it did).
    pub reason: Option<Reason>,
    /// Stop cause of a successful run.
    pub stopped_by: Option<StopCause>,
    /// Human-readable detail of the outcome.
    pub message: String,
    /// Steps taken in total (the clock's iteration count).
    pub steps: u64,
    /// Simulated time at the end, T.
    pub t: f64,
    /// Wall-clock seconds spent in `run`, earlier runs of a resumed checkpoint included.
    pub wall_s: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_with_nan_round_trip_through_json() {
        let d = Diagnostics {
            steady_residual: f64::NAN,
            div_particle_max: f64::NAN,
            ..Diagnostics::default()
        };
        let text = serde_json::to_string(&d).unwrap();
        assert!(text.contains("\"steady_residual\":null"));
        let back: Diagnostics = serde_json::from_str(&text).unwrap();
        assert!(back.steady_residual.is_nan() && back.div_particle_max.is_nan());
    }
}
