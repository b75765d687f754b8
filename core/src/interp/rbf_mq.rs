//! The 4-node RBF-MQ interpolant in polynomial form (seed slides "RBF-MQ in polynomial
//! expression"; docs/derivations/rbf-flat-limit.md §1).
//!
//! Kernel `phi(r) = sqrt(1 + eps r^2)` (eps is the square of the usual shape parameter and may
//! be negative). On the cell-local square `(xi, eta) in [-1, 1]^2` with nodes ordered
//! counter-clockwise from the lower left, `f1 = (-1,-1)`, `f2 = (1,-1)`, `f3 = (1,1)`,
//! `f4 = (-1,1)`, the interpolant is the Laurent series `s = P0 + eps P1 + eps^2 P2 + O(eps^3)`
//! (singular parts vanish, pole order 2). P0 is bilinear.
//!
//! **Units.** eps is in *local* units (r measured in units of the stencil half-width `a`):
//! `eps_phys = eps_local / a^2`. Local coordinates from physical ones:
//! `xi = 2 (x - x_i)/dx - 1`, `eta = 2 (y - y_j)/dy - 1`.
//! The series converges for `|eps| < 1/8` (branch point of `sqrt(1 + 8 eps)`) and the
//! truncation after eps^2 is accurate for `|eps| <~ 1e-2` (see [`crate::interp::shape`]).
//!
//! Depends on nothing outside this file except nalgebra's LU (the reference solve).

/// Mode variables of the 4 node values: `S = f1+f2+f3+f4`, `D = f1-f2+f3-f4`, `U = f1-f3`,
/// `V = f2-f4` (D §0).
#[inline]
fn modes(f: [f64; 4]) -> (f64, f64, f64, f64) {
    (
        f[0] + f[1] + f[2] + f[3],
        f[0] - f[1] + f[2] - f[3],
        f[0] - f[2],
        f[1] - f[3],
    )
}

/// Bilinear interpolant `P0` on the local cell (the flat limit of the 4-node MQ).
///
/// `f` in node order (-1,-1), (1,-1), (1,1), (-1,1); `xi`, `eta` local (dimensionless).
#[inline]
pub fn bilinear(f: [f64; 4], xi: f64, eta: f64) -> f64 {
    let (s, d, u, v) = modes(f);
    0.25 * (s + d * xi * eta - u * (xi + eta) + v * (xi - eta))
}

/// The series coefficients `[P0, P1, P2]` of the 4-node MQ interpolant at `(xi, eta)`.
///
/// `s(xi, eta; eps) = P0 + eps P1 + eps^2 P2 + O(eps^3)`, eps in local units (see module docs).
/// Closed forms of the seed (verified exactly in D §1):
/// `P1 = [S(xi^2+eta^2-2) + D(6 xi eta - 3 xi^3 eta - 3 xi eta^3) + U(...) + V(...)] / 8`,
/// `P2 = [...] / 32`. Valid for any finite `(xi, eta)`; the cell is `[-1, 1]^2`.
pub fn cell_series(f: [f64; 4], xi: f64, eta: f64) -> [f64; 3] {
    let (s, d, u, v) = modes(f);
    let (x, y) = (xi, eta);
    let (x2, y2) = (x * x, y * y);
    let (x3, y3) = (x2 * x, y2 * y);
    let (x4, y4) = (x2 * x2, y2 * y2);
    let (x5, y5) = (x4 * x, y4 * y);
    let xy = x * y;
    let p0 = 0.25 * (s + d * xy - u * (x + y) + v * (x - y));
    let p1 = 0.125
        * (s * (x2 + y2 - 2.0)
            + d * (6.0 * xy - 3.0 * x3 * y - 3.0 * x * y3)
            + u * (x3 + y3 + x2 * y + x * y2 - 2.0 * x - 2.0 * y)
            + v * (-x3 + y3 + x2 * y - x * y2 + 2.0 * x - 2.0 * y));
    let p2 = (1.0 / 32.0)
        * (d * (15.0 * (x5 * y + x * y5) + 8.0 * (x3 * y + x * y3) + 30.0 * x3 * y3 - 76.0 * xy)
            + s * (-(x4 + y4) - 16.0 * (x2 + y2) - 2.0 * x2 * y2 + 36.0)
            + u * (-3.0 * (x5 + y5) - 8.0 * (x3 + y3) + 36.0 * (x + y)
                - 3.0 * (x4 * y + x * y4)
                - 6.0 * (x3 * y2 + x2 * y3)
                - 16.0 * (x2 * y + x * y2))
            + v * (3.0 * (x5 - y5) + 8.0 * (x3 - y3) - 36.0 * (x - y) - 3.0 * (x4 * y - x * y4)
                + 6.0 * (x3 * y2 - x2 * y3)
                - 16.0 * (x2 * y - x * y2)));
    [p0, p1, p2]
}

/// Local gradients of the series coefficients: `([dP0/dxi, dP1/dxi, dP2/dxi],
/// [dP0/deta, dP1/deta, dP2/deta])`.
///
/// Physical gradient: `d/dx = (2/dx) d/dxi`, `d/dy = (2/dy) d/deta`.
pub fn cell_series_grad(f: [f64; 4], xi: f64, eta: f64) -> ([f64; 3], [f64; 3]) {
    let (s, d, u, v) = modes(f);
    let (x, y) = (xi, eta);
    let (x2, y2) = (x * x, y * y);
    let (x3, y3) = (x2 * x, y2 * y);
    let (x4, y4) = (x2 * x2, y2 * y2);
    let xy = x * y;
    let gx0 = 0.25 * (d * y - u + v);
    let gy0 = 0.25 * (d * x - u - v);
    let gx1 = 0.125
        * (s * 2.0 * x
            + d * (6.0 * y - 9.0 * x2 * y - 3.0 * y3)
            + u * (3.0 * x2 + 2.0 * xy + y2 - 2.0)
            + v * (-3.0 * x2 + 2.0 * xy - y2 + 2.0));
    let gy1 = 0.125
        * (s * 2.0 * y
            + d * (6.0 * x - 3.0 * x3 - 9.0 * x * y2)
            + u * (3.0 * y2 + x2 + 2.0 * xy - 2.0)
            + v * (3.0 * y2 + x2 - 2.0 * xy - 2.0));
    let gx2 = (1.0 / 32.0)
        * (d * (15.0 * (5.0 * x4 * y + y4 * y) + 8.0 * (3.0 * x2 * y + y3) + 90.0 * x2 * y3
            - 76.0 * y)
            + s * (-4.0 * x3 - 32.0 * x - 4.0 * x * y2)
            + u * (-15.0 * x4 - 24.0 * x2 + 36.0
                - 3.0 * (4.0 * x3 * y + y4)
                - 6.0 * (3.0 * x2 * y2 + 2.0 * x * y3)
                - 16.0 * (2.0 * xy + y2))
            + v * (15.0 * x4 + 24.0 * x2 - 36.0 - 3.0 * (4.0 * x3 * y - y4)
                + 6.0 * (3.0 * x2 * y2 - 2.0 * x * y3)
                - 16.0 * (2.0 * xy - y2)));
    let gy2 = (1.0 / 32.0)
        * (d * (15.0 * (x4 * x + 5.0 * x * y4) + 8.0 * (x3 + 3.0 * x * y2) + 90.0 * x3 * y2
            - 76.0 * x)
            + s * (-4.0 * y3 - 32.0 * y - 4.0 * x2 * y)
            + u * (-15.0 * y4 - 24.0 * y2 + 36.0
                - 3.0 * (x4 + 4.0 * x * y3)
                - 6.0 * (2.0 * x3 * y + 3.0 * x2 * y2)
                - 16.0 * (x2 + 2.0 * xy))
            + v * (-15.0 * y4 - 24.0 * y2 + 36.0 - 3.0 * (x4 - 4.0 * x * y3)
                + 6.0 * (2.0 * x3 * y - 3.0 * x2 * y2)
                - 16.0 * (x2 - 2.0 * xy)));
    ([gx0, gx1, gx2], [gy0, gy1, gy2])
}

/// Evaluates the truncated series `P0 + eps P1 + eps^2 P2` (eps in local units).
///
/// Finite for any finite input; `eps = 0` gives exactly the bilinear value.
#[inline]
pub fn eval(f: [f64; 4], xi: f64, eta: f64, eps: f64) -> f64 {
    let [p0, p1, p2] = cell_series(f, xi, eta);
    p0 + eps * (p1 + eps * p2)
}

/// Local gradient `(ds/dxi, ds/deta)` of the truncated series at `eps` (local units).
pub fn eval_grad(f: [f64; 4], xi: f64, eta: f64, eps: f64) -> (f64, f64) {
    let (gx, gy) = cell_series_grad(f, xi, eta);
    (
        gx[0] + eps * (gx[1] + eps * gx[2]),
        gy[0] + eps * (gy[1] + eps * gy[2]),
    )
}

/// Reference only: the untruncated 4-node MQ interpolant by a direct double-precision solve
/// of `A(eps) alpha = f`, `A_ij = sqrt(1 + eps r_ij^2)`.
///
/// Ill-conditioned for small `|eps|` (cond ~ 1/eps^2); use for studies with `|eps| >~ 1e-4`.
/// Returns `None` for `eps = 0`, a singular matrix or `1 + eps r^2 < 0`.
pub fn exact_mq(f: [f64; 4], xi: f64, eta: f64, eps: f64) -> Option<f64> {
    const NODES: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
    let phi = |p: [f64; 2], q: [f64; 2]| {
        let r2 = (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
        let arg = 1.0 + eps * r2;
        (arg >= 0.0).then(|| arg.sqrt())
    };
    if eps == 0.0 {
        return None;
    }
    let mut a = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            a[i][j] = phi(NODES[i], NODES[j])?;
        }
    }
    // nalgebra's LU with partial pivoting; `None` for a zero pivot
    let alpha = nalgebra::Matrix4::from_fn(|i, j| a[i][j])
        .lu()
        .solve(&nalgebra::Vector4::from(f))?;
    let mut s = 0.0;
    for (k, al) in alpha.iter().enumerate() {
        s += al * phi([xi, eta], NODES[k])?;
    }
    s.is_finite().then_some(s)
}

#[cfg(test)]
mod tests {
    use super::super::double_double::{self as dd, Dd};
    use super::*;

    const NODES: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

    /// Seed worked example (D §2): inner cell values of f at h = 1/8.
    fn seed_f(x: f64, y: f64) -> f64 {
        25.0 / (25.0 + (x - 0.2).powi(2) + 2.0 * y * y)
    }

    #[test]
    fn worked_example_inner_series() {
        let h = 0.125;
        let f = [
            seed_f(0.25, 0.25),
            seed_f(0.25 + h, 0.25),
            seed_f(0.25 + h, 0.25 + h),
            seed_f(0.25, 0.25 + h),
        ];
        let [p0, p1, p2] = cell_series(f, 0.0, 0.0);
        assert!((p0 - 0.99129887).abs() < 5e-9, "{p0}");
        assert!((p1 + 0.99129887).abs() < 5e-9, "{p1}");
        assert!((p2 - 4.4608449).abs() < 5e-8, "{p2}");
    }

    #[test]
    fn nodal_interpolation_and_centre() {
        let f = [0.3, -1.2, 0.7, 2.0];
        for (k, n) in NODES.iter().enumerate() {
            let [p0, p1, p2] = cell_series(f, n[0], n[1]);
            assert!((p0 - f[k]).abs() < 1e-15);
            assert!(p1.abs() < 1e-14 && p2.abs() < 1e-14, "{p1} {p2}");
        }
        let m = f.iter().sum::<f64>() / 4.0;
        let [p0, p1, p2] = cell_series(f, 0.0, 0.0);
        assert!((p0 - m).abs() < 1e-15 && (p1 + m).abs() < 1e-15);
        assert!((p2 - 4.5 * m).abs() < 1e-14);
    }

    /// D §1, §8: truncated series vs exact 4-node MQ at (0.37, -0.61).
    #[test]
    fn series_remainder_matches_report() {
        let f = [0.3, -1.2, 0.7, 2.0];
        let (x, y) = (0.37, -0.61);
        let r2 = (exact_mq(f, x, y, 1e-2).expect("solve") - eval(f, x, y, 1e-2)).abs();
        let r3 = (exact_mq(f, x, y, 1e-3).expect("solve") - eval(f, x, y, 1e-3)).abs();
        assert!((r2 / 2.213e-5 - 1.0).abs() < 2e-3, "{r2}");
        assert!((r3 / 2.320e-8 - 1.0).abs() < 5e-3, "{r3}");
    }

    /// Exact MQ interpolant in double-double (r^2 from the coordinates in double-double).
    fn mq_dd(f: [f64; 4], x: [f64; 2], eps: Dd) -> Dd {
        let phi = |p: [f64; 2], q: [f64; 2]| {
            let dx = Dd::new(p[0]) - Dd::new(q[0]);
            let dy = Dd::new(p[1]) - Dd::new(q[1]);
            (Dd::new(1.0) + eps * (dx * dx + dy * dy)).sqrt()
        };
        let mut a = Vec::with_capacity(16);
        for i in NODES {
            for j in NODES {
                a.push(phi(i, j));
            }
        }
        let alpha = dd::solve(a, f.iter().map(|&v| Dd::new(v)).collect(), 4);
        let mut s = Dd::new(0.0);
        for (k, al) in alpha.iter().enumerate() {
            s = s + *al * phi(x, NODES[k]);
        }
        s
    }

    /// Independent check of the closed forms: fit the small-eps expansion of the full MQ
    /// solve, computed in double-double at eps = k h (k = +-1..+-4, h = 2^-13), by the
    /// degree-7 interpolating polynomial; its coefficients 0..2 are P0..P2.
    #[test]
    fn closed_forms_match_double_double_fit() {
        let h = (2.0f64).powi(-13);
        let ks = [-4.0, -3.0, -2.0, -1.0, 1.0, 2.0, 3.0, 4.0];
        let cases = [
            ([0.3, -1.2, 0.7, 2.0], [0.37, -0.61]),
            ([1.0, 1.0, 1.0, 1.0], [0.25, 0.75]),
            ([0.1, 0.9, -0.4, 0.25], [-0.8, 0.3]),
            ([2.0, -1.0, 3.0, 0.5], [1.0, -0.2]),
        ];
        for (f, x) in cases {
            let mut vand = Vec::with_capacity(64);
            let mut rhs = Vec::with_capacity(8);
            for &k in &ks {
                let mut p = Dd::new(1.0);
                for _ in 0..8 {
                    vand.push(p);
                    p = p * Dd::new(k);
                }
                rhs.push(mq_dd(f, x, Dd::new(k * h)));
            }
            let a = dd::solve(vand, rhs, 8);
            let fit = [a[0].to_f64(), a[1].to_f64() / h, a[2].to_f64() / (h * h)];
            let closed = cell_series(f, x[0], x[1]);
            for k in 0..3 {
                let tol = 1e-11 * (1.0 + closed[k].abs());
                assert!(
                    (fit[k] - closed[k]).abs() < tol,
                    "P{k}: {} vs {}",
                    fit[k],
                    closed[k]
                );
            }
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let f = [0.3, -1.2, 0.7, 2.0];
        let d = 1e-6;
        for &(x, y) in &[(0.37, -0.61), (-0.9, 0.2), (0.5, 0.5), (1.0, -1.0)] {
            let (gx, gy) = cell_series_grad(f, x, y);
            let (px, mx) = (cell_series(f, x + d, y), cell_series(f, x - d, y));
            let (py, my) = (cell_series(f, x, y + d), cell_series(f, x, y - d));
            for k in 0..3 {
                let fx = (px[k] - mx[k]) / (2.0 * d);
                let fy = (py[k] - my[k]) / (2.0 * d);
                assert!((gx[k] - fx).abs() < 1e-7 * (1.0 + fx.abs()), "x P{k}");
                assert!((gy[k] - fy).abs() < 1e-7 * (1.0 + fy.abs()), "y P{k}");
            }
        }
    }

    #[test]
    fn flat_limit_is_bilinear_and_tiny_eps_is_finite() {
        let f = [0.3, -1.2, 0.7, 2.0];
        for &(x, y) in &[(0.37, -0.61), (-0.75, 0.25), (0.0, 0.0)] {
            let b = bilinear(f, x, y);
            assert_eq!(eval(f, x, y, 0.0), b);
            for eps in [1e-14, -1e-14, 1e-300, -0.0, f64::MIN_POSITIVE] {
                let s = eval(f, x, y, eps);
                assert!(s.is_finite() && (s - b).abs() < 1e-14, "{eps}: {s} {b}");
                let (gx, gy) = eval_grad(f, x, y, eps);
                assert!(gx.is_finite() && gy.is_finite());
            }
        }
    }

    #[test]
    fn p0_reproduces_linear_fields() {
        // f = 1.5 + 0.3 xi - 2 eta at the nodes
        let lin = |x: f64, y: f64| 1.5 + 0.3 * x - 2.0 * y;
        let f = NODES.map(|n| lin(n[0], n[1]));
        for &(x, y) in &[(0.37, -0.61), (-0.75, 0.25)] {
            assert!((bilinear(f, x, y) - lin(x, y)).abs() < 1e-15);
        }
    }
}
