//! Zero viscosity and the Taylor–Green mode in a closed box: the energy never grows.

use super::particle_energy;
use mlemp_core::scene::{Boundary, PressureSplit, TransferScheme, Vortex};
use mlemp_core::{Scene, Simulation};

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

#[test]
fn inviscid_box_with_slip_walls_stays_bounded_to_t_20() {
    // With slip walls the mode above is an exact steady Euler solution with the boundary
    // condition an inviscid flow can satisfy (no-slip walls at nu = 0 ask for a vortex sheet at
    // the wall; there the default schemes grow the energy after t ~ 4 and are stopped as
    // `diverged` or reach E/E0 5.4 by t = 20 at 32^2, docs/schemes.md). Measured at 32^2,
    // default schemes, to t = 20 (1517 steps): E/E0 1.0038 at t = 2, 1.0081 at t = 4,
    // 1.0420 at t = 20: a steady gain of about 0.21 % per unit time, the same under-damping as
    // the periodic Taylor-Green decay-rate error (core/tests/convergence.rs), and no blow-up.
    // The gain is pinned (10 %) so that a 2x change fails.
    let mut s = taylor_green_box(32, 20.0);
    for b in [
        &mut s.boundaries.left,
        &mut s.boundaries.right,
        &mut s.boundaries.bottom,
        &mut s.boundaries.top,
    ] {
        *b = Boundary::Slip;
    }
    let (grid, _) = energies(&s);
    let e0 = 0.25;
    let last = grid.last().copied().expect("steps");
    let lo = grid.iter().cloned().fold(f64::INFINITY, f64::min);
    println!(
        "slip box 32^2: {} steps, E/E0 min {:.4} last {:.4}",
        grid.len(),
        lo / e0,
        last / e0
    );
    assert!(lo / e0 > 0.99, "min E/E0 {}", lo / e0);
    crate::support::assert_pinned("slip box gain to t = 20", last / e0 - 1.0, 0.0420, 0.1);
}
