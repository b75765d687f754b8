//! Stability at the extremes (issue 7): every run either succeeds with finite fields or stops as
//! `diverged` with a named cause, never returns non-finite fields as a success.
//!
//! Default tier (a few seconds in all): CFL sweep, dt beyond the viscous limit, eps -> 0 end to
//! end, particle-count / disorder / clustering extremes, tiny grids, the inviscid closed-box
//! Taylor–Green energy bound (the periodic Taylor–Green decay and its observed order are in
//! `convergence.rs`).
//! Ignored (minutes; run with `nice cargo test -p mlemp-core --test stability -- --ignored
//! --nocapture --test-threads 1`): cavity Re 3200 / 5000 on 128^2, the 1024^2 grid, and
//! 100,000 steps of cavity Re 100 on 32^2. Their measured numbers are quoted at each test.

mod support;

use mlemp_core::scene::{EpsSpec, G2pScheme, PressureSplit, TransferScheme, ViscousScheme, Vortex};
use mlemp_core::{Diagnostics, Monitor, Reason, Scene, Simulation, Status};
use support::cavity;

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

// ---------------------------------------------------------------------------------------------
// Time step extremes

/// CFL numbers of the sweeps.
const CFLS: [f64; 5] = [0.1, 0.5, 1.0, 2.0, 3.0];

/// The 16^2 cavity to t = 2 at each CFL of [`CFLS`] with `set` applied: checks the run
/// contract and returns, per CFL, whether the run succeeded (a failure is `diverged` with a
/// named cause, checked by [`contract`]).
fn cfl_sweep(label: &str, set: impl Fn(&mut Scene)) -> Vec<(f64, Status)> {
    CFLS.iter()
        .map(|&cfl| {
            let mut s = cavity(16, 2.0);
            set(&mut s);
            s.time.cfl = cfl;
            let (st, _, n, _) = check(&s);
            println!("{label} cfl {cfl}: {st:?}, {n} particles");
            (cfl, st)
        })
        .collect()
}

/// Every CFL of the sweep runs to the end (as measured, and as the README says).
fn all_succeed() -> Vec<(f64, Status)> {
    CFLS.iter().map(|&c| (c, Status::Succeeded)).collect()
}

#[test]
fn cfl_sweep_runs_at_every_cfl_up_to_3() {
    for scheme in [ViscousScheme::Grid, ViscousScheme::GridImplicit] {
        let r = cfl_sweep(&format!("{scheme:?}"), |s| s.schemes.viscous = scheme);
        assert_eq!(r, all_succeed(), "{scheme:?}");
    }
}

#[test]
fn cfl_sweep_with_apic_and_the_midpoint_split_runs_at_every_cfl_up_to_3() {
    // the cavity cases' schemes
    for flip in [0.0, 0.95] {
        let r = cfl_sweep(&format!("apic flip {flip} midpoint"), |s| {
            s.schemes.transfer = TransferScheme::Apic;
            s.schemes.pressure_split = PressureSplit::Midpoint;
            s.schemes.flip = flip;
        });
        assert_eq!(r, all_succeed(), "apic flip {flip}");
    }
}

#[test]
fn explicit_dt_beyond_the_viscous_limit_runs_or_diverges_with_the_cause() {
    // h^2 / (4 nu) = 0.0977 at 16^2, nu = 0.01. Measured: the particle round trip damps the
    // grid's checkerboard mode, so 1.5x and 3x the grid limit still run (finite fields); from 4x
    // on the run must stop as diverged, naming the viscous limit, within a bounded number of steps.
    let mut s = cavity(16, 50.0);
    s.schemes.viscous = ViscousScheme::Grid;
    for factor in [1.5, 3.0] {
        s.time.dt = Some(factor * 0.0977);
        check(&s);
    }
    for factor in [4.0, 8.0] {
        s.time.dt = Some(factor * 0.0977);
        let mut sim = Simulation::new(&s).unwrap();
        let r = sim.run(&mut mlemp_core::NoMonitor);
        assert_eq!(r.status, Status::Failed, "factor {factor}: {}", r.message);
        assert!(r.steps < 200, "factor {factor}: took {} steps", r.steps);
        assert!(r.message.contains("viscous limit"), "{}", r.message);
    }
}

/// A change planted in a checkpoint's particles.
type Plant = fn(&mut mlemp_core::Particles);

/// One step of a 8^2 cavity restored from a checkpoint in which particle 7 was changed by
/// `plant`; then a run to the end. Returns (the step's result, the run's status, the number of
/// particles with a non-finite position or velocity at the end).
fn step_with_planted_particle(
    plant: Plant,
) -> (
    Result<Diagnostics, mlemp_core::simulation::StepError>,
    Status,
    usize,
) {
    let mut sim = Simulation::new(&cavity(8, 1.0)).unwrap();
    sim.step().unwrap();
    let mut cp = sim.checkpoint();
    plant(&mut cp.particles);
    let mut sim = Simulation::restore(&cp).unwrap();
    let step = sim.step();
    let r = sim.run(&mut mlemp_core::NoMonitor);
    let p = sim.particles();
    let bad = (0..p.len())
        .filter(|&k| {
            ![p.x[k], p.y[k], p.u[k], p.v[k]]
                .iter()
                .all(|x| x.is_finite())
        })
        .count();
    (step, r.status, bad)
}

#[test]
fn a_non_finite_particle_velocity_fails_the_step_as_diverged() {
    // The blow-up check looks at the grid energy, the grid and particle speeds and the pressure.
    // A NaN or infinite particle velocity (planted through a checkpoint) must not survive a step
    // as a success: P2G spreads it to the grid and the step fails, naming non-finite values.
    let plants: [(&str, Plant); 3] = [
        ("u = NaN", |p| p.u[7] = f64::NAN),
        ("v = inf", |p| p.v[7] = f64::INFINITY),
        ("u = -inf", |p| p.u[7] = f64::NEG_INFINITY),
    ];
    for (what, plant) in plants {
        let (step, status, _) = step_with_planted_particle(plant);
        let e = step.expect_err(what);
        assert_eq!(e.reason, Reason::Diverged, "{what}: {e}");
        assert!(e.message.contains("non-finite"), "{what}: {}", e.message);
        assert_eq!(status, Status::Failed, "{what}");
    }
}

#[test]
fn a_particle_with_a_non_finite_position_fails_the_run() {
    // Expected: the blow-up check also requires finite particle positions and velocities.
    // Observed: step 2 succeeds with finite diagnostics and the run (8^2 cavity to t = 1) ends
    // as succeeded with one particle of NaN position and velocity in `particles()` (and so in
    // the particles output).
    let (step, status, bad) = step_with_planted_particle(|p| p.x[7] = f64::NAN);
    println!("step: {step:?}; run {status:?}; {bad} non-finite particle(s) at the end");
    assert!(
        status == Status::Failed || bad == 0,
        "the run {status:?} with {bad} non-finite particle(s)"
    );
    assert!(step.is_err(), "the step succeeded: {step:?}");
}

// ---------------------------------------------------------------------------------------------
// Cavity at high Reynolds number (128^2, default schemes)

/// Cavity at `re` on 128^2 for `t_end` lid-travel times (L / U = 1): the contract, plus bounds.
///
/// Energy bound: the lid is the only source of motion and a lid-driven flow stays slower than
/// its lid (Ghia's and Botella's profiles: |u| <= U), so E = 0.5 rho int |u|^2 dA is at most
/// E_lid = 0.5 rho U^2 W H = 0.5, the energy of the whole box moving at the lid speed; a run
/// above it has gained energy it cannot have. Measured values are under a tenth of it (see the
/// callers). The particles' speed is bounded by 2 U (FLIP noise near the lid corners included:
/// measured up to 1.52 U).
fn high_re_cavity(re: f64, t_end: f64) -> Track {
    let n = 128;
    let mut s = cavity(n, t_end);
    s.fluid.viscosity = 1.0 / re;
    s.output.every = 10;
    let mut sim = Simulation::new(&s).unwrap();
    let mut track = Track::new();
    let c0 = cpu_seconds();
    let r = sim.run(&mut track);
    let cpu = c0.and_then(|c| cpu_seconds().map(|c1| c1 - c));
    contract(&sim, &r);
    let last = sim.last_diagnostics().unwrap();
    println!(
        "cavity Re {re} {n}^2: {:?} ({}) after {} steps, t = {:.3}, wall {:.1} s, CPU {:?} s; \
         last E {:.5}, max E {:.5}, max |u_p| {:.3}, max div_grid {:.2e}, max div_particle {:.3}, \
         particles {}..{}, max CFL {:.3}",
        r.status,
        r.message,
        r.steps,
        r.t,
        r.wall_s,
        cpu,
        last.kinetic_energy,
        track.max_ke,
        track.max_particle_speed,
        track.max_div_grid,
        track.max_div_particle,
        track.min_particles,
        track.max_particles,
        track.max_cfl
    );
    if r.status == Status::Succeeded {
        assert!((r.t - t_end).abs() < 1e-9 * t_end, "{}", r.message);
        let e_lid = 0.5 * s.fluid.density * s.domain.width * s.domain.height;
        assert!(track.max_ke <= e_lid, "energy {} > {e_lid}", track.max_ke);
        assert!(
            track.max_particle_speed <= 2.0,
            "{}",
            track.max_particle_speed
        );
        // projection: discretely divergence-free to round-off relative to U / h
        assert!(
            track.max_div_grid / n as f64 <= 1e-9,
            "{}",
            track.max_div_grid
        );
        // never emptier than one particle per cell, never above the cap 2 k^2 per cell
        assert!(track.min_particles >= (n * n) as u64);
        assert!(track.max_particles <= 8 * (n * n) as u64);
    }
    track
}

#[test]
#[ignore = "cavity Re 3200, 128^2, 30 lid-travel times: ~9,000 steps, ~4 CPU min"]
fn cavity_re3200_on_128_runs_or_diverges_with_a_cause() {
    // Measured: succeeded, 8710 steps to t = 30, 229 CPU s (490 s wall, 2 shared cores);
    // E 0.0214 at t = 10, 0.0385 at t = 30 (still spinning up, E_lid = 0.5); max |u_p| 1.32;
    // div_grid_max <= 1.1e-11; div_particle_max <= 27.3 / T (0.21 U / h); 65318..67727
    // particles (65536 seeded); max CFL 0.53.
    high_re_cavity(3200.0, 30.0);
}

#[test]
#[ignore = "cavity Re 5000, 128^2, 30 lid-travel times: ~9,000 steps, ~4 CPU min"]
fn cavity_re5000_on_128_runs_or_diverges_with_a_cause() {
    // Measured: succeeded, 9119 steps to t = 30, 235 CPU s (386 s wall); E 0.0205 at t = 10,
    // 0.0375 at t = 30 (still spinning up); max |u_p| 1.52; div_grid_max <= 1.1e-11;
    // div_particle_max <= 32.5 / T (0.25 U / h); 65352..67650 particles; max CFL 0.60.
    high_re_cavity(5000.0, 30.0);
}

// ---------------------------------------------------------------------------------------------
// Zero viscosity and the Taylor–Green mode

fn taylor_green_box(n: usize, t_end: f64) -> Scene {
    let mut s = Scene::default();
    s.grid.nx = n;
    s.grid.ny = n;
    s.fluid.viscosity = 0.0;
    s.initial.vortex = Some(Vortex::TaylorGreen {
        amplitude: 1.0,
        half_waves: [1, 1],
    });
    s.stop.t_end = t_end;
    s
}

/// Step until t_end; the grid energy after each step and the particle energy before the first
/// and after each step.
fn energies(s: &Scene) -> (Vec<f64>, Vec<f64>) {
    let mut sim = Simulation::new(s).unwrap();
    let (mut grid, mut parts) = (Vec::new(), vec![particle_energy(&sim)]);
    while sim.clock().time < s.stop.t_end * (1.0 - 1e-12) {
        let d = sim.advance().expect("no blow-up");
        grid.push(d.kinetic_energy);
        parts.push(particle_energy(&sim));
    }
    (grid, parts)
}

/// Largest relative growth of `e` over its own past maximum: max_n (e_n / max_{m<n} e_m - 1).
fn max_growth(e: &[f64]) -> f64 {
    let mut peak = e[0];
    let mut g = f64::NEG_INFINITY;
    for &x in &e[1..] {
        g = g.max(x / peak - 1.0);
        peak = peak.max(x);
    }
    g
}

#[test]
fn inviscid_closed_box_energy_does_not_grow() {
    // nu = 0, walls at rest, u = sin(pi x) cos(pi y), v = -cos(pi x) sin(pi y) (zero normal
    // velocity on every wall): a steady Euler solution with E = rho A^2 W H / 4 = 0.25. Nothing
    // supplies energy, so neither the grid nor the particle energy may rise above its start.
    // Measured at 32^2, default schemes (apic, flip 0, midpoint; exact initial affine part),
    // t = 2 (138 steps): the first transfer (kernel P2G) leaves the grid 0.949 E0 and the
    // particles 0.917 E0; after that neither rises in any step, and E(t = 2) = 0.946 E0 grid,
    // 0.910 E0 particles. (The plain FLIP 0.95 / `end` scheme lost 42 % by t = 2: E = 0.58 E0,
    // its projection dissipation.)
    let s = taylor_green_box(32, 2.0);
    let (grid, parts) = energies(&s);
    let e0 = 0.25;
    assert!((parts[0] - e0).abs() < 1e-12 * e0, "{}", parts[0]);
    let gmax = grid.iter().cloned().fold(0.0, f64::max);
    let pmax = parts.iter().cloned().fold(0.0, f64::max);
    let (gg, pg) = (max_growth(&grid), max_growth(&parts));
    println!(
        "inviscid TG 32^2: {} steps, grid E/E0 first {:.5} max {:.5} last {:.5} (max rise {gg:.2e}); \
         particle E/E0 max {:.5} last {:.5} (max rise {pg:.2e})",
        grid.len(),
        grid[0] / e0,
        gmax / e0,
        grid.last().unwrap() / e0,
        pmax / e0,
        parts.last().unwrap() / e0,
    );
    // tolerance: round-off of the sums (1e-12), not a modelling allowance
    assert!(gmax <= e0 * (1.0 + 1e-12), "grid energy {gmax} > {e0}");
    assert!(pmax <= e0 * (1.0 + 1e-12), "particle energy {pmax} > {e0}");
    assert!(gg <= 1e-12, "grid energy rose by {gg:e} in one step");
    assert!(pg <= 1e-12, "particle energy rose by {pg:e} in one step");
    // and the run is not trivially at rest: it keeps more than half its energy to t = 2
    assert!(grid.last().unwrap() / e0 > 0.5);
}

#[test]
fn pure_flip_gains_at_most_a_little_particle_energy_in_the_inviscid_box() {
    // Finding, recorded: with flip = 1 (the seed's pressure-gradient form) the particle energy of
    // the inviscid closed-box Taylor–Green mode rises above its start. Measured to t = 4:
    // +5.0e-4 at 16^2, +1.7e-4 at 32^2, +4.8e-5 at 64^2: it falls with h (observed order 1.6,
    // 1.8), and the bound below is twice the 16^2 value. The grid energy never exceeds its
    // first-step value. (Measured with the plain FLIP transfer and the `end` split; the default
    // schemes never gain, test above.)
    let mut s = taylor_green_box(16, 4.0);
    s.schemes.flip = 1.0;
    s.schemes.transfer = TransferScheme::Flip;
    s.schemes.pressure_split = PressureSplit::End;
    let (grid, parts) = energies(&s);
    let gain = parts.iter().cloned().fold(0.0, f64::max) / parts[0] - 1.0;
    println!("flip 1, 16^2: particle energy gain {gain:.3e}");
    assert!(gain < 1e-3, "particle energy gain {gain:e}");
    assert!(grid.iter().all(|&e| e <= grid[0] * (1.0 + 1e-12)));
}

// ---------------------------------------------------------------------------------------------
// eps -> 0 end to end

#[test]
fn rbf_mq_with_eps_to_zero_equals_the_bilinear_run() {
    // rbf_mq is P0 + eps P1 + eps^2 P2 with P0 the bilinear interpolant, so a fixed eps gives the
    // bilinear run plus O(eps). Measured on the 16^2 cavity to t = 2 (64 steps), max relative
    // field difference (u, v, p): 3.9e-15 / 1.1e-14 / 1.2e-14 at eps = 0 (same formula, other
    // operation order), 2.3e-13 at +1e-14, 5.8e-14 at -1e-14, and 1.1e-5 (v) at -1e-6: linear in
    // eps with coefficient ~11, so the bilinear limit is reached continuously, without NaN.
    // (plain FLIP transfer: apic needs bilinear G2P)
    let mut base = cavity(16, 2.0);
    base.schemes.transfer = TransferScheme::Flip;
    let mut b = Simulation::new(&base).unwrap();
    assert_eq!(b.run(&mut mlemp_core::NoMonitor).status, Status::Succeeded);
    let fb = b.fields();
    for value in [1e-14, 0.0, -0.0, -1e-14, -1e-6] {
        let mut s = base.clone();
        s.schemes.g2p = G2pScheme::RbfMq;
        s.schemes.eps = EpsSpec::Fixed { value };
        let mut sim = Simulation::new(&s).unwrap();
        let r = sim.run(&mut mlemp_core::NoMonitor);
        assert_eq!(r.status, Status::Succeeded, "eps {value}: {}", r.message);
        assert_eq!(r.steps, b.clock().iteration, "eps {value}");
        let d = sim.last_diagnostics().unwrap();
        assert!(d.div_particle_max.is_finite() && d.kinetic_energy.is_finite());
        assert_eq!(
            d.eps_fallback_fraction,
            Some(0.0),
            "fixed eps never falls back"
        );
        assert_eq!(sim.particles().len(), b.particles().len());
        let f = sim.fields();
        let tol = 1e-10 + 100.0 * value.abs();
        for name in ["u", "v", "p"] {
            let a = fb.fields.get(name).unwrap();
            let c = f.fields.get(name).unwrap();
            assert!(c.iter().all(|x| x.is_finite()), "eps {value}: {name} NaN");
            let scale = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let diff = a
                .iter()
                .zip(c)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            println!(
                "eps {value:e}: {name} relative difference {:.2e}",
                diff / scale
            );
            assert!(
                diff <= tol * scale,
                "eps {value}: {name} differs by {diff:e}"
            );
        }
    }
}

#[test]
fn eps_beyond_the_series_radius_is_rejected_with_a_pointer() {
    // scene.rs validates |eps| <= 1/8 (the radius of convergence of the eps series, branch point
    // of sqrt(1 + 8 eps)); it rejects rather than clamps.
    for value in ["0.5", "-0.2", "0.12500001"] {
        let text = format!(
            r#"{{"schemes": {{"g2p": "rbf_mq", "transfer": "flip", "eps": {{"policy": "fixed", "value": {value}}}}}}}"#
        );
        let errs = Scene::from_json(&text).unwrap_err();
        assert_eq!(errs.len(), 1, "{errs:?}");
        assert_eq!(errs[0].pointer, "/schemes/eps/value");
        assert_eq!(errs[0].value.as_f64(), value.parse::<f64>().ok());
        assert!(errs[0].message.contains("0.125"), "{}", errs[0].message);
    }
    // the radius itself is accepted and runs
    let mut s = cavity(8, 0.5);
    s.schemes.g2p = G2pScheme::RbfMq;
    s.schemes.transfer = TransferScheme::Flip;
    s.schemes.eps = EpsSpec::Fixed { value: -0.125 };
    check(&s);
    s.schemes.eps = EpsSpec::Fixed { value: f64::NAN };
    let errs = s.validate();
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].pointer, "/schemes/eps/value");
    assert!(matches!(
        Simulation::new(&s),
        Err(mlemp_core::simulation::SetupError::Invalid(_))
    ));
}

// ---------------------------------------------------------------------------------------------
// Particles: counts, disorder, clustering

#[test]
fn particle_counts_and_disorder_extremes_recover() {
    for (per_cell, jitter) in [(1, 0.0), (1, 0.5), (16, 0.0), (16, 0.5), (4, 0.5)] {
        let mut s = cavity(16, 2.0);
        s.particles.per_cell = per_cell;
        s.particles.jitter = jitter;
        let (st, _, n, div) = check(&s);
        println!(
            "per_cell {per_cell} jitter {jitter}: {st:?}, {n} particles, div_particle_max {div:.3}"
        );
        assert_eq!(st, Status::Succeeded);
        assert!(div.is_finite());
        // reseeding fills the empty cells: at least one particle per cell at the end
        assert!(n >= 256, "{n} particles");
        // the cap bounds the count: 2 k^2 per cell
        let k = (per_cell as f64).sqrt() as u64;
        assert!(n <= 2 * k * k * 256, "{n} particles");
    }
}

#[test]
fn particles_clustered_in_a_quarter_recover() {
    // 4 per cell seeded only in [0, 0.5]^2 of the 16^2 cavity (64 of 256 cells): the first step
    // finds the other 192 cells empty and reseeds one particle in each; from then on the flow
    // mixes them and reseeding keeps every cell occupied. Measured to t = 5 (160 steps): at most
    // 8 empty cells (3.1 %) in a step after the first, 0.64 % on average over the last 50 steps
    // (uniformly seeded run: at most 5, mean 0.3 %); particles 448 -> 756 (uniform run: 1024 ->
    // 994); div_particle_max 2.39 / T at the end (uniform 2.26); energy 0.0286 (uniform 0.0261).
    // The count recovers only slowly: reseeding restores >= 1 per cell, not 4 per cell.
    let n = 16;
    let cells = (n * n) as u64;
    let mut uniform = Simulation::new(&cavity(n, 5.0)).unwrap();
    uniform.run(&mut mlemp_core::NoMonitor);
    let n_uniform = uniform.particles().len() as u64;
    let d_uniform = uniform.last_diagnostics().unwrap();

    let mut s = cavity(n, 5.0);
    s.particles.region = Some([0.0, 0.0, 0.5, 0.5]);
    let mut sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.particles().len(), 256);
    let mut track = Track::new();
    let r = sim.run(&mut track);
    contract(&sim, &r);
    assert_eq!(r.status, Status::Succeeded, "{}", r.message);
    let first = track.first.unwrap();
    let last = sim.last_diagnostics().unwrap();
    println!(
        "clustered: first step {} empty, {} particles; later max empty {}; end {} particles \
         (uniform run {n_uniform}), div_particle_max {:.3} (max {:.3}; uniform {:.3}), E {:.4} \
         (uniform {:.4})",
        first.empty_cells,
        first.particles,
        track.max_empty_after_first,
        last.particles,
        last.div_particle_max,
        track.max_div_particle,
        d_uniform.div_particle_max,
        last.kinetic_energy,
        d_uniform.kinetic_energy
    );
    assert_eq!(first.empty_cells, cells * 3 / 4);
    assert_eq!(first.particles, 256 + cells * 3 / 4);
    // empty-cell fraction after the first step: below 4 % every step, and below 1.5 % on average
    // over the last 50 steps (75 % at the first step)
    let tail = &track.empty[track.empty.len() - 50..];
    let tail_mean = tail.iter().sum::<u64>() as f64 / 50.0 / cells as f64;
    println!("  empty fraction, mean of the last 50 steps: {tail_mean:.4}");
    assert!(
        track.max_empty_after_first * 100 <= 4 * cells,
        "{}",
        track.max_empty_after_first
    );
    assert!(tail_mean <= 0.015, "{tail_mean}");
    // every cell holds a particle after management, and the count recovers towards the
    // uniformly seeded run's
    assert!(track.min_particles >= cells);
    assert!(last.particles * 3 >= 2 * n_uniform, "{}", last.particles);
    assert!(last.particles <= 8 * cells);
    assert!(last.div_particle_max.is_finite() && track.max_div_particle.is_finite());
}

// ---------------------------------------------------------------------------------------------
// Grid size extremes

#[test]
fn tiny_grids_run_or_are_refused() {
    for n in [4, 3, 2] {
        let (st, ..) = check(&cavity(n, 1.0));
        assert_eq!(st, Status::Succeeded, "{n}^2");
    }
    let errs = cavity(1, 1.0).validate();
    let mut pointers: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
    pointers.sort();
    assert_eq!(pointers, ["/grid/nx", "/grid/ny"], "{errs:?}");
}

/// ms per step over `steps` steps after a warm-up step (which builds the implicit operator).
fn ms_per_step(n: usize, steps: usize) -> f64 {
    let mut sim = Simulation::new(&cavity(n, 100.0)).unwrap();
    sim.advance().unwrap();
    let t = std::time::Instant::now();
    for _ in 0..steps {
        let d = sim.advance().unwrap();
        assert!(d.kinetic_energy.is_finite());
    }
    t.elapsed().as_secs_f64() * 1e3 / steps as f64
}

#[test]
#[ignore = "1024^2 cavity (4.2 M particles): setup and 7 steps, ~1.5 min, 2.6 GiB peak"]
fn grid_1024_runs_within_memory_at_the_expected_rate() {
    let t256 = ms_per_step(256, 10);
    let hwm256 = vm_hwm_mib();
    let setup = std::time::Instant::now();
    let mut sim = Simulation::new(&cavity(1024, 100.0)).unwrap();
    let setup_s = setup.elapsed().as_secs_f64();
    let first = std::time::Instant::now();
    sim.advance().unwrap();
    let first_s = first.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    let steps = 5;
    for _ in 0..steps {
        let d = sim.advance().unwrap();
        assert!(d.kinetic_energy.is_finite());
    }
    let t1024 = t.elapsed().as_secs_f64() * 1e3 / steps as f64;
    let d = sim.step().unwrap();
    let hwm = vm_hwm_mib();
    let exponent = (t1024 / t256).ln() / 16f64.ln();
    println!(
        "1024^2: setup {setup_s:.1} s, first step {first_s:.1} s, {t1024:.0} ms/step; 256^2 \
         {t256:.1} ms/step; ratio {:.1} = N^{exponent:.2}; VmHWM {hwm:?} MiB (after 256^2: \
         {hwm256:?}); particles {}, div_grid {:.1e}",
        t1024 / t256,
        d.particles,
        d.div_grid_max
    );
    // a few steps move few particles: the count stays within 0.1 % of the 4 per cell seeded
    let seeded = 4 * 1024 * 1024u64;
    assert!(
        d.particles.abs_diff(seeded) * 1000 <= seeded,
        "{}",
        d.particles
    );
    // memory: measured VmHWM 2.6 GiB (setup 11 s: pressure factorisation; first step 20-37 s:
    // the implicit viscous factorisation); bound 8 GiB, a third of this 24 GiB machine
    if let Some(h) = hwm {
        assert!(h < 8192.0, "VmHWM {h} MiB");
    }
    // per-step cost: ~N^1.2 measured at 64..256 (12.5 / 57 / 286 ms); 256 -> 1024 measured
    // N^0.98 (379 ms -> 5.76 s per step) and N^0.86 (285 ms -> 3.11 s) in two runs on 2 shared
    // cores. Bounds N^0.7..N^1.5: no superlinear blow-up (a dense or refactorised operator
    // would show as >= N^1.5), and the work is done.
    assert!((0.7..=1.5).contains(&exponent), "cost exponent {exponent}");
}

// ---------------------------------------------------------------------------------------------
// Long runs

#[test]
#[ignore = "100,000 steps of cavity Re 100 on 32^2, ~4 min (146 CPU s)"]
fn long_run_stays_bounded() {
    // Measured (t = 1318): particles 3836..4165 (4096 seeded; last 3877), energy max 0.0327,
    // last 0.0319, div_grid_max <= 3.1e-13, div_particle_max <= 5.26 / T (0.16 U / h), at most
    // 9 empty cells in a step; 146 CPU s, 249 s wall on 2 shared cores.
    let mut s = cavity(32, 1e9);
    s.stop.max_steps = 100_000;
    let mut sim = Simulation::new(&s).unwrap();
    let mut track = Track::new();
    let c0 = cpu_seconds();
    let wall = std::time::Instant::now();
    for k in 0..100_000u64 {
        // the particle divergence every 100 steps (as a run reporting every 100 would)
        let d = if k % 100 == 99 {
            sim.step()
        } else {
            sim.advance()
        }
        .expect("no blow-up");
        track.add(&d);
    }
    let d = sim.last_diagnostics().unwrap();
    println!(
        "100,000 steps, t = {:.1}, wall {:.0} s, CPU {:?} s: particles {}..{} (last {}), \
         E max {:.5} last {:.5}, div_grid max {:.2e}, div_particle max {:.3} last {:.3}, \
         max empty cells {}",
        sim.clock().time,
        wall.elapsed().as_secs_f64(),
        c0.and_then(|c| cpu_seconds().map(|c1| c1 - c)),
        track.min_particles,
        track.max_particles,
        d.particles,
        track.max_ke,
        d.kinetic_energy,
        track.max_div_grid,
        track.max_div_particle,
        d.div_particle_max,
        track.max_empty_after_first
    );
    // the count stays within 10 % of the seeded 4 per cell (no drift, no pile-up)
    let seeded = 4 * 32 * 32;
    assert!(
        track.min_particles * 10 >= 9 * seeded,
        "{}",
        track.min_particles
    );
    assert!(
        track.max_particles * 10 <= 11 * seeded,
        "{}",
        track.max_particles
    );
    // energy: steady Re 100 cavity is ~0.03; E_lid = 0.5 rho U^2 W H = 0.5
    assert!(track.max_ke < 0.1);
    assert!(track.max_div_grid / 32.0 <= 1e-9);
    // the particle-velocity divergence stays a fraction of U / h = 32 / T
    assert!(
        track.max_div_particle < 0.3 * 32.0,
        "{}",
        track.max_div_particle
    );
}
