//! Stability at the extremes: every run either succeeds with finite fields or stops as
//! `diverged` with a named cause, never returns non-finite fields as a success.

use mlemp_core::scene::{Boundary, PressureSplit, TransferScheme, ViscousScheme};
use mlemp_core::{Reason, Scene, Simulation, Status};

fn cavity(n: usize, t_end: f64) -> Scene {
    let mut s = Scene::default();
    s.grid.nx = n;
    s.grid.ny = n;
    s.boundaries.top = Boundary::Wall {
        velocity: [1.0, 0.0],
    };
    s.stop.t_end = t_end;
    s
}

/// Run and check the contract; returns (status, reason, particles at the end, div_particle_max).
fn check(s: &Scene) -> (Status, Option<Reason>, u64, f64) {
    let mut sim = Simulation::new(s).expect("setup");
    let r = sim.run(&mut mlemp_core::NoMonitor);
    let d = sim.last_diagnostics().expect("a record");
    match r.status {
        Status::Succeeded => {
            let f = sim.output_fields();
            for name in ["u", "v", "p"] {
                assert!(
                    f.fields.get(name).unwrap().iter().all(|x| x.is_finite()),
                    "{name} not finite"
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
        }
        Status::Cancelled => panic!("not cancelled"),
    }
    (r.status, r.reason, d.particles, d.div_particle_max)
}

#[test]
fn cfl_sweep_runs_or_fails_with_a_cause() {
    for scheme in [ViscousScheme::Grid, ViscousScheme::GridImplicit] {
        for cfl in [0.1, 0.5, 1.0, 2.0, 3.0] {
            let mut s = cavity(16, 2.0);
            s.schemes.viscous = scheme;
            s.time.cfl = cfl;
            let (st, _, n, _) = check(&s);
            println!("{scheme:?} cfl {cfl}: {st:?}, {n} particles");
        }
    }
}

#[test]
fn cfl_sweep_with_apic_and_the_midpoint_split_runs_or_fails_with_a_cause() {
    // the cavity cases' schemes
    for flip in [0.0, 0.95] {
        for cfl in [0.1, 0.5, 1.0, 2.0, 3.0] {
            let mut s = cavity(16, 2.0);
            s.schemes.transfer = TransferScheme::Apic;
            s.schemes.pressure_split = PressureSplit::Midpoint;
            s.schemes.flip = flip;
            s.time.cfl = cfl;
            let (st, _, n, _) = check(&s);
            println!("apic flip {flip} midpoint cfl {cfl}: {st:?}, {n} particles");
        }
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

#[test]
fn particle_counts_and_disorder_extremes_recover() {
    for (per_cell, jitter, region) in [
        (1, 0.0, None),
        (16, 0.0, None),
        (4, 0.5, None),
        (4, 0.0, Some([0.0, 0.0, 0.5, 0.5])),
    ] {
        let mut s = cavity(16, 2.0);
        s.particles.per_cell = per_cell;
        s.particles.jitter = jitter;
        s.particles.region = region;
        let (st, _, n, div) = check(&s);
        println!(
            "per_cell {per_cell} jitter {jitter} region {region:?}: {st:?}, {n} particles, div_particle_max {div:.3}"
        );
        assert_eq!(st, Status::Succeeded);
        // reseeding fills the empty cells: at least one particle per cell at the end
        assert!(n >= 256, "{n} particles");
        // the cap bounds the count: 2 k^2 per cell
        let k = (per_cell as f64).sqrt() as u64;
        assert!(n <= 2 * k * k * 256, "{n} particles");
    }
}

#[test]
fn tiny_grid_runs() {
    let (st, ..) = check(&cavity(4, 1.0));
    assert_eq!(st, Status::Succeeded);
}

#[test]
#[ignore = "100,000 steps, several minutes"]
fn long_run_stays_bounded() {
    let mut s = cavity(32, 1e9);
    s.stop.max_steps = 100_000;
    let mut sim = Simulation::new(&s).unwrap();
    let mut max_n = 0u64;
    let mut max_e = 0.0f64;
    for _ in 0..100_000 {
        let d = sim.step().expect("no blow-up");
        max_n = max_n.max(d.particles);
        max_e = max_e.max(d.kinetic_energy);
    }
    println!("max particles {max_n}, max kinetic energy {max_e}");
    assert!(max_n <= 8 * 32 * 32);
    assert!(max_e < 0.1);
}
