//! Time-dependent inflow (issue 14, item 4) through the whole step: the inflow flux follows
//! `U(t_{n+1}) x span` at every step, the projected field stays discretely divergence-free and
//! the outflow balances the inflow; an amplitude equal to a constant reproduces the constant
//! bit for bit; a restart resumes the amplitude exactly; the gate refuses bad amplitudes with
//! their pointers. The ramp is the shipped case `cases/channel-ramp.json`.

mod support;

use mlemp_core::scene::{Amplitude, Boundary};
use mlemp_core::{Checkpoint, Scene, Simulation};
use serde_json::{Value, json};
use support::{case, case_value};

/// The channel-ramp case with the left inflow's `velocity` replaced by `velocity`.
fn channel(velocity: Value, extra: &[&str]) -> Scene {
    let mut v = case_value("channel-ramp", extra);
    v["boundaries"]["left"]["velocity"] = velocity;
    Scene::from_value(&v).unwrap_or_else(|e| panic!("{e:?}"))
}

fn amplitude(s: &Scene) -> Amplitude {
    match &s.boundaries.left {
        Boundary::Inflow { velocity, .. } => velocity.clone(),
        b => panic!("not an inflow: {b:?}"),
    }
}

/// Runs `s` to its end; per step asserts flux_in = U(t) H, |div| and |flux_out - flux_in| at
/// round-off. Returns (steps, worst flux_in error, worst divergence, worst imbalance).
fn flux_follows_the_amplitude(s: &Scene) -> (usize, f64, f64, f64) {
    let a = amplitude(s);
    let h = s.domain.height;
    let mut sim = Simulation::new(s).expect("setup");
    let (mut n, mut e_in, mut div, mut imb) = (0, 0.0f64, 0.0f64, 0.0f64);
    while sim.clock().time < s.stop.t_end - 1e-12 {
        let d = sim.step().expect("step");
        let (q_in, q_out) = (d.flux_in.expect("open"), d.flux_out.expect("open"));
        e_in = e_in.max((q_in - a.at(d.t) * h).abs());
        div = div.max(d.div_grid_max);
        imb = imb.max((q_out - q_in).abs());
        n += 1;
    }
    (n, e_in, div, imb)
}

#[test]
fn ramp_and_sine_inflow_fluxes_follow_the_amplitude_step_by_step() {
    let ramp = case("channel-ramp", &[]);
    let sine = channel(
        json!({"sine": {"amplitude": 0.5, "omega": std::f64::consts::TAU, "phase": 0.0, "offset": 1.0}}),
        &[],
    );
    for (name, s) in [("ramp", ramp), ("sine", sine)] {
        let (n, e_in, div, imb) = flux_follows_the_amplitude(&s);
        println!(
            "{name}: {n} steps, max |flux_in - U(t) H| {e_in:.2e}, max |div| {div:.2e}, \
             max |flux_out - flux_in| {imb:.2e}"
        );
        assert!(n > 20, "{name}: {n} steps");
        // U ~ 1, H = 1, 10 faces: a few ulps (measured 1.1e-16 / 4.4e-16)
        assert!(e_in < 1e-14, "{name}: flux_in off the amplitude by {e_in}");
        // h = 0.1: |div| h / U at round-off (measured 4.3e-14 / 6.2e-13 for |div|, and
        // 7.7e-15 / 1.3e-13 for the outflow imbalance: ramp / sine)
        assert!(div * 0.1 < 1e-12, "{name}: divergence {div}");
        assert!(imb < 1e-12, "{name}: outflow misses the inflow by {imb}");
    }
}

/// Bit-for-bit equality of the model state.
fn same_state(a: &Checkpoint, b: &Checkpoint) {
    assert_eq!(a.clock, b.clock);
    assert_eq!(a.rng, b.rng);
    assert!(a.particles == b.particles, "particles differ");
    assert!(a.u == b.u && a.v == b.v && a.p == b.p, "grid fields differ");
    assert_eq!(a.inflow_acc, b.inflow_acc);
}

fn run_steps(s: &Scene, n: usize) -> Simulation {
    let mut sim = Simulation::new(s).expect("setup");
    for _ in 0..n {
        sim.step().expect("step");
    }
    sim
}

#[test]
fn a_constant_table_gives_the_numbers_of_the_plain_number() {
    // staircase (the default): bit for bit, through the grid's faces, the implicit viscous
    // rows, the projection and the injector
    let plain = channel(json!(0.8), &[]);
    let table = channel(json!({"table": [[0.0, 0.8]]}), &[]);
    let two_rows = channel(json!({"table": [[0.0, 0.8], [10.0, 0.8]]}), &[]);
    let a = run_steps(&plain, 30).checkpoint();
    same_state(&a, &run_steps(&table, 30).checkpoint());
    same_state(&a, &run_steps(&two_rows, 30).checkpoint());
}

#[test]
fn a_constant_table_with_cut_cells_matches_the_plain_number_to_round_off() {
    // cut cells: the viscous rows re-read their fixed faces (`CutRow::rhs_at`) in another
    // summation order than the built row, so in general the runs agree to round-off only;
    // measured here: identical (max |du| 0 after 20 steps: the inflow rows' other terms are 0)
    let solid = ["solids_method=cut", "schemes.pressure_split=end"];
    let mut plain = channel(json!(0.8), &solid);
    plain.solids = vec![mlemp_core::scene::Solid::new(
        mlemp_core::geometry::shape::Shape::Circle(mlemp_core::geometry::shape::Circle {
            centre: [1.0, 0.5],
            radius: 0.2,
        }),
    )];
    let mut table = plain.clone();
    table.boundaries.left = match &plain.boundaries.left {
        Boundary::Inflow {
            profile, from, to, ..
        } => Boundary::Inflow {
            profile: *profile,
            velocity: Amplitude::Table(vec![[0.0, 0.8]]),
            from: *from,
            to: *to,
        },
        b => panic!("{b:?}"),
    };
    assert!(table.validate().is_empty(), "{:?}", table.validate());
    let (a, b) = (
        run_steps(&plain, 20).checkpoint(),
        run_steps(&table, 20).checkpoint(),
    );
    let du =
        a.u.iter()
            .zip(&b.u)
            .chain(a.v.iter().zip(&b.v))
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
    println!("cut cells: constant table vs number, max |du| after 20 steps {du:.2e}");
    assert!(du < 1e-12, "{du}");
}

#[test]
fn a_restart_inside_the_ramp_resumes_bit_for_bit() {
    let sine = channel(
        json!({"sine": {"amplitude": 0.3, "omega": 5.0, "phase": 0.4, "offset": 0.7}}),
        &[],
    );
    for s in [case("channel-ramp", &[]), sine] {
        let cont = run_steps(&s, 24).checkpoint();
        let half = run_steps(&s, 12);
        assert!(half.clock().time < 1.0, "the restart is inside the ramp");
        let json = serde_json::to_string(&half.checkpoint()).unwrap();
        let mut resumed = Simulation::restore(&serde_json::from_str(&json).unwrap()).unwrap();
        for _ in 0..12 {
            resumed.step().unwrap();
        }
        same_state(&cont, &resumed.checkpoint());
    }
}

fn pointers(v: Value) -> Vec<String> {
    let mut base = case_value("channel-ramp", &[]);
    base["boundaries"]["left"]["velocity"] = v;
    let mut p: Vec<String> = Scene::from_value(&base)
        .err()
        .unwrap_or_default()
        .into_iter()
        .map(|e| e.pointer)
        .collect();
    p.sort();
    p
}

#[test]
fn bad_amplitudes_are_refused_with_their_pointers() {
    let at = |s: &str| format!("/boundaries/left/velocity{s}");
    for (v, want) in [
        // negative within [0, t_end = 3]
        (json!(-1.0), vec![at("")]),
        (json!({"ramp": {"to": -1.0, "over": 2.0}}), vec![at("")]),
        (
            json!({"sine": {"amplitude": 1.0, "omega": 2.0, "offset": 0.5}}),
            vec![at("")],
        ),
        // dips below zero at row 2 only
        (
            json!({"table": [[0.0, 1.0], [1.0, 0.5], [2.0, -0.1], [3.0, 1.0]]}),
            vec![at("/table/2")],
        ),
        // ... and between rows 1 and 2 when the end cuts it short: row 2 brings it down
        (
            json!({"table": [[0.0, 1.0], [2.0, 0.5], [4.0, -1.0]]}),
            vec![at("/table/2")],
        ),
        // form errors
        (
            json!({"ramp": {"to": 1.0, "over": 0.0}}),
            vec![at("/ramp/over")],
        ),
        (
            json!({"ramp": {"to": 1.0, "over": -2.0}}),
            vec![at("/ramp/over")],
        ),
        (json!({"table": []}), vec![at("/table")]),
        (
            json!({"table": [[0.0, 1.0], [1.0, 1.0], [1.0, 2.0]]}),
            vec![at("/table/2/0")],
        ),
        (
            json!({"table": [[0.0, 1.0], [2.0, 1.0], [1.0, 2.0]]}),
            vec![at("/table/2/0")],
        ),
        // no flow ever
        (json!({"ramp": {"to": 0.0, "over": 1.0}}), vec![at("")]),
    ] {
        assert_eq!(pointers(v.clone()), want, "{v}");
    }
    // type errors: the parser's pointer stops at the side (inside the internally tagged
    // boundary); the message names the place in the amplitude
    for (v, message) in [
        (
            json!({"ramp": {"to": 1.0, "over": 1.0, "from": 0.0}}),
            "velocity/ramp/from: unknown field `from`",
        ),
        (json!({"square": {"to": 1.0}}), "unknown variant `square`"),
        (json!("fast"), "an inflow velocity: a number or one of"),
        (
            json!({"table": [[0.0, 1.0], [1.0]]}),
            "velocity/table/1: invalid length 1",
        ),
    ] {
        let mut base = case_value("channel-ramp", &[]);
        base["boundaries"]["left"]["velocity"] = v.clone();
        let e = Scene::from_value(&base).unwrap_err();
        assert_eq!(e.len(), 1, "{v}: {e:?}");
        assert_eq!(e[0].pointer, "/boundaries/left", "{v}");
        assert!(e[0].message.contains(message), "{v}: {}", e[0].message);
    }
    // non-negative over the run but negative after it: accepted
    assert!(pointers(json!({"table": [[0.0, 1.0], [3.0, 1.0], [5.0, -1.0]]})).is_empty());
    // sine bottoming out at exactly 0: accepted
    assert!(pointers(json!({"sine": {"amplitude": 1.0, "omega": 3.0, "offset": 1.0}})).is_empty());
}

#[test]
fn every_form_round_trips_through_a_scene() {
    for v in [
        json!(1.5),
        json!({"ramp": {"to": 1.0, "over": 1.0}}),
        json!({"sine": {"amplitude": 0.5, "omega": 6.0, "phase": 0.1, "offset": 1.0}}),
        json!({"table": [[0.0, 0.0], [1.0, 2.0], [3.0, 2.0]]}),
    ] {
        let s = channel(v.clone(), &[]);
        let back = serde_json::to_value(&s).unwrap();
        assert_eq!(back["boundaries"]["left"]["velocity"], v);
        assert_eq!(Scene::from_value(&back).unwrap(), s);
    }
    // a plain number stays a plain number (every existing scene and result is unchanged)
    let text = serde_json::to_string(&channel(json!(1.5), &[])).unwrap();
    assert!(text.contains(r#""velocity":1.5"#), "{text}");
}
