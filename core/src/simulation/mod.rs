//! The run controller: owns the scene, the model state ([`crate::model`]) and the stepper
//! ([`crate::step`]); [`run`] holds the run loop and the stop criteria, [`checkpoint`] the
//! restart state, [`results`] the outputs of a finished run.

pub mod checkpoint;
pub mod results;
pub mod run;

pub use crate::model::{Averager, Clock, WindowMean};
pub use crate::output::result::RunResult;
pub use crate::step::StepError;
pub use checkpoint::Checkpoint;
pub use run::{CancelToken, DT_FLOOR, Monitor, NoMonitor};

use crate::boundary::Injector;
use crate::grid::{MacGrid, Unsupported};
use crate::model::Model;
use crate::output::diagnostics::Diagnostics;
use crate::output::fields::FieldSet;
use crate::output::metrics::dfg_delta_p;
use crate::output::periodic::ForceHistory;
use crate::output::point_series::PointSeries;
use crate::particles::{Particles, SplitMix64};
use crate::scene::{DfgCase, Reference, Scene, SceneError};
use crate::step::Stepper;
use crate::step::pressure::solver::PressureError;
use std::time::Instant;

/// Version of this crate, recorded in results and checkpoints.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// Why a simulation could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    /// The scene failed validation.
    #[error("invalid scene: {} error(s)", .0.len())]
    Invalid(Vec<SceneError>),
    /// What this build does not model.
    #[error("unsupported: {0}")]
    Unsupported(#[from] Unsupported),
    /// The pressure operator could not be factorised.
    #[error("pressure operator: {0}")]
    Pressure(#[from] PressureError),
    /// A checkpoint that does not fit its scene.
    #[error("checkpoint does not match its scene: {0}")]
    Checkpoint(String),
}

/// A simulation: model state plus run control.
#[derive(Debug)]
pub struct Simulation {
    pub(crate) scene: Scene,
    pub(crate) model: Model,
    pub(crate) stepper: Stepper,
    pub(crate) rng: SplitMix64,
    pub(crate) last: Option<Diagnostics>,
    /// Wall seconds of earlier `run` calls (restored from a checkpoint).
    pub(crate) prior_wall_s: f64,
    /// Start of the `run` call in progress.
    pub(crate) run_started: Option<Instant>,
    /// Force history, one sample per step, kept only for a periodic-flow reference (DFG
    /// 2D-2: [`crate::output::periodic`]).
    pub(crate) history: Option<ForceHistory>,
    /// Point-probe samples, one row per reported record (None without `output.points`).
    pub(crate) points: Option<PointSeries>,
}

impl Simulation {
    /// Set up a run of `scene` (validated here again); the scheme families are resolved here,
    /// once.
    ///
    /// # Errors
    /// [`SetupError`] for invalid scenes or what this build does not model.
    pub fn new(scene: &Scene) -> Result<Simulation, SetupError> {
        let errors = scene.validate();
        if !errors.is_empty() {
            return Err(SetupError::Invalid(errors));
        }
        // The gate has checked every rule setup depends on (scene::compat, scene::magnitude):
        // an error below is a bug of the gate (test core/tests/gate.rs iterates the table).
        let grid = MacGrid::from_scene(scene)?;
        let k = (scene.particles.per_cell as f64).sqrt().round() as usize;
        let u_ref = velocity_scale(scene);
        let stepper = Stepper::new(scene, &grid, k, u_ref)?;
        let mut rng = SplitMix64(scene.particles.seed);
        let mut parts = Particles::seed_lattice(
            &grid,
            k,
            scene.particles.jitter,
            scene.particles.region,
            scene.initial.velocity,
            &mut rng,
        );
        let init = scene.initial;
        let (w, h) = (grid.width, grid.height);
        if init.vortex.is_some() {
            parts.ensure_affine();
            for p in 0..parts.len() {
                let (x, y) = (parts.x[p], parts.y[p]);
                [parts.u[p], parts.v[p]] = init.velocity_at(x, y, w, h);
                if scene.schemes.transfer == crate::scene::TransferScheme::Apic {
                    parts.c[p] = init.velocity_gradient_at(x, y, w, h);
                }
            }
        }
        parts.sort_by_cell(&grid);
        parts.reserve_headroom();
        let mut u = vec![0.0; grid.n_u()];
        let mut v = vec![0.0; grid.n_v()];
        for (k, x) in u.iter_mut().enumerate() {
            if grid.u_active(k) {
                let (i, j) = (k % grid.nux, k / grid.nux);
                let (px, py) = (i as f64 * grid.dx, (j as f64 + 0.5) * grid.dy);
                *x = init.velocity_at(px, py, w, h)[0];
            }
        }
        for (k, x) in v.iter_mut().enumerate() {
            if grid.v_active(k) {
                let (i, j) = (k % grid.nx, k / grid.nx);
                let (px, py) = ((i as f64 + 0.5) * grid.dx, j as f64 * grid.dy);
                *x = init.velocity_at(px, py, w, h)[1];
            }
        }
        grid.apply_fixed(&mut u, &mut v);
        grid.fill_ghosts(&mut u, &mut v, crate::grid::Ghost::Mirror);
        let p = vec![0.0; grid.n_cells()];
        let averager = scene.output.average_over.map(|w| Averager {
            window: w,
            acc_u: vec![0.0; grid.n_u()],
            acc_v: vec![0.0; grid.n_v()],
            acc_p: vec![0.0; grid.n_cells()],
            ..Averager::default()
        });
        let injector = Injector::new(scene, &grid, k);
        Ok(Simulation {
            scene: scene.clone(),
            model: Model {
                grid,
                parts,
                u,
                v,
                p,
                clock: Clock::default(),
                k,
                injector,
                averager,
            },
            stepper,
            rng,
            last: None,
            prior_wall_s: 0.0,
            run_started: None,
            history: matches!(
                scene.output.reference,
                Some(Reference::DfgCylinder {
                    case: DfgCase::Periodic
                })
            )
            .then(ForceHistory::default),
            points: PointSeries::for_scene(scene),
        })
    }

    /// The scene this simulation runs.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The model clock.
    pub fn clock(&self) -> Clock {
        self.model.clock
    }

    /// The MAC grid.
    pub fn grid(&self) -> &MacGrid {
        &self.model.grid
    }

    /// The particles.
    pub fn particles(&self) -> &Particles {
        &self.model.parts
    }

    /// The last diagnostics record.
    pub fn last_diagnostics(&self) -> Option<Diagnostics> {
        self.last
    }

    /// Fraction of the run done (by time), in [0, 1].
    pub fn progress(&self) -> f64 {
        (self.model.clock.time / self.scene.stop.t_end).clamp(0.0, 1.0)
    }

    /// max |div| of the G2P interpolant (the scene's scheme) of the grid field, sampled at the
    /// four points (+-1/4, +-1/4) of every fluid cell, 1/T.
    pub fn particle_divergence(&self) -> f64 {
        self.stepper.particle_divergence(&self.model)
    }

    /// One step; `full` also computes the particle-divergence diagnostic. Keeps the last
    /// record (a record without it keeps the last full record's particle divergence).
    pub(crate) fn step_inner(&mut self, full: bool) -> Result<Diagnostics, StepError> {
        let d = self.stepper.step(&mut self.model, full)?;
        if let Some(h) = self.history.as_mut() {
            let p = FieldSet {
                p: self.model.p.clone(),
                ..FieldSet::default()
            };
            let dp = dfg_delta_p(&self.scene, &self.model.grid, &p);
            let nan = f64::NAN;
            h.push(d.t, d.cd.unwrap_or(nan), d.cl.unwrap_or(nan), dp);
        }
        if full {
            self.last = Some(d);
        } else if let Some(last) = self.last.as_mut() {
            let keep = last.div_particle_max;
            *last = d;
            last.div_particle_max = keep;
        } else {
            self.last = Some(d);
        }
        Ok(d)
    }

    /// Sample the point probes for the record `d` (no-op without `output.points`): called for
    /// every reported record, so points.csv has the rows of diagnostics.csv.
    pub(crate) fn record_points(&mut self, d: &Diagnostics) {
        if let Some(series) = self.points.as_mut() {
            let m = &self.model;
            series.record(&self.scene, &m.grid, d.step, d.t, [&m.u, &m.v, &m.p]);
        }
    }

    /// The point-probe series so far (None without `output.points`).
    pub fn point_series(&self) -> Option<&PointSeries> {
        self.points.as_ref()
    }

    /// Advance one step (all diagnostics computed).
    ///
    /// # Errors
    /// [`StepError`] with reason `diverged` when the state blows up.
    pub fn step(&mut self) -> Result<Diagnostics, StepError> {
        self.step_inner(true)
    }

    /// Advance one step as [`Simulation::run`] does between reported records: the
    /// particle-divergence diagnostic is not computed (NaN in the returned record).
    ///
    /// # Errors
    /// As [`Simulation::step`].
    pub fn advance(&mut self) -> Result<Diagnostics, StepError> {
        self.step_inner(false)
    }
}

/// Characteristic velocity of a scene: wall and inflow speeds, initial velocity (with the peak
/// speed of an initial vortex), and the Poiseuille centre speed f H^2 / (8 nu) of a body force
/// (capped by sqrt(|f| L)).
pub fn velocity_scale(scene: &Scene) -> f64 {
    scene.velocity_scale()
}
