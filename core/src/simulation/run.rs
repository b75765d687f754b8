//! The run loop and its stop criteria (end time, max steps, steady state, wall-time limit,
//! cancellation, and the dt-collapse safety net), with the observation/cancellation hook.

use super::Simulation;
use crate::output::diagnostics::{Diagnostics, Reason, RunSummary, Status, StopCause};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Smallest step a run may take, relative to `stop.t_end`: a step below `DT_FLOOR * t_end`
/// means dt collapsed (e.g. an absurd body force: `[1e308, -1e308]` ran 200,000 steps to
/// t = 1e-151 of t_end = 0.1 and "succeeded"). The run then fails as `diverged`.
pub const DT_FLOOR: f64 = 1e-12;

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
    /// A token not yet cancelled.
    pub fn new() -> Self {
        Self::default()
    }
    /// Cancel (idempotent).
    pub fn cancel(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    /// Whether [`CancelToken::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

impl Simulation {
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
            steps: sim.model.clock.iteration,
            t: sim.model.clock.time,
            wall_s: prior + start.elapsed().as_secs_f64(),
        };
        loop {
            let t_left = stop.t_end - self.model.clock.time;
            if t_left <= 1e-12 * stop.t_end {
                return summary(
                    self,
                    Status::Succeeded,
                    None,
                    Some(StopCause::EndTime),
                    format!("reached t_end = {}", stop.t_end),
                );
            }
            if self.model.clock.iteration >= stop.max_steps {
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
                        self.model.clock.time
                    ),
                );
            }
            let next = self.model.clock.iteration + 1;
            let report = next.is_multiple_of(every) || next == stop.max_steps;
            match self.step_inner(report) {
                Ok(d) => {
                    let done_time = stop.t_end - self.model.clock.time <= 1e-12 * stop.t_end;
                    if !done_time && d.dt < DT_FLOOR * stop.t_end {
                        monitor.on_record(&d);
                        return summary(
                            self,
                            Status::Failed,
                            Some(Reason::Diverged),
                            None,
                            format!(
                                "step {}: dt collapsed to {:.3e} (< {DT_FLOOR:e} x t_end = {:.3e}) \
                                 at t = {:.3e} of t_end = {}",
                                d.step,
                                d.dt,
                                DT_FLOOR * stop.t_end,
                                d.t,
                                stop.t_end
                            ),
                        );
                    }
                    let steady = self.is_steady();
                    let mut d = d;
                    if (done_time || steady) && !report {
                        d.div_particle_max = self.particle_divergence();
                        self.last = Some(d);
                    }
                    if report || done_time || steady {
                        self.record_points(&d);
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
                                self.model.clock.time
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
    fn is_steady(&self) -> bool {
        let Some(tol) = self.scene.stop.steady_tol else {
            return false;
        };
        match &self.model.averager {
            Some(a) => a.residual.is_some_and(|r| r < tol),
            None => {
                self.model.clock.iteration >= 10
                    && self.last.is_some_and(|d| d.steady_residual < tol)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn box_scene(force: [f64; 2], t_end: f64) -> Scene {
        let mut s = Scene::default();
        s.grid.nx = 8;
        s.grid.ny = 8;
        s.body_force = force;
        s.stop.t_end = t_end;
        s
    }

    /// Issue 17 item 6: a run whose dt collapses fails with that cause instead of
    /// "succeeding" at a tiny t. The gate (scene::magnitude) now refuses the scenes that did
    /// this (body force `[1e308, -1e308]`), so the safety net is shown on a scene the gate
    /// accepts: a fixed dt of 5e-14 t_end (below the floor of 1e-12 t_end) with a step budget
    /// large enough for the gate's estimate (t_end / dt = 2e13 <= 1e6 x max_steps = 1e14).
    #[test]
    fn a_collapsing_dt_fails_the_run_with_that_cause() {
        let mut s = box_scene([0.0, 0.0], 0.1);
        s.time.dt = Some(5e-15);
        s.stop.max_steps = 100_000_000;
        assert!(
            s.validate().is_empty(),
            "the safety net's scene must pass the gate: {:?}",
            s.validate()
        );
        let mut sim = Simulation::new(&s).expect("setup");
        let r = sim.run(&mut NoMonitor);
        assert_eq!(r.status, Status::Failed, "{}", r.message);
        assert_eq!(r.reason, Some(Reason::Diverged));
        assert_eq!(r.stopped_by, None);
        assert!(r.message.contains("dt collapsed"), "{}", r.message);
        assert_eq!(r.steps, 1);
        assert_eq!(r.t, 5e-15);
    }

    /// The gate refuses the body force that once collapsed dt, naming the field.
    #[test]
    fn the_absurd_body_force_is_refused_by_the_gate() {
        let s = box_scene([1e308, -1e308], 0.1);
        let e = s.validate();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/body_force");
    }

    /// The floor does not cut a regular run, nor the short last step onto t_end.
    #[test]
    fn a_regular_run_reaches_t_end_past_the_floor() {
        let s = box_scene([1.0, 0.0], 0.05);
        let mut sim = Simulation::new(&s).expect("setup");
        let r = sim.run(&mut NoMonitor);
        assert_eq!(r.status, Status::Succeeded, "{}", r.message);
        assert_eq!(r.stopped_by, Some(StopCause::EndTime));
        assert!((r.t - 0.05).abs() <= 1e-12 * 0.05, "t = {}", r.t);
    }
}
