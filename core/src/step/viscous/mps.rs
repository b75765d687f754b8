//! The seed's MPS viscous step on the particles (seed eq. 1):
//!
//! `u*_i = u_i + dt nu (2 d / (lambda n0)) sum_j (u_j - u_i) w(r_ij) + dt f`, `w(r) = re / r - 1`
//! for `r < re`, with `d = 2`, `re = 2.1 l0`, and `n0`, `lambda = sum r^2 w / sum w` from the
//! initial lattice (spacing `l0 = h / k`).
//!
//! What the prototype measured as necessary (docs/derivations/prototype-findings.md §3, §5 step 6),
//! all done here:
//! - a weight floor: `w` is evaluated at `max(r, 0.5 l0)` (without it runs blew up in ~100 steps);
//! - mirror-ghost wall particles: 3 lattice layers outside every wall whose velocity is
//!   `2 U_wall - u_g(mirror point)` from the previous grid field (corner blocks take part with
//!   the mirror value of the nearer wall);
//! - density control: the per-cell cap of particle management;
//! - `nu dt / l0^2 <= 0.25` (half of [`stable_dt`]).
//!
//! The neighbour search uses the cell list (cells of the MAC grid, particles sorted by cell).

use crate::grid::{Ghost, MacGrid, SideKind};
use crate::particles::Particles;
use crate::scene::Side;
use rayon::prelude::*;

/// Kernel radius in units of l0.
pub const RE_OVER_L0: f64 = 2.1;
/// Weight floor in units of l0.
pub const R_MIN_OVER_L0: f64 = 0.5;
/// Wall layers.
pub const LAYERS: usize = 3;

/// MPS kernel constants from the initial lattice.
#[derive(Debug, Clone, Copy)]
pub struct MpsConstants {
    /// Lattice spacing, L.
    pub l0: f64,
    /// Kernel radius `RE_OVER_L0 l0`, L.
    pub re: f64,
    /// Particle number density n0 of an interior lattice particle.
    pub n0: f64,
    /// Laplacian constant `sum r^2 w / n0`, L^2.
    pub lambda: f64,
}

fn weight(r: f64, re: f64, rmin: f64) -> f64 {
    if r >= re { 0.0 } else { re / r.max(rmin) - 1.0 }
}

impl MpsConstants {
    /// n0 and lambda of an interior particle of the square lattice with spacing `l0`.
    pub fn new(l0: f64) -> MpsConstants {
        let re = RE_OVER_L0 * l0;
        let rmin = R_MIN_OVER_L0 * l0;
        let (mut n0, mut r2w) = (0.0, 0.0);
        let m = (RE_OVER_L0.ceil()) as i32;
        for a in -m..=m {
            for b in -m..=m {
                if a == 0 && b == 0 {
                    continue;
                }
                let r = l0 * ((a * a + b * b) as f64).sqrt();
                let w = weight(r, re, rmin);
                n0 += w;
                r2w += r * r * w;
            }
        }
        MpsConstants {
            l0,
            re,
            n0,
            lambda: r2w / n0,
        }
    }
}

/// Explicit stability limit of the MPS operator on the initial lattice, `0.5 l0^2 / nu`
/// (measured spectral radius 3.887 / l0^2 for re = 2.1 l0: limit 0.515 l0^2 / nu), T. The
/// adaptive step takes half of it, the prototype's budget (P §2.5, §5 step 6) `nu dt / l0^2 <=
/// 0.25`.
pub fn stable_dt(l0: f64, nu: f64) -> f64 {
    if nu <= 0.0 {
        f64::INFINITY
    } else {
        0.5 * l0 * l0 / nu
    }
}

/// Apply the MPS viscous step (and the body force) to the particle velocities in place.
/// `grid_u`, `grid_v` = the previous grid field (for the mirror-ghost wall particles);
/// `out_u`, `out_v` are scratch buffers.
#[allow(clippy::too_many_arguments)]
pub fn step(
    grid: &MacGrid,
    parts: &mut Particles,
    c: &MpsConstants,
    grid_u: &[f64],
    grid_v: &[f64],
    nu: f64,
    force: [f64; 2],
    dt: f64,
    out_u: &mut Vec<f64>,
    out_v: &mut Vec<f64>,
) {
    let n = parts.len();
    out_u.resize(n, 0.0);
    out_v.resize(n, 0.0);
    let coef = nu * dt * 2.0 * 2.0 / (c.lambda * c.n0);
    let rmin = R_MIN_OVER_L0 * c.l0;
    let re2 = c.re * c.re;
    let reach = (c.re / grid.dx.min(grid.dy)).ceil() as isize;
    let (nx, ny) = (grid.nx as isize, grid.ny as isize);
    let (w, h) = (grid.width, grid.height);
    let (px, py) = (grid.periodic_x(), grid.periodic_y());
    let walls = [Side::Left, Side::Right, Side::Bottom, Side::Top];
    let wall_kind = |s: Side| match s {
        Side::Left => grid.left,
        Side::Right => grid.right,
        Side::Bottom => grid.bottom,
        Side::Top => grid.top,
    };
    // ghost velocities 2 U_wall - u_g(mirror point), per side, layer and lattice index
    let ghost_range = |side: Side| -> (isize, isize) {
        let len = match side {
            Side::Left | Side::Right => h,
            Side::Bottom | Side::Top => w,
        };
        let na = (len / c.l0).round() as isize;
        match side {
            Side::Left | Side::Right => (0, na - 1),
            Side::Bottom | Side::Top => (-(LAYERS as isize) - 3, na + LAYERS as isize + 2),
        }
    };
    let ghosts: Vec<(isize, isize, Vec<[f64; 2]>)> = walls
        .iter()
        .map(|&side| {
            let (amin, amax) = ghost_range(side);
            let SideKind::Wall { tangential } = wall_kind(side) else {
                return (amin, amax, Vec::new());
            };
            let (uw, vw) = match side {
                Side::Left | Side::Right => (0.0, tangential),
                Side::Bottom | Side::Top => (tangential, 0.0),
            };
            let mut vals = Vec::with_capacity(LAYERS * (amax - amin + 1) as usize);
            for m in 1..=LAYERS {
                let depth = (m as f64 - 0.5) * c.l0;
                for a in amin..=amax {
                    let t = (a as f64 + 0.5) * c.l0;
                    let (mx, my) = match side {
                        Side::Left => (depth, t),
                        Side::Right => (w - depth, t),
                        Side::Bottom => (t, depth),
                        Side::Top => (t, h - depth),
                    };
                    let (mxc, myc) = (mx.clamp(0.0, w), my.clamp(0.0, h));
                    let gu = grid.sample_u(grid_u, mxc, myc, Ghost::Mirror);
                    let gv = grid.sample_v(grid_v, mxc, myc, Ghost::Mirror);
                    vals.push([2.0 * uw - gu, 2.0 * vw - gv]);
                }
            }
            (amin, amax, vals)
        })
        .collect();
    let parts_ref = &*parts;
    (out_u.par_iter_mut(), out_v.par_iter_mut())
        .into_par_iter()
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, (ou, ov))| {
            let (xi, yi, ui, vi) = (
                parts_ref.x[i],
                parts_ref.y[i],
                parts_ref.u[i],
                parts_ref.v[i],
            );
            let ci = ((xi / grid.dx).floor() as isize).clamp(0, nx - 1);
            let cj = ((yi / grid.dy).floor() as isize).clamp(0, ny - 1);
            let (mut su, mut sv) = (0.0, 0.0);
            for dj in -reach..=reach {
                let mut jj = cj + dj;
                let mut sy = 0.0;
                if jj < 0 || jj >= ny {
                    if !py {
                        continue;
                    }
                    sy = if jj < 0 { -h } else { h };
                    jj = jj.rem_euclid(ny);
                }
                for di in -reach..=reach {
                    let mut ii = ci + di;
                    let mut sx = 0.0;
                    if ii < 0 || ii >= nx {
                        if !px {
                            continue;
                        }
                        sx = if ii < 0 { -w } else { w };
                        ii = ii.rem_euclid(nx);
                    }
                    for j in parts_ref.in_cell((jj * nx + ii) as usize) {
                        if j == i {
                            continue;
                        }
                        let (ddx, ddy) = (parts_ref.x[j] + sx - xi, parts_ref.y[j] + sy - yi);
                        let r2 = ddx * ddx + ddy * ddy;
                        if r2 < re2 {
                            let wgt = c.re / r2.sqrt().max(rmin) - 1.0;
                            su += (parts_ref.u[j] - ui) * wgt;
                            sv += (parts_ref.v[j] - vi) * wgt;
                        }
                    }
                }
            }
            // mirror-ghost wall particles: lattice layers outside each wall within re
            for (k, &side) in walls.iter().enumerate() {
                let (amin, amax, vals) = &ghosts[k];
                if vals.is_empty() {
                    continue;
                }
                let dist = match side {
                    Side::Left => xi,
                    Side::Right => w - xi,
                    Side::Bottom => yi,
                    Side::Top => h - yi,
                };
                if dist >= c.re {
                    continue;
                }
                let s = match side {
                    Side::Left | Side::Right => yi,
                    Side::Bottom | Side::Top => xi,
                };
                let a0 = ((((s - c.re) / c.l0) - 0.5).floor() as isize).max(*amin);
                let a1 = ((((s + c.re) / c.l0) - 0.5).ceil() as isize).min(*amax);
                let stride = (amax - amin + 1) as usize;
                for m in 1..=LAYERS {
                    let depth = (m as f64 - 0.5) * c.l0;
                    for a in a0..=a1 {
                        let t = (a as f64 + 0.5) * c.l0;
                        let (gx, gy) = match side {
                            Side::Left => (-depth, t),
                            Side::Right => (w + depth, t),
                            Side::Bottom => (t, -depth),
                            Side::Top => (t, h + depth),
                        };
                        let wgt = weight((gx - xi).hypot(gy - yi), c.re, rmin);
                        if wgt <= 0.0 {
                            continue;
                        }
                        let g = vals[(m - 1) * stride + (a - amin) as usize];
                        su += (g[0] - ui) * wgt;
                        sv += (g[1] - vi) * wgt;
                    }
                }
            }
            *ou = ui + coef * su + dt * force[0];
            *ov = vi + coef * sv + dt * force[1];
        });
    std::mem::swap(&mut parts.u, out_u);
    std::mem::swap(&mut parts.v, out_v);
}

/// The `mps` scheme: the particle phase with its kernel constants and scratch; the grid phase
/// passes the transferred field on.
#[derive(Debug, Clone)]
pub struct Mps {
    c: MpsConstants,
    out_u: Vec<f64>,
    out_v: Vec<f64>,
}

impl Mps {
    /// The scheme for initial particle spacing `l0`, L.
    pub fn new(l0: f64) -> Mps {
        Mps {
            c: MpsConstants::new(l0),
            out_u: Vec::new(),
            out_v: Vec::new(),
        }
    }
}

impl super::ViscousStep for Mps {
    fn scheme(&self) -> crate::scene::ViscousScheme {
        crate::scene::ViscousScheme::Mps
    }

    fn stable_dt(&self, _grid: &MacGrid, nu: f64) -> f64 {
        stable_dt(self.c.l0, nu)
    }

    fn particles(
        &mut self,
        grid: &MacGrid,
        parts: &mut Particles,
        grid_u: &[f64],
        grid_v: &[f64],
        nu: f64,
        force: [f64; 2],
        dt: f64,
    ) {
        step(
            grid,
            parts,
            &self.c,
            grid_u,
            grid_v,
            nu,
            force,
            dt,
            &mut self.out_u,
            &mut self.out_v,
        );
    }

    fn grid(&mut self, _grid: &MacGrid, io: super::GridInput<'_>) -> Result<(), String> {
        io.out_u.copy_from_slice(io.u);
        io.out_v.copy_from_slice(io.v);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lattice_constants_are_positive_and_laplacian_is_exact_for_quadratics() {
        let c = MpsConstants::new(0.1);
        assert!(c.n0 > 0.0 && c.lambda > 0.0);
        // (2d / (lambda n0)) sum (f_j - f_i) w on the lattice equals lap f = 4 for f = x^2 + y^2
        let rmin = R_MIN_OVER_L0 * c.l0;
        let mut s = 0.0;
        for a in -3i32..=3 {
            for b in -3i32..=3 {
                if a == 0 && b == 0 {
                    continue;
                }
                let (x, y) = (a as f64 * c.l0, b as f64 * c.l0);
                s += (x * x + y * y) * weight(x.hypot(y), c.re, rmin);
            }
        }
        let lap = 4.0 / (c.lambda * c.n0) * s;
        assert!((lap - 4.0).abs() < 1e-12, "{lap}");
    }
}
