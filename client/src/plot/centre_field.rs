//! Cell-centred fields as a run directory stores them (`fields.json`: row-major,
//! `value[j * nx + i]` at `(x0 + (i + 1/2) dx, y0 + (j + 1/2) dy)`, solid cells NaN): the grid
//! geometry, bilinear sampling between centres, and vorticity by finite differences.
//!
//! Owns: client-side derived quantities for plots. Must not depend on plotting or I/O.

/// Geometry of a cell-centred field (lengths in the scene's unit L).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CentreGrid {
    pub nx: usize,
    pub ny: usize,
    pub x0: f64,
    pub y0: f64,
    pub dx: f64,
    pub dy: f64,
}

impl CentreGrid {
    /// Domain width and height, L.
    pub fn size(&self) -> (f64, f64) {
        (self.nx as f64 * self.dx, self.ny as f64 * self.dy)
    }

    /// Centre of cell (i, j).
    pub fn centre(&self, i: usize, j: usize) -> (f64, f64) {
        (
            self.x0 + (i as f64 + 0.5) * self.dx,
            self.y0 + (j as f64 + 0.5) * self.dy,
        )
    }

    /// Bilinear interpolation of `f` at (x, y) between the four surrounding cell centres; within
    /// half a cell of the domain edge the nearest row/column of centres is used (constant
    /// extrapolation). `None` outside the domain or when a centre used is NaN (a solid cell).
    pub fn sample(&self, f: &[f64], x: f64, y: f64) -> Option<f64> {
        let (w, h) = self.size();
        let (rx, ry) = (x - self.x0, y - self.y0);
        if !(rx >= 0.0 && rx <= w && ry >= 0.0 && ry <= h) {
            return None;
        }
        fn axis(r: f64, h: f64, n: usize) -> (usize, usize, f64) {
            let s = (r / h - 0.5).clamp(0.0, (n - 1) as f64);
            let i0 = (s.floor() as usize).min(n.saturating_sub(2));
            let i1 = (i0 + 1).min(n - 1);
            (i0, i1, s - i0 as f64)
        }
        let (i0, i1, tx) = axis(rx, self.dx, self.nx);
        let (j0, j1, ty) = axis(ry, self.dy, self.ny);
        let at = |i: usize, j: usize| f.get(j * self.nx + i).copied().unwrap_or(f64::NAN);
        let a0 = at(i0, j0) * (1.0 - tx) + at(i1, j0) * tx;
        let a1 = at(i0, j1) * (1.0 - tx) + at(i1, j1) * tx;
        let v = a0 * (1.0 - ty) + a1 * ty;
        v.is_finite().then_some(v)
    }
}

/// d f / d(axis) at cell `c` with neighbours `lo`, `hi` (indices, None beyond the domain):
/// central where both neighbours are fluid, one-sided where only one is, NaN where neither.
fn derivative(f: &[f64], c: usize, lo: Option<usize>, hi: Option<usize>, h: f64) -> f64 {
    let fc = f[c];
    let get = |k: Option<usize>| k.map(|k| f[k]).filter(|v| v.is_finite());
    match (get(lo), get(hi)) {
        (Some(a), Some(b)) => (b - a) / (2.0 * h),
        (None, Some(b)) => (b - fc) / h,
        (Some(a), None) => (fc - a) / h,
        (None, None) => f64::NAN,
    }
}

/// Vorticity omega = dv/dx - du/dy (1/T) at the cell centres from the cell-centred velocity:
/// second-order central differences inside, first-order one-sided differences at the domain
/// edge and next to solid (NaN) cells, NaN in solid cells and where a direction has no fluid
/// neighbour. Exact (to rounding) for velocity fields linear in x and y.
///
/// Used when a run directory's `fields.json` has no `vorticity` (the core's own vorticity,
/// formed at cell corners with the wall ghost values, is preferred when present).
pub fn vorticity(g: &CentreGrid, u: &[f64], v: &[f64]) -> Vec<f64> {
    let (nx, ny) = (g.nx, g.ny);
    let mut w = vec![f64::NAN; nx * ny];
    if u.len() != nx * ny || v.len() != nx * ny {
        return w;
    }
    for j in 0..ny {
        for i in 0..nx {
            let c = j * nx + i;
            if !(u[c].is_finite() && v[c].is_finite()) {
                continue;
            }
            let left = (i > 0).then(|| c - 1);
            let right = (i + 1 < nx).then_some(c + 1);
            let down = (j > 0).then(|| c - nx);
            let up = (j + 1 < ny).then_some(c + nx);
            w[c] = derivative(v, c, left, right, g.dx) - derivative(u, c, down, up, g.dy);
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> CentreGrid {
        CentreGrid {
            nx: 16,
            ny: 12,
            x0: 0.0,
            y0: 0.0,
            dx: 1.0 / 16.0,
            dy: 0.75 / 12.0,
        }
    }

    /// u, v from a function of the cell centre.
    fn field(g: &CentreGrid, f: impl Fn(f64, f64) -> (f64, f64)) -> (Vec<f64>, Vec<f64>) {
        let mut u = Vec::new();
        let mut v = Vec::new();
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (x, y) = g.centre(i, j);
                let (a, b) = f(x, y);
                u.push(a);
                v.push(b);
            }
        }
        (u, v)
    }

    #[test]
    fn solid_body_rotation_has_vorticity_two_everywhere() {
        let g = grid();
        // u = -(y - yc), v = x - xc: omega = 2 in every cell, edges included
        let (u, v) = field(&g, |x, y| (-(y - 0.4), x - 0.5));
        let w = vorticity(&g, &u, &v);
        assert_eq!(w.len(), g.nx * g.ny);
        for (k, wk) in w.iter().enumerate() {
            assert!((wk - 2.0).abs() < 1e-12, "cell {k}: omega = {wk}");
        }
    }

    #[test]
    fn linear_shear_and_solids() {
        let g = grid();
        // u = 3 y, v = -x / 2: omega = -1/2 - 3 = -3.5
        let (mut u, mut v) = field(&g, |x, y| (3.0 * y, -0.5 * x));
        // a solid block in the middle: its cells are NaN, the fluid around it stays exact
        for j in 4..7 {
            for i in 5..9 {
                u[j * g.nx + i] = f64::NAN;
                v[j * g.nx + i] = f64::NAN;
            }
        }
        let w = vorticity(&g, &u, &v);
        for j in 0..g.ny {
            for i in 0..g.nx {
                let c = j * g.nx + i;
                if u[c].is_nan() {
                    assert!(w[c].is_nan());
                } else {
                    assert!((w[c] + 3.5).abs() < 1e-12, "({i}, {j}): {}", w[c]);
                }
            }
        }
    }

    #[test]
    fn bilinear_sampling_is_exact_for_linear_fields_and_none_outside() {
        let g = grid();
        let (u, _) = field(&g, |x, y| (2.0 * x - y + 0.25, 0.0));
        for &(x, y) in &[(0.2f64, 0.3f64), (0.5, 0.5), (0.9, 0.1), (0.04, 0.7)] {
            let (cx, cy) = (
                x.clamp(g.dx / 2.0, 1.0 - g.dx / 2.0),
                y.clamp(g.dy / 2.0, 0.75 - g.dy / 2.0),
            );
            let s = g.sample(&u, x, y).expect("inside");
            assert!(
                (s - (2.0 * cx - cy + 0.25)).abs() < 1e-12,
                "({x}, {y}): {s}"
            );
        }
        assert!(g.sample(&u, -0.01, 0.5).is_none());
        assert!(g.sample(&u, 0.5, 0.76).is_none());
        let mut holed = u.clone();
        holed[5 * g.nx + 8] = f64::NAN;
        let (x, y) = g.centre(8, 5);
        assert!(g.sample(&holed, x + 0.01, y).is_none());
    }
}
