//! The pressure-split impulse bookkeeping: the impulse `tau (f - grad p / rho)` of the current
//! (old) pressure and the body force on the active faces, and under the `midpoint` split the
//! half impulse the particles carry (see [`crate::scene::PressureSplit`]).

use crate::grid::{Ghost, MacGrid};
use crate::step::pressure::solver::subtract_gradient;

/// Add `tau (f - grad p / rho)` (the pressure `p` of the fluid cells, `force` per unit mass)
/// to the active faces of `u`, `v`.
pub fn add_old(
    grid: &MacGrid,
    p: &[f64],
    tau: f64,
    rho: f64,
    force: [f64; 2],
    u: &mut [f64],
    v: &mut [f64],
) {
    subtract_gradient(grid, u, v, |c| (!grid.solid[c]).then(|| p[c]), tau / rho);
    add_active(grid, [tau * force[0], tau * force[1]], u, v);
}

/// Pressure split `midpoint`, after the projection: `u`, `v` become the half impulse the
/// particles will carry, `dt (f - grad p / rho) / 2` with the total pressure (with the body
/// force, so that a pressure balancing it, e.g. hydrostatic, moves nothing); odd ghosts in
/// solids.
pub fn half(
    grid: &MacGrid,
    p: &[f64],
    dt: f64,
    rho: f64,
    force: [f64; 2],
    u: &mut [f64],
    v: &mut [f64],
) {
    u.iter_mut().for_each(|q| *q = 0.0);
    v.iter_mut().for_each(|q| *q = 0.0);
    add_old(grid, p, 0.5 * dt, rho, force, u, v);
    grid.fill_ghosts(u, v, Ghost::Odd);
}

/// Add the constant `a` to every active face (the faces a body force acts on).
fn add_active(grid: &MacGrid, a: [f64; 2], u: &mut [f64], v: &mut [f64]) {
    if a[0] != 0.0 {
        for (k, x) in u.iter_mut().enumerate() {
            if grid.u_active(k) {
                *x += a[0];
            }
        }
    }
    if a[1] != 0.0 {
        for (k, x) in v.iter_mut().enumerate() {
            if grid.v_active(k) {
                *x += a[1];
            }
        }
    }
}
