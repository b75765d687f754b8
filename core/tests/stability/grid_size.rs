//! Grid size extremes: tiny grids run or are refused; the 1024^2 grid (ignored tier).

use super::{check, vm_hwm_mib};
use crate::support::cavity;
use mlemp_core::{Simulation, Status};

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
