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
    scene_split(per_d, t_end, method, "midpoint")
}

/// [`scene`] with `schemes.pressure_split` `split` (`midpoint`, the default, or `end`).
fn scene_split(per_d: usize, t_end: f64, method: &str, split: &str) -> mlemp_core::Scene {
    let nx = format!("grid.nx={}", 22 * per_d);
    let ny = format!("grid.ny={}", 41 * per_d / 10);
    let t = format!("stop.t_end={t_end}");
    let m = format!("solids_method={method}");
    let p = format!("schemes.pressure_split={split}");
    support::case("cylinder-dfg-2d1", &[&nx, &ny, &t, &m, &p])
}

fn run(per_d: usize, t_end: f64) -> (f64, f64, f64, u64, f64) {
    run_method(per_d, t_end, "staircase")
}

fn run_method(per_d: usize, t_end: f64, method: &str) -> (f64, f64, f64, u64, f64) {
    run_scene(&scene(per_d, t_end, method))
}

fn run_scene(s: &mlemp_core::Scene) -> (f64, f64, f64, u64, f64) {
    run_scene_last(s).0
}

/// [`run_scene`], and the (dt, cd) of the last two records.
#[allow(clippy::type_complexity)]
fn run_scene_last(s: &mlemp_core::Scene) -> ((f64, f64, f64, u64, f64), [(f64, f64); 2]) {
    let t0 = Instant::now();
    let (r, rec) = support::run_recorded(s);
    let secs = t0.elapsed().as_secs_f64();
    let m = &r.metrics;
    let last = |d: &mlemp_core::output::diagnostics::Diagnostics| {
        (d.dt, d.cd.expect("the case names output.forces"))
    };
    let n = rec.len();
    (
        (m["cd"], m["cl"], m["delta_p"], r.steps, secs),
        [last(&rec[n - 2]), last(&rec[n - 1])],
    )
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
    // MLEMP_SOLIDS=staircase|cut, MLEMP_SPLIT=midpoint|end, MLEMP_SURFACE_P2G=one_sided|
    // mirrored (the defaults: the case's)
    let method = std::env::var("MLEMP_SOLIDS").unwrap_or_else(|_| "staircase".into());
    let split = std::env::var("MLEMP_SPLIT").unwrap_or_else(|_| "midpoint".into());
    let surface = std::env::var("MLEMP_SURFACE_P2G").unwrap_or_else(|_| "one_sided".into());
    for per_d in [10, 20, 40] {
        let mut s = scene_split(per_d, 8.0, &method, &split);
        s.schemes.surface_p2g = serde_json::from_value(serde_json::Value::String(surface.clone()))
            .expect("MLEMP_SURFACE_P2G: one_sided or mirrored");
        let (cd, cl, dp, steps, secs) = run_scene(&s);
        println!(
            "{method} {split} per_d {per_d}: cd {cd:.5} cl {cl:.5} delta_p {dp:.5} steps \
             {steps} wall_s {secs:.1}"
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

/// How far the last record's cd may lie from the one before (relative). Measured with the
/// remainder split in two (`step::dt::land_on`): +0.61 % (`midpoint`, last dt 0.86 of the one
/// before), +0.18 % (`end`); with the last step cut to land on t = 8 (dt 1e-4 to 1e-2 of the
/// regular one) it was +9 % and +2.6 %.
const LAST_CD: f64 = 0.02;

/// The coarse grid with cut cells (10 cells per D, t = 8), under both pressure splits, forces
/// by the volume form (`output/forces/volume.rs`). Measured (this build, test profile, about
/// 5-10 s each): `midpoint` cd 5.69566 (+2.08 %), cl 0.01953, delta_p 0.11658 (-0.80 %); `end`
/// cd 5.98575 (+7.28 %: its first-order time error, docs/cylinder.md), cl 0.01661, delta_p
/// 0.11832 (+0.68 %). delta_p by the surface-pressure fit of `output::points` (session 12;
/// the linear extrapolation before gave 0.11686 / 0.11797). The surface integral over the cut
/// segments gave cd 5.19689 / 5.55783 on the same runs (session 10). cd pinned within 2 %,
/// delta_p within 0.5 % (a doubled error fails), cl (noise level at this grid) within 30 %.
#[test]
fn coarse_grid_cut_numbers_are_pinned() {
    for (split, cd_m, cl_m, dp_m) in [
        ("midpoint", 5.69566, 0.01953, 0.11658),
        ("end", 5.98575, 0.01661, 0.11832),
    ] {
        let ((cd, cl, dp, _, _), [(dt0, cd0), (dt1, cd1)]) =
            run_scene_last(&scene_split(10, 8.0, "cut", split));
        println!(
            "cut {split}: cd {cd:.5} cl {cl:.5} delta_p {dp:.5}; last two steps dt {dt0:.3e} \
             {dt1:.3e}, cd {cd0:.5} {cd1:.5}"
        );
        // the run lands on t_end without a sliver of a last step (step::dt::land_on)
        assert!(dt1 >= 0.5 * dt0, "last step {dt1} after {dt0}");
        support::assert_pinned(&format!("cut {split} last step's cd"), cd1, cd0, LAST_CD);
        support::assert_pinned(&format!("cut {split} cd"), cd, cd_m, 0.02);
        support::assert_pinned(&format!("cut {split} cl"), cl, cl_m, 0.3);
        support::assert_pinned(&format!("cut {split} delta_p"), dp, dp_m, 0.005);
    }
}

/// `surface_p2g: mirrored` on the coarse cut grid (10 per D, `midpoint`, t = 8). Measured
/// (test profile, about 5 s): cd 5.78020 (+3.60 %, against +2.08 % one-sided), cl 0.02121,
/// delta_p 0.11738 (-0.12 %); and the last step's cd 6.11213 against 5.73504 the step before
/// (+6.6 %; one-sided +0.61 %): the images make the P2G field next to the surface depend on dt
/// (docs/cylinder.md, "P2G images across the true surface"). At 20 per D: cd 5.62962 (+0.90 %,
/// one-sided +0.36 %), cl 0.01314; at 40 per D cd 5.57959 (+0.001 %, one-sided -0.105 %), cl
/// 0.01295 (+22.0 %: misses the 20 % bar; one-sided +16.8 %), delta_p -0.22 %. cd and delta_p
/// pinned within 2 % and 0.5 %, the last-step jump within 25 %.
#[test]
fn coarse_grid_cut_mirrored_images_are_pinned() {
    let mut s = scene_split(10, 8.0, "cut", "midpoint");
    s.schemes.surface_p2g = mlemp_core::scene::SurfaceP2g::Mirrored;
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    let ((cd, cl, dp, _, _), [(_, cd0), (_, cd1)]) = run_scene_last(&s);
    println!(
        "cut midpoint mirrored: cd {cd:.5} cl {cl:.5} delta_p {dp:.5}; last cd {cd0:.5} {cd1:.5}"
    );
    support::assert_pinned("mirrored cd", cd, 5.78020, 0.02);
    support::assert_pinned("mirrored delta_p", dp, 0.11738, 0.005);
    support::assert_pinned(
        "mirrored last-step cd jump",
        cd1 / cd0 - 1.0,
        6.11213 / 5.73504 - 1.0,
        0.25,
    );
    assert!(cl.is_finite() && cl.abs() < 0.05, "{cl}");
}

/// Cut cells, the default `midpoint` split, 20 cells per D (about 60 s), volume-form forces:
/// measured cd 5.59946 (+0.36 %), cl 0.01479 (+39 %), delta_p 0.11680 (-0.61 %; session 12's
/// surface-pressure fit, 0.11552 before) (docs/cylinder.md). cd and delta_p pinned within 1 %,
/// cl within 10 %.
#[test]
#[ignore = "60 s: cut cells at 20 cells per D"]
fn cut_20_per_d_numbers_are_pinned() {
    let (cd, cl, dp, _, _) = run_scene(&scene_split(20, 8.0, "cut", "midpoint"));
    support::assert_pinned("cut midpoint cd, 20 per D", cd, 5.59946, 0.01);
    support::assert_pinned("cut midpoint cl, 20 per D", cl, 0.01479, 0.1);
    support::assert_pinned("cut midpoint delta_p, 20 per D", dp, 0.11680, 0.01);
}

/// The cut-cell rows of `crank_nicolson` end to end: 10 cells per D, split `end`, t = 8.
/// Measured (test profile, volume-form forces, session 11; delta_p by session 12's surface
/// fit): cd 5.98012, delta_p 0.11836 (+0.71 %), cl 0.01432; backward Euler on the same run: cd
/// 5.98575, delta_p 0.11832 (test above): Crank-Nicolson does not remove the `end` split's time
/// error. cd pinned within 2 %, delta_p within 0.5 %.
#[test]
fn coarse_grid_cut_crank_nicolson_numbers_are_pinned() {
    let mut s = scene_split(10, 8.0, "cut", "end");
    s.schemes.viscous = mlemp_core::scene::ViscousScheme::CrankNicolson;
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    let (cd, cl, dp, _, _) = run_scene(&s);
    println!("cut end crank_nicolson: cd {cd:.5} cl {cl:.5} delta_p {dp:.5}");
    support::assert_pinned("cut crank_nicolson cd", cd, 5.98012, 0.02);
    support::assert_pinned("cut crank_nicolson delta_p", dp, 0.11836, 0.005);
    assert!(cl.is_finite() && cl.abs() < 0.05, "{cl}");
}
