//! DFG benchmark 2D-2 (Re 100, periodic vortex shedding; `cases/cylinder-dfg-2d2.json`): the
//! force history behind the periodic metrics (`output::periodic`) is recorded every step and
//! survives a checkpoint bit for bit; the 10-per-D metrics are pinned for the staircase and
//! the cut cells. `measure_2d2` (ignored, minutes) runs the case and prints the metrics of
//! docs/cylinder.md (`MLEMP_PER_D=30 MLEMP_SOLIDS=cut cargo test --workspace --test
//! cylinder_periodic -- --ignored --nocapture measure_2d2`); `metrics_of_a_recorded_history`
//! re-reads a history it wrote.

mod support;

use mlemp_core::scene::ViscousScheme;
use mlemp_core::simulation::Checkpoint;
use mlemp_core::{NoMonitor, Simulation, Status};
use std::time::Instant;

/// The case at `per_d` cells per diameter (grid 22 per_d x 4.1 per_d), to `t_end`, with
/// `solids_method` `method` (the case's is `cut`).
fn scene(per_d: usize, t_end: f64, method: &str) -> mlemp_core::Scene {
    let nx = format!("grid.nx={}", 22 * per_d);
    let ny = format!("grid.ny={}", 41 * per_d / 10);
    let t = format!("stop.t_end={t_end}");
    let m = format!("solids_method={method}");
    support::case("cylinder-dfg-2d2", &[&nx, &ny, &t, &m])
}

/// A run stopped at a checkpoint, restored and finished gives the result
/// (force-history metrics included) of the uninterrupted run bit for bit; the history has one
/// sample per step.
#[test]
fn the_force_history_survives_a_checkpoint() {
    let s = scene(10, 0.06, "cut");
    let mut whole = Simulation::new(&s).expect("setup");
    let r = whole.run(&mut NoMonitor);
    assert_eq!(r.status, Status::Succeeded, "{}", r.message);
    let cp = whole.checkpoint();
    let h = cp.history.as_ref().expect("2D-2 keeps a force history");
    assert_eq!(h.len() as u64, r.steps, "one sample per step");
    assert!(
        h.cd.iter()
            .chain(&h.cl)
            .chain(&h.delta_p)
            .all(|x| x.is_finite())
    );

    let mut first = s.clone();
    first.stop.max_steps = r.steps / 2;
    let mut a = Simulation::new(&first).expect("setup");
    a.run(&mut NoMonitor);
    // (the server stores checkpoints as MessagePack, bit-exact; a clone stands for that here)
    let mut back: Checkpoint = a.checkpoint();
    back.scene.stop.max_steps = s.stop.max_steps;
    let mut b = Simulation::restore(&back).expect("restore");
    let rb = b.run(&mut NoMonitor);
    assert_eq!(rb.steps, r.steps);
    assert_eq!(b.checkpoint().history, cp.history, "history bit for bit");
    assert_eq!(b.metrics(), whole.metrics());

    // a steady reference keeps no history
    let steady = support::case("cylinder-dfg-2d1", &["grid.nx=220", "grid.ny=41"]);
    let sim = Simulation::new(&steady).expect("setup");
    assert!(sim.checkpoint().history.is_none());
}

/// Runs the case at 10 cells per D to t = 10 with `method` and the viscous step `viscous`,
/// asserts its step and period counts and pins `strouhal`, `cd_max`, `cd_min`, `cl_max`,
/// `cl_min`, `delta_p` to `want` (St within 0.5 %, the drag and delta_p within 1 %, the lift
/// within 2 %); its metrics.
fn pinned_10_per_d(
    (method, viscous): (&str, ViscousScheme),
    steps: u64,
    periods: f64,
    want: [f64; 6],
) -> std::collections::BTreeMap<String, f64> {
    let mut s = scene(10, 10.0, method);
    s.schemes.viscous = viscous;
    let (r, _) = support::run_recorded(&s);
    let m = r.metrics;
    println!(
        "{method} {viscous:?}: {} steps, {} periods, {:?}",
        r.steps,
        m["periods"],
        [
            "strouhal", "cd_max", "cd_min", "cl_max", "cl_min", "delta_p"
        ]
        .map(|k| m[k])
    );
    assert_eq!(r.steps, steps);
    assert_eq!(m["periods"], periods);
    let names = [
        "strouhal", "cd_max", "cd_min", "cl_max", "cl_min", "delta_p",
    ];
    let bands = [0.005, 0.01, 0.01, 0.02, 0.02, 0.01];
    for ((name, v), band) in names.iter().zip(want).zip(bands) {
        support::assert_pinned(&format!("{method} {name}"), m[*name], v, band);
    }
    m
}

/// The case at 10 cells per D (220 x 41, 2473 steps) with the staircase, default split and
/// backward Euler (the case's viscous step until session 14, kept so these rows stay): the
/// shedding metrics pinned to what was measured (docs/cylinder.md; release and test profile
/// give the same numbers), tight enough that a 2x change of any error fails. The extremes are
/// those of the per-period series fit (session 12); the largest samples lie outward of them
/// by the noise (measured: cd_max 3.86327 against 3.76770, cl_max 0.90777 against 0.84007).
#[test]
fn coarse_2d2_numbers_are_pinned() {
    let m = &pinned_10_per_d(
        ("staircase", ViscousScheme::GridImplicit),
        2473,
        13.0,
        [0.285086, 3.767699, 3.426937, 0.840069, -0.905989, 2.587487],
    );
    assert!(m["cd_max_sampled"] > m["cd_max"] && m["cl_max_sampled"] > m["cl_max"]);
    assert!(m["cd_min_sampled"] < m["cd_min"] && m["cl_min_sampled"] < m["cl_min"]);
    // the reference values come from the table, not from here
    let r2 = mlemp_core::reference::dfg::dfg_2d2();
    assert_eq!(Some(m["strouhal_ref"]), r2.strouhal.reference());
}

/// The shipped configuration (cut cells, `midpoint`, Crank-Nicolson, volume-form forces) at 10
/// cells per D (220 x 41, 2516 steps, 13 periods), pinned to what was measured (session 14, test
/// profile): St -5.39 %, cd_max +19.3 %, cl_max +27.0 %, delta_p +5.29 % (the ring of the
/// volume form is one diameter wide here; 30 per D meets the bars, docs/cylinder.md). Backward
/// Euler on the same run (session 12): 2518 steps, 14 periods, St -5.18 %, cd_max +18.6 %,
/// cl_max +30.6 %, delta_p +5.97 %.
#[test]
fn coarse_2d2_cut_numbers_are_pinned() {
    pinned_10_per_d(
        ("cut", ViscousScheme::CrankNicolson),
        2516,
        13.0,
        [0.285567, 3.849965, 3.560594, 1.252832, -1.294688, 2.616369],
    );
}

/// The 2D-2 metrics at 10 and 20 cells per D or `MLEMP_PER_D` (printed; docs/cylinder.md),
/// with the per-step force history written to `target/cylinder-2d2-N-per-d-history.csv`.
#[test]
#[ignore = "minutes: cargo test --release -p mlemp-core --test cylinder_periodic -- --ignored"]
fn measure_2d2() {
    let per_d: Vec<usize> = std::env::var("MLEMP_PER_D")
        .ok()
        .map(|v| v.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![10, 20]);
    let t_end: f64 = std::env::var("MLEMP_T_END")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10.0);
    for n in per_d {
        let t0 = Instant::now();
        // MLEMP_SOLIDS=staircase|cut, MLEMP_SPLIT=midpoint|end (defaults: the case's)
        let method = std::env::var("MLEMP_SOLIDS").unwrap_or_else(|_| "staircase".into());
        let split = std::env::var("MLEMP_SPLIT").unwrap_or_else(|_| "midpoint".into());
        let s = support::case(
            "cylinder-dfg-2d2",
            &[
                &format!("grid.nx={}", 22 * n),
                &format!("grid.ny={}", 41 * n / 10),
                &format!("stop.t_end={t_end}"),
                &format!("solids_method={method}"),
                &format!("schemes.pressure_split={split}"),
            ],
        );
        println!("{n} per D, {method}, {split}:");
        let mut sim = Simulation::new(&s).expect("setup");
        let summary = sim.run(&mut NoMonitor);
        let secs = t0.elapsed().as_secs_f64();
        assert_eq!(summary.status, Status::Succeeded, "{}", summary.message);
        let r = sim.result(&summary, None);
        // the force history, for plotting (t, cd, cl, delta_p per step)
        if let Some(h) = sim.checkpoint().history {
            let path = format!(
                "{}/../target/cylinder-2d2-{n}-per-d-history.csv",
                env!("CARGO_MANIFEST_DIR")
            );
            let mut csv = String::from("t,cd,cl,delta_p\n");
            for k in 0..h.len() {
                csv.push_str(&format!(
                    "{},{},{},{}\n",
                    h.t[k], h.cd[k], h.cl[k], h.delta_p[k]
                ));
            }
            std::fs::write(&path, csv).expect("write the history");
            println!("history: {path}");
        }
        println!("{n} per D: {} steps, {secs:.1} s wall", r.steps);
        for (k, v) in &r.metrics {
            println!("  {k} = {v:.6}");
        }
    }
}

/// The 2D-2 metrics of a force history that `measure_2d2` wrote (the CSV `t,cd,cl,delta_p`
/// named by `MLEMP_HISTORY`), by the shipped rule of `output::periodic`: re-reads a long run
/// without re-running it (docs/cylinder.md, session 12).
#[test]
#[ignore = "needs MLEMP_HISTORY=path/to/history.csv"]
fn metrics_of_a_recorded_history() {
    use mlemp_core::output::periodic::ForceHistory;
    let path = std::env::var("MLEMP_HISTORY").expect("MLEMP_HISTORY names a history CSV");
    let text = std::fs::read_to_string(&path).expect("read the history");
    let mut h = ForceHistory::default();
    for line in text.lines().skip(1) {
        let x: Vec<f64> = line
            .split(',')
            .map(|v| v.trim().parse().expect("a number"))
            .collect();
        assert_eq!(x.len(), 4, "t,cd,cl,delta_p: {line}");
        h.push(x[0], x[1], x[2], x[3]);
    }
    let s = support::case("cylinder-dfg-2d2", &[]);
    let m = mlemp_core::metrics::periodic_dfg_metrics(&s, &h);
    println!("{path}: {} samples", h.len());
    for (k, v) in &m {
        println!("  {k} = {v:.6}");
    }
    assert!(m.contains_key("strouhal"), "no whole period in the history");
}
