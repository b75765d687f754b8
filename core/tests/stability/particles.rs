//! Particles: counts, disorder and clustering extremes recover.

use super::{Track, check, contract};
use crate::support::cavity;
use mlemp_core::{Simulation, Status};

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
    // finds the other 192 cells empty and, the count being 768 short of the fluid area's, gives
    // each its 2 x 2 lattice back; from then on the flow mixes them and reseeding keeps every
    // cell occupied. Measured to t = 5 (160 steps): at most 3 empty cells in a step after the
    // first, 0.14 % on average over the last 50 steps; particles 1024 -> 1049 (uniformly seeded
    // run: 1024 -> 1044); div_particle_max 2.32 / T at the end (uniform 2.34); energy 0.0269
    // (uniform 0.0270). Before the count-aware reseeding (one particle per empty cell) the
    // clustered run ended with 756 particles and E 0.0286 against the uniform run's 994 and
    // 0.0261.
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
    // the count is short of the fluid area's 4 per cell by 768 = 4 x 192: every empty cell
    // gets its whole 2 x 2 lattice back at once
    assert_eq!(first.particles, 256 + 4 * cells * 3 / 4);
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
