//! Effective viscosity of the particle transfers: Taylor-Green vortex decay in a periodic box
//! (no walls), u = A sin(kx) cos(ky), v = -A cos(kx) sin(ky), k = 2 pi, KE ~ exp(-4 nu k^2 t).
//! Prints nu_eff / nu from the kinetic-energy decay rate over [t_end / 4, t_end].
//!
//! Usage: `cargo run -p mlemp-core --example tg_decay -- N NU A CFL T_END [path=value ...]`
//! (overrides as in `mlemp-client run --set`, e.g. `schemes.flip=0 'schemes.transfer="apic"'`).

use mlemp_core::Simulation;
use mlemp_core::scene::{Scene, apply_override};
use std::f64::consts::PI;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a[1].parse().unwrap();
    let nu: f64 = a[2].parse().unwrap();
    let amp: f64 = a[3].parse().unwrap();
    let cfl: f64 = a[4].parse().unwrap();
    let t_end: f64 = a[5].parse().unwrap();
    let mut value = serde_json::json!({
        "domain": {"width": 1.0, "height": 1.0},
        "fluid": {"density": 1.0, "viscosity": nu},
        "boundaries": {"top": {"type": "periodic"}, "bottom": {"type": "periodic"},
                       "left": {"type": "periodic"}, "right": {"type": "periodic"}},
        "grid": {"nx": n, "ny": n},
        "particles": {"per_cell": 4},
        "initial": {"vortex": {"kind": "taylor_green", "amplitude": amp, "half_waves": [2, 2]}},
        "time": {"cfl": cfl},
        "stop": {"t_end": t_end}
    });
    for s in &a[6..] {
        apply_override(&mut value, s).unwrap();
    }
    let scene = Scene::from_value(&value).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let k = 2.0 * PI;
    let t0 = std::time::Instant::now();
    let mut rec: Vec<(f64, f64)> = Vec::new();
    while sim.clock().time < t_end - 1e-12 {
        let d = sim.advance().unwrap();
        rec.push((d.t, d.kinetic_energy));
    }
    // least-squares slope of ln KE over [t_end/4, t_end]
    let pts: Vec<(f64, f64)> = rec
        .iter()
        .filter(|(t, _)| *t >= 0.25 * t_end)
        .map(|&(t, e)| (t, e.ln()))
        .collect();
    let m = pts.len() as f64;
    let (st, se) = pts.iter().fold((0.0, 0.0), |(a, b), (t, e)| (a + t, b + e));
    let (mt, me) = (st / m, se / m);
    let (num, den) = pts.iter().fold((0.0, 0.0), |(a, b), (t, e)| {
        (a + (t - mt) * (e - me), b + (t - mt) * (t - mt))
    });
    let slope = num / den;
    let nu_eff = -slope / (4.0 * k * k);
    let last = sim.last_diagnostics().unwrap();
    println!(
        "TG n {n} nu {nu} A {amp} cfl {cfl} {} steps {} dt {:.4e} nu_eff {:.4e} nu_eff/nu {:.3} particles {} cpu {:.1}",
        a[6..].join(" "),
        sim.clock().iteration,
        last.dt,
        nu_eff,
        nu_eff / nu,
        last.particles,
        t0.elapsed().as_secs_f64()
    );
}
