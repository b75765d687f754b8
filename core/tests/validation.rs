//! Validation against analytic series and published tables (refdata copied into
//! `core/src/reference/data`). Fast cases run by default; the long cavity runs are `#[ignore]`d
//! (run them with `cargo test -p mlemp-core --test validation -- --ignored`).
//!
//! Every test asserts two things: the published bar (the accuracy the case promises) and the
//! number measured today, pinned within 15 % so that a 2x regression of any one error fails
//! even while it is still below the bar (`support::assert_pinned`; measured in the dev profile,
//! and the runs are deterministic).

mod support;

use mlemp_core::Scene;
use support::{assert_pinned, case, run_metrics as run};

/// Relative band of a pinned validation error.
const PIN: f64 = 0.15;

/// The channel cases are periodic in x and the flow is 1-D, so a channel of length 1 with the
/// case's dx (= 5/100) and dy (= 1/20) is the same problem at a fifth of the cost.
const SHORT_CHANNEL: [&str; 3] = ["domain.width=1", "grid.nx=20", "output.probes=[]"];

fn channel(name: &str, t_end: f64) -> Scene {
    let t = format!("stop.t_end={t_end}");
    let mut o: Vec<&str> = SHORT_CHANNEL.to_vec();
    o.push(&t);
    case(name, &o)
}

/// Runs `scene`, then asserts each `(metric, bar, measured)`: `metric <= bar`, and the metric
/// pinned at `measured`.
fn check(what: &str, scene: &Scene, metrics: &[(&str, f64, f64)]) {
    let m = run(scene);
    for &(key, bar, measured) in metrics {
        let e = m[key];
        assert_pinned(&format!("{what} {key}"), e, measured, PIN);
        assert!(e <= bar, "{what} {key}: {e} > bar {bar}");
    }
}

#[test]
fn couette_startup_matches_the_series() {
    // nu = 0.01, h = 1: nu t / h^2 = 0.05, 0.2 and 1.5 (steady to 1e-8)
    for (t, bar, measured) in [
        (5.0, 0.01, 9.19e-4),
        (20.0, 0.01, 3.93e-4),
        (150.0, 0.002, 1.12e-8),
    ] {
        check(
            &format!("couette t = {t}"),
            &channel("couette-re100", t),
            &[("couette_max_err_over_u", bar, measured)],
        );
    }
}

#[test]
fn poiseuille_startup_matches_the_series() {
    // nu = 0.1, H = 1: nu t / H^2 = 0.05, 0.2 and 1.5.
    // Steady: the mirror-ghost wall makes the discrete steady solution the exact one plus
    // f h^2 / (8 nu), i.e. an error of (h/H)^2 = 0.25% of u_max at ny = 20 for *any* 2nd-order
    // MAC solver with this wall treatment; the bar is that floor plus 0.1%.
    let floor = (1.0f64 / 20.0).powi(2);
    for (t, bar, measured) in [
        (0.5, 0.01, 3.26e-3),
        (2.0, 0.01, 2.84e-3),
        (15.0, floor + 0.001, 1.83e-3),
    ] {
        check(
            &format!("poiseuille t = {t}"),
            &channel("poiseuille-re12_5", t),
            &[("poiseuille_max_err_over_umax", bar, measured)],
        );
    }
}

/// The cavity case `name` against Ghia et al. (1982): max |u - u_Ghia| on the vertical and
/// max |v - v_Ghia| on the horizontal centreline, each below its bar and pinned.
fn cavity(name: &str, (u_bar, u_measured): (f64, f64), (v_bar, v_measured): (f64, f64)) {
    check(
        name,
        &case(name, &[]),
        &[
            ("ghia_u_max_abs", u_bar, u_measured),
            ("ghia_v_max_abs", v_bar, v_measured),
        ],
    );
}

#[test]
fn cavity_re100_quickstart_meets_ghia() {
    // 32^2, CFL 0.5, 1280 steps to t = 20
    cavity("cavity", (0.010, 7.31e-3), (0.012, 9.46e-3));
}

#[test]
fn cavity_re100_64_meets_ghia() {
    // 768 steps to the steady stop, about 3 s
    cavity("cavity-re100", (0.010, 4.87e-3), (0.012, 1.085e-2));
}

#[test]
fn cavity_re100_fast_one_particle_per_cell_meets_ghia() {
    // 768 steps, about 2 s: the issue-7 bar of 0.01 on both
    cavity("cavity-re100-fast", (0.010, 6.00e-3), (0.010, 5.66e-3));
}

#[test]
#[ignore = "64x64 to t = 40, about 1 min"]
fn cavity_re400_meets_ghia() {
    // pinned at the README's measurement (not re-run in the session that pinned it)
    cavity("cavity-re400", (0.015, 0.0107), (0.020, 0.0093));
}

#[test]
#[ignore = "128x128 to t = 60, several minutes"]
fn cavity_re1000_meets_ghia() {
    // pinned at the README's measurement (not re-run in the session that pinned it)
    cavity("cavity-re1000", (0.020, 0.0030), (0.025, 0.0129));
}
