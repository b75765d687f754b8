//! `solids_method: cut` (docs/design/cut-cells.md): the weighted projection with a circle
//! (discrete divergence and flux balance at round-off), a 1e-12 sliver, and the whole step on
//! the DFG channel.

mod support;

use mlemp_core::geometry::shape::{Circle, Shape};
use mlemp_core::grid::{Ghost, MacGrid};
use mlemp_core::particles::SplitMix64;
use mlemp_core::pressure::PressureSolver;
use mlemp_core::scene::{Solid, SolidsMethod};

/// The DFG 2D-1 channel at `per_d` cells per D, cut cells.
fn dfg(per_d: usize, overrides: &[&str]) -> mlemp_core::Scene {
    let nx = format!("grid.nx={}", 22 * per_d);
    let ny = format!("grid.ny={}", 41 * per_d / 10);
    let mut o = vec![nx.as_str(), ny.as_str(), "solids_method=\"cut\""];
    o.extend_from_slice(overrides);
    support::case("cylinder-dfg-2d1", &o)
}

/// Project a random field; returns (max |div| h / |u|max after, flux imbalance / inflow).
fn project_random(grid: &MacGrid, seed: u64) -> (f64, f64, Vec<f64>) {
    let mut ps = PressureSolver::new(grid).expect("factorises");
    let mut rng = SplitMix64(seed);
    let mut u: Vec<f64> = (0..grid.n_u()).map(|_| rng.next_f64() - 0.5).collect();
    let mut v: Vec<f64> = (0..grid.n_v()).map(|_| rng.next_f64() - 0.5).collect();
    grid.apply_fixed(&mut u, &mut v);
    grid.fill_ghosts(&mut u, &mut v, Ghost::Mirror);
    let mut p = vec![0.0; grid.n_cells()];
    let info = ps.project(grid, &mut u, &mut v, &mut p, 0.01, 1.0);
    let umax = u.iter().chain(&v).fold(0.0f64, |m, x| m.max(x.abs()));
    let rel = info.div_after * grid.h() / umax;
    let q_in = grid.inflow_flux();
    let balance = (q_in - grid.outflow_flux(&u, &v)).abs() / q_in.abs();
    (rel, balance, p)
}

/// Measured (relative divergence max |D_c| h / |u|max; flux imbalance / inflow): 2.3e-13 and
/// 1.3e-12 at 10 cells per D, 5.6e-13 and 7.1e-12 at 20, the staircase's own round-off on the
/// same field (1.6e-13 / 2.1e-12, 5.7e-13 / 8.1e-12).
#[test]
fn projection_with_a_circle_is_divergence_free_to_round_off() {
    for per_d in [10, 20] {
        let s = dfg(per_d, &[]);
        let g = MacGrid::from_scene(&s).expect("grid");
        let c = g.cut.as_ref().expect("cut geometry");
        // the circle cuts faces into fractions strictly between 0 and 1
        let cut_faces = c.u_weight.iter().filter(|w| **w > 0.0 && **w < 1.0).count();
        assert!(cut_faces >= per_d, "{cut_faces} cut u-faces");
        let (rel, balance, p) = project_random(&g, 11);
        // the staircase on the same grid and field, for the size of round-off
        let stair = MacGrid::from_scene(&support::case(
            "cylinder-dfg-2d1",
            &[
                &format!("grid.nx={}", 22 * per_d),
                &format!("grid.ny={}", 41 * per_d / 10),
            ],
        ))
        .expect("grid");
        let (srel, sbal, _) = project_random(&stair, 11);
        println!(
            "per_d {per_d}: relative divergence {rel:.2e} (staircase {srel:.2e}), flux \
             balance {balance:.2e} (staircase {sbal:.2e})"
        );
        assert!(rel < 1e-12, "divergence {rel}");
        assert!(balance < 1e-11, "flux balance {balance}");
        assert!(p.iter().zip(&g.solid).all(|(p, s)| *s || p.is_finite()));
    }
}

/// A circle whose surface passes 1e-12 h outside a grid node: the faces at that node keep
/// fluid fractions of about 1e-12, which the projection takes as weights without a
/// threshold. The matrix factorises, the pressure is finite, the divergence stays at
/// round-off.
#[test]
fn a_sliver_factorises_without_nan() {
    let mut s = dfg(10, &[]);
    let h = 0.01;
    let r = 0.05;
    // the node (0.25, 0.25) at distance r (1 + 1e-12 h / r) from the centre, along 45 degrees
    let d = (r + 1e-12 * h) / 2f64.sqrt();
    s.solids = vec![Solid::new(Shape::Circle(Circle {
        centre: [0.25 - d, 0.25 - d],
        radius: r,
    }))];
    assert_eq!(s.solids_method, SolidsMethod::Cut);
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    let g = MacGrid::from_scene(&s).expect("grid");
    let c = g.cut.as_ref().expect("cut");
    let smallest = c
        .u_weight
        .iter()
        .chain(&c.v_weight)
        .filter(|w| **w > 0.0)
        .fold(1.0f64, |m, w| m.min(*w));
    println!("smallest positive face fraction {smallest:.3e}");
    assert!(smallest > 0.0 && smallest < 1e-10, "{smallest}");
    let (rel, balance, p) = project_random(&g, 5);
    // measured 1.8e-13 and 1.1e-12: the 1e-12 weights cost a digit of the flux balance
    println!("relative divergence {rel:.2e}, flux balance {balance:.2e}");
    assert!(rel < 1e-12 && balance < 1e-11, "{rel} {balance}");
    assert!(p.iter().zip(&g.solid).all(|(p, s)| *s || p.is_finite()));
    // and the whole step runs
    s.stop.t_end = 0.05;
    s.output.average_over = None;
    let (r, rec) = support::run_recorded(&s);
    assert!(
        rec.iter()
            .all(|d| d.kinetic_energy.is_finite() && d.div_grid_max < 1e-9)
    );
    assert!(r.metrics.values().all(|m| m.is_finite()), "{:?}", r.metrics);
}

/// Median wall milliseconds per step of `scene` over `repeats` blocks of `steps` steps, after
/// `warm` steps (the viscous factors of the dt ladder are built in the first steps).
fn ms_per_step(scene: &mlemp_core::Scene, warm: usize, steps: usize, repeats: usize) -> Vec<f64> {
    let mut sim = mlemp_core::Simulation::new(scene).expect("setup");
    for _ in 0..warm {
        sim.advance().expect("step");
    }
    (0..repeats)
        .map(|_| {
            let t0 = std::time::Instant::now();
            for _ in 0..steps {
                sim.advance().expect("step");
            }
            t0.elapsed().as_secs_f64() * 1e3 / steps as f64
        })
        .collect()
}

/// The cost of a cut-cell step against a staircase step on the same grid (DFG 2D-1, 20 cells
/// per D, from t = 0), median of 5 blocks of 20 steps after 40; prints both and the ratio
/// (docs/cylinder.md).
#[test]
#[ignore = "timing: run alone, --release or the test profile"]
fn step_cost_against_the_staircase() {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for per_d in [20, 40] {
        let cut = dfg(per_d, &[]);
        let stair = support::case(
            "cylinder-dfg-2d1",
            &[
                &format!("grid.nx={}", 22 * per_d),
                &format!("grid.ny={}", 41 * per_d / 10),
            ],
        );
        let (c, s) = (
            median(ms_per_step(&cut, 40, 20, 5)),
            median(ms_per_step(&stair, 40, 20, 5)),
        );
        println!(
            "per_d {per_d}: cut {c:.2} ms/step, staircase {s:.2} ms/step, ratio {:.3}",
            c / s
        );
    }
}
