//! The scene's `initial` section: the uniform form (backward compatible) and the Taylor–Green
//! vortex option, its validation (JSON pointers) and how a simulation is seeded with it.

use mlemp_core::scene::{Boundary, Initial, Vortex};
use mlemp_core::simulation::velocity_scale;
use mlemp_core::{Scene, Simulation};
use std::f64::consts::PI;

fn tg(amplitude: f64, half_waves: [u32; 2]) -> Option<Vortex> {
    Some(Vortex::TaylorGreen {
        amplitude,
        half_waves,
    })
}

#[test]
fn the_uniform_form_still_parses_and_means_no_vortex() {
    let s = Scene::from_json(r#"{"initial": {"velocity": [0.3, -0.1]}}"#).unwrap();
    assert_eq!(s.initial.velocity, [0.3, -0.1]);
    assert_eq!(s.initial.vortex, None);
    assert_eq!(s.initial.velocity_at(0.2, 0.7, 1.0, 1.0), [0.3, -0.1]);
    let s = Scene::from_json(r#"{"initial": {"velocity": [0, 0], "vortex": null}}"#).unwrap();
    assert_eq!(s.initial, Initial::default());
}

#[test]
fn taylor_green_parses_with_documented_defaults() {
    let s = Scene::from_json(r#"{"initial": {"vortex": {"kind": "taylor_green"}}}"#).unwrap();
    assert_eq!(s.initial.vortex, tg(1.0, [1, 1]));
    assert_eq!(s.initial.velocity, [0.0, 0.0]);
    let text = r#"{"initial": {"vortex": {"kind": "taylor_green", "amplitude": 2.5,
                                          "half_waves": [2, 4]}}}"#;
    let s = Scene::from_json(text).unwrap();
    assert_eq!(s.initial.vortex, tg(2.5, [2, 4]));
    // and it round-trips through JSON
    let back: Scene = serde_json::from_value(serde_json::to_value(&s).unwrap()).unwrap();
    assert_eq!(back, s);
}

#[test]
fn vortex_mistakes_are_reported_with_pointers() {
    let errs = Scene::from_json(r#"{"initial": {"vortex": {"kind": "taylor_green", "amp": 1}}}"#)
        .unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(errs[0].pointer.starts_with("/initial"), "{errs:?}");
    assert!(errs[0].message.contains("amp"), "{errs:?}");
    let errs = Scene::from_json(r#"{"initial": {"vortex": {"kind": "hill"}}}"#).unwrap_err();
    assert!(errs[0].pointer.starts_with("/initial"), "{errs:?}");
    assert!(errs[0].message.contains("hill"), "{errs:?}");

    // odd half-wave counts on a periodic axis are not periodic; zero is no mode at all
    let text = r#"{
        "boundaries": {"left": {"type": "periodic"}, "right": {"type": "periodic"}},
        "initial": {"vortex": {"kind": "taylor_green", "half_waves": [1, 0]}}
    }"#;
    let errs = Scene::from_json(text).unwrap_err();
    let mut pointers: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
    pointers.sort();
    assert_eq!(
        pointers,
        [
            "/initial/vortex/half_waves/0",
            "/initial/vortex/half_waves/1"
        ],
        "{errs:?}"
    );
    assert!(errs.iter().any(|e| e.message.contains("even")), "{errs:?}");
    let odd = errs
        .iter()
        .find(|e| e.pointer == "/initial/vortex/half_waves/0")
        .expect("the odd count is reported");
    assert_eq!(odd.value, serde_json::json!(1));

    let mut s = Scene::default();
    s.initial.vortex = tg(f64::NAN, [1, 1]);
    let errs = s.validate();
    assert_eq!(errs.len(), 1);
    assert_eq!(errs[0].pointer, "/initial/vortex/amplitude");
}

#[test]
fn the_box_mode_has_no_normal_velocity_on_the_walls_and_no_divergence() {
    for (w, h, m) in [(1.0, 1.0, [1, 1]), (2.0, 0.5, [3, 2])] {
        let init = Initial {
            velocity: [0.0, 0.0],
            vortex: tg(1.5, m),
        };
        for k in 0..=20 {
            let s = k as f64 / 20.0;
            assert!(init.velocity_at(0.0, s * h, w, h)[0].abs() < 1e-12);
            assert!(init.velocity_at(w, s * h, w, h)[0].abs() < 1e-12);
            assert!(init.velocity_at(s * w, 0.0, w, h)[1].abs() < 1e-12);
            assert!(init.velocity_at(s * w, h, w, h)[1].abs() < 1e-12);
        }
        // central differences of the analytic field: du/dx + dv/dy = 0 to O(d^2)
        let d = 1e-5;
        for (x, y) in [(0.13, 0.31), (0.77 * w, 0.4 * h), (0.5 * w, 0.9 * h)] {
            let du = init.velocity_at(x + d, y, w, h)[0] - init.velocity_at(x - d, y, w, h)[0];
            let dv = init.velocity_at(x, y + d, w, h)[1] - init.velocity_at(x, y - d, w, h)[1];
            assert!(
                ((du + dv) / (2.0 * d)).abs() < 1e-6,
                "{}",
                (du + dv) / (2.0 * d)
            );
        }
        // peak speed: A max(1, kx / ky)
        let kx_over_ky = (m[0] as f64 / w) / (m[1] as f64 / h);
        assert!((init.max_speed(w, h) - 1.5 * kx_over_ky.max(1.0)).abs() < 1e-12);
    }
}

#[test]
fn a_simulation_starts_from_the_vortex_on_particles_and_faces() {
    let mut s = Scene::default();
    s.grid.nx = 12;
    s.grid.ny = 12;
    s.particles.jitter = 0.4;
    s.initial.vortex = tg(2.0, [1, 1]);
    let sim = Simulation::new(&s).unwrap();
    let p = sim.particles();
    for k in 0..p.len() {
        let e = s.initial.velocity_at(p.x[k], p.y[k], 1.0, 1.0);
        assert_eq!([p.u[k], p.v[k]], e, "particle {k}");
    }
    // the face field: the mode sampled at the face centres, discretely divergence-free on square
    // cells (kx dx = ky dy), energy rho A^2 W H / 4 exactly (sums of sin^2 over the nodes)
    let f = sim.fields();
    let u_cc = f.fields.u[5 * 12 + 3];
    let y = 5.5 / 12.0;
    let uf = |x: f64| 2.0 * (PI * x).sin() * (PI * y).cos();
    assert!((u_cc - 0.5 * (uf(3.0 / 12.0) + uf(4.0 / 12.0))).abs() < 1e-12);
    let ck = sim.checkpoint();
    let g = sim.grid();
    assert!(
        g.max_divergence(&ck.u, &ck.v) < 1e-12,
        "{}",
        g.max_divergence(&ck.u, &ck.v)
    );
    let e: f64 = 0.5
        * g.dx
        * g.dy
        * (ck.u.iter().map(|x| x * x).sum::<f64>() + ck.v.iter().map(|x| x * x).sum::<f64>());
    assert!((e - 1.0).abs() < 1e-12, "{e}");
    // the velocity scale (blow-up threshold, dt ladder) knows the vortex
    assert_eq!(velocity_scale(&s), 2.0);
    s.initial.vortex = tg(2.0, [2, 1]);
    assert_eq!(velocity_scale(&s), 4.0);
}

#[test]
fn periodic_vortex_runs() {
    let mut s = Scene::default();
    s.grid.nx = 8;
    s.grid.ny = 8;
    for b in [
        &mut s.boundaries.left,
        &mut s.boundaries.right,
        &mut s.boundaries.top,
        &mut s.boundaries.bottom,
    ] {
        *b = Boundary::Periodic;
    }
    s.initial.vortex = tg(1.0, [2, 2]);
    s.stop.t_end = 0.2;
    let mut sim = Simulation::new(&s).unwrap();
    let r = sim.run(&mut mlemp_core::NoMonitor);
    assert_eq!(r.status, mlemp_core::Status::Succeeded, "{}", r.message);
    assert!(sim.last_diagnostics().unwrap().kinetic_energy > 0.1);
}
