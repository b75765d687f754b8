//! Test support shared by the `core/tests` files and the benches (`mod support;` in each,
//! `#[path = "../tests/support/mod.rs"]` in a bench): building scenes from the shipped cases,
//! running them to their results, the diagnostics recorder, least-squares fits and the
//! pinned-number check. Only the public API of `mlemp_core` is used here.
//!
//! Not every file uses every helper, hence the `dead_code` allowance.
#![allow(dead_code)]

use mlemp_core::scene::{
    Boundary, Forces, PressureSplit, Solid, SolidsMethod, TransferScheme, Vortex, apply_override,
};
use mlemp_core::{Diagnostics, Monitor, RunResult, Scene, Simulation, Status};
use serde_json::Value;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Path of the shipped case `cases/{name}.json`.
pub fn case_path(name: &str) -> String {
    format!("{}/../cases/{name}.json", env!("CARGO_MANIFEST_DIR"))
}

/// The shipped case `cases/{name}.json` as JSON, with `path=value` overrides applied (the
/// CLI's `--set` syntax, [`apply_override`]).
pub fn case_value(name: &str, overrides: &[&str]) -> Value {
    let path = case_path(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    for o in overrides {
        apply_override(&mut v, o).unwrap_or_else(|e| panic!("{name}: override {o}: {e}"));
    }
    v
}

/// The shipped case `cases/{name}.json` with overrides, parsed and validated.
pub fn case(name: &str, overrides: &[&str]) -> Scene {
    Scene::from_value(&case_value(name, overrides)).unwrap_or_else(|e| panic!("{name}: {e:?}"))
}

/// A body-force channel (`f = 8`, `nu = 1`, so the exact profile's u_max is 1) periodic in x
/// with `n` fluid rows between two solid blocks two rows thick, to t = 1 (steady), with the
/// forces (length and velocity 1) and the Poiseuille metrics on.
pub fn body_force_channel(n: usize) -> Scene {
    let mut s = Scene::default();
    let h = 1.0 / n as f64;
    s.domain.height = 1.0 + 4.0 * h;
    s.grid.nx = 16;
    s.grid.ny = n + 4;
    s.boundaries.left = Boundary::Periodic;
    s.boundaries.right = Boundary::Periodic;
    s.solids = vec![
        Solid::rectangle(0.0, 0.0, 1.0, 2.0 * h),
        Solid::rectangle(0.0, 1.0 + 2.0 * h, 1.0, 1.0 + 4.0 * h),
    ];
    s.fluid.viscosity = 1.0;
    s.body_force = [8.0, 0.0]; // u_max = f H^2 / (8 nu) = 1
    s.stop.t_end = 1.0;
    s.output.every = 10;
    s.output.forces = Some(Forces {
        length: 1.0,
        velocity: 1.0,
    });
    s.output.reference = Some(mlemp_core::scene::Reference::Poiseuille);
    s
}

/// Lower wall of [`cut_body_force_channel`], in cells: the fluid lies between `y0 = 1.63 h`
/// and `y0 + 1`.
pub const CUT_CHANNEL_Y0: f64 = 1.63;

/// [`body_force_channel`] in `cut` mode with its walls off the grid lines: fluid between
/// y0 = 1.63 h and y0 + 1 (the blocks cut the rows next to them at 0.63 and 0.37).
pub fn cut_body_force_channel(n: usize) -> Scene {
    let mut s = body_force_channel(n);
    let h = 1.0 / n as f64;
    let y0 = CUT_CHANNEL_Y0 * h;
    s.solids = vec![
        Solid::rectangle(0.0, 0.0, 1.0, y0),
        Solid::rectangle(0.0, y0 + 1.0, 1.0, 1.0 + 4.0 * h),
    ];
    s.solids_method = SolidsMethod::Cut;
    s
}

/// The default scene as a lid-driven cavity on `n x n` (lid speed 1) to `t_end`.
pub fn cavity(n: usize, t_end: f64) -> Scene {
    let mut s = Scene::default();
    s.grid.nx = n;
    s.grid.ny = n;
    s.boundaries.top = Boundary::Wall {
        velocity: [1.0, 0.0],
    };
    s.stop.t_end = t_end;
    s
}

/// Collects every diagnostics record a run reports.
#[derive(Debug, Default)]
pub struct Records {
    /// The records in order.
    pub records: Vec<Diagnostics>,
}

impl Monitor for Records {
    fn on_record(&mut self, d: &Diagnostics) {
        self.records.push(*d);
    }
}

/// Runs `scene` to its stop, asserting success; returns the result (result.json) and every
/// reported record.
pub fn run_recorded(scene: &Scene) -> (RunResult, Vec<Diagnostics>) {
    let mut sim = Simulation::new(scene).expect("setup");
    let mut rec = Records::default();
    let s = sim.run(&mut rec);
    assert_eq!(s.status, Status::Succeeded, "{}", s.message);
    (sim.result(&s, None), rec.records)
}

/// Runs `scene` to its stop, asserting success; returns its metrics.
pub fn run_metrics(scene: &Scene) -> BTreeMap<String, f64> {
    run_recorded(scene).0.metrics
}

/// Least-squares slope of `y` over `x`.
pub fn slope(x: &[f64], y: &[f64]) -> f64 {
    let m = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / m, y.iter().sum::<f64>() / m);
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    sxy / sxx
}

/// Observed order `log2(e_coarse / e_fine)` of an error that falls from `e_coarse` to `e_fine`
/// when the grid spacing halves.
pub fn observed_order(e_coarse: f64, e_fine: f64) -> f64 {
    (e_coarse / e_fine).log2()
}

/// Asserts that the measured `value` is within `rel` (relative) of the `pinned` measurement.
pub fn assert_pinned(what: &str, value: f64, pinned: f64, rel: f64) {
    println!(
        "{what}: {value:.6e} (pinned {pinned:.6e} +- {:.0} %)",
        rel * 100.0
    );
    assert!(
        (value - pinned).abs() <= rel * pinned.abs(),
        "{what}: measured {value:e}, pinned {pinned:e} +- {rel}"
    );
}

/// The periodic Taylor-Green result of [`periodic_taylor_green`].
#[derive(Clone, Copy, Debug)]
pub struct TaylorGreen {
    /// Relative error of the kinetic-energy decay rate, fitted over every step, against the
    /// exact `16 pi^2 nu`.
    pub rate_err: f64,
    /// `max |u - u_exact|, |v - v_exact|` at cell centres at t = 1, over the amplitude
    /// `U0 exp(-8 pi^2 nu t)`.
    pub velocity_err: f64,
}

/// The shipped case `cases/taylor-green-re100.json` on n^2: periodic unit box,
/// u = sin(2 pi x) cos(2 pi y), v = -cos(2 pi x) sin(2 pi y), nu = 0.01 (Re = U L / nu = 100),
/// to t = 1 (the overrides may change nu and t_end), with the case's schemes
/// (`plain_flip = false`) or the plain FLIP 0.95 transfer with the `end` split, and the
/// `overrides` (`path=value`).
pub fn periodic_taylor_green(n: usize, plain_flip: bool, overrides: &[&str]) -> TaylorGreen {
    let mut s = case("taylor-green-re100", overrides);
    let nu = s.nu();
    if overrides.is_empty() {
        assert_eq!((nu, s.stop.t_end), (0.01, 1.0));
    }
    let t_end = s.stop.t_end;
    assert!(s.boundaries.periodic_x() && s.boundaries.periodic_y());
    assert_eq!(
        s.initial.vortex,
        Some(Vortex::TaylorGreen {
            amplitude: 1.0,
            half_waves: [2, 2],
        })
    );
    s.grid.nx = n;
    s.grid.ny = n;
    if plain_flip {
        s.schemes.transfer = TransferScheme::Flip;
        s.schemes.flip = 0.95;
        s.schemes.pressure_split = PressureSplit::End;
    }
    let mut sim = Simulation::new(&s).expect("setup");
    let (mut ts, mut ls) = (Vec::new(), Vec::new());
    while sim.clock().time < t_end - 1e-12 {
        let d = sim.advance().expect("step");
        ts.push(d.t);
        ls.push(d.kinetic_energy.ln());
    }
    // E ~ exp(-4 nu k^2 t), k = 2 pi
    let exact = 16.0 * PI * PI * nu;
    let rate_err = (-slope(&ts, &ls) - exact) / exact;
    let t = sim.clock().time;
    let amp = (-8.0 * PI * PI * nu * t).exp();
    let f = sim.fields();
    let mut emax = 0.0f64;
    for j in 0..n {
        for i in 0..n {
            let (x, y) = ((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64);
            let ue = amp * (2.0 * PI * x).sin() * (2.0 * PI * y).cos();
            let ve = -amp * (2.0 * PI * x).cos() * (2.0 * PI * y).sin();
            emax = emax
                .max((f.fields.u[j * n + i] - ue).abs())
                .max((f.fields.v[j * n + i] - ve).abs());
        }
    }
    TaylorGreen {
        rate_err,
        velocity_err: emax / amp,
    }
}
