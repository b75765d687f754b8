//! `cargo bench -p mlemp-core --bench step`: per-phase cost and particle-steps per second of
//! the full MLEMP step on the lid-driven cavity at 64², 128², 256² (4 particles per cell), for
//! the baseline transfers and each G2P scheme at 64², with the fitted growth exponent; and the
//! Taylor-Green vortex at 128² with the `apic` and `semi_lagrangian` transfers (the price of the
//! second-order transfer).
//! Medians over repeated steps (timings on a shared machine are noisy).

use mlemp_core::scene::{G2pScheme, P2gScheme, TransferScheme};
use mlemp_core::{Scene, Simulation};
use std::time::Instant;

#[path = "../tests/support/mod.rs"]
mod support;

/// The lid-driven cavity on n^2 at CFL 1, run by steps (no stop time).
fn cavity(n: usize) -> Scene {
    let mut s = support::cavity(n, 1e6);
    s.time.cfl = 1.0;
    s
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

/// (median ms per step, per-phase medians, particles)
fn time_steps(s: &Scene, warm: usize, steps: usize) -> (f64, [f64; 5], usize) {
    let mut sim = Simulation::new(s).expect("setup");
    for _ in 0..warm {
        sim.advance().expect("step");
    }
    let mut total = Vec::new();
    let mut ph: [Vec<f64>; 5] = Default::default();
    for _ in 0..steps {
        let t = Instant::now();
        let d = sim.advance().expect("step");
        total.push(t.elapsed().as_secs_f64() * 1e3);
        for (k, v) in [
            d.ms_viscous,
            d.ms_p2g,
            d.ms_pressure,
            d.ms_g2p,
            d.ms_particles,
        ]
        .into_iter()
        .enumerate()
        {
            ph[k].push(v);
        }
    }
    let phases = ph.map(median);
    (median(total), phases, sim.particles().len())
}

fn main() {
    println!(
        "full step, cavity Re 100, 4 particles/cell, default schemes (grid_implicit, kernel P2G, bilinear G2P, apic, midpoint)"
    );
    println!(
        "{:>5} {:>9} {:>9} {:>14} | {:>8} {:>8} {:>8} {:>8} {:>8}",
        "n",
        "particles",
        "ms/step",
        "particle-steps/s",
        "viscous",
        "p2g",
        "pressure",
        "g2p",
        "manage"
    );
    let mut pts = Vec::new();
    for n in [64, 128, 256] {
        let steps = if n == 256 { 15 } else { 40 };
        let (ms, p, np) = time_steps(&cavity(n), 5, steps);
        println!(
            "{n:>5} {np:>9} {ms:>9.3} {:>14.3e} | {:>8.3} {:>8.3} {:>8.3} {:>8.3} {:>8.3}",
            np as f64 / (ms * 1e-3),
            p[0],
            p[1],
            p[2],
            p[3],
            p[4]
        );
        pts.push(((n * n) as f64, ms));
    }
    // least-squares exponent of cost ~ N^a over the three grids
    let (lx, ly): (Vec<f64>, Vec<f64>) = pts.iter().map(|(x, y)| (x.ln(), y.ln())).unzip();
    println!(
        "cost per step grows as N^{:.3} (N = cells)",
        support::slope(&lx, &ly)
    );

    // apic needs bilinear G2P: the scheme comparison runs the plain FLIP transfer throughout
    println!("\nG2P schemes at 64², transfer flip 0.95 (ms per step; g2p phase)");
    let flip = |mut s: Scene| {
        s.schemes.transfer = TransferScheme::Flip;
        s.schemes.flip = 0.95;
        s
    };
    let base = time_steps(&flip(cavity(64)), 5, 30);
    for g in [
        G2pScheme::Bilinear,
        G2pScheme::MacLinear,
        G2pScheme::RbfMq,
        G2pScheme::RbfBubble,
        G2pScheme::AnisoBubble,
        G2pScheme::Bicubic,
        G2pScheme::Divfree,
    ] {
        let mut s = flip(cavity(64));
        s.schemes.g2p = g;
        let (ms, p, _) = time_steps(&s, 5, 30);
        println!(
            "{:>14}: {ms:8.3} ms/step ({:.2}x baseline), g2p {:.3} ms",
            format!("{g:?}"),
            ms / base.0,
            p[3]
        );
    }
    // the periodic Taylor-Green vortex (Crank-Nicolson): the affine transfer against the
    // semi-Lagrangian one, side by side
    println!("\nTaylor-Green Re 100 at 128², crank_nicolson, CFL 0.5 (ms per step; p2g phase)");
    let tg = |transfer: &str| {
        support::case(
            "taylor-green-re100",
            &[
                "grid.nx=128",
                "grid.ny=128",
                "stop.t_end=1e6",
                r#"schemes.viscous="crank_nicolson""#,
                &format!("schemes.transfer=\"{transfer}\""),
            ],
        )
    };
    let apic = time_steps(&tg("apic"), 5, 40);
    let sl = time_steps(&tg("semi_lagrangian"), 5, 40);
    for (name, (ms, p, _)) in [("apic", apic), ("semi_lagrangian", sl)] {
        println!(
            "{name:>16}: {ms:8.3} ms/step ({:.2}x apic), p2g {:.3} ms",
            ms / apic.0,
            p[1]
        );
    }

    let mut s = flip(cavity(64));
    s.schemes.p2g = P2gScheme::RbfMq;
    let (ms, p, _) = time_steps(&s, 5, 30);
    println!(
        "{:>14}: {ms:8.3} ms/step ({:.2}x baseline), p2g {:.3} ms (kernel {:.3} ms)",
        "P2G RbfMq",
        ms / base.0,
        p[1],
        base.1[1]
    );
}
