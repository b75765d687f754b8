//! Long runs: 100,000 steps of the 32^2 cavity stay bounded (ignored tier).

use super::{Track, cpu_seconds};
use crate::support::cavity;
use mlemp_core::Simulation;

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
