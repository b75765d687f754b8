//! P2G of transfer `semi_lagrangian`: each particle sends, to each of the four faces of its
//! tent support (per velocity component), the previous grid field at that face's departure
//! point through the particle's linearised flow map,
//!
//! `u_f <- sum_p w_pf U(X_pf) / sum_p w_pf`,  `X_pf = x_p - dt w_p + (I + dt grad U)^-1 (x_f - x_p)`,
//!
//! where `U` is the Catmull-Rom interpolant ([`crate::interp::catmull_rom`]) of the field the
//! particles were given at the end of the last step (the grid velocity plus, under the
//! `midpoint` split, the half impulse they carried), `w_p` the velocity the particle moved with
//! over that step (so `x_p - dt w_p` is where it left from; a reseeded particle, placed after
//! the move with the grid velocity at its spot, counts as one that arrived there), `grad U`
//! taken there, and `w_pf` the bilinear tent weight. With `dt = 0` every face gets its own
//! value back. The deposit is exact for quadratic fields whatever the particle arrangement, so
//! the arrangement changing under the flow costs O(h^3) per unit change instead of the O(h^2)
//! of the affine (`apic`) transfer. Doubly periodic grids only (the gate, `compat.rs`).
//!
//! The deposits are computed per particle in parallel, then summed in particle order: the same
//! bits for any thread count.

use crate::grid::MacGrid;
use crate::interp::catmull_rom::PeriodicNodes;
use crate::particles::Particles;
use crate::step::g2p::FacePair;
use rayon::prelude::*;

/// One particle's deposits: `(face index, weight, value)` for 4 u-faces then 4 v-faces.
type Deposits = [(usize, f64, f64); 8];

/// Reused per-particle deposit buffer and face accumulators.
#[derive(Debug, Default)]
pub struct SlWorkspace {
    deposits: Vec<Deposits>,
    acc_u: Vec<[f64; 2]>,
    acc_v: Vec<[f64; 2]>,
}

/// The departure point of `x_f` (offset `d = x_f - x_p` from the particle) through the
/// linearised map of a particle that left `x_old` with velocity gradient `g` (rows: grad U_x,
/// grad U_y) over `dt`: `x_old + (I + dt g)^-1 d`.
#[inline]
fn departure(x_old: [f64; 2], g: [[f64; 2]; 2], dt: f64, d: [f64; 2]) -> [f64; 2] {
    let (a, b) = (1.0 + dt * g[0][0], dt * g[0][1]);
    let (c, e) = (dt * g[1][0], 1.0 + dt * g[1][1]);
    let det = a * e - b * c;
    [
        x_old[0] + (e * d[0] - b * d[1]) / det,
        x_old[1] + (-c * d[0] + a * d[1]) / det,
    ]
}

/// Transfer to the faces of the doubly periodic `grid`: `field` is the field the particles
/// were given at the end of the last step (L/T), `dt` that step (T); `u`, `v` hold the
/// previous field on entry (kept on faces no particle reaches) and the transfer on exit.
/// Returns the number of empty faces.
pub fn p2g(
    grid: &MacGrid,
    parts: &Particles,
    field: FacePair<'_>,
    dt: f64,
    u: &mut [f64],
    v: &mut [f64],
    ws: &mut SlWorkspace,
) -> usize {
    debug_assert!(grid.periodic_x() && grid.periodic_y());
    let (nx, ny, dx, dy) = (grid.nx, grid.ny, grid.dx, grid.dy);
    let nodes_u = PeriodicNodes {
        f: field.u,
        n: [nx, ny],
        h: [dx, dy],
        offset: [0.0, 0.5],
    };
    let nodes_v = PeriodicNodes {
        f: field.v,
        n: [nx, ny],
        h: [dx, dy],
        offset: [0.5, 0.0],
    };
    ws.deposits.resize(parts.len(), [(0, 0.0, 0.0); 8]);
    (
        ws.deposits.par_iter_mut(),
        parts.x.par_iter(),
        parts.y.par_iter(),
        parts.u.par_iter(),
        parts.v.par_iter(),
    )
        .into_par_iter()
        .with_min_len(1024)
        .for_each(|(out, &x, &y, &pu, &pv)| {
            let x_old = [x - dt * pu, y - dt * pv];
            let g = [
                nodes_u.gradient(x_old[0], x_old[1]),
                nodes_v.gradient(x_old[0], x_old[1]),
            ];
            for (comp, nodes) in [&nodes_u, &nodes_v].into_iter().enumerate() {
                let fx = x / dx - nodes.offset[0];
                let fy = y / dy - nodes.offset[1];
                let (i0, j0) = (fx.floor(), fy.floor());
                let (tx, ty) = (fx - i0, fy - j0);
                for dj in 0..2 {
                    for di in 0..2 {
                        let wx = if di == 0 { 1.0 - tx } else { tx };
                        let wy = if dj == 0 { 1.0 - ty } else { ty };
                        let d = [(di as f64 - tx) * dx, (dj as f64 - ty) * dy];
                        let xd = departure(x_old, g, dt, d);
                        let i = (i0 as isize + di as isize).rem_euclid(nx as isize) as usize;
                        let j = (j0 as isize + dj as isize).rem_euclid(ny as isize) as usize;
                        out[4 * comp + 2 * dj + di] =
                            (j * nx + i, wx * wy, nodes.value(xd[0], xd[1]));
                    }
                }
            }
        });
    ws.acc_u.clear();
    ws.acc_u.resize(grid.n_u(), [0.0; 2]);
    ws.acc_v.clear();
    ws.acc_v.resize(grid.n_v(), [0.0; 2]);
    for dep in &ws.deposits {
        for (k, &(f, w, val)) in dep.iter().enumerate() {
            let acc = if k < 4 {
                &mut ws.acc_u[f]
            } else {
                &mut ws.acc_v[f]
            };
            acc[0] += w * val;
            acc[1] += w;
        }
    }
    let mut empty = 0;
    for (out, acc) in [(u, &ws.acc_u), (v, &ws.acc_v)] {
        for (o, a) in out.iter_mut().zip(acc.iter()) {
            if a[1] > 0.0 {
                *o = a[0] / a[1];
            } else {
                empty += 1;
            }
        }
    }
    empty
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::SplitMix64;
    use crate::scene::{Boundary, Scene};

    /// Measured: the worst deposit error at 16 cells, and its order 16 -> 32.
    const E16: f64 = 1.690e-4;
    const ORDER: f64 = 2.92;

    fn periodic_grid(n: usize) -> MacGrid {
        let mut s = Scene::default();
        s.grid.nx = n;
        s.grid.ny = n;
        for side in [
            &mut s.boundaries.left,
            &mut s.boundaries.right,
            &mut s.boundaries.bottom,
            &mut s.boundaries.top,
        ] {
            *side = Boundary::Periodic;
        }
        MacGrid::from_scene(&s).expect("grid")
    }

    /// The deposit against `U` at the faces' exact departure points (fixed-point iteration of
    /// `X = x_f - dt U(X)`) for a smooth periodic field on a jittered particle cloud (no two
    /// arrangements near a face alike) moved for one step with the field itself (`w_p =
    /// U(x_old)`), CFL 0.5. What is left is the linearisation of the flow map over a face's
    /// distance from the particle, O(dt h^2): third order at a fixed CFL (measured 1.690e-4 at
    /// 16 cells, 2.228e-5 at 32: order 2.92). With `dt = 0` every face gets its own value back.
    fn deposit_error(n: usize) -> (f64, f64) {
        use std::f64::consts::PI;
        let g = periodic_grid(n);
        let h = g.dx;
        let fu = |x: f64, y: f64| 0.5 + 0.2 * (2.0 * PI * x).sin() * (2.0 * PI * y).cos();
        let fv = |x: f64, y: f64| -0.3 - 0.2 * (2.0 * PI * x).cos() * (2.0 * PI * y).sin();
        let mut u = vec![0.0; g.n_u()];
        let mut v = vec![0.0; g.n_v()];
        for j in 0..n {
            for i in 0..n {
                u[j * n + i] = fu(i as f64 * h, (j as f64 + 0.5) * h);
                v[j * n + i] = fv((i as f64 + 0.5) * h, j as f64 * h);
            }
        }
        let node = |f, offset| PeriodicNodes {
            f,
            n: [n, n],
            h: [h, h],
            offset,
        };
        let (cu, cv) = (node(&u, [0.0, 0.5]), node(&v, [0.5, 0.0]));
        let dt = 0.5 * h / 0.8;
        let mut rng = SplitMix64(7);
        let mut parts = Particles::seed_lattice(&g, 2, 0.9, None, [0.0; 2], &mut rng);
        for p in 0..parts.len() {
            let (x0, y0) = (parts.x[p], parts.y[p]);
            let w = [cu.value(x0, y0), cv.value(x0, y0)];
            parts.x[p] = (x0 + dt * w[0]).rem_euclid(1.0);
            parts.y[p] = (y0 + dt * w[1]).rem_euclid(1.0);
            parts.u[p] = w[0];
            parts.v[p] = w[1];
        }
        parts.sort_by_cell(&g);
        let (mut ou, mut ov) = (u.clone(), v.clone());
        let mut ws = SlWorkspace::default();
        let field = FacePair { u: &u, v: &v };
        let empty = p2g(&g, &parts, field, dt, &mut ou, &mut ov, &mut ws);
        assert_eq!(empty, 0);
        let exact = |nodes: &PeriodicNodes<'_>, x: f64, y: f64| {
            let mut xd = [x, y];
            for _ in 0..40 {
                xd = [
                    x - dt * cu.value(xd[0], xd[1]),
                    y - dt * cv.value(xd[0], xd[1]),
                ];
            }
            nodes.value(xd[0], xd[1])
        };
        let mut worst = 0.0f64;
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (i as f64 * h, (j as f64 + 0.5) * h);
                worst = worst.max((ou[j * n + i] - exact(&cu, x, y)).abs());
                let (x, y) = ((i as f64 + 0.5) * h, j as f64 * h);
                worst = worst.max((ov[j * n + i] - exact(&cv, x, y)).abs());
            }
        }
        let (mut zu, mut zv) = (u.clone(), v.clone());
        p2g(&g, &parts, field, 0.0, &mut zu, &mut zv, &mut ws);
        let back = zu
            .iter()
            .zip(&u)
            .chain(zv.iter().zip(&v))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        (worst, back)
    }

    #[test]
    fn deposits_the_field_at_the_departure_points() {
        let (e16, back) = deposit_error(16);
        let (e32, _) = deposit_error(32);
        println!("deposit error {e16:.4e} (16), {e32:.4e} (32)");
        assert!(back < 1e-14, "dt = 0 gives {back:e}");
        assert!(
            (e16 - E16).abs() < 0.1 * E16,
            "16 cells: {e16:e}, pinned {E16:e}"
        );
        let p = (e16 / e32).log2();
        assert!((p - ORDER).abs() < 0.15, "order {p}, pinned {ORDER}");
    }
}
