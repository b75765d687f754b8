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
    // MAC solver with this wall treatment; the bar is that floor plus 0.1%. Measured at t = 15:
    // 6.25e-4 since the run ends with two equal steps (1.83e-3 when its last step was cut to a
    // sliver to land on t_end: that step's record, not the steady state), a quarter of that
    // estimate, which the bar keeps as an upper bound.
    let floor = (1.0f64 / 20.0).powi(2);
    for (t, bar, measured) in [
        (0.5, 0.01, 3.26e-3),
        (2.0, 0.01, 2.84e-3),
        (15.0, floor + 0.001, 6.25e-4),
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

#[test]
fn half_poiseuille_under_a_slip_wall_matches_the_series() {
    // The lower half (height 0.5, the case's dy = 1/20) of the Poiseuille case, with a
    // free-slip top on the centreline: the same start-up series as the full channel (the
    // metric uses the channel of height 2 x 0.5 = 1 when the top is `slip`), u_max at the slip
    // wall. nu t / (2h)^2 = 0.05, 0.2 and 1.5.
    // The measured errors are the full channel's (same bars as its test): the slip ghost
    // (= inner) is the full channel's mirror image across its centreline.
    let key = "poiseuille_max_err_over_umax";
    let floor = (1.0f64 / 20.0).powi(2);
    for (t, bar, measured) in [
        (0.5, 0.01, 3.26e-3),
        (2.0, 0.01, 2.84e-3),
        (15.0, floor + 0.001, 6.25e-4),
    ] {
        let t_end = format!("stop.t_end={t}");
        let mut o: Vec<&str> = SHORT_CHANNEL.to_vec();
        o.extend([
            t_end.as_str(),
            "domain.height=0.5",
            "grid.ny=10",
            "boundaries.top={\"type\":\"slip\"}",
        ]);
        let half = case("poiseuille-re12_5", &o);
        check(
            &format!("half poiseuille t = {t}"),
            &half,
            &[(key, bar, measured)],
        );
        if t == 0.5 {
            // and the same number as the full channel to round-off
            let (e_half, e_full) = (run(&half)[key], run(&channel("poiseuille-re12_5", t))[key]);
            println!("half {e_half:e} full {e_full:e}");
            assert!(
                (e_half - e_full).abs() <= 1e-9 * e_full,
                "{e_half} vs {e_full}"
            );
        }
    }
}

/// Max |u_p - u0| and |v_p - v0| over the particles after running the short Poiseuille channel
/// with no force, the uniform initial velocity `(u0, v0)` and the given overrides.
fn uniform_drift(u0: f64, v0: f64, overrides: &[&str]) -> (f64, usize) {
    let init = format!("initial.velocity=[{u0},{v0}]");
    let mut o: Vec<&str> = SHORT_CHANNEL.to_vec();
    o.extend(["stop.t_end=2", "body_force=[0,0]", "output.reference=null"]);
    o.push(&init);
    o.extend(overrides);
    let scene = case("poiseuille-re12_5", &o);
    let mut sim = mlemp_core::Simulation::new(&scene).expect("setup");
    let mut rec = support::Records::default();
    let s = sim.run(&mut rec);
    assert_eq!(s.status, mlemp_core::Status::Succeeded, "{}", s.message);
    let p = sim.particles();
    let err =
        p.u.iter()
            .zip(&p.v)
            .map(|(u, v)| (u - u0).abs().max((v - v0).abs()))
            .fold(0.0f64, f64::max);
    (err, rec.records.len())
}

#[test]
fn uniform_flow_between_two_slip_walls_stays_uniform() {
    // along x between slip bottom and top (periodic in x), and along y between slip left and
    // right (periodic in y): no shear anywhere, so the flow stays uniform to round-off
    let slip = "{\"type\":\"slip\"}";
    let periodic = "{\"type\":\"periodic\"}";
    let (bottom, top) = (
        format!("boundaries.bottom={slip}"),
        format!("boundaries.top={slip}"),
    );
    let (e, steps) = uniform_drift(1.0, 0.0, &[&bottom, &top]);
    println!("uniform u between slip walls: max drift {e:e} over {steps} records");
    assert!(e < 1e-12, "{e}");
    let sides = [
        format!("boundaries.left={slip}"),
        format!("boundaries.right={slip}"),
        format!("boundaries.bottom={periodic}"),
        format!("boundaries.top={periodic}"),
    ];
    let sides: Vec<&str> = sides.iter().map(String::as_str).collect();
    let (e, steps) = uniform_drift(0.0, 1.0, &sides);
    println!("uniform v between slip walls: max drift {e:e} over {steps} records");
    assert!(e < 1e-12, "{e}");
}
