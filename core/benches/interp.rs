//! `cargo bench -p mlemp-core --bench interp`: cost of the interpolation stencil builds.
//!
//! The dense-linear-algebra paths (the general flat-limit Laurent expansion: SVD rank
//! detection and a minimum-norm solve, faer; the direct 4-node MQ solve: 4x4 LU, nalgebra)
//! are timed on 4-, 9- and 16-node stencils; the closed forms the solver calls every step (4-node flat
//! limit, divergence-free cell, shape prediction) are timed beside them as controls.
//! Each line is the median over repeated batches of the per-call time in microseconds (timings
//! on a shared machine are noisy); a checksum of the results keeps the work from being
//! optimised away and shows that the results did not change.

use mlemp_core::interp::divfree::DivFreeCell;
use mlemp_core::interp::flat_limit::{self, FlatLimitParams};
use mlemp_core::interp::{rbf_mq, shape};
use std::hint::black_box;
use std::time::Instant;

/// Median of `batches` timings of `reps` calls of `f`, microseconds per call, and the sum of
/// the returned values of the last batch.
fn time_us(batches: usize, reps: usize, mut f: impl FnMut(usize) -> f64) -> (f64, f64) {
    let mut t = Vec::with_capacity(batches);
    let mut sum = 0.0;
    for _ in 0..batches {
        sum = 0.0;
        let start = Instant::now();
        for k in 0..reps {
            sum += black_box(f(k));
        }
        t.push(start.elapsed().as_secs_f64() * 1e6 / reps as f64);
    }
    t.sort_by(|a, b| a.total_cmp(b));
    (t[t.len() / 2], sum)
}

/// Seed test function of the interpolation study.
fn seed_f(x: f64, y: f64) -> f64 {
    25.0 / (25.0 + (x - 0.2).powi(2) + 2.0 * y * y)
}

/// `m x m` lattice of spacing `h` about the origin, jittered by `jitter * h` (deterministic).
fn lattice(m: usize, h: f64, jitter: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut pts = Vec::with_capacity(m * m);
    for j in 0..m {
        for i in 0..m {
            let k = (i * 7 + j * 13) % 11;
            let d = jitter * h * (k as f64 / 11.0 - 0.5);
            let x = (i as f64 - 0.5 * (m as f64 - 1.0)) * h + d;
            let y = (j as f64 - 0.5 * (m as f64 - 1.0)) * h - 0.7 * d;
            pts.push([x, y]);
        }
    }
    let vals = pts.iter().map(|p| seed_f(p[0], p[1])).collect();
    (pts, vals)
}

fn line(name: &str, (us, sum): (f64, f64)) {
    println!("{name:>44}: {us:10.3} us/call   checksum {sum:.15e}");
}

fn main() {
    let params = FlatLimitParams::default();
    println!("interpolation stencil builds (median of 15 batches)");
    println!("-- dense linear algebra (Laurent expansion: SVD rank + min-norm solve; 4x4 LU) --");
    for (m, jitter, reps) in [(2, 0.3, 400), (3, 0.3, 100), (4, 0.0, 20)] {
        let (pts, vals) = lattice(m, 0.125, jitter);
        let name = format!("flat_limit::interpolate, {} nodes", m * m);
        line(
            &name,
            time_us(15, reps, |k| {
                let x = [0.01 * (k % 5) as f64, -0.013 * (k % 3) as f64];
                flat_limit::interpolate(&pts, &vals, x, 0.0, &params).map_or(f64::NAN, |v| v.value)
            }),
        );
    }
    let f = [
        seed_f(0.25, 0.25),
        seed_f(0.375, 0.25),
        seed_f(0.375, 0.375),
        seed_f(0.25, 0.375),
    ];
    line(
        "rbf_mq::exact_mq (4x4 LU)",
        time_us(15, 20_000, |k| {
            let xi = -0.9 + 1.8 * (k % 97) as f64 / 97.0;
            rbf_mq::exact_mq(f, xi, 0.3, -4.5e-4).unwrap_or(f64::NAN)
        }),
    );
    println!("-- closed forms used by the solver (no dense algebra; controls) --");
    let square = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    line(
        "flat_limit::four_node_limit",
        time_us(15, 20_000, |k| {
            let x = [-0.9 + 1.8 * (k % 97) as f64 / 97.0, 0.2];
            flat_limit::four_node_limit(&square, &f, x).unwrap_or(f64::NAN)
        }),
    );
    let u = [0.1, 0.3, -0.2, 0.05];
    let v = [0.2, -0.1, 0.15, 0.3];
    line(
        "divfree::DivFreeCell::new + eval",
        time_us(15, 20_000, |k| {
            let x = -0.9 + 1.8 * (k % 97) as f64 / 97.0;
            let c = DivFreeCell::new(u, v);
            c.eval(x, 0.3, 1e-3).u
        }),
    );
    let ring = [
        seed_f(0.25, 0.25),
        seed_f(0.5, 0.25),
        seed_f(0.5, 0.5),
        seed_f(0.25, 0.5),
    ];
    let eps_params = shape::EpsParams::default();
    line(
        "shape::predict_eps",
        time_us(15, 20_000, |k| {
            let ft = seed_f(0.375, 0.375) * (1.0 + 1e-6 * (k % 7) as f64);
            shape::predict_eps(ring, ft, &eps_params).eps()
        }),
    );
}
