//! Non-finite particle values planted through a checkpoint: the step or the run fails, never
//! succeeds with them.

use crate::support::cavity;
use mlemp_core::{Diagnostics, Reason, Simulation, Status};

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
