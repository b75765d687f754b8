//! The typed scene: everything a run needs, and nothing else.
//!
//! A scene is parsed from JSON ([`Scene::from_json`]), every field has a documented default
//! (the table in `core/src/scene_defaults.json`, tested against [`Scene::default`]) and unit
//! (consistent units: lengths in L, times in T, velocities in L/T, `density` in M/L^2,
//! `viscosity` (dynamic, mu) in M/T; nu = mu / density). Unknown fields are rejected.
//!
//! One gate: [`Scene::validate`] returns *all* problems, each with the JSON pointer of the
//! offending field and its value: the field rules, the compatibility table
//! [`compat::RULES`] (scheme x boundary x transfer x split) and the physical range table
//! [`magnitude::RULES`]. A scene that passes sets up ([`crate::Simulation::new`] refusing
//! it is a bug). Parsing ([`Scene::from_json`], [`Scene::from_value`]) reports type errors
//! and value errors together.
//!
//! Owns: the schema and its validation. Must not depend on the solver.
//!
//! Layout: one module per section of the scene (`domain`, `fluid`, `boundary`, `initial`,
//! `discretisation`, `time`, `schemes`, `output`), then `error` (the problem type), `text`
//! (the JSON text pre-scan), `parse` (collecting deserialisation), `validate` (the field
//! rules), `compat` and `magnitude` (the rule tables), `overrides` (`--set path=value`).

mod boundary;
pub mod compat;
mod discretisation;
mod domain;
mod error;
mod fluid;
mod initial;
pub mod magnitude;
mod output;
mod overrides;
mod parse;
mod schemes;
pub mod text;
mod time;
mod validate;

pub use boundary::{Amplitude, Boundaries, Boundary, InflowProfile, Side};
pub use compat::Rule;
pub use discretisation::{GridSpec, ParticleSpec};
pub use domain::{Domain, Solid, SolidsMethod};
pub use error::SceneError;
pub(crate) use error::err;
pub use fluid::Fluid;
pub use initial::{Initial, Vortex};
pub use output::{DfgCase, Forces, Output, PointProbe, Probe, Reference};
pub use overrides::apply_override;
pub use schemes::{
    EPS_SERIES_RADIUS, EpsSpec, G2pScheme, P2gScheme, PressureSplit, Schemes, SurfaceP2g,
    TransferScheme, ViscousScheme,
};
pub use text::SceneText;
pub use time::{Stop, TimeSpec};

use serde::{Deserialize, Serialize};

/// The documented defaults, as JSON: the scene `{}` parses to exactly this.
pub const DEFAULT_SCENE_JSON: &str = include_str!("../scene_defaults.json");

/// Largest grid accepted by validation (cells), a guard against absurd input.
pub const MAX_CELLS: usize = 4096 * 4096;

/// A complete simulation scene. `Default` = the documented defaults (a 64x64 closed box at rest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Short identifier. Default: `"unnamed"`.
    pub name: String,
    /// Free text; cases state their Reynolds-number definition here. Default: `""`.
    pub description: String,
    /// The rectangular domain `[0, width] x [0, height]`.
    pub domain: Domain,
    /// Solids blocked out of the domain: rectangles, circles, polygons (union by listing
    /// several). Default: none.
    #[cfg_attr(
        feature = "utoipa",
        schema(value_type = Vec<crate::geometry::shape::ShapeRepr>)
    )]
    pub solids: Vec<Solid>,
    /// How the solids enter the numerics. Default: `staircase`.
    pub solids_method: SolidsMethod,
    /// Fluid properties.
    pub fluid: Fluid,
    /// Body force per unit mass `[fx, fy]`, L/T^2. Default: `[0, 0]`.
    pub body_force: [f64; 2],
    /// One boundary condition per side.
    pub boundaries: Boundaries,
    /// Initial condition.
    pub initial: Initial,
    /// The Eulerian (MAC) grid.
    pub grid: GridSpec,
    /// Particle seeding.
    pub particles: ParticleSpec,
    /// Time-step control.
    pub time: TimeSpec,
    /// Numerical schemes (each a named registry entry).
    pub schemes: Schemes,
    /// Stop criteria.
    pub stop: Stop,
    /// What to record.
    pub output: Output,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "unnamed".into(),
            description: String::new(),
            domain: Domain::default(),
            solids: Vec::new(),
            solids_method: SolidsMethod::default(),
            fluid: Fluid::default(),
            body_force: [0.0, 0.0],
            boundaries: Boundaries::default(),
            initial: Initial::default(),
            grid: GridSpec::default(),
            particles: ParticleSpec::default(),
            time: TimeSpec::default(),
            schemes: Schemes::default(),
            stop: Stop::default(),
            output: Output::default(),
        }
    }
}

impl Scene {
    /// Kinematic viscosity nu, L^2/T.
    pub fn nu(&self) -> f64 {
        self.fluid.nu()
    }

    /// Cell sizes (dx, dy), L.
    pub fn cell_size(&self) -> (f64, f64) {
        (
            self.domain.width / self.grid.nx.max(1) as f64,
            self.domain.height / self.grid.ny.max(1) as f64,
        )
    }

    /// True when the centre of cell (i, j) lies strictly inside a solid (the staircase rule,
    /// [`Solid::contains`]).
    pub fn cell_is_solid(&self, i: usize, j: usize) -> bool {
        self.solid_at_cell(i, j).is_some()
    }

    /// The first solid (scene order) whose interior holds the centre of cell (i, j).
    pub fn solid_at_cell(&self, i: usize, j: usize) -> Option<usize> {
        let (dx, dy) = self.cell_size();
        let x = (i as f64 + 0.5) * dx;
        let y = (j as f64 + 0.5) * dy;
        self.solids.iter().position(|s| s.contains([x, y]))
    }

    /// True when some side is an inflow or an outflow.
    pub fn is_open(&self) -> bool {
        Side::ALL.iter().any(|&s| {
            matches!(
                self.boundaries.get(s),
                Boundary::Inflow { .. } | Boundary::Outflow
            )
        })
    }

    /// True when the solids block out at least one cell (a solid that covers no cell centre
    /// is not seen by the grid).
    pub fn has_solid_cells(&self) -> bool {
        !self.solids.is_empty()
            && (0..self.grid.ny).any(|j| (0..self.grid.nx).any(|i| self.cell_is_solid(i, j)))
    }

    /// The velocity scale U of the scene, L/T: the largest of the initial speed bound, the
    /// wall speeds, 1.5 x the inflow mean speeds (the largest over `[0, t_end]` of a
    /// time-dependent one, [`Amplitude::peak`]), and for a body force `f` the smaller of the
    /// viscous-balance speed `|f| h^2 / (8 nu)` (h the smaller domain side, doubled when one of
    /// its two sides is a free-slip wall, unbounded when both are) and the free-fall
    /// bound `10 sqrt(|f| L)` (L the larger side); 1 when all of these are zero.
    pub fn velocity_scale(&self) -> f64 {
        let mut u: f64 = self
            .initial
            .max_speed(self.domain.width, self.domain.height);
        for side in Side::ALL {
            match self.boundaries.get(side) {
                Boundary::Wall { velocity } => u = u.max(velocity[0].hypot(velocity[1])),
                Boundary::Inflow { velocity, .. } => {
                    u = u.max(1.5 * velocity.peak(self.stop.t_end))
                }
                _ => {}
            }
        }
        let f = self.body_force[0].hypot(self.body_force[1]);
        if f > 0.0 {
            let l = self.domain.width.max(self.domain.height);
            // a free-slip side mirrors the domain: one doubles the gap, two leave no wall shear
            let gap = |len: f64, a: Side, b: Side| match [a, b]
                .iter()
                .filter(|&&s| matches!(self.boundaries.get(s), Boundary::Slip))
                .count()
            {
                0 => len,
                1 => 2.0 * len,
                _ => f64::INFINITY,
            };
            let h = gap(self.domain.height, Side::Bottom, Side::Top).min(gap(
                self.domain.width,
                Side::Left,
                Side::Right,
            ));
            let nu = self.nu();
            let visc = if nu > 0.0 {
                f * h * h / (8.0 * nu)
            } else {
                f64::INFINITY
            };
            u = u.max(visc.min((f * l).sqrt() * 10.0));
        }
        if u > 0.0 { u } else { 1.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    #[test]
    fn default_matches_documented_defaults() {
        let documented: Scene = serde_json::from_str(DEFAULT_SCENE_JSON).unwrap();
        assert_eq!(documented, Scene::default());
        let empty: Scene = Scene::from_json("{}").unwrap();
        assert_eq!(empty, Scene::default());
        // and the documented file lists every field (serialising the default reproduces it)
        let a: Value = serde_json::from_str(DEFAULT_SCENE_JSON).unwrap();
        let b = serde_json::to_value(Scene::default()).unwrap();
        assert_eq!(a, b);
    }
}
