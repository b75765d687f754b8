//! Catmull-Rom (Keys a = -1/2 cubic convolution) interpolation on a periodic node grid.
//!
//! On the four nodes `-1, 0, 1, 2` around a point at local `t in [0, 1)` the weights are
//! `((-t^3 + 2 t^2 - t), (3 t^3 - 5 t^2 + 2), (-3 t^3 + 4 t^2 + t), (t^3 - t^2)) / 2`: C1 across
//! cells, exact for quadratics (value error O(h^3), gradient O(h^2)), and the tensor product of
//! the 1-D rule in 2-D. Depends on nothing.

/// The weights of nodes `-1, 0, 1, 2` at `t` and their derivatives d/dt.
#[inline]
pub fn weights(t: f64) -> ([f64; 4], [f64; 4]) {
    let (t2, t3) = (t * t, t * t * t);
    (
        [
            0.5 * (-t3 + 2.0 * t2 - t),
            0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
            0.5 * (-3.0 * t3 + 4.0 * t2 + t),
            0.5 * (t3 - t2),
        ],
        [
            0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
            0.5 * (9.0 * t2 - 10.0 * t),
            0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
            0.5 * (3.0 * t2 - 2.0 * t),
        ],
    )
}

/// A doubly periodic node grid: `nx x ny` values (row-major, `f[j * nx + i]`), node `(i, j)` at
/// `((i + ox) dx, (j + oy) dy)` (offsets in cells: a MAC u-grid has `(0, 1/2)`).
#[derive(Debug, Clone, Copy)]
pub struct PeriodicNodes<'a> {
    /// Node values.
    pub f: &'a [f64],
    /// Nodes per row and rows.
    pub n: [usize; 2],
    /// Node spacing, L.
    pub h: [f64; 2],
    /// Offset of node (0, 0) in cells.
    pub offset: [f64; 2],
}

impl PeriodicNodes<'_> {
    /// The stencil at `(x, y)`: first node indices (wrapped later) and local coordinates.
    #[inline]
    fn locate(&self, x: f64, y: f64) -> ([isize; 2], [f64; 2]) {
        let fx = x / self.h[0] - self.offset[0];
        let fy = y / self.h[1] - self.offset[1];
        let (i, j) = (fx.floor(), fy.floor());
        ([i as isize - 1, j as isize - 1], [fx - i, fy - j])
    }

    /// The wrapped column indices and row offsets of the 4 x 4 stencil from `(i0, j0)`.
    #[inline]
    fn stencil(&self, i0: isize, j0: isize) -> ([usize; 4], [usize; 4]) {
        let (nx, ny) = (self.n[0] as isize, self.n[1] as isize);
        let cols = [0, 1, 2, 3].map(|a| (i0 + a).rem_euclid(nx) as usize);
        let rows = [0, 1, 2, 3].map(|b| (j0 + b).rem_euclid(ny) as usize * self.n[0]);
        (cols, rows)
    }

    /// The interpolant at `(x, y)` (any position: the grid repeats).
    #[inline]
    pub fn value(&self, x: f64, y: f64) -> f64 {
        let ([i0, j0], [s, t]) = self.locate(x, y);
        let (wa, _) = weights(s);
        let (wb, _) = weights(t);
        let (cols, rows) = self.stencil(i0, j0);
        let mut r = 0.0;
        for (wb, row0) in wb.iter().zip(rows) {
            let line = &self.f[row0..row0 + self.n[0]];
            let row: f64 = wa.iter().zip(cols).map(|(wa, c)| wa * line[c]).sum();
            r += wb * row;
        }
        r
    }

    /// The gradient `[d/dx, d/dy]` of the interpolant at `(x, y)`, 1/L times the unit of `f`.
    #[inline]
    pub fn gradient(&self, x: f64, y: f64) -> [f64; 2] {
        let ([i0, j0], [s, t]) = self.locate(x, y);
        let (wa, da) = weights(s);
        let (wb, db) = weights(t);
        let (cols, rows) = self.stencil(i0, j0);
        let (mut gx, mut gy) = (0.0, 0.0);
        for b in 0..4 {
            let line = &self.f[rows[b]..rows[b] + self.n[0]];
            let (mut row, mut drow) = (0.0, 0.0);
            for a in 0..4 {
                let v = line[cols[a]];
                row += wa[a] * v;
                drow += da[a] * v;
            }
            gx += wb[b] * drow;
            gy += db[b] * row;
        }
        [gx / self.h[0], gy / self.h[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize, f: impl Fn(f64, f64) -> f64) -> Vec<f64> {
        let h = 1.0 / n as f64;
        (0..n * n)
            .map(|k| f((k % n) as f64 * h, ((k / n) as f64 + 0.5) * h))
            .collect()
    }

    /// The weights sum to one, reproduce t and t^2 (exact for quadratics), and their
    /// derivatives sum to zero.
    #[test]
    fn weights_reproduce_quadratics() {
        for k in 0..=10 {
            let t = k as f64 / 10.0;
            let (w, d) = weights(t);
            let nodes = [-1.0f64, 0.0, 1.0, 2.0];
            let m = |p: i32| -> f64 { w.iter().zip(&nodes).map(|(w, x)| w * x.powi(p)).sum() };
            assert!((m(0) - 1.0).abs() < 1e-14);
            assert!((m(1) - t).abs() < 1e-14);
            assert!((m(2) - t * t).abs() < 1e-14);
            let dm: f64 = d.iter().zip(&nodes).map(|(d, x)| d * x).sum();
            assert!(d.iter().sum::<f64>().abs() < 1e-14 && (dm - 1.0).abs() < 1e-14);
        }
    }

    /// On a smooth periodic field the value error falls as h^3 and the gradient error as h^2
    /// (max over 97 points, 32 -> 64 nodes; measured value order 3.17, pinned within 0.1).
    #[test]
    fn periodic_interpolation_orders() {
        use std::f64::consts::PI;
        let f = |x: f64, y: f64| (2.0 * PI * x).sin() * (2.0 * PI * y).cos();
        let fx = |x: f64, y: f64| 2.0 * PI * (2.0 * PI * x).cos() * (2.0 * PI * y).cos();
        let err = |n: usize| {
            let vals = grid(n, f);
            let nodes = PeriodicNodes {
                f: &vals,
                n: [n, n],
                h: [1.0 / n as f64; 2],
                offset: [0.0, 0.5],
            };
            let (mut ev, mut eg) = (0.0f64, 0.0f64);
            for k in 0..97 {
                let (x, y) = (0.013 + 0.0101 * k as f64, 0.71 - 0.0173 * k as f64);
                ev = ev.max((nodes.value(x, y) - f(x, y)).abs());
                eg = eg.max((nodes.gradient(x, y)[0] - fx(x, y)).abs());
            }
            (ev, eg)
        };
        let (a, b) = (err(32), err(64));
        let (pv, pg) = ((a.0 / b.0).log2(), (a.1 / b.1).log2());
        println!("value order {pv:.3}, gradient order {pg:.3}");
        assert!((pv - 3.17).abs() < 0.1, "value order {pv}");
        assert!((pg - 2.0).abs() < 0.15, "gradient order {pg}");
        // periodic: a position one period away gives the same value
        let vals = grid(16, f);
        let nodes = PeriodicNodes {
            f: &vals,
            n: [16, 16],
            h: [1.0 / 16.0; 2],
            offset: [0.0, 0.5],
        };
        assert!((nodes.value(0.3, 0.2) - nodes.value(1.3, -0.8)).abs() < 1e-12);
    }
}
