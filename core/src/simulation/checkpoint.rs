//! Full restartable state (STYLE 9) and the restart: a run restored from a checkpoint
//! continues bit for bit.

use super::{SetupError, Simulation, VERSION};
use crate::model::{Averager, Clock};
use crate::output::diagnostics::Diagnostics;
use crate::output::periodic::ForceHistory;
use crate::output::point_series::PointSeries;
use crate::particles::{Particles, SplitMix64};
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// Full restartable state (STYLE 9): particles, grid fields, clock, RNG, scene, version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Version of mlemp-core that wrote the checkpoint.
    pub version: String,
    /// The scene being run.
    pub scene: Scene,
    /// Simulated time and step count.
    pub clock: Clock,
    /// Random generator state (jitter, reseeding).
    pub rng: SplitMix64,
    /// The particles.
    pub particles: Particles,
    /// Grid u-face velocities, L/T.
    pub u: Vec<f64>,
    /// Grid v-face velocities, L/T.
    pub v: Vec<f64>,
    /// Cell-centred pressure.
    pub p: Vec<f64>,
    /// Time-averaging state, when averaging.
    pub averager: Option<Averager>,
    /// The last diagnostics record.
    pub last: Option<Diagnostics>,
    /// Wall-clock seconds spent in `run` before this checkpoint (so a resumed run reports the
    /// total). Default: 0.
    #[serde(default)]
    pub wall_s: f64,
    /// Inflow lanes' travel since their last emission, L (empty without inflows).
    #[serde(default)]
    pub inflow_acc: Vec<f64>,
    /// Force history of a periodic-flow reference (DFG 2D-2), one sample per step; null
    /// otherwise. Default: null.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<ForceHistory>,
    /// Point-probe samples so far (null without `output.points`). Default: null.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub points: Option<PointSeries>,
}

impl Simulation {
    /// Restore a simulation from a checkpoint (bit-for-bit continuation).
    ///
    /// # Errors
    /// [`SetupError`] when the checkpoint's scene cannot be set up or its arrays do not fit.
    pub fn restore(cp: &Checkpoint) -> Result<Simulation, SetupError> {
        let mut sim = Simulation::new(&cp.scene)?;
        if cp.u.len() != sim.model.u.len()
            || cp.v.len() != sim.model.v.len()
            || cp.p.len() != sim.model.p.len()
        {
            return Err(SetupError::Checkpoint(
                "field sizes differ from the scene's grid".into(),
            ));
        }
        let n = cp.particles.x.len();
        if [
            cp.particles.y.len(),
            cp.particles.u.len(),
            cp.particles.v.len(),
        ]
        .iter()
        .any(|&m| m != n)
        {
            return Err(SetupError::Checkpoint(
                "particle arrays differ in length".into(),
            ));
        }
        sim.model.parts = cp.particles.clone();
        sim.model.parts.sort_by_cell(&sim.model.grid);
        sim.model.parts.reserve_headroom();
        sim.model.u.clone_from(&cp.u);
        sim.model.v.clone_from(&cp.v);
        sim.model.p.clone_from(&cp.p);
        sim.model.clock = cp.clock;
        // time-dependent inflows: the fixed faces the next step's P2G sees are those of now
        sim.model.grid.set_inflow_time(cp.clock.time);
        sim.rng = cp.rng;
        sim.model.averager.clone_from(&cp.averager);
        sim.last = cp.last;
        sim.prior_wall_s = cp.wall_s;
        if cp.inflow_acc.len() != sim.model.injector.acc.len() {
            return Err(SetupError::Checkpoint(
                "inflow lanes differ from the scene's".into(),
            ));
        }
        sim.model.injector.acc.clone_from(&cp.inflow_acc);
        if sim.history.is_some() != cp.history.is_some() {
            return Err(SetupError::Checkpoint(
                "the force history does not fit the scene's reference".into(),
            ));
        }
        sim.history.clone_from(&cp.history);
        match (&sim.points, &cp.points) {
            (None, None) => {}
            (Some(a), Some(b)) if a.names == b.names => sim.points.clone_from(&cp.points),
            _ => {
                return Err(SetupError::Checkpoint(
                    "the point series does not fit the scene's points".into(),
                ));
            }
        }
        Ok(sim)
    }

    /// The full state, for a restart.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            version: VERSION.into(),
            scene: self.scene.clone(),
            clock: self.model.clock,
            rng: self.rng,
            particles: self.model.parts.clone(),
            u: self.model.u.clone(),
            v: self.model.v.clone(),
            p: self.model.p.clone(),
            averager: self.model.averager.clone(),
            last: self.last,
            wall_s: self.prior_wall_s + self.run_started.map_or(0.0, |s| s.elapsed().as_secs_f64()),
            inflow_acc: self.model.injector.acc.clone(),
            history: self.history.clone(),
            points: self.points.clone(),
        }
    }
}
