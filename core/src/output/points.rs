//! Point values of the cell-centred fields next to the solids.
//!
//! A point farther than `1.5 h` from every solid (h the larger cell side) is sampled
//! bilinearly. A point closer is evaluated at itself when it lies in the fluid, at its nearest
//! surface point `x_s` when it lies on or inside a solid (distance `d = 0`), by one of two
//! rules:
//!
//! - **pressure next to cut-cell solids** (`solids_method: cut`): the least-squares quadratic
//!   through the pressures of the non-solid cells whose centres lie within [`FIT_RADIUS`] `h`
//!   of the evaluation point. Every cell with fluid, cut cells whose centre lies inside the
//!   solid included, holds a pressure unknown of the weighted projection (its value extends the
//!   fluid pressure smoothly across the wall), so the fit interpolates rather than
//!   extrapolates. Measured on the manufactured projection at a circle
//!   (`core/tests/cut_cells.rs::the_surface_pressure_of_the_cut_projection`, n = 32 ... 256):
//!   max error on the surface 1.3e-4 ... 2.2e-6, against 6.4e-3 ... 9.0e-5 for the linear
//!   extrapolation below (second order both, a 40x smaller constant). Where the fit has too few
//!   cells, the extrapolation;
//! - **everything else** (velocities; the staircase, whose solid cells hold nothing): linear
//!   extrapolation along the outward normal n of `x_s` from two samples in the fluid,
//!   `a = 1.5 h`: `f = f(x_s + a n) + (d - a) / a [f(x_s + 2 a n) - f(x_s + a n)]`. Both
//!   bilinear stencils then hold fluid cells only (each of their cell centres is within
//!   `sqrt(2) h < a` of the sample point, so at a positive distance from the surface), and the
//!   value is exact for a field linear along the normal.
//!
//! This is how the DFG pressure difference, whose points lie on the cylinder, is measured.
//!
//! Owns: these sampling rules. Must not depend on the step or the run controller.

use crate::geometry::shape::Union;
use crate::grid::MacGrid;
use crate::output::fields::{CentreSampler, FieldSet};

/// Radius of the pressure fit next to cut-cell solids, in cells (`h`): about 20 cell centres
/// in the disc, half of them or more with a pressure unknown next to a convex wall, for the 6
/// coefficients of the quadratic. Measured on the manufactured projection: 2 h leaves points
/// with too few cells, 2.5 h and 3 h give the same errors (1.3e-4 / 2.2e-4 at n = 32, 2.2e-6 /
/// 1.6e-6 at n = 256).
pub const FIT_RADIUS: f64 = 2.5;

/// Field `name` of `fs` at `x` (L) by the rules of this module.
pub fn sample_near_solids(
    grid: &MacGrid,
    fs: &FieldSet,
    solids: &Union,
    name: &str,
    x: [f64; 2],
) -> f64 {
    let sampler = CentreSampler::new(grid, fs);
    let h = grid.dx.max(grid.dy);
    let a = 1.5 * h;
    if solids.shapes.is_empty() || solids.distance(x) > a {
        return sampler.sample(name, x[0], x[1]);
    }
    let xs = solids.project(x);
    let d = solids.distance(x).max(0.0);
    if name == "p" && grid.cut.is_some() {
        let at = if d > 0.0 { x } else { xs };
        if let Some(p) = local_fit(grid, &fs.p, at, FIT_RADIUS * h) {
            return p;
        }
    }
    let n = solids.normal(xs);
    let at = |s: f64| sampler.sample(name, xs[0] + s * n[0], xs[1] + s * n[1]);
    let (f1, f2) = (at(a), at(2.0 * a));
    f1 + (d - a) / a * (f2 - f1)
}

/// The least-squares quadratic `c_0 + c_1 X + c_2 Y + c_3 X^2 + c_4 X Y + c_5 Y^2` (X, Y the
/// offsets from `x` in cells) through the values `f` of the non-solid cells whose centres lie
/// within `radius` (L) of `x`, evaluated at `x` (`c_0`); `None` with fewer than 8 such cells
/// (6 coefficients and a margin against a degenerate pattern) or a singular fit.
fn local_fit(grid: &MacGrid, f: &[f64], x: [f64; 2], radius: f64) -> Option<f64> {
    use nalgebra::{DMatrix, DVector};
    let (dx, dy) = (grid.dx, grid.dy);
    let scale = dx.max(dy);
    let range = |s: f64, d: f64, n: usize| {
        let lo = ((s - radius) / d - 0.5).floor().max(0.0) as usize;
        let hi = (((s + radius) / d - 0.5).ceil().max(0.0) as usize).min(n - 1);
        lo..=hi
    };
    let mut rows: Vec<[f64; 6]> = Vec::new();
    let mut vals = Vec::new();
    for j in range(x[1], dy, grid.ny) {
        for i in range(x[0], dx, grid.nx) {
            let c = j * grid.nx + i;
            let (ox, oy) = ((i as f64 + 0.5) * dx - x[0], (j as f64 + 0.5) * dy - x[1]);
            if grid.solid[c] || !f[c].is_finite() || ox.hypot(oy) > radius {
                continue;
            }
            let (sx, sy) = (ox / scale, oy / scale);
            rows.push([1.0, sx, sy, sx * sx, sx * sy, sy * sy]);
            vals.push(f[c]);
        }
    }
    if rows.len() < 8 {
        return None;
    }
    let a = DMatrix::from_fn(rows.len(), 6, |r, k| rows[r][k]);
    let b = DVector::from_vec(vals);
    let c = (a.transpose() * &a).cholesky()?.solve(&(a.transpose() * b));
    c[0].is_finite().then_some(c[0])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shape::{Circle, Shape};
    use crate::grid::MacGrid;
    use crate::output::fields::cell_centred;
    use crate::scene::{Scene, Solid};

    #[test]
    fn a_linear_field_is_recovered_on_the_surface_and_inside() {
        let mut s = Scene::default();
        s.grid.nx = 40;
        s.grid.ny = 40;
        let c = Shape::Circle(Circle {
            centre: [0.5, 0.45],
            radius: 0.15,
        });
        s.solids = vec![Solid::new(c.clone())];
        let g = MacGrid::from_scene(&s).unwrap();
        let p: Vec<f64> = (0..g.n_cells())
            .map(|k| {
                let (x, y) = (
                    ((k % g.nx) as f64 + 0.5) * g.dx,
                    ((k / g.nx) as f64 + 0.5) * g.dy,
                );
                2.0 - 3.0 * x + 0.5 * y
            })
            .collect();
        let fs = cell_centred(&g, &vec![0.0; g.n_u()], &vec![0.0; g.n_v()], &p);
        let u = Union::new(vec![c]);
        // on the surface (front and back points, as the DFG dp), just outside, and inside
        for (x, want) in [
            ([0.35, 0.45], [0.35, 0.45]),
            ([0.65, 0.45], [0.65, 0.45]),
            ([0.5, 0.61], [0.5, 0.61]),
            ([0.5, 0.5], [0.5, 0.6]),
        ] {
            let got = sample_near_solids(&g, &fs, &u, "p", x);
            let exact = 2.0 - 3.0 * want[0] + 0.5 * want[1];
            assert!((got - exact).abs() < 1e-12, "{x:?}: {got} vs {exact}");
        }
    }
}
