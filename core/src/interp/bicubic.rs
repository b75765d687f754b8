//! Bicubic reference interpolant: tensor-product cubic Lagrange on a 4x4 node stencil.
//!
//! This is the "bicubic (4x4 Lagrange)" of docs/derivations/rbf-flat-limit.md §5 (fourth order,
//! exact for every `x^a y^b` with `a, b <= 3`, so exact on the seed's cubic f3). Not C1 across
//! cells. At the domain edge the stencil is shifted inwards (one-sided, [`stencil_start`]), which
//! keeps the cubic exactness and the order; it needs at least 4 nodes per direction.
//!
//! Coordinates: the stencil nodes sit at stencil coordinate `t = 0, 1, 2, 3` (grid units); a
//! point in the cell with lower-left node `i` and local `xi in [-1, 1]` has
//! `t = (i - start) + (xi + 1)/2`. Depends on nothing.

/// Cubic Lagrange weights for nodes at `0, 1, 2, 3` evaluated at `t` (sum to 1; exact for
/// cubics).
#[inline]
pub fn lagrange_weights(t: f64) -> [f64; 4] {
    let (a, b, c, d) = (t, t - 1.0, t - 2.0, t - 3.0);
    [
        -b * c * d / 6.0,
        a * c * d / 2.0,
        -a * b * d / 2.0,
        a * b * c / 6.0,
    ]
}

/// Derivatives `d/dt` of [`lagrange_weights`].
#[inline]
pub fn lagrange_weights_deriv(t: f64) -> [f64; 4] {
    let (a, b, c, d) = (t, t - 1.0, t - 2.0, t - 3.0);
    [
        -(c * d + b * d + b * c) / 6.0,
        (c * d + a * d + a * c) / 2.0,
        -(b * d + a * d + a * b) / 2.0,
        (b * c + a * c + a * b) / 6.0,
    ]
}

/// First stencil node for the cell with lower-left node `cell` on a line of `nodes` nodes:
/// `cell - 1`, shifted to stay inside `0..nodes` (one-sided at the edges).
///
/// Returns `None` when `nodes < 4` (no cubic stencil) or `cell + 1 >= nodes` (no such cell).
#[inline]
pub fn stencil_start(cell: usize, nodes: usize) -> Option<usize> {
    if nodes < 4 || cell + 1 >= nodes {
        return None;
    }
    Some(cell.saturating_sub(1).min(nodes - 4))
}

/// Tensor cubic Lagrange value on the stencil `g[j][i]` (row `j` in y) at stencil
/// coordinates `(tx, ty)` (grid units, nodes at 0..=3).
pub fn bicubic(g: &[[f64; 4]; 4], tx: f64, ty: f64) -> f64 {
    let wx = lagrange_weights(tx);
    let wy = lagrange_weights(ty);
    let mut s = 0.0;
    for (row, wyj) in g.iter().zip(wy) {
        let r: f64 = row.iter().zip(wx).map(|(v, w)| v * w).sum();
        s += wyj * r;
    }
    s
}

/// Gradient `(d/dtx, d/dty)` of [`bicubic`] in grid units (physical: divide by dx, dy).
pub fn bicubic_grad(g: &[[f64; 4]; 4], tx: f64, ty: f64) -> (f64, f64) {
    let (wx, dwx) = (lagrange_weights(tx), lagrange_weights_deriv(tx));
    let (wy, dwy) = (lagrange_weights(ty), lagrange_weights_deriv(ty));
    let (mut gx, mut gy) = (0.0, 0.0);
    for j in 0..4 {
        let mut rx = 0.0;
        let mut r = 0.0;
        for i in 0..4 {
            rx += g[j][i] * dwx[i];
            r += g[j][i] * wx[i];
        }
        gx += wy[j] * rx;
        gy += dwy[j] * r;
    }
    (gx, gy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_on_tensor_cubics_including_shifted_stencils() {
        let f = |x: f64, y: f64| {
            0.25 * (x.powi(3) + y.powi(3))
                + 0.1 * x * x * y
                + 0.2 * x * y * y
                + 0.3 * x * x
                + 1.7 * x.powi(3) * y.powi(3)
                - 2.0
        };
        let n = 9;
        let h = 1.0 / (n as f64 - 1.0);
        for cell in [0usize, 3, 7] {
            let s = stencil_start(cell, n).expect("stencil");
            let mut g = [[0.0; 4]; 4];
            for (j, row) in g.iter_mut().enumerate() {
                for (i, v) in row.iter_mut().enumerate() {
                    *v = f((s + i) as f64 * h, (s + j) as f64 * h);
                }
            }
            for xi in [-0.75, -0.25, 0.25, 0.75, 1.0] {
                let t = (cell - s) as f64 + 0.5 * (xi + 1.0);
                let x = (s as f64 + t) * h;
                let v = bicubic(&g, t, t);
                assert!((v - f(x, x)).abs() < 1e-14, "{cell} {xi}: {v}");
            }
        }
        assert_eq!(stencil_start(0, 9), Some(0));
        assert_eq!(stencil_start(7, 9), Some(5));
        assert_eq!(stencil_start(8, 9), None);
        assert_eq!(stencil_start(0, 3), None);
    }

    #[test]
    fn weights_and_gradient() {
        for t in [0.0, 0.3, 1.5, 2.9] {
            let w = lagrange_weights(t);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
            let lin: f64 = w.iter().enumerate().map(|(k, w)| k as f64 * w).sum();
            assert!((lin - t).abs() < 1e-14);
        }
        let mut g = [[0.0; 4]; 4];
        for (j, row) in g.iter_mut().enumerate() {
            for (i, v) in row.iter_mut().enumerate() {
                *v = ((i * 3 + j * 5) % 7) as f64;
            }
        }
        let d = 1e-6;
        let (gx, gy) = bicubic_grad(&g, 1.3, 1.7);
        let fx = (bicubic(&g, 1.3 + d, 1.7) - bicubic(&g, 1.3 - d, 1.7)) / (2.0 * d);
        let fy = (bicubic(&g, 1.3, 1.7 + d) - bicubic(&g, 1.3, 1.7 - d)) / (2.0 * d);
        assert!((gx - fx).abs() < 1e-7 && (gy - fy).abs() < 1e-7);
    }
}
