//! Explicit viscous step on the MAC grid: `u* = u + dt (nu lap_h u + f)`.
//!
//! 5-point Laplacian per face; beyond a wall the tangential component uses the no-slip mirror
//! ghost `2 U_wall - u` (the lid ghost of the cavity); wall-normal faces stay at zero; periodic
//! sides wrap. Stable for `dt <= 1 / (2 nu (1/dx^2 + 1/dy^2))` (= h^2 / (4 nu) on square cells).

use crate::grid::{Ghost, MacGrid};
use rayon::prelude::*;

/// Largest stable explicit step, T (infinite for nu = 0).
pub fn stable_dt(grid: &MacGrid, nu: f64) -> f64 {
    if nu <= 0.0 {
        return f64::INFINITY;
    }
    1.0 / (2.0 * nu * (1.0 / (grid.dx * grid.dx) + 1.0 / (grid.dy * grid.dy)))
}

/// Write `u + dt (nu lap u + f)` into `out_u`, `out_v` (`force` = body force per unit mass).
#[allow(clippy::too_many_arguments)]
pub fn step(
    grid: &MacGrid,
    u: &[f64],
    v: &[f64],
    out_u: &mut [f64],
    out_v: &mut [f64],
    nu: f64,
    force: [f64; 2],
    dt: f64,
) {
    let (ax, ay) = (nu * dt / (grid.dx * grid.dx), nu * dt / (grid.dy * grid.dy));
    let (nx, ny, nux) = (grid.nx, grid.ny, grid.nux);
    let px = grid.periodic_x();
    // u faces: rows j in 0..ny, columns 0..nux
    out_u.par_chunks_mut(nux).enumerate().for_each(|(j, row)| {
        let y = (j as f64 + 0.5) * grid.dy;
        for (i, o) in row.iter_mut().enumerate() {
            if grid.u_face_on_wall(i) {
                *o = 0.0;
                continue;
            }
            let c = u[j * nux + i];
            let (l, r) = if px {
                (u[j * nux + (i + nx - 1) % nx], u[j * nux + (i + 1) % nx])
            } else {
                (u[j * nux + i - 1], u[j * nux + i + 1])
            };
            let x = i as f64 * grid.dx;
            // rows above/below with ghosts (sample at the neighbouring row centre)
            let d = grid.sample_u(u, x, y - grid.dy, Ghost::Mirror);
            let t = grid.sample_u(u, x, y + grid.dy, Ghost::Mirror);
            *o = c + ax * (l - 2.0 * c + r) + ay * (d - 2.0 * c + t) + dt * force[0];
        }
    });
    let py = grid.periodic_y();
    out_v.par_chunks_mut(nx).enumerate().for_each(|(j, row)| {
        if grid.v_face_on_wall(j) {
            row.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        let y = j as f64 * grid.dy;
        for (i, o) in row.iter_mut().enumerate() {
            let c = v[j * nx + i];
            let (d, t) = if py {
                (v[((j + ny - 1) % ny) * nx + i], v[((j + 1) % ny) * nx + i])
            } else {
                (v[(j - 1) * nx + i], v[(j + 1) * nx + i])
            };
            let x = (i as f64 + 0.5) * grid.dx;
            let l = grid.sample_v(v, x - grid.dx, y, Ghost::Mirror);
            let r = grid.sample_v(v, x + grid.dx, y, Ghost::Mirror);
            *o = c + ax * (l - 2.0 * c + r) + ay * (d - 2.0 * c + t) + dt * force[1];
        }
    });
}
