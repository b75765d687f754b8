//! The run controller: owns the model state (grid, particles, fields, clock), the stop criteria,
//! the adaptive-dt policy, the blow-up check and the observation/cancellation hook.
//!
//! One step's phases live in [`crate::stepper`]; this module decides when to step and when to stop.

use crate::diagnostics::{Diagnostics, Reason, RunSummary, Status, StopCause};
use crate::fields::{self, CentreSampler, FieldSet, Fields, GridInfo, ProbeResult};
use crate::grid::{MacGrid, Unsupported};
use crate::particles::{Particles, SplitMix64};
use crate::pressure::{PressureError, PressureSolver};
use crate::reference;
use crate::scene::{Reference, Scene, SceneError, Side};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Version of this crate, recorded in results and checkpoints.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The model clock (time, iteration, last dt).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    pub time: f64,
    pub iteration: u64,
    pub last_dt: f64,
}

/// Why a simulation could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum SetupError {
    #[error("invalid scene: {} error(s)", .0.len())]
    Invalid(Vec<SceneError>),
    #[error("unsupported: {0}")]
    Unsupported(#[from] Unsupported),
    #[error("pressure operator: {0}")]
    Pressure(#[from] PressureError),
    #[error("checkpoint does not match its scene: {0}")]
    Checkpoint(String),
}

/// A failed step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("step {step}: {message}")]
pub struct StepError {
    pub step: u64,
    pub reason: Reason,
    pub message: String,
}

/// Observation and cancellation hook, called between steps.
pub trait Monitor {
    /// Called with every reported record (every `output.every` steps and the last step).
    fn on_record(&mut self, _record: &Diagnostics) {}
    /// Polled before each step; returning true cancels the run.
    fn cancelled(&mut self) -> bool {
        false
    }
    /// Called after every successful step with read access to the whole simulation (take
    /// snapshots of fields, or a [`Simulation::checkpoint`] every K steps, here).
    fn after_step(&mut self, _sim: &Simulation) {}
}

/// A monitor that does nothing.
#[derive(Debug, Default)]
pub struct NoMonitor;
impl Monitor for NoMonitor {}

/// A shareable cancellation flag.
#[derive(Debug, Clone, Default)]
pub struct CancelToken(Arc<AtomicBool>);

impl CancelToken {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// A complete window mean: (u faces, v faces, cell pressure, window end time).
pub type WindowMean = (Vec<f64>, Vec<f64>, Vec<f64>, f64);

/// Running time-window means of the face fields (for `output.average_over`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Averager {
    pub window: f64,
    pub index: u64,
    pub acc_t: f64,
    pub acc_u: Vec<f64>,
    pub acc_v: Vec<f64>,
    pub acc_p: Vec<f64>,
    /// Last complete window mean: (u faces, v faces, p, window end time).
    pub last: Option<WindowMean>,
    /// max |mean_k - mean_{k-1}| / window over u and v, once two windows are complete.
    pub residual: Option<f64>,
}

/// Full restartable state (STYLE 9): particles, grid fields, clock, RNG, scene, version.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    pub version: String,
    pub scene: Scene,
    pub clock: Clock,
    pub rng: SplitMix64,
    pub particles: Particles,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub p: Vec<f64>,
    pub averager: Option<Averager>,
    pub last: Option<Diagnostics>,
    /// Wall-clock seconds spent in `run` before this checkpoint (so a resumed run reports the
    /// total). Default: 0.
    #[serde(default)]
    pub wall_s: f64,
    /// Inflow lanes' travel since their last emission, L (empty without inflows).
    #[serde(default)]
    pub inflow_acc: Vec<f64>,
}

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

/// A simulation: model state plus run control.
#[derive(Debug)]
pub struct Simulation {
    pub(crate) scene: Scene,
    pub(crate) grid: MacGrid,
    pub(crate) parts: Particles,
    /// Corrected grid velocity (faces) and cell pressure.
    pub(crate) u: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) p: Vec<f64>,
    pub(crate) ws: crate::stepper::Workspace,
    pub(crate) pressure: PressureSolver,
    pub(crate) clock: Clock,
    pub(crate) rng: SplitMix64,
    /// Lattice size k (per_cell = k^2).
    pub(crate) k: usize,
    pub(crate) averager: Option<Averager>,
    pub(crate) last: Option<Diagnostics>,
    /// Characteristic velocity scale (walls, initial, body force), L/T.
    pub(crate) u_ref: f64,
    /// Wall seconds of earlier `run` calls (restored from a checkpoint).
    pub(crate) prior_wall_s: f64,
    /// Start of the `run` call in progress.
    pub(crate) run_started: Option<Instant>,
    /// Particle source at inflows.
    pub(crate) injector: crate::boundary::Injector,
}

impl Simulation {
    /// Set up a run of `scene` (validated here again).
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
        let pressure = PressureSolver::new(&grid)?;
        let k = (scene.particles.per_cell as f64).sqrt().round() as usize;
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
        let ws = crate::stepper::Workspace::new(&grid, k);
        let u_ref = velocity_scale(scene);
        let injector = crate::boundary::Injector::new(scene, &grid, k);
        Ok(Simulation {
            injector,
            scene: scene.clone(),
            grid,
            parts,
            u,
            v,
            p,
            ws,
            pressure,
            clock: Clock::default(),
            rng,
            k,
            averager,
            last: None,
            u_ref,
            prior_wall_s: 0.0,
            run_started: None,
        })
    }

    /// Restore a simulation from a checkpoint (bit-for-bit continuation).
    ///
    /// # Errors
    /// [`SetupError`] when the checkpoint's scene cannot be set up or its arrays do not fit.
    pub fn restore(cp: &Checkpoint) -> Result<Simulation, SetupError> {
        let mut sim = Simulation::new(&cp.scene)?;
        if cp.u.len() != sim.u.len() || cp.v.len() != sim.v.len() || cp.p.len() != sim.p.len() {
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
        sim.parts = cp.particles.clone();
        sim.parts.sort_by_cell(&sim.grid);
        sim.parts.reserve_headroom();
        sim.u.clone_from(&cp.u);
        sim.v.clone_from(&cp.v);
        sim.p.clone_from(&cp.p);
        sim.clock = cp.clock;
        sim.rng = cp.rng;
        sim.averager.clone_from(&cp.averager);
        sim.last = cp.last;
        sim.prior_wall_s = cp.wall_s;
        if cp.inflow_acc.len() != sim.injector.acc.len() {
            return Err(SetupError::Checkpoint(
                "inflow lanes differ from the scene's".into(),
            ));
        }
        sim.injector.acc.clone_from(&cp.inflow_acc);
        Ok(sim)
    }

    /// The full state, for a restart.
    pub fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            version: VERSION.into(),
            scene: self.scene.clone(),
            clock: self.clock,
            rng: self.rng,
            particles: self.parts.clone(),
            u: self.u.clone(),
            v: self.v.clone(),
            p: self.p.clone(),
            averager: self.averager.clone(),
            last: self.last,
            wall_s: self.prior_wall_s + self.run_started.map_or(0.0, |s| s.elapsed().as_secs_f64()),
            inflow_acc: self.injector.acc.clone(),
        }
    }

    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    pub fn clock(&self) -> Clock {
        self.clock
    }

    pub fn grid(&self) -> &MacGrid {
        &self.grid
    }

    pub fn particles(&self) -> &Particles {
        &self.parts
    }

    /// The last diagnostics record.
    pub fn last_diagnostics(&self) -> Option<Diagnostics> {
        self.last
    }

    /// Fraction of the run done (by time), in [0, 1].
    pub fn progress(&self) -> f64 {
        (self.clock.time / self.scene.stop.t_end).clamp(0.0, 1.0)
    }

    /// Instantaneous cell-centred fields.
    pub fn fields(&self) -> Fields {
        Fields {
            grid: GridInfo::of(&self.grid),
            t: self.clock.time,
            step: self.clock.iteration,
            averaged: false,
            fields: fields::cell_centred(&self.grid, &self.u, &self.v, &self.p),
        }
    }

    /// The fields a run directory records: the last complete window mean when
    /// `output.average_over` is set (and one exists), else the instantaneous fields.
    pub fn output_fields(&self) -> Fields {
        if let Some(Some((u, v, p, t))) = self.averager.as_ref().map(|a| a.last.as_ref()) {
            return Fields {
                grid: GridInfo::of(&self.grid),
                t: *t,
                step: self.clock.iteration,
                averaged: true,
                fields: fields::cell_centred(&self.grid, u, v, p),
            };
        }
        self.fields()
    }

    /// The scene's line probes, sampled on the output fields.
    pub fn probes(&self) -> BTreeMap<String, ProbeResult> {
        let f = self.output_fields();
        let sampler = CentreSampler::new(&self.grid, &f.fields);
        self.scene
            .output
            .probes
            .iter()
            .map(|p| (p.name.clone(), fields::probe(&sampler, p.from, p.to, p.n)))
            .collect()
    }

    /// Error metrics against the scene's `output.reference` (empty without one).
    pub fn metrics(&self) -> BTreeMap<String, f64> {
        let mut m = BTreeMap::new();
        let Some(reference) = self.scene.output.reference else {
            return m;
        };
        let out = self.output_fields();
        let inst = self.fields();
        let sets: Vec<(&str, &FieldSet)> = if out.averaged {
            vec![("", &out.fields), ("_instantaneous", &inst.fields)]
        } else {
            vec![("", &inst.fields)]
        };
        for (suffix, fs) in sets {
            let s = CentreSampler::new(&self.grid, fs);
            match reference {
                Reference::Ghia1982 { re } => {
                    for comp in ['u', 'v'] {
                        let Some(table) = reference::ghia(re, comp) else {
                            continue;
                        };
                        let (mut max, mut sq, mut n) = (0.0f64, 0.0, 0usize);
                        for k in 0..table.coord.len() {
                            if !table.used[k] {
                                continue;
                            }
                            let c = table.coord[k];
                            let val = if comp == 'u' {
                                s.sample("u", 0.5 * self.grid.width, c * self.grid.height)
                            } else {
                                s.sample("v", c * self.grid.width, 0.5 * self.grid.height)
                            };
                            let e = (val - table.value[k]).abs();
                            max = max.max(e);
                            sq += e * e;
                            n += 1;
                        }
                        m.insert(format!("ghia_{comp}_max_abs{suffix}"), max);
                        m.insert(
                            format!("ghia_{comp}_rms{suffix}"),
                            (sq / n.max(1) as f64).sqrt(),
                        );
                    }
                }
                Reference::Couette | Reference::Poiseuille => {
                    let (h, nu, t) = (self.grid.height, self.scene.nu(), out.t);
                    let (name, scale, exact): (&str, f64, Box<dyn Fn(f64) -> f64>) = match reference
                    {
                        Reference::Couette => {
                            let uw = self.grid.wall_speed(Side::Top);
                            (
                                "couette_max_err_over_u",
                                uw.abs(),
                                Box::new(move |y| reference::couette(y, t, h, uw, nu)),
                            )
                        }
                        _ => {
                            let f = self.scene.body_force[0];
                            let umax = f * h * h / (8.0 * nu);
                            (
                                "poiseuille_max_err_over_umax",
                                umax.abs(),
                                Box::new(move |y| reference::poiseuille(y, t, h, f, nu)),
                            )
                        }
                    };
                    // column mean of the cell-centred u at each row
                    let (nx, ny) = (self.grid.nx, self.grid.ny);
                    let mut max = 0.0f64;
                    for j in 0..ny {
                        let y = (j as f64 + 0.5) * self.grid.dy;
                        let mean = (0..nx).map(|i| fs.u[j * nx + i]).sum::<f64>() / nx as f64;
                        max = max.max((mean - exact(y)).abs());
                    }
                    m.insert(
                        format!("{name}{suffix}"),
                        max / scale.max(f64::MIN_POSITIVE),
                    );
                }
                _ => m.extend(crate::metrics::open_metrics(
                    &self.scene,
                    &self.grid,
                    fs,
                    suffix,
                )),
            }
        }
        if self.grid.is_open() {
            let q_in = self.grid.inflow_flux();
            m.insert("flux_in".into(), q_in);
            let (u, v) = self.out_faces();
            let q_out = self.grid.outflow_flux(u, v);
            m.insert("flux_out".into(), q_out);
            if q_in > 0.0 {
                m.insert("flux_imbalance".into(), (q_in - q_out).abs() / q_in);
            }
            m.insert(
                "particle_volume".into(),
                self.parts.len() as f64 * self.particle_area() / self.grid.fluid_area(),
            );
        }
        m
    }

    /// The face fields the outputs are computed from (window mean when averaging).
    fn out_faces(&self) -> (&[f64], &[f64]) {
        match self.averager.as_ref().and_then(|a| a.last.as_ref()) {
            Some((u, v, _, _)) => (u, v),
            None => (&self.u, &self.v),
        }
    }

    /// Assemble result.json for a finished run (`cpu_s` from the caller).
    pub fn result(&self, summary: &RunSummary, cpu_s: Option<f64>) -> RunResult {
        let ok = summary.status == Status::Succeeded;
        RunResult {
            status: summary.status,
            reason: summary.reason,
            stopped_by: summary.stopped_by,
            message: summary.message.clone(),
            steps: summary.steps,
            t: summary.t,
            wall_s: summary.wall_s,
            cpu_s,
            version: VERSION.into(),
            last: self.last,
            probes: if ok { self.probes() } else { BTreeMap::new() },
            metrics: if ok { self.metrics() } else { BTreeMap::new() },
        }
    }

    /// Run until a stop criterion, reporting records to `monitor`.
    pub fn run(&mut self, monitor: &mut dyn Monitor) -> RunSummary {
        let start = Instant::now();
        self.run_started = Some(start);
        let prior = self.prior_wall_s;
        let stop = self.scene.stop;
        let every = self.scene.output.every;
        let summary = |sim: &Simulation, status, reason, stopped_by, message: String| RunSummary {
            status,
            reason,
            stopped_by,
            message,
            steps: sim.clock.iteration,
            t: sim.clock.time,
            wall_s: prior + start.elapsed().as_secs_f64(),
        };
        loop {
            let t_left = stop.t_end - self.clock.time;
            if t_left <= 1e-12 * stop.t_end {
                return summary(
                    self,
                    Status::Succeeded,
                    None,
                    Some(StopCause::EndTime),
                    format!("reached t_end = {}", stop.t_end),
                );
            }
            if self.clock.iteration >= stop.max_steps {
                return summary(
                    self,
                    Status::Succeeded,
                    None,
                    Some(StopCause::MaxSteps),
                    format!("reached max_steps = {}", stop.max_steps),
                );
            }
            if monitor.cancelled() {
                return summary(
                    self,
                    Status::Cancelled,
                    Some(Reason::Cancelled),
                    None,
                    "cancelled".into(),
                );
            }
            if let Some(w) = stop.wall_time_s
                && start.elapsed().as_secs_f64() > w
            {
                return summary(
                    self,
                    Status::Failed,
                    Some(Reason::DeadlineExceeded),
                    None,
                    format!(
                        "wall-time limit of {w} s reached at t = {}",
                        self.clock.time
                    ),
                );
            }
            let next = self.clock.iteration + 1;
            let report = next.is_multiple_of(every) || next == stop.max_steps;
            match self.step_inner(report) {
                Ok(d) => {
                    let done_time = stop.t_end - self.clock.time <= 1e-12 * stop.t_end;
                    let steady = self.is_steady();
                    let mut d = d;
                    if (done_time || steady) && !report {
                        d.div_particle_max = self.particle_divergence();
                        self.last = Some(d);
                    }
                    if report || done_time || steady {
                        monitor.on_record(&d);
                    }
                    monitor.after_step(self);
                    if steady {
                        return summary(
                            self,
                            Status::Succeeded,
                            None,
                            Some(StopCause::Steady),
                            format!(
                                "steady: residual below {} at t = {:.4}",
                                stop.steady_tol.unwrap_or(0.0),
                                self.clock.time
                            ),
                        );
                    }
                }
                Err(e) => {
                    if let Some(d) = self.last {
                        monitor.on_record(&d);
                    }
                    return summary(self, Status::Failed, Some(e.reason), None, e.to_string());
                }
            }
        }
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

    fn is_steady(&self) -> bool {
        let Some(tol) = self.scene.stop.steady_tol else {
            return false;
        };
        match &self.averager {
            Some(a) => a.residual.is_some_and(|r| r < tol),
            None => {
                self.clock.iteration >= 10 && self.last.is_some_and(|d| d.steady_residual < tol)
            }
        }
    }
}

/// Characteristic velocity of a scene: wall and inflow speeds, initial velocity (with the peak
/// speed of an initial vortex), and the Poiseuille centre speed f H^2 / (8 nu) of a body force
/// (capped by sqrt(|f| L)).
pub fn velocity_scale(scene: &Scene) -> f64 {
    scene.velocity_scale()
}
