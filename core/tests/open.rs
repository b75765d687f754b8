//! Open boundaries and solids (issue 4): inflow/outflow channels against their analytic
//! profiles, the backward-facing step against the 2-D references (tables in
//! `core/src/reference/data`), and the mass balance. The fast cases run by default; the long
//! ones are `#[ignore]`d (`cargo test --release -p mlemp-core --test open -- --ignored`).

mod support;

use mlemp_core::{Scene, Simulation, Status};
use std::collections::BTreeMap;
use support::{Records as Balance, assert_pinned, case};

/// Relative band of a pinned measured error (a 2x regression fails).
const PIN: f64 = 0.15;

fn run(scene: &Scene) -> (BTreeMap<String, f64>, Balance) {
    let mut sim = Simulation::new(scene).expect("setup");
    let mut b = Balance::default();
    let s = sim.run(&mut b);
    assert_eq!(s.status, Status::Succeeded, "{}", s.message);
    (sim.metrics(), b)
}

fn profile_errors(name: &str, m: &BTreeMap<String, f64>) -> [f64; 3] {
    let e = [
        m["profile_err_mid_third"],
        m["profile_err_first_tenth"],
        m["profile_err_last_tenth"],
    ];
    println!(
        "{name}: profile error / u_max: middle third {:.4}, first tenth {:.4}, last tenth {:.4}",
        e[0], e[1], e[2]
    );
    e
}

/// Asserts the three profile errors of `name` against the bar `bar` and pins them at
/// `measured` (middle third, first tenth, last tenth).
fn check_profile(name: &str, m: &BTreeMap<String, f64>, bar: f64, measured: [f64; 3]) {
    let e = profile_errors(name, m);
    for (k, part) in ["middle third", "first tenth", "last tenth"]
        .iter()
        .enumerate()
    {
        assert_pinned(&format!("{name} {part}"), e[k], measured[k], PIN);
        assert!(e[k] <= bar, "{name} {part}: {} > {bar}", e[k]);
    }
}

#[test]
fn open_couette_keeps_the_linear_profile() {
    // issue 4: within 0.5% of U over the middle third; inlet and outlet bounded too.
    // Measured: 3.9e-6 / 4.0e-5 / 8.1e-5 (middle third / first tenth / last tenth)
    let (m, _) = run(&case("couette-open-re100", &[]));
    check_profile("couette-open-re100", &m, 0.005, [3.93e-6, 4.04e-5, 8.14e-5]);
}

#[test]
fn open_poiseuille_keeps_the_parabola() {
    let (m, _) = run(&case("poiseuille-open-re12_5", &[]));
    check_profile(
        "poiseuille-open-re12_5",
        &m,
        0.005,
        [1.55e-3, 1.42e-3, 1.55e-3],
    );
}

#[test]
fn open_couette_and_poiseuille_at_high_re_keep_their_profiles() {
    // Re 1000 / 1250: the profile is carried in from the inlet, not diffused across the gap;
    // measured (defaults: apic, flip 0, midpoint): steady by t = 18 / 14, middle third 0.09% /
    // 0.14%, inlet 0.01% / 0.12%, outlet 0.44% / 0.14% (the plain FLIP 0.95 scheme: 2.2% / 5.2%
    // in the middle third at t = 1500)
    for (name, measured) in [
        ("couette-open-re1000", [8.47e-4, 9.90e-5, 4.41e-3]),
        ("poiseuille-open-re1250", [1.39e-3, 1.17e-3, 1.40e-3]),
    ] {
        let (m, _) = run(&case(name, &[]));
        check_profile(name, &m, 0.005, measured);
    }
}

#[test]
fn channel_re100_outlet_is_parabolic_at_the_case_resolution() {
    // 200x20 (the case): outlet centre 1.4934 U_mean measured (within 1% of 1.5); the
    // development length needs the finer grid (ignored test below)
    let (m, _) = run(&case("channel-re100", &["stop.t_end=12"]));
    let c = m["outlet_centre_over_umean"];
    let e = m["outlet_profile_max_err_over_umax"];
    println!("channel Re 100 200x20: outlet centre / U_mean = {c:.4}, profile error {e:.4}");
    assert!((c - 1.5).abs() / 1.5 <= 0.01, "outlet centre {c}");
    assert!(e <= 0.01, "outlet profile error {e}");
    assert_pinned(
        "outlet centre deficit 1 - c / 1.5",
        1.0 - c / 1.5,
        4.43e-3,
        PIN,
    );
    assert_pinned("outlet profile error", e, 1.93e-3, PIN);
}

#[test]
fn flux_balance_and_particle_count_over_ten_flow_throughs() {
    // U_mean = 0.5 through a channel of length 5: a flow-through is 10 time units
    let scene = case(
        "couette-open-re100",
        &["stop.t_end=100", "stop.steady_tol=null", "output.every=20"],
    );
    let (m, b) = run(&scene);
    assert!(b.records.len() > 50);
    for d in &b.records {
        let (qi, qo) = (d.flux_in.unwrap(), d.flux_out.unwrap());
        assert!(
            (qi - qo).abs() / qi <= 0.01,
            "step {}: in {qi} out {qo}",
            d.step
        );
    }
    let vol: Vec<f64> = b.records.iter().map(|d| d.particle_volume).collect();
    let (lo, hi) = vol
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    // bounded (measured: a slow oscillation between 0.984 and 1.003 over 20 flow-throughs), and
    // no depletion: the second half dips no lower than the first
    let half = vol.len() / 2;
    let min = |s: &[f64]| s.iter().copied().fold(f64::INFINITY, f64::min);
    let (early, late) = (min(&vol[..half]), min(&vol[half..]));
    println!(
        "particle volume over 10 flow-throughs: min {lo:.4} max {hi:.4}, min of halves {early:.4} / {late:.4}; flux imbalance {:.2e}",
        m["flux_imbalance"]
    );
    assert!(
        lo >= 0.97 && hi <= 1.03,
        "particle volume left [0.97, 1.03]: {lo} {hi}"
    );
    assert!(late >= early - 0.01, "depletion {early} -> {late}");
}

#[test]
fn step_re100_reattaches_near_the_2d_references() {
    // a shorter run than the case (t = 30 instead of 80): the recirculation has settled
    let (m, _) = run(&case("step-re100", &["stop.t_end=30", "output.probes=[]"]));
    let x1 = m["reattachment_x_over_s"];
    let r = m["reattachment_ref_x_over_s"];
    println!("step Re 100, 352x33: x1/S = {x1:.3} (2-D reference {r})");
    assert!((x1 - r).abs() / r <= 0.05, "x1/S = {x1} vs {r}");
    assert_pinned("step Re 100 (x1 - ref) / ref", (x1 - r) / r, -2.18e-2, PIN);
}

#[test]
fn injection_keeps_the_inlet_cells_filled() {
    // after many flow-throughs of the first cell column, every inlet cell holds about the
    // seeded k^2 = 4 particles (lanes emit at the lattice spacing)
    let scene = case(
        "channel-re100",
        &[
            "grid.nx=40",
            "grid.ny=8",
            "domain.width=4",
            "stop.t_end=4",
            "stop.steady_tol=null",
            "output.probes=[]",
        ],
    );
    let mut sim = Simulation::new(&scene).expect("setup");
    let s = sim.run(&mut mlemp_core::NoMonitor);
    assert_eq!(s.status, Status::Succeeded, "{}", s.message);
    let (dx, dy) = (sim.grid().dx, sim.grid().dy);
    let p = sim.particles();
    let mut count = vec![0usize; 8];
    for (x, y) in p.x.iter().zip(&p.y) {
        if *x < dx {
            count[((y / dy) as usize).min(7)] += 1;
        }
    }
    println!("channel 40x8: particles per inlet cell {count:?}");
    assert!(count.iter().all(|&c| (2..=8).contains(&c)), "{count:?}");
}

/// Developing channel `name` on `nx` x `ny`: development length within 5% of Durst's
/// correlation and the outlet centre velocity within 1% of 1.5 U_mean.
fn channel_development(name: &str, nx: usize, ny: usize) {
    let (gx, gy) = (format!("grid.nx={nx}"), format!("grid.ny={ny}"));
    let (m, _) = run(&case(name, &[&gx, &gy, "stop.t_end=40"]));
    let l = m["development_length_over_h"];
    let d = m["development_length_durst_over_h"];
    let c = m["outlet_centre_over_umean"];
    println!("{name} {nx}x{ny}: L/H = {l:.3} (Durst {d:.3}), outlet centre / U_mean = {c:.4}");
    assert!((c - 1.5).abs() / 1.5 <= 0.01, "outlet centre {c}");
    assert!((l - d).abs() / d <= 0.05, "development length {l} vs {d}");
}

#[test]
#[ignore = "minutes: channel Re 100 at ny = 80"]
fn channel_re100_development_length_and_outlet() {
    // measured L/H (Durst 4.54): 5.46 / 4.86 / 4.73 at 200x20 / 400x40 / 800x80 (+20%, +6.9%,
    // +4.1%; Richardson limit about +3.4%), outlet centre 1.4934 / 1.4980 / 1.4991 U_mean;
    // 800x80: steady at t = 10, 1201 steps, 131 CPU s
    channel_development("channel-re100", 800, 80);
}

#[test]
#[ignore = "minutes: channel Re 200 at ny = 80"]
fn channel_re200_development_length_and_outlet() {
    // measured L/H (Durst 8.92): 10.60 / 9.45 / 9.22 at 360x20 / 720x40 / 1440x80 (+19%, +5.9%,
    // +3.4%), outlet centre 1.4906 / 1.4954 / 1.4966 U_mean; 1440x80: steady at t = 14, 1681
    // steps, 350 CPU s
    channel_development("channel-re200", 1440, 80);
}

#[test]
#[ignore = "minutes: step Re 389"]
fn step_re389_reattaches_near_the_2d_references() {
    // measured: 544x33 (the case) x1/S = 7.862 (-1.7%), steady at t = 126, 3036 steps, 84 CPU s;
    // 1088x66 7.663 (-4.2%) at its steady stop (t = 100, 4825 steps, 576 CPU s)
    let (m, _) = run(&case("step-re389", &[]));
    let x1 = m["reattachment_x_over_s"];
    let r = m["reattachment_ref_x_over_s"];
    println!("step Re 389: x1/S = {x1:.3} (2-D reference {r})");
    assert!((x1 - r).abs() / r <= 0.05, "x1/S = {x1} vs {r}");
}
