//! Explicit viscous step on the MAC grid: `u* = u + dt (nu lap_h u + f)`.
//!
//! 5-point Laplacian per active face ([`MacGrid::u_neighbours`]): beyond a wall the tangential
//! component uses the no-slip mirror ghost `2 U_wall - u` (the lid ghost of the cavity), inside a
//! solid `-u`, beyond an outflow the zero-gradient ghost `u`; fixed faces are Dirichlet values;
//! periodic sides wrap. Non-active faces are copied. Stable for
//! `dt <= 1 / (2 nu (1/dx^2 + 1/dy^2))` (= h^2 / (4 nu) on square cells).

use crate::grid::{MacGrid, Nb};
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
    let coef = [ax, ax, ay, ay];
    // (sum of a (nb - centre)) for the 5-point stencil with fixed values and ghosts
    let lap = |f: &[f64], c: f64, nbs: [Nb; 4]| -> f64 {
        nbs.iter()
            .zip(coef)
            .map(|(nb, a)| {
                let x = match *nb {
                    Nb::Face(k) => f[k],
                    Nb::Value(x) => x,
                    Nb::Ghost { sign, c: g } => sign * c + g,
                };
                a * (x - c)
            })
            .sum()
    };
    out_u
        .par_chunks_mut(grid.nux)
        .enumerate()
        .for_each(|(j, row)| {
            for (i, o) in row.iter_mut().enumerate() {
                let k = j * grid.nux + i;
                if !grid.u_active(k) {
                    *o = u[k];
                    continue;
                }
                *o = u[k] + lap(u, u[k], grid.u_neighbours(k)) + dt * force[0];
            }
        });
    out_v
        .par_chunks_mut(grid.nx)
        .enumerate()
        .for_each(|(j, row)| {
            for (i, o) in row.iter_mut().enumerate() {
                let k = j * grid.nx + i;
                if !grid.v_active(k) {
                    *o = v[k];
                    continue;
                }
                *o = v[k] + lap(v, v[k], grid.v_neighbours(k)) + dt * force[1];
            }
        });
}

/// The `grid` scheme: explicit, limited to [`stable_dt`].
#[derive(Debug, Clone, Copy, Default)]
pub struct Explicit;

impl super::ViscousStep for Explicit {
    fn scheme(&self) -> crate::scene::ViscousScheme {
        crate::scene::ViscousScheme::Grid
    }

    fn stable_dt(&self, grid: &MacGrid, nu: f64) -> f64 {
        stable_dt(grid, nu)
    }

    fn grid(&mut self, grid: &MacGrid, io: super::GridInput<'_>) -> Result<(), String> {
        step(grid, io.u, io.v, io.out_u, io.out_v, io.nu, io.force, io.dt);
        Ok(())
    }
}
