//! Pure-Eulerian reference on the SAME MAC grid, implicit viscous step and pressure projection
//! as the particle solver, with grid advection instead of particles (diagnostic, issue 2).
//!
//! Usage: `cargo run -p mlemp-core --example eulerian -- CASE.json N ADV CFL T_END`
//! ADV: `central` (conservative 2nd-order, AB2) | `sl` (semi-Lagrangian, RK2 backtrace,
//! bilinear with mirror ghosts: the same interpolant as G2P) | `upwind` (1st-order donor cell).
//! Fixed dt = CFL h (lid speed 1). Prints the Ghia error every tenth of the run and, at the end,
//! the error at every Ghia point.

use mlemp_core::Scene;
use mlemp_core::fields::{CentreSampler, cell_centred};
use mlemp_core::grid::{Ghost, MacGrid};
use mlemp_core::pressure::PressureSolver;
use mlemp_core::reference;
use mlemp_core::scene::{Reference, Side};
use mlemp_core::step::viscous::grid_implicit::ImplicitViscous;

fn ghia_err(grid: &MacGrid, u: &[f64], v: &[f64], p: &[f64], re: u32, points: bool) -> (f64, f64) {
    let fs = cell_centred(grid, u, v, p);
    let s = CentreSampler::new(grid, &fs);
    let mut out = [0.0f64; 2];
    for (k, comp) in ['u', 'v'].into_iter().enumerate() {
        let t = reference::ghia(re, comp).unwrap();
        for i in 0..t.coord.len() {
            if !t.used[i] {
                continue;
            }
            let c = t.coord[i];
            let val = if comp == 'u' {
                s.sample("u", 0.5, c)
            } else {
                s.sample("v", c, 0.5)
            };
            out[k] = out[k].max((val - t.value[i]).abs());
            if points {
                println!(
                    "point {comp} {:.4} ghia {:.4} err {:+.4}",
                    c,
                    t.value[i],
                    val - t.value[i]
                );
            }
        }
    }
    (out[0], out[1])
}

/// u at (x, y) with mirror ghosts; v likewise.
fn vel(g: &MacGrid, u: &[f64], v: &[f64], x: f64, y: f64) -> (f64, f64) {
    (
        g.sample_u(u, x, y, Ghost::Mirror),
        g.sample_v(v, x, y, Ghost::Mirror),
    )
}

/// Advection tendency -(u.grad)u at every face (central conservative or upwind).
fn tendency(g: &MacGrid, u: &[f64], v: &[f64], upwind: bool, au: &mut [f64], av: &mut [f64]) {
    let (nx, ny, nux) = (g.nx, g.ny, g.nux);
    let (dx, dy) = (g.dx, g.dy);
    let ut = g.wall_speed(Side::Top);
    let ub = g.wall_speed(Side::Bottom);
    let vl = g.wall_speed(Side::Left);
    let vr = g.wall_speed(Side::Right);
    let uf = |i: usize, j: isize| -> f64 {
        if j < 0 {
            2.0 * ub - u[i]
        } else if j >= ny as isize {
            2.0 * ut - u[(ny - 1) * nux + i]
        } else {
            u[j as usize * nux + i]
        }
    };
    let vf = |i: isize, j: usize| -> f64 {
        if i < 0 {
            2.0 * vl - v[j * nx]
        } else if i >= nx as isize {
            2.0 * vr - v[j * nx + nx - 1]
        } else {
            v[j * nx + i as usize]
        }
    };
    // flux product of advecting velocity a with advected quantity (qm, qp) at an interface
    let flux = |a: f64, qm: f64, qp: f64| -> f64 {
        if upwind {
            if a > 0.0 { a * qm } else { a * qp }
        } else {
            a * 0.5 * (qm + qp)
        }
    };
    for j in 0..ny {
        for i in 1..nx {
            // d(uu)/dx: cell centres i-1 (left) and i (right)
            let ue = 0.5 * (u[j * nux + i] + u[j * nux + i + 1]);
            let uw = 0.5 * (u[j * nux + i - 1] + u[j * nux + i]);
            let fe = flux(ue, u[j * nux + i], u[j * nux + i + 1]);
            let fw = flux(uw, u[j * nux + i - 1], u[j * nux + i]);
            // d(uv)/dy: corners (i, j+1) and (i, j)
            let vn = 0.5 * (v[(j + 1) * nx + i - 1] + v[(j + 1) * nx + i]);
            let vs = 0.5 * (v[j * nx + i - 1] + v[j * nx + i]);
            let fnn = flux(vn, uf(i, j as isize), uf(i, j as isize + 1));
            let fs = flux(vs, uf(i, j as isize - 1), uf(i, j as isize));
            au[j * nux + i] = -((fe - fw) / dx + (fnn - fs) / dy);
        }
    }
    for j in 1..ny {
        for i in 0..nx {
            let vn = 0.5 * (v[j * nx + i] + v[(j + 1) * nx + i]);
            let vs = 0.5 * (v[(j - 1) * nx + i] + v[j * nx + i]);
            let fnn = flux(vn, v[j * nx + i], v[(j + 1) * nx + i]);
            let fs = flux(vs, v[(j - 1) * nx + i], v[j * nx + i]);
            let ue = 0.5 * (u[(j - 1) * nux + i + 1] + u[j * nux + i + 1]);
            let uw = 0.5 * (u[(j - 1) * nux + i] + u[j * nux + i]);
            let fe = flux(ue, vf(i as isize, j), vf(i as isize + 1, j));
            let fw = flux(uw, vf(i as isize - 1, j), vf(i as isize, j));
            av[j * nx + i] = -((fe - fw) / dx + (fnn - fs) / dy);
        }
    }
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&a[1]).unwrap();
    let mut scene = Scene::from_json(&text).unwrap();
    let n: usize = a[2].parse().unwrap();
    let adv = a[3].as_str();
    let cfl: f64 = a[4].parse().unwrap();
    let t_end: f64 = a[5].parse().unwrap();
    scene.grid.nx = n;
    scene.grid.ny = n;
    let re = match scene.output.reference {
        Some(Reference::Ghia1982 { re }) => re,
        _ => panic!("needs a ghia reference"),
    };
    let nu = scene.nu();
    let g = MacGrid::from_scene(&scene).unwrap();
    let mut ps = PressureSolver::new(&g).unwrap();
    let mut iv = ImplicitViscous::new(&g);
    let (mut u, mut v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
    let mut p = vec![0.0; g.n_cells()];
    let (mut us, mut vs) = (u.clone(), v.clone());
    let (mut au, mut av) = (u.clone(), v.clone());
    let (mut au0, mut av0) = (u.clone(), v.clone());
    let (mut un, mut vn) = (u.clone(), v.clone());
    let dt = cfl * g.h();
    let steps = (t_end / dt).round() as usize;
    let cpu0 = std::time::Instant::now();
    let mut first = true;
    for s in 0..steps {
        match adv {
            "central" | "upwind" => {
                tendency(&g, &u, &v, adv == "upwind", &mut au, &mut av);
                for k in 0..u.len() {
                    let a = if first {
                        au[k]
                    } else {
                        1.5 * au[k] - 0.5 * au0[k]
                    };
                    us[k] = u[k] + dt * a;
                }
                for k in 0..v.len() {
                    let a = if first {
                        av[k]
                    } else {
                        1.5 * av[k] - 0.5 * av0[k]
                    };
                    vs[k] = v[k] + dt * a;
                }
                std::mem::swap(&mut au, &mut au0);
                std::mem::swap(&mut av, &mut av0);
                first = false;
            }
            "sl" => {
                for j in 0..g.ny {
                    for i in 0..g.nux {
                        let k = j * g.nux + i;
                        if g.u_face_on_wall(i) {
                            us[k] = 0.0;
                            continue;
                        }
                        let (x, y) = (i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
                        let (a, b) = vel(&g, &u, &v, x, y);
                        let (xm, ym) = (x - 0.5 * dt * a, y - 0.5 * dt * b);
                        let (a, b) = vel(&g, &u, &v, xm, ym);
                        let (xd, yd) = ((x - dt * a).clamp(0.0, 1.0), (y - dt * b).clamp(0.0, 1.0));
                        us[k] = g.sample_u(&u, xd, yd, Ghost::Mirror);
                    }
                }
                for j in 0..g.nvy {
                    for i in 0..g.nx {
                        let k = j * g.nx + i;
                        if g.v_face_on_wall(j) {
                            vs[k] = 0.0;
                            continue;
                        }
                        let (x, y) = ((i as f64 + 0.5) * g.dx, j as f64 * g.dy);
                        let (a, b) = vel(&g, &u, &v, x, y);
                        let (xm, ym) = (x - 0.5 * dt * a, y - 0.5 * dt * b);
                        let (a, b) = vel(&g, &u, &v, xm, ym);
                        let (xd, yd) = ((x - dt * a).clamp(0.0, 1.0), (y - dt * b).clamp(0.0, 1.0));
                        vs[k] = g.sample_v(&v, xd, yd, Ghost::Mirror);
                    }
                }
            }
            _ => panic!("unknown advection {adv}"),
        }
        iv.step(&us, &vs, &mut un, &mut vn, nu, [0.0, 0.0], dt)
            .unwrap();
        ps.project(&g, &mut un, &mut vn, &mut p, dt, 1.0);
        let res = un
            .iter()
            .zip(&u)
            .chain(vn.iter().zip(&v))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / dt;
        std::mem::swap(&mut u, &mut un);
        std::mem::swap(&mut v, &mut vn);
        if (s + 1) % (steps / 10).max(1) == 0 || s + 1 == steps {
            let (eu, ev) = ghia_err(&g, &u, &v, &p, re, false);
            println!(
                "t {:.2} step {} res {:.2e} err u {:.4} v {:.4}",
                (s + 1) as f64 * dt,
                s + 1,
                res,
                eu,
                ev
            );
        }
    }
    // per-point errors of the final field
    let (eu, ev) = ghia_err(&g, &u, &v, &p, re, true);
    println!(
        "FINAL re {re} n {n} adv {adv} cfl {cfl} steps {steps} cpu_s {:.1} u {:.4} v {:.4}",
        cpu0.elapsed().as_secs_f64(),
        eu,
        ev
    );
}
