//! DFG benchmark 2D-1 (flow past a cylinder, Re 20; `cases/cylinder-dfg-2d1.json`) with the
//! staircase solid: drag and lift coefficients and the pressure difference against the
//! reference values of `reference/data/cylinder_dfg.csv`, as measured (docs/cylinder.md).
//!
//! `measure_grid_sequence` (ignored, minutes) runs 10 / 20 / 40 cells per diameter and prints
//! the table of docs/cylinder.md: `cargo test -p mlemp-core --test cylinder -- --ignored
//! --nocapture measure`.

mod support;

use mlemp_core::reference::dfg::dfg_2d1;
use std::time::Instant;

/// The case at `per_d` cells per diameter (grid 22 per_d x 4.1 per_d), to `t_end`, with
/// `solids_method` `method` (`staircase` or `cut`).
fn scene(per_d: usize, t_end: f64, method: &str) -> mlemp_core::Scene {
    let nx = format!("grid.nx={}", 22 * per_d);
    let ny = format!("grid.ny={}", 41 * per_d / 10);
    let t = format!("stop.t_end={t_end}");
    let m = format!("solids_method={method}");
    support::case("cylinder-dfg-2d1", &[&nx, &ny, &t, &m])
}

fn run(per_d: usize, t_end: f64) -> (f64, f64, f64, u64, f64) {
    run_method(per_d, t_end, "staircase")
}

fn run_method(per_d: usize, t_end: f64, method: &str) -> (f64, f64, f64, u64, f64) {
    let s = scene(per_d, t_end, method);
    let t0 = Instant::now();
    let (r, _) = support::run_recorded(&s);
    let secs = t0.elapsed().as_secs_f64();
    let m = &r.metrics;
    (m["cd"], m["cl"], m["delta_p"], r.steps, secs)
}

#[test]
#[ignore = "minutes: the grid sequence of docs/cylinder.md"]
fn measure_grid_sequence() {
    let r = dfg_2d1();
    println!(
        "reference cd {:?} cl {:?} dp {:?}",
        r.cd.reference(),
        r.cl.reference(),
        r.delta_p.reference()
    );
    let method = std::env::var("MLEMP_SOLIDS").unwrap_or_else(|_| "staircase".into());
    for per_d in [10, 20, 40] {
        let (cd, cl, dp, steps, secs) = run_method(per_d, 8.0, &method);
        println!(
            "{method} per_d {per_d}: cd {cd:.5} cl {cl:.5} delta_p {dp:.5} steps {steps} \
             wall_s {secs:.1}"
        );
    }
}

/// The coarse grid (10 cells per D, 220 x 41, t = 8), staircase. Measured (this build, 2
/// loaded cores, test profile, 8 s): cd 5.72343 (+2.6 %), cl 0.01959 (+84 %), delta_p
/// 0.11804 (+0.44 %). Pinned +-15 % of the measured values.
#[test]
fn coarse_grid_numbers_are_pinned() {
    let (cd, cl, dp, _, _) = run(10, 8.0);
    support::assert_pinned("cd, 10 per D", cd, 5.72343, 0.15);
    support::assert_pinned("cl, 10 per D", cl, 0.01959, 0.15);
    support::assert_pinned("delta_p, 10 per D", dp, 0.11804, 0.15);
}

/// Scratch: the cut method at 10 cells per D.
#[test]
#[ignore]
fn scratch_cut_10() {
    let (cd, cl, dp, steps, secs) = run_method(10, 8.0, "cut");
    println!("cut 10: cd {cd:.5} cl {cl:.5} dp {dp:.5} steps {steps} s {secs:.1}");
}
