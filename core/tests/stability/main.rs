//! Stability at the extremes (issue 7): every run either succeeds with finite fields or stops as
//! `diverged` with a named cause, never returns non-finite fields as a success.
//!
//! Default tier (a few seconds in all): CFL sweep, dt beyond the viscous limit
//! ([`time_step`]), non-finite particles ([`non_finite`]), eps -> 0 end to end ([`eps`]),
//! particle-count / disorder / clustering extremes ([`particles`]), tiny grids
//! ([`grid_size`]), the inviscid closed-box Taylor–Green energy bound ([`inviscid`]; the
//! periodic Taylor–Green decay and its observed order are in `convergence.rs`).
//! Ignored (minutes; run with `nice cargo test -p mlemp-core --test stability -- --ignored
//! --nocapture --test-threads 1`): cavity Re 3200 / 5000 on 128^2 ([`high_re`]), the 1024^2
//! grid ([`grid_size`]), and 100,000 steps of cavity Re 100 on 32^2 ([`long_run`]). Their
//! measured numbers are quoted at each test.
//!
//! This file holds what the groups share: the run contract and the per-step tracker.

#[path = "../support/mod.rs"]
mod support;

mod eps;
mod grid_size;
mod high_re;
mod inviscid;
mod long_run;
mod non_finite;
mod particles;
mod time_step;

use mlemp_core::{Diagnostics, Monitor, Reason, Scene, Simulation, Status};

/// Check the run contract of a finished run: success means finite output fields, failure means
/// `diverged` with a named cause.
fn contract(sim: &Simulation, r: &mlemp_core::RunSummary) {
    match r.status {
        Status::Succeeded => {
            let f = sim.output_fields();
            for name in ["u", "v", "p"] {
                assert!(
                    f.fields.get(name).unwrap().iter().all(|x| x.is_finite()),
                    "{name} not finite in a succeeded run"
                );
            }
        }
        Status::Failed => {
            assert_eq!(r.reason, Some(Reason::Diverged), "{}", r.message);
            assert!(
                r.message.contains("CFL")
                    || r.message.contains("viscous limit")
                    || r.message.contains("velocity grew"),
                "{}",
                r.message
            );
            assert!(sim.result(r, None).metrics.is_empty());
        }
        Status::Cancelled => panic!("not cancelled"),
    }
}

/// Run and check the contract; returns (status, reason, particles at the end, div_particle_max).
fn check(s: &Scene) -> (Status, Option<Reason>, u64, f64) {
    let mut sim = Simulation::new(s).expect("setup");
    let r = sim.run(&mut mlemp_core::NoMonitor);
    let d = sim.last_diagnostics().expect("a record");
    contract(&sim, &r);
    (r.status, r.reason, d.particles, d.div_particle_max)
}

/// Extremes over a run, collected after every step (div_particle_max on reported steps only).
#[derive(Debug, Default)]
struct Track {
    steps: u64,
    max_ke: f64,
    max_div_grid: f64,
    max_div_particle: f64,
    max_cfl: f64,
    max_particle_speed: f64,
    min_particles: u64,
    max_particles: u64,
    max_empty_after_first: u64,
    /// empty_cells of every step
    empty: Vec<u64>,
    first: Option<Diagnostics>,
}

impl Track {
    fn new() -> Track {
        Track {
            min_particles: u64::MAX,
            ..Track::default()
        }
    }
    fn add(&mut self, d: &Diagnostics) {
        self.steps += 1;
        self.empty.push(d.empty_cells);
        if self.first.is_none() {
            self.first = Some(*d);
        } else {
            self.max_empty_after_first = self.max_empty_after_first.max(d.empty_cells);
        }
        self.max_ke = self.max_ke.max(d.kinetic_energy);
        self.max_div_grid = self.max_div_grid.max(d.div_grid_max);
        if d.div_particle_max.is_finite() {
            self.max_div_particle = self.max_div_particle.max(d.div_particle_max);
        }
        self.max_cfl = self.max_cfl.max(d.cfl);
        self.min_particles = self.min_particles.min(d.particles);
        self.max_particles = self.max_particles.max(d.particles);
    }
}

impl Monitor for Track {
    fn after_step(&mut self, sim: &Simulation) {
        let d = sim.last_diagnostics().expect("a record after a step");
        self.add(&d);
        let p = sim.particles();
        let vmax = (0..p.len())
            .map(|k| p.u[k].hypot(p.v[k]))
            .fold(0.0, f64::max);
        self.max_particle_speed = self.max_particle_speed.max(vmax);
    }
}

/// Process CPU seconds (user + system) from /proc/self/stat; None where it cannot be read.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    // fields 14 and 15 of stat(5) are utime and stime; `rest` starts at field 3
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ is 100 on Linux
}

/// Peak resident set size of this process, MiB (VmHWM of /proc/self/status).
fn vm_hwm_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Kinetic energy of the particles, 0.5 rho A <|u_p|^2> (each particle stands for A / N).
fn particle_energy(sim: &Simulation) -> f64 {
    let p = sim.particles();
    let s = sim.scene();
    let sum: f64 = (0..p.len())
        .map(|k| p.u[k] * p.u[k] + p.v[k] * p.v[k])
        .sum();
    0.5 * s.fluid.density * s.domain.width * s.domain.height * sum / p.len() as f64
}
