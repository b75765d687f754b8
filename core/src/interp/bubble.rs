//! Root-free curvature "bubble" corrections of bilinear interpolation
//! (docs/derivations/rbf-flat-limit.md §6.2 (C), (D)).
//!
//! * [`rbf_bubble`] (C): the seed scheme's translation-invariant limit (the seed applied to
//!   `f + C`, `C -> infinity`): `s = P0 + ((m_r - f_t)/8)(xi^2 + eta^2 - 2)`, with the ring
//!   mean `m_r` and test value `f_t` of [`crate::interp::shape`]. Equivalent to
//!   `P0 - (h^2/16) Lap_x f(t) (2 - xi^2 - eta^2)` (diagonal 5-point Laplacian): it removes the
//!   isotropic part of the bilinear error only, so it stays second order. No roots, no
//!   fallbacks, invariant under `f -> f + C`; reproduces `x^2 + y^2` exactly.
//! * [`aniso_bubble`] (D): `s = P0 - (d2x/8)(1 - xi^2) - (d2y/8)(1 - eta^2)` with the
//!   *undivided* central second differences `d2x = f_{i+1} - 2 f_i + f_{i-1}` (and `d2y`)
//!   averaged over the cell corners, i.e. `-(a_x^2/2) f_xx (1 - xi^2) - ...` with `a = h/2`.
//!   Third order, translation invariant, root-free; reproduces all quadratics exactly.
//!
//! Neither is C0 across cell edges (the bubble amplitude differs per cell). Local
//! coordinates and node order as in [`crate::interp::rbf_mq`]. Depends only on `rbf_mq`.

use super::rbf_mq;

/// Amplitude `(m_r - f_t)/8` of the isotropic bubble from the ring values and the test-node
/// value at the ring centre (node order as in `rbf_mq`).
#[inline]
pub fn iso_amplitude(ring: [f64; 4], f_t: f64) -> f64 {
    (0.25 * (ring[0] + ring[1] + ring[2] + ring[3]) - f_t) / 8.0
}

/// D §6.2 (C): `P0(f; xi, eta) + ((m_r - f_t)/8)(xi^2 + eta^2 - 2)`.
///
/// `f`: the cell's 4 node values; `ring`, `f_t`: the ring of the test node (twice the cell
/// size, centred on the test node) and the test-node value, as for
/// [`crate::interp::shape::predict_eps`]. Local coordinates, dimensionless.
#[inline]
pub fn rbf_bubble(f: [f64; 4], ring: [f64; 4], f_t: f64, xi: f64, eta: f64) -> f64 {
    rbf_mq::bilinear(f, xi, eta) + iso_amplitude(ring, f_t) * (xi * xi + eta * eta - 2.0)
}

/// Local gradient `(d/dxi, d/deta)` of [`rbf_bubble`].
pub fn rbf_bubble_grad(f: [f64; 4], ring: [f64; 4], f_t: f64, xi: f64, eta: f64) -> (f64, f64) {
    let (gx, gy) = rbf_mq::cell_series_grad(f, xi, eta);
    let b = iso_amplitude(ring, f_t);
    (gx[0] + 2.0 * b * xi, gy[0] + 2.0 * b * eta)
}

/// D §6.2 (D): `P0 - (d2x/8)(1 - xi^2) - (d2y/8)(1 - eta^2)`.
///
/// `d2x`, `d2y`: undivided second differences of the data (grid units, i.e.
/// `h^2 f_xx`), averaged over the cell corners (see [`corner_second_differences`]).
#[inline]
pub fn aniso_bubble(f: [f64; 4], d2x: f64, d2y: f64, xi: f64, eta: f64) -> f64 {
    rbf_mq::bilinear(f, xi, eta) - 0.125 * (d2x * (1.0 - xi * xi) + d2y * (1.0 - eta * eta))
}

/// Local gradient `(d/dxi, d/deta)` of [`aniso_bubble`].
pub fn aniso_bubble_grad(f: [f64; 4], d2x: f64, d2y: f64, xi: f64, eta: f64) -> (f64, f64) {
    let (gx, gy) = rbf_mq::cell_series_grad(f, xi, eta);
    (gx[0] + 0.25 * d2x * xi, gy[0] + 0.25 * d2y * eta)
}

/// Corner-averaged undivided second differences `(d2x, d2y)` of an interior cell from its
/// 4x4 stencil `g[j][i]` (rows in y, nodes `i, j = -1..=2` relative to the cell's lower-left
/// node, so the cell is `g[1..=2][1..=2]`).
pub fn corner_second_differences(g: &[[f64; 4]; 4]) -> (f64, f64) {
    let mut d2x = 0.0;
    let mut d2y = 0.0;
    for j in 1..=2 {
        for i in 1..=2 {
            d2x += g[j][i + 1] - 2.0 * g[j][i] + g[j][i - 1];
            d2y += g[j + 1][i] - 2.0 * g[j][i] + g[j - 1][i];
        }
    }
    (0.25 * d2x, 0.25 * d2y)
}

/// Second-order one-sided undivided second difference at a boundary node:
/// `2 f0 - 5 f1 + 4 f2 - f3` from the node `f0` and its next three inward neighbours
/// (`= h^2 f''(x_0) + O(h^4)`; exact for cubics).
#[inline]
pub fn boundary_second_difference(f: [f64; 4]) -> f64 {
    2.0 * f[0] - 5.0 * f[1] + 4.0 * f[2] - f[3]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_f(x: f64, y: f64) -> f64 {
        25.0 / (25.0 + (x - 0.2).powi(2) + 2.0 * y * y)
    }

    /// D §2: the bubble limit at the worked-example point has error -8.80e-6.
    #[test]
    fn worked_example_bubble() {
        let h = 0.125;
        let inner = [
            seed_f(0.25, 0.25),
            seed_f(0.25 + h, 0.25),
            seed_f(0.25 + h, 0.25 + h),
            seed_f(0.25, 0.25 + h),
        ];
        let ring = [
            seed_f(0.25, 0.25),
            seed_f(0.5, 0.25),
            seed_f(0.5, 0.5),
            seed_f(0.25, 0.5),
        ];
        let s = rbf_bubble(inner, ring, seed_f(0.375, 0.375), 0.0, 0.0);
        let err = s - seed_f(0.3125, 0.3125);
        assert!((err + 8.80e-6).abs() < 5e-9, "{err}");
    }

    /// Grid sampler: node (i, j) of a grid with spacing h, origin (x0, y0).
    fn stencil(f: &dyn Fn(f64, f64) -> f64, x0: f64, y0: f64, h: f64) -> [[f64; 4]; 4] {
        let mut g = [[0.0; 4]; 4];
        for (j, row) in g.iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate() {
                *v = f(x0 + (i as f64 - 1.0) * h, y0 + (j as f64 - 1.0) * h);
            }
        }
        g
    }

    #[test]
    fn reproduction_properties() {
        let h = 0.1;
        let (x0, y0) = (0.3, -0.2);
        let pts = [(0.25, -0.75), (-0.75, 0.75), (0.1, 0.0), (1.0, -1.0)];
        type Case<'a> = (&'a dyn Fn(f64, f64) -> f64, bool);
        let cases: [Case; 5] = [
            (&|_, _| 3.25, true),
            (&|x, y| 1.0 + 2.0 * x - 0.7 * y, true),
            (&|x, y| x * x + y * y - x * y, true),
            (&|x, y| 2.0 * x * x - 0.5 * y * y + 0.3 * x, false),
            (&|x, y| 1e6 + x * y, true),
        ];
        for (f, iso_exact) in cases {
            let g = stencil(f, x0, y0, h);
            let cell = [g[1][1], g[1][2], g[2][2], g[2][1]];
            // test node: upper-right corner (g[2][2]); its ring: g[1][1], g[1][3], g[3][3], g[3][1]
            let ring = [g[1][1], g[1][3], g[3][3], g[3][1]];
            let (d2x, d2y) = corner_second_differences(&g);
            for &(xi, eta) in &pts {
                let (x, y) = (x0 + 0.5 * h * (xi + 1.0), y0 + 0.5 * h * (eta + 1.0));
                let exact = f(x, y);
                let a = aniso_bubble(cell, d2x, d2y, xi, eta);
                assert!((a - exact).abs() < 1e-12 * exact.abs().max(1.0), "aniso");
                let b = rbf_bubble(cell, ring, g[2][2], xi, eta);
                if iso_exact {
                    assert!(
                        (b - exact).abs() < 1e-12 * exact.abs().max(1.0),
                        "iso {b} {exact}"
                    );
                }
            }
        }
    }

    #[test]
    fn boundary_second_difference_is_exact_for_cubics() {
        let f = |x: f64| 0.3 - x + 2.0 * x * x - 0.7 * x.powi(3);
        let h = 0.1;
        let d = boundary_second_difference([f(0.0), f(h), f(2.0 * h), f(3.0 * h)]);
        assert!((d - h * h * 4.0).abs() < 1e-14, "{d}");
    }

    #[test]
    fn translation_invariance_and_gradients() {
        let g = stencil(&|x, y| (x + 2.0 * y).sin(), 0.2, 0.1, 0.2);
        let cell = [g[1][1], g[1][2], g[2][2], g[2][1]];
        let ring = [g[1][1], g[1][3], g[3][3], g[3][1]];
        let c = 17.5;
        let shift = |a: [f64; 4]| a.map(|v| v + c);
        let b0 = rbf_bubble(cell, ring, g[2][2], 0.3, -0.4);
        let b1 = rbf_bubble(shift(cell), shift(ring), g[2][2] + c, 0.3, -0.4);
        assert!((b1 - b0 - c).abs() < 1e-13);
        let d = 1e-6;
        let (d2x, d2y) = corner_second_differences(&g);
        let (gx, gy) = rbf_bubble_grad(cell, ring, g[2][2], 0.3, -0.4);
        let fx = (rbf_bubble(cell, ring, g[2][2], 0.3 + d, -0.4)
            - rbf_bubble(cell, ring, g[2][2], 0.3 - d, -0.4))
            / (2.0 * d);
        let fy = (rbf_bubble(cell, ring, g[2][2], 0.3, -0.4 + d)
            - rbf_bubble(cell, ring, g[2][2], 0.3, -0.4 - d))
            / (2.0 * d);
        assert!((gx - fx).abs() < 1e-8 && (gy - fy).abs() < 1e-8);
        let (ax, ay) = aniso_bubble_grad(cell, d2x, d2y, 0.3, -0.4);
        let fx = (aniso_bubble(cell, d2x, d2y, 0.3 + d, -0.4)
            - aniso_bubble(cell, d2x, d2y, 0.3 - d, -0.4))
            / (2.0 * d);
        let fy = (aniso_bubble(cell, d2x, d2y, 0.3, -0.4 + d)
            - aniso_bubble(cell, d2x, d2y, 0.3, -0.4 - d))
            / (2.0 * d);
        assert!((ax - fx).abs() < 1e-8 && (ay - fy).abs() < 1e-8);
    }
}
