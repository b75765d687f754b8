//! Time step extremes: the CFL sweep up to 3 and explicit steps beyond the viscous limit.

use super::check;
use crate::support::cavity;
use mlemp_core::scene::{PressureSplit, TransferScheme, ViscousScheme};
use mlemp_core::{Scene, Simulation, Status};

/// CFL numbers of the sweeps.
const CFLS: [f64; 5] = [0.1, 0.5, 1.0, 2.0, 3.0];

/// The 16^2 cavity to t = 2 at each CFL of [`CFLS`] with `set` applied: checks the run
/// contract and returns, per CFL, whether the run succeeded (a failure is `diverged` with a
/// named cause, checked by [`super::contract`]).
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
