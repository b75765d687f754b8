//! Cavity at high Reynolds number (128^2, default schemes; ignored tier).

use super::{Track, contract, cpu_seconds};
use crate::support::cavity;
use mlemp_core::{Simulation, Status};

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
