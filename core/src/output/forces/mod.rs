//! Forces of the flow on the solids (drag along x, lift along y), per solid, and their
//! coefficients `c = 2 F / (rho U^2 L)`.
//!
//! Which integral ([`forces`]): on a staircase the surface integral over the blocked cells'
//! faces ([`staircase_forces`]); in `cut` mode the volume form of John (2004)
//! ([`volume`]), with the surface integral over the cut segments ([`cut_forces`]) for a solid
//! too close to another or to the domain's sides for the volume form's ring.
//!
//! Staircase faces ([`crate::grid::WallFace`]): `F = sum_faces L_f (-p_f n + mu (du_t/dn) t)`,
//! n the unit normal out of the solid into the fluid, t the face's tangent. On each face:
//! - `p_f` is the cell pressure extrapolated linearly along the normal to the face,
//!   `1.5 p_1 - 0.5 p_2` (cells 1 and 2 the first two fluid cells; `p_1` when cell 2 is not
//!   fluid): exact for a linear pressure field, so a body in a uniform pressure gradient gets
//!   `-grad p` times its staircase area;
//! - `du_t/dn = u_t,1 / (h / 2)`: the tangential velocity at the fluid cell centre over its
//!   distance to the face. This is the wall flux of the viscous step itself (its no-slip
//!   mirror ghost `-u_t,1` at distance h), so the viscous force is the momentum the step takes
//!   from the fluid at the wall: in a steady channel the wall forces balance the body force on
//!   the fluid exactly. It is first order (the staircase body is not the true body).
//!
//! Why the volume form in `cut` mode: the surface integral needs u and p within a few cells
//! of the wall, where the cut cells' fields are least accurate (on DFG 2D-1 it converged
//! slowly, -6.86 % / -4.72 % / -2.18 % at 10 / 20 / 40 cells per D, where the volume form
//! gives +2.08 % / +0.36 % / -0.105 %: docs/cylinder.md); the volume form needs only point
//! values of u and p in a ring away from the wall and the rate of the momentum inside it. On
//! a staircase the surface form is kept: it is the viscous step's own wall flux (exact in a
//! channel).
//!
//! Owns: the force integration. Must not depend on the step or the run controller.

use crate::grid::MacGrid;

pub mod volume;

/// Cell-centred velocity `[u, v]` of cell `c` from the face fields (the mean of its two
/// faces per component, as [`crate::output::fields::cell_centred`] computes it), L/T.
pub fn centre_velocity(grid: &MacGrid, u: &[f64], v: &[f64], c: usize) -> [f64; 2] {
    let (nx, ny) = (grid.nx, grid.ny);
    let (i, j) = (c % nx, c / nx);
    let ip = if grid.periodic_x() {
        (i + 1) % nx
    } else {
        i + 1
    };
    let jp = if grid.periodic_y() {
        (j + 1) % ny
    } else {
        j + 1
    };
    [
        0.5 * (u[j * grid.nux + i] + u[j * grid.nux + ip]),
        0.5 * (v[j * nx + i] + v[jp * nx + i]),
    ]
}

/// Force of the fluid on each solid, `[F_x, F_y]` per solid in scene order, M L/T^2 per unit
/// depth, from cell-centred values: `centre(c) = [u, v, p]` of fluid cell `c` (L/T, L/T,
/// M/(L T^2)); `mu` the dynamic viscosity, M/T. Solids that block no cell get `[0, 0]`.
pub fn staircase_forces(
    grid: &MacGrid,
    mu: f64,
    centre: impl Fn(usize) -> [f64; 3],
) -> Vec<[f64; 2]> {
    let mut f = vec![[0.0; 2]; grid.n_solids];
    for w in &grid.surface {
        let [u1, v1, p1] = centre(w.fluid);
        let p = match w.beyond {
            Some(c2) => 1.5 * p1 - 0.5 * centre(c2)[2],
            None => p1,
        };
        // tangential velocity (the solid is at rest) over the distance to the face
        let shear = if w.normal[0] != 0.0 {
            [0.0, mu * v1 / (0.5 * grid.dx)]
        } else {
            [mu * u1 / (0.5 * grid.dy), 0.0]
        };
        f[w.solid][0] += w.length * (-p * w.normal[0] + shear[0]);
        f[w.solid][1] += w.length * (-p * w.normal[1] + shear[1]);
    }
    f
}

/// Bilinear interpolation of the cell-centred values `centre` at `x` (L) over the non-solid
/// cells of the 2 x 2 block around it (renormalised when some are solid).
fn sample_centres(grid: &MacGrid, centre: &impl Fn(usize) -> [f64; 3], x: [f64; 2]) -> [f64; 3] {
    let (fx, fy) = (x[0] / grid.dx - 0.5, x[1] / grid.dy - 0.5);
    let i0 = (crate::grid::floor(fx).max(0.0) as usize).min(grid.nx - 2);
    let j0 = (crate::grid::floor(fy).max(0.0) as usize).min(grid.ny - 2);
    let (tx, ty) = (
        (fx - i0 as f64).clamp(0.0, 1.0),
        (fy - j0 as f64).clamp(0.0, 1.0),
    );
    let mut acc = [0.0; 3];
    let mut wsum = 0.0;
    for (dj, wy) in [(0, 1.0 - ty), (1, ty)] {
        for (di, wx) in [(0, 1.0 - tx), (1, tx)] {
            let c = (j0 + dj) * grid.nx + i0 + di;
            let w = wx * wy;
            if grid.solid[c] || w == 0.0 {
                continue;
            }
            let val = centre(c);
            for (a, v) in acc.iter_mut().zip(val) {
                *a += w * v;
            }
            wsum += w;
        }
    }
    if wsum > 0.0 {
        acc.iter_mut().for_each(|a| *a /= wsum);
    }
    acc
}

/// `cut` mode: the surface integral over the cut segments (docs/design/cut-cells.md section 5),
/// `F = sum_s L_s [-p(x_s) n_s + mu (du/dn)(x_s)]`, with `x_s` the segment midpoint projected
/// onto the true surface and `n_s` the exact normal there. Along the normal, samples at
/// `a = 1.5 h` and `2 a` (bilinear in the cell-centred fields, all of whose cells then lie in
/// the fluid): `p(x_s) = 2 p_1 - p_2` (linear), `du/dn = (4 u_1 - u_2) / (2 a)` (the quadratic
/// through the resting wall and the two samples). At a no-slip wall with div u = 0,
/// `2 mu D n = mu du/dn`.
pub fn cut_forces(
    grid: &MacGrid,
    cut: &crate::grid::CutGeometry,
    mu: f64,
    centre: &impl Fn(usize) -> [f64; 3],
) -> Vec<[f64; 2]> {
    let mut f = vec![[0.0; 2]; grid.n_solids];
    let a = 1.5 * grid.dx.max(grid.dy);
    for seg in &cut.fractions.surface {
        let mid = [0.5 * (seg.a[0] + seg.b[0]), 0.5 * (seg.a[1] + seg.b[1])];
        let shape = &cut.solids.shapes[seg.solid];
        let (d, nm) = (shape.distance(mid), shape.normal(mid));
        let xs = [mid[0] - d * nm[0], mid[1] - d * nm[1]];
        let n = shape.normal(xs);
        let at = |s: f64| sample_centres(grid, centre, [xs[0] + s * n[0], xs[1] + s * n[1]]);
        let (s1, s2) = (at(a), at(2.0 * a));
        let p = 2.0 * s1[2] - s2[2];
        let dudn = [
            (4.0 * s1[0] - s2[0]) / (2.0 * a),
            (4.0 * s1[1] - s2[1]) / (2.0 * a),
        ];
        f[seg.solid][0] += seg.length * (-p * n[0] + mu * dudn[0]);
        f[seg.solid][1] += seg.length * (-p * n[1] + mu * dudn[1]);
    }
    f
}

/// Force of the fluid on each solid, `[F_x, F_y]` per solid in scene order (M L/T^2 per unit
/// depth), by the integral of the grid's kind (module docs), from the cell-centred
/// `centre(c) = [u, v, p]`; `rho` the density (M/L^2 per unit depth), `mu` the dynamic
/// viscosity, `body_force` the scene's (L/T^2). `rate` (per solid, M L/T^2): the volume
/// form's `d/dt int rho u phi` ([`volume::ForceWeights::momentum`] over the step); None leaves
/// it out (exact for a steady flow; the window-mean fields of result.json).
pub fn forces(
    grid: &MacGrid,
    weights: Option<&volume::ForceWeights>,
    rho: f64,
    mu: f64,
    body_force: [f64; 2],
    centre: &impl Fn(usize) -> [f64; 3],
    rate: Option<&[[f64; 2]]>,
) -> Vec<[f64; 2]> {
    let (Some(cut), Some(w)) = (&grid.cut, weights) else {
        return staircase_forces(grid, mu, centre);
    };
    let steady = w.steady_part(rho, mu, body_force, centre);
    let needs_surface = steady.iter().any(Option::is_none);
    let surface = needs_surface.then(|| cut_forces(grid, cut, mu, centre));
    steady
        .iter()
        .enumerate()
        .map(|(s, f)| match (f, &surface) {
            (Some(f), _) => {
                let r = rate.and_then(|r| r.get(s)).copied().unwrap_or([0.0; 2]);
                [f[0] - r[0], f[1] - r[1]]
            }
            (None, Some(surf)) => surf[s],
            (None, None) => [0.0; 2],
        })
        .collect()
}

/// [`forces`] of the face fields `(u, v)` and cell pressure `p` at the end of a step of `dt`
/// (T) that started from the faces `previous`: the rate term of the volume form is
/// `(M(u, v) - M(previous)) / dt`. `weights`: the grid's [`volume::ForceWeights`] in `cut`
/// mode (a function of the grid alone: built once per run).
pub fn forces_of_faces(
    grid: &MacGrid,
    weights: Option<&volume::ForceWeights>,
    rho: f64,
    mu: f64,
    body_force: [f64; 2],
    [u, v, p]: [&[f64]; 3],
    previous: Option<([&[f64]; 2], f64)>,
) -> Vec<[f64; 2]> {
    let centre = |c: usize| {
        let [a, b] = centre_velocity(grid, u, v, c);
        [a, b, p[c]]
    };
    let rate = match (weights, previous) {
        (Some(w), Some(([uo, vo], dt))) if dt > 0.0 => {
            let old = |c: usize| {
                let [a, b] = centre_velocity(grid, uo, vo, c);
                [a, b, 0.0]
            };
            let (m1, m0) = (w.momentum(rho, &centre), w.momentum(rho, &old));
            Some(
                m1.iter()
                    .zip(&m0)
                    .map(|(a, b)| [(a[0] - b[0]) / dt, (a[1] - b[1]) / dt])
                    .collect::<Vec<_>>(),
            )
        }
        _ => None,
    };
    forces(grid, weights, rho, mu, body_force, &centre, rate.as_deref())
}

/// The coefficient `2 F / (rho U^2 L)` of a force `F` (M L/T^2 per unit depth).
pub fn coefficient(force: f64, rho: f64, velocity: f64, length: f64) -> f64 {
    2.0 * force / (rho * velocity * velocity * length)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Boundary, Scene, Solid};

    /// A periodic channel 1 x 1.25 on 16 x 20 cells whose walls are two solid blocks (two
    /// rows each): fluid between y = 0.125 and y = 1.125.
    fn channel() -> (Scene, MacGrid) {
        let mut s = Scene::default();
        s.domain.height = 1.25;
        s.grid.nx = 16;
        s.grid.ny = 20;
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        s.solids = vec![
            Solid::rectangle(0.0, 0.0, 1.0, 0.125),
            Solid::rectangle(0.0, 1.125, 1.0, 1.25),
        ];
        let g = MacGrid::from_scene(&s).unwrap();
        (s, g)
    }

    #[test]
    fn couette_shear_and_uniform_pressure_are_exact() {
        // u = U (y - y0) / H above the lower block (at rest): wall shear mu U / H per length
        let (_, g) = channel();
        let (uw, h, mu) = (2.0, 1.0, 0.3);
        let mut u = vec![0.0; g.n_u()];
        for j in 0..g.ny {
            let y = (j as f64 + 0.5) * g.dy;
            for i in 0..g.nux {
                u[j * g.nux + i] = uw * (y - 0.125) / h;
            }
        }
        let v = vec![0.0; g.n_v()];
        let p = vec![0.7; g.n_cells()];
        let f = forces_of_faces(&g, None, 1.0, mu, [0.0; 2], [&u, &v, &p], None);
        // the channel is 1 long; the fluid drags the lower block along +x
        assert!((f[0][0] - mu * uw / h).abs() < 1e-12, "{f:?}");
        // a uniform pressure pushes the lower block down and the upper one up
        assert!((f[0][1] + 0.7).abs() < 1e-12, "{f:?}");
        assert!((f[1][1] - 0.7).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn a_block_in_a_pressure_gradient_feels_minus_grad_p_times_its_area() {
        let mut s = Scene::default();
        s.grid.nx = 20;
        s.grid.ny = 20;
        s.solids = vec![Solid::rectangle(0.3, 0.4, 0.55, 0.6)];
        let g = MacGrid::from_scene(&s).unwrap();
        let (gx, gy) = (3.0, -2.0);
        let p: Vec<f64> = (0..g.n_cells())
            .map(|c| {
                let (x, y) = (
                    ((c % g.nx) as f64 + 0.5) * g.dx,
                    ((c / g.nx) as f64 + 0.5) * g.dy,
                );
                1.0 + gx * x + gy * y
            })
            .collect();
        let (u, v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
        let f = forces_of_faces(&g, None, 1.0, 0.1, [0.0; 2], [&u, &v, &p], None);
        let area = 0.25 * 0.2; // 5 x 4 cells of 0.05
        assert!((f[0][0] + gx * area).abs() < 1e-12, "{f:?}");
        assert!((f[0][1] + gy * area).abs() < 1e-12, "{f:?}");
    }
}
