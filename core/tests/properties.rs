//! Properties of the step: transfers, determinism, checkpoints, blow-up detection, and the
//! registry of shipped cases (every case validates and runs 10 steps).

mod support;

use mlemp_core::scene::{Boundary, apply_override};
use mlemp_core::{Monitor, Reason, Scene, Simulation, Status};
use serde_json::Value;

#[test]
fn uniform_velocity_is_transferred_exactly() {
    // fully periodic box with a uniform velocity: P2G -> projection -> G2P keeps it to round-off
    let mut s = Scene::default();
    s.grid.nx = 12;
    s.grid.ny = 10;
    for b in [
        &mut s.boundaries.left,
        &mut s.boundaries.right,
        &mut s.boundaries.top,
        &mut s.boundaries.bottom,
    ] {
        *b = Boundary::Periodic;
    }
    s.initial.velocity = [0.3, -0.2];
    s.particles.jitter = 0.5;
    let mut sim = Simulation::new(&s).unwrap();
    for _ in 0..20 {
        sim.step().unwrap();
    }
    let p = sim.particles();
    for k in 0..p.len() {
        assert!(
            (p.u[k] - 0.3).abs() < 1e-12 && (p.v[k] + 0.2).abs() < 1e-12,
            "particle {k}: {} {}",
            p.u[k],
            p.v[k]
        );
    }
}

#[test]
fn projection_leaves_a_divergence_free_grid() {
    let mut sim = Simulation::new(&support::cavity(24, 0.5)).unwrap();
    for _ in 0..30 {
        let d = sim.step().unwrap();
        // relative to the velocity scale U / h
        assert!(d.div_grid_max * (1.0 / 24.0) <= 1e-10, "{}", d.div_grid_max);
    }
}

/// Bit-for-bit equality of the model state (the diagnostics' wall-clock timings excluded).
fn same_state(a: &mlemp_core::Checkpoint, b: &mlemp_core::Checkpoint) {
    assert_eq!(a.clock, b.clock);
    assert_eq!(a.rng, b.rng);
    assert!(a.particles == b.particles, "particles differ");
    assert!(a.u == b.u && a.v == b.v && a.p == b.p, "grid fields differ");
    assert!(a.averager == b.averager, "averages differ");
}

#[test]
fn runs_are_deterministic() {
    let s = support::cavity(16, 0.5);
    let mut a = Simulation::new(&s).unwrap();
    let mut b = Simulation::new(&s).unwrap();
    a.run(&mut mlemp_core::NoMonitor);
    b.run(&mut mlemp_core::NoMonitor);
    same_state(&a.checkpoint(), &b.checkpoint());
}

#[test]
fn checkpoint_restart_equals_a_continuous_run() {
    let mut s = support::cavity(16, 0.5);
    s.particles.jitter = 0.3;
    s.output.average_over = Some(0.1);
    let mut cont = Simulation::new(&s).unwrap();
    for _ in 0..40 {
        cont.step().unwrap();
    }
    let mut half = Simulation::new(&s).unwrap();
    for _ in 0..20 {
        half.step().unwrap();
    }
    let json = serde_json::to_string(&half.checkpoint()).unwrap();
    let mut resumed = Simulation::restore(&serde_json::from_str(&json).unwrap()).unwrap();
    for _ in 0..20 {
        resumed.step().unwrap();
    }
    same_state(&cont.checkpoint(), &resumed.checkpoint());
}

#[test]
fn a_step_beyond_the_stable_limit_fails_as_diverged_with_a_cause() {
    let mut s = support::cavity(16, 0.5);
    // explicit viscous step at 4x its stability limit (h^2 / (4 nu) = 0.098)
    s.schemes.viscous = mlemp_core::scene::ViscousScheme::Grid;
    s.time.dt = Some(0.4);
    s.stop.t_end = 100.0;
    let mut sim = Simulation::new(&s).unwrap();
    let r = sim.run(&mut mlemp_core::NoMonitor);
    assert_eq!(r.status, Status::Failed);
    assert_eq!(r.reason, Some(Reason::Diverged));
    assert!(r.steps < 100, "stopped after {} steps", r.steps);
    assert!(
        r.message.contains("viscous limit") || r.message.contains("CFL"),
        "{}",
        r.message
    );
    // never NaN fields as a success: the result carries no metrics
    assert!(sim.result(&r, None).metrics.is_empty());
}

struct CancelAfter(u64, u64);
impl Monitor for CancelAfter {
    fn cancelled(&mut self) -> bool {
        self.1 += 1;
        self.1 > self.0
    }
}

#[test]
fn cancellation_stops_between_steps() {
    let mut sim = Simulation::new(&support::cavity(16, 0.5)).unwrap();
    let r = sim.run(&mut CancelAfter(5, 0));
    assert_eq!(r.status, Status::Cancelled);
    assert_eq!(r.steps, 5);
}

#[test]
fn steady_stop_on_window_means() {
    let mut s = support::cavity(16, 0.5);
    s.stop.t_end = 200.0;
    s.output.average_over = Some(2.0);
    s.stop.steady_tol = Some(2e-2);
    let mut sim = Simulation::new(&s).unwrap();
    let r = sim.run(&mut mlemp_core::NoMonitor);
    assert_eq!(r.status, Status::Succeeded);
    assert_eq!(
        r.stopped_by,
        Some(mlemp_core::StopCause::Steady),
        "{}",
        r.message
    );
    assert!(r.t < 200.0);
}

#[test]
fn every_shipped_case_validates_and_runs_ten_steps() {
    let dir = format!("{}/../cases", env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    let mut entries: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .collect();
    entries.sort();
    for path in entries {
        if path.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let mut v: Value = serde_json::from_str(&text).unwrap();
        apply_override(&mut v, "stop.max_steps=10").unwrap();
        let scene = Scene::from_value(&v).unwrap_or_else(|e| panic!("{}: {e:?}", path.display()));
        assert!(
            !scene.description.is_empty(),
            "{}: every case states its Re definition",
            path.display()
        );
        let mut sim = Simulation::new(&scene).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let r = sim.run(&mut mlemp_core::NoMonitor);
        assert_eq!(
            r.status,
            Status::Succeeded,
            "{}: {}",
            path.display(),
            r.message
        );
        assert_eq!(r.steps, 10);
        n += 1;
    }
    assert!(n >= 8, "found only {n} cases");
}

/// Taylor-Green vortex u = A sin(kx) cos(ky), v = -A cos(kx) sin(ky), k = 2 pi, in a periodic
/// unit box (no walls; `initial.vortex`, which also gives apic particles the exact gradient as
/// their affine part); returns nu_eff / nu from the kinetic-energy decay KE ~ exp(-4 nu k^2 t).
fn taylor_green_nu_ratio(n: usize, overrides: &[&str]) -> f64 {
    use std::f64::consts::PI;
    let nu = 0.0025;
    let k = 2.0 * PI;
    let mut value = serde_json::json!({
        "fluid": {"density": 1.0, "viscosity": nu},
        "boundaries": {"top": {"type": "periodic"}, "bottom": {"type": "periodic"},
                       "left": {"type": "periodic"}, "right": {"type": "periodic"}},
        "grid": {"nx": n, "ny": n},
        "initial": {"vortex": {"kind": "taylor_green", "amplitude": 0.5, "half_waves": [2, 2]}},
        "time": {"dt": 1.0 / n as f64},
        "stop": {"t_end": 1.0}
    });
    for o in overrides {
        apply_override(&mut value, o).unwrap();
    }
    let scene = Scene::from_value(&value).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let mut rec = Vec::new();
    while sim.clock().time < 1.0 - 1e-12 {
        let d = sim.advance().unwrap();
        rec.push((d.t, d.kinetic_energy.ln()));
    }
    // least-squares slope of ln KE over t in [0.25, 1]
    let (t, e): (Vec<f64>, Vec<f64>) = rec.into_iter().filter(|(t, _)| *t >= 0.25).unzip();
    -support::slope(&t, &e) / (4.0 * k * k) / nu
}

#[test]
fn midpoint_pressure_split_removes_the_projection_dissipation() {
    // measured at 32^2, dt = h (CFL 0.5 at A = 0.5): apic + end 1.27, apic + midpoint 0.99
    let apic = ["schemes.transfer=apic", "schemes.flip=0"];
    let end = taylor_green_nu_ratio(32, &[apic[0], apic[1], "schemes.pressure_split=end"]);
    let mid = taylor_green_nu_ratio(32, &[apic[0], apic[1], "schemes.pressure_split=midpoint"]);
    println!("Taylor-Green nu_eff / nu: end {end:.3}, midpoint {mid:.3}");
    assert!(end > 1.15, "end {end}");
    assert!((mid - 1.0).abs() < 0.03, "midpoint {mid}");
}

#[test]
fn incremental_projection_lets_a_box_come_to_rest_under_gravity() {
    // A closed box at rest under gravity. Without the incremental pressure correction
    // (`viscous: grid`, split `end`) the force goes through the viscous step first, whose
    // no-slip ghosts bend it near the side walls, and the projection leaves a spurious current
    // every step (a dt-dependent steady state). `grid_implicit` and the `midpoint` split start
    // each step from the old pressure impulse: only the first step (no old pressure yet) makes
    // a current, which then decays viscously, and the pressure written out is the hydrostatic
    // one, p = rho g (0.5 - y).
    let mut s = Scene::default();
    s.grid.nx = 8;
    s.grid.ny = 8;
    s.body_force = [0.0, -2.0];
    s.time.dt = Some(0.01);
    s.stop.t_end = 10.0;
    let umax = |sim: &Simulation| {
        let cp = sim.checkpoint();
        cp.u.iter().chain(&cp.v).fold(0.0f64, |m, x| m.max(x.abs()))
    };
    for (viscous, split) in [
        ("grid", "end"),
        ("grid", "midpoint"),
        ("grid_implicit", "end"),
        ("grid_implicit", "midpoint"),
    ] {
        let mut v = serde_json::to_value(&s).unwrap();
        apply_override(&mut v, &format!("schemes.pressure_split={split}")).unwrap();
        apply_override(&mut v, &format!("schemes.viscous={viscous}")).unwrap();
        apply_override(&mut v, "schemes.transfer=apic").unwrap();
        let mut sim = Simulation::new(&Scene::from_value(&v).unwrap()).unwrap();
        sim.step().unwrap();
        let first = umax(&sim);
        for _ in 0..299 {
            sim.step().unwrap();
        }
        let last = umax(&sim);
        println!("{viscous} {split}: |u| after 1 step {first:.3e}, after 300 {last:.3e}");
        if (viscous, split) == ("grid", "end") {
            assert!(last > 0.5 * first, "{viscous} {split}: {first} -> {last}");
            continue;
        }
        assert!(last < 0.1 * first, "{viscous} {split}: {first} -> {last}");
        let p = sim.checkpoint().p;
        for j in 0..8 {
            let y = (j as f64 + 0.5) / 8.0;
            let want = 2.0 * (0.5 - y);
            let got = p[j * 8 + 3];
            assert!((got - want).abs() < 1e-3, "p({y}) = {got}, want {want}");
        }
    }
}
