//! Divergence-free velocity interpolation in a cell (docs/derivations/rbf-flat-limit.md §4, recipe
//! §6.3).
//!
//! * [`DivFreeCell`]: the divergence-free matrix-valued MQ interpolant (seed eq. 8, confirmed
//!   exact in D §4). Kernel `Psi = Phi / (-eps)`,
//!   `Phi = (-Lap I + grad grad^T) sqrt(1 + eps r^2)`; on the 4-node cell (local `X, Y` in
//!   `[-1, 1]^2`, nodes as in [`crate::interp::rbf_mq`]) with collocated `(u_k, v_k)` at the
//!   corners, `u = P0 + eps P1 + eps^2 P2`, `v = Q0 + eps Q1 + eps^2 Q2`, one shared eps
//!   (local units). Each `(P_k, Q_k)` is divergence free, so the field is divergence free
//!   *inside the cell* for any eps; the normal flux is discontinuous across cell edges. The flat
//!   limit is cubic (not bilinear); P0/Q0 reproduce the 5 linear divergence-free fields. Not
//!   Galilean invariant for eps != 0. Coefficients: [`table`] (exact rationals from the exact
//!   sympy expansion, D §4, parsed once at first use); the allocation-free cardinal basis of the
//!   G2P hot path: [`basis`].
//! * [`mac_linear()`]: the MAC baseline, `u` linear in x between its two x-faces, `v` linear in
//!   y between its two y-faces; its divergence is the cell's discrete divergence (zero after a
//!   projection), constant in the cell.
//!
//! Non-square cells: [`DivFreeCell::physical`] interpolates the local-unit components
//! `(2u/dx, 2v/dy)`, which keeps `du/dx + dv/dy = 0` exactly for any aspect ratio.
//! Depends on [`crate::interp::shape`] (root rule, fallbacks).

pub mod basis;
pub mod mac_linear;
pub mod table;

pub use basis::{basis_at, combine};
pub use mac_linear::{MacFaces, mac_linear};

use super::shape::{self, EpsChoice, EpsParams, FallbackReason};
use table::{DEG, dpowers, poly, powers, table};

/// Velocity and its gradient at one point. Units: those of the input velocities, and
/// velocity per length unit of the constructor (local for [`DivFreeCell::new`], physical for
/// [`DivFreeCell::physical`] and [`mac_linear()`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VelocitySample {
    /// x component.
    pub u: f64,
    /// y component.
    pub v: f64,
    /// `du/dx`.
    pub du_dx: f64,
    /// `du/dy`.
    pub du_dy: f64,
    /// `dv/dx`.
    pub dv_dx: f64,
    /// `dv/dy`.
    pub dv_dy: f64,
}

impl VelocitySample {
    /// Analytic divergence `du/dx + dv/dy`.
    #[inline]
    pub fn div(&self) -> f64 {
        self.du_dx + self.dv_dy
    }
}

/// The divergence-free MQ interpolant of one cell, coefficients combined once per cell.
#[derive(Clone, Debug)]
pub struct DivFreeCell {
    /// `[k][0: u, 1: v][px][py]` polynomial coefficients of P_k / Q_k for this cell's data.
    c: [[[[f64; DEG]; DEG]; 2]; 3],
    /// Half-widths `(dx/2, dy/2)` (1 for local units).
    half: [f64; 2],
}

impl DivFreeCell {
    /// Cell with corner velocities `u`, `v` (node order of `rbf_mq`), local units: samples
    /// have derivatives d/dX, d/dY.
    pub fn new(u: [f64; 4], v: [f64; 4]) -> Self {
        Self::with_half_widths(u, v, [1.0, 1.0])
    }

    /// Cell of physical size `dx x dy`: interpolates `(2u/dx, 2v/dy)` in local coordinates so
    /// the physical divergence vanishes for any aspect ratio; samples are physical.
    pub fn physical(u: [f64; 4], v: [f64; 4], dx: f64, dy: f64) -> Self {
        Self::with_half_widths(u, v, [0.5 * dx, 0.5 * dy])
    }

    fn with_half_widths(u: [f64; 4], v: [f64; 4], half: [f64; 2]) -> Self {
        let tab = table();
        let mut data = [0.0; 8];
        for k in 0..4 {
            data[k] = u[k] / half[0];
            data[k + 4] = v[k] / half[1];
        }
        let mut c = [[[[0.0; DEG]; DEG]; 2]; 3];
        for (k, ck) in c.iter_mut().enumerate() {
            for (comp, cc) in ck.iter_mut().enumerate() {
                for (d, &val) in data.iter().enumerate() {
                    if val == 0.0 {
                        continue;
                    }
                    let t = &tab[2 * k + comp][d];
                    for px in 0..DEG {
                        for py in 0..DEG {
                            cc[px][py] += val * t[px][py];
                        }
                    }
                }
            }
        }
        Self { c, half }
    }

    /// Series values at local `(x, y)`: `([P0, P1, P2], [Q0, Q1, Q2])` in local velocity
    /// units (`2u/dx`, `2v/dy` for [`DivFreeCell::physical`]).
    pub fn series_at(&self, x: f64, y: f64) -> ([f64; 3], [f64; 3]) {
        let (xp, yp) = (powers(x), powers(y));
        let mut out = ([0.0; 3], [0.0; 3]);
        for k in 0..3 {
            out.0[k] = poly(&self.c[k][0], &xp, &yp);
            out.1[k] = poly(&self.c[k][1], &xp, &yp);
        }
        out
    }

    /// Velocity and gradient at local `(x, y)` for the shared eps (local units).
    ///
    /// The divergence of the result is zero up to rounding for every eps (no validity limit is
    /// applied here; use [`predict_eps`] or validate a fixed eps with [`shape::validate_fixed`]).
    pub fn eval(&self, x: f64, y: f64, eps: f64) -> VelocitySample {
        let (xp, yp) = (powers(x), powers(y));
        let (dxp, dyp) = (dpowers(x), dpowers(y));
        let mut acc = [[0.0; 3]; 2]; // [comp][value, d/dX, d/dY]
        let mut w = 1.0;
        for k in 0..3 {
            for (comp, a) in acc.iter_mut().enumerate() {
                let cc = &self.c[k][comp];
                a[0] += w * poly(cc, &xp, &yp);
                a[1] += w * poly(cc, &dxp, &yp);
                a[2] += w * poly(cc, &xp, &dyp);
            }
            w *= eps;
        }
        let [hx, hy] = self.half;
        VelocitySample {
            u: hx * acc[0][0],
            v: hy * acc[1][0],
            du_dx: acc[0][1],
            du_dy: hx / hy * acc[0][2],
            dv_dx: hy / hx * acc[1][1],
            dv_dy: acc[1][2],
        }
    }
}

/// `([P0, P1, P2], [Q0, Q1, Q2])` at the cell centre in closed form (D §4):
/// `P0(0) = S_u/4 + 7 D_v/32`, `P1(0) = 9 S_u/32 + 27 D_v/64`, `P2(0) = -147 S_u/64 - 201 D_v/128`
/// with `S_u = u1+u2+u3+u4`, `D_v = v1-v2+v3-v4`; Q likewise with u and v swapped. Local units;
/// equals `DivFreeCell::new(u, v).series_at(0, 0)` (tested) at a fraction of its cost.
pub fn centre_series(u: [f64; 4], v: [f64; 4]) -> ([f64; 3], [f64; 3]) {
    let s = |a: [f64; 4]| a[0] + a[1] + a[2] + a[3];
    let d = |a: [f64; 4]| a[0] - a[1] + a[2] - a[3];
    let f = |sm: f64, dm: f64| {
        [
            sm / 4.0 + 7.0 * dm / 32.0,
            9.0 * sm / 32.0 + 27.0 * dm / 64.0,
            -147.0 * sm / 64.0 - 201.0 * dm / 128.0,
        ]
    };
    (f(s(u), d(v)), f(s(v), d(u)))
}

/// One shared eps for u and v (D §6.3): the smaller-magnitude real root of the u-ring and
/// v-ring quadratics `P0(0) + eps P1(0) + eps^2 P2(0) = u_t` (and Q for v) at the ring
/// centre, times `params.ring_to_inner`, then [`shape::limit`]. Ring values in node order;
/// `u_t`, `v_t` at the test node (ring centre). Fallback when neither has a real root.
pub fn predict_eps(
    ring_u: [f64; 4],
    ring_v: [f64; 4],
    u_t: f64,
    v_t: f64,
    params: &EpsParams,
) -> EpsChoice {
    let all = ring_u.iter().chain(&ring_v).chain([&u_t, &v_t]);
    if all.into_iter().any(|x| !x.is_finite()) {
        return EpsChoice::Fallback(FallbackReason::NonFinite);
    }
    let (p, q) = centre_series(ring_u, ring_v);
    let ru = shape::smaller_root(p[0] - u_t, p[1], p[2]);
    let rv = shape::smaller_root(q[0] - v_t, q[1], q[2]);
    let root = match (ru, rv) {
        (Ok(a), Ok(b)) => Ok(if a.abs() <= b.abs() { a } else { b }),
        (Ok(a), Err(_)) | (Err(_), Ok(a)) => Ok(a),
        (Err(e), Err(_)) => Err(e),
    };
    match root {
        Ok(e) => shape::limit(e * params.ring_to_inner, params),
        Err(r) => EpsChoice::Fallback(r),
    }
}

/// The unit square in the node order of [`crate::interp::rbf_mq`] (tests).
#[cfg(test)]
const NODES: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::super::test_rng::Rng;
    use super::*;

    #[test]
    fn nodal_interpolation_and_centre_values() {
        let u = [0.3, -1.2, 0.7, 2.0];
        let v = [-0.4, 0.9, 0.25, -1.1];
        let cell = DivFreeCell::new(u, v);
        for (k, n) in NODES.iter().enumerate() {
            let (p, q) = cell.series_at(n[0], n[1]);
            assert!((p[0] - u[k]).abs() < 1e-14 && (q[0] - v[k]).abs() < 1e-14);
            for m in 1..3 {
                assert!(p[m].abs() < 1e-13 && q[m].abs() < 1e-13, "P{m} at node {k}");
            }
        }
        // D §4: centre values used by the ring equation
        let su: f64 = u.iter().sum();
        let sv: f64 = v.iter().sum();
        let dv = v[0] - v[1] + v[2] - v[3];
        let du = u[0] - u[1] + u[2] - u[3];
        let (p, q) = cell.series_at(0.0, 0.0);
        let (pc, qc) = centre_series(u, v);
        for k in 0..3 {
            assert!(
                (pc[k] - p[k]).abs() < 1e-13 && (qc[k] - q[k]).abs() < 1e-13,
                "centre P{k}"
            );
        }
        let close = |a: f64, b: f64| (a - b).abs() < 1e-13;
        assert!(close(p[0], su / 4.0 + 7.0 * dv / 32.0));
        assert!(close(p[1], 9.0 * su / 32.0 + 27.0 * dv / 64.0));
        assert!(close(p[2], -147.0 * su / 64.0 - 201.0 * dv / 128.0));
        assert!(close(q[0], sv / 4.0 + 7.0 * du / 32.0));
        assert!(close(q[1], 9.0 * sv / 32.0 + 27.0 * du / 64.0));
        assert!(close(q[2], -147.0 * sv / 64.0 - 201.0 * du / 128.0));
    }

    /// 1e4 random points, data and eps: |div| / |grad u|_F < 1e-12.
    #[test]
    fn analytic_divergence_vanishes() {
        let mut rng = Rng(42);
        let mut worst: f64 = 0.0;
        for it in 0..10_000 {
            let u = [0; 4].map(|_| 2.0 * rng.next() - 1.0);
            let v = [0; 4].map(|_| 2.0 * rng.next() - 1.0);
            let (x, y) = (2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0);
            let eps = 0.02 * rng.next() - 0.01;
            let s = if it % 2 == 0 {
                DivFreeCell::new(u, v).eval(x, y, eps)
            } else {
                DivFreeCell::physical(u, v, 0.1, 0.037).eval(x, y, eps)
            };
            let g = (s.du_dx.powi(2) + s.du_dy.powi(2) + s.dv_dx.powi(2) + s.dv_dy.powi(2)).sqrt();
            worst = worst.max(s.div().abs() / g);
        }
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn reproduces_linear_divergence_free_fields_in_flat_limit() {
        let fields: [&dyn Fn(f64, f64) -> (f64, f64); 6] = [
            &|_, _| (1.0, 0.0),
            &|_, _| (0.0, 1.0),
            &|x, y| (x, -y),
            &|_, y| (y, 0.0),
            &|x, _| (0.0, x),
            // psi = x^3 y - x y^3: u = psi_y, v = -psi_x
            &|x, y| (x.powi(3) - 3.0 * x * y * y, -(3.0 * x * x * y - y.powi(3))),
        ];
        for f in fields {
            let u = NODES.map(|n| f(n[0], n[1]).0);
            let v = NODES.map(|n| f(n[0], n[1]).1);
            let cell = DivFreeCell::new(u, v);
            for (x, y) in [(0.25, -0.75), (0.6, 0.1), (-0.3, 0.9)] {
                let s = cell.eval(x, y, 0.0);
                let (ue, ve) = f(x, y);
                assert!((s.u - ue).abs() < 1e-14 && (s.v - ve).abs() < 1e-14);
            }
        }
        // tiny eps: finite, equal to the flat limit
        let cell = DivFreeCell::new([1.0, 2.0, 3.0, 4.0], [0.5, 0.0, -1.0, 2.0]);
        let s0 = cell.eval(0.3, 0.2, 0.0);
        for eps in [1e-14, -1e-14] {
            let s = cell.eval(0.3, 0.2, eps);
            assert!(s.u.is_finite() && (s.u - s0.u).abs() < 1e-13);
        }
    }

    /// D §4 table: Taylor-Green, flat limit, L2 over 16 points per cell:
    /// 3.038e-3 (n = 9), 6.604e-4 (n = 17), bilinear 1.91e-2, 4.82e-3, all for the vector
    /// error `sqrt(mean(eu^2 + ev^2))` (the prototype analysis labelled it "per component"; D §4).
    #[test]
    fn taylor_green_flat_limit_matches_report() {
        use std::f64::consts::PI;
        let tg = |x: f64, y: f64| {
            (
                (PI * x).sin() * (PI * y).cos(),
                -(PI * x).cos() * (PI * y).sin(),
            )
        };
        for (n, expect, bil_expect) in [(9usize, 3.038e-3, 1.91e-2), (17, 6.604e-4, 4.82e-3)] {
            let h = 1.0 / (n as f64 - 1.0);
            let (mut e2, mut b2, mut cnt) = (0.0, 0.0, 0.0);
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    let corner = |k: usize| {
                        let (a, b) = ([0, 1, 1, 0][k], [0, 0, 1, 1][k]);
                        tg((i + a) as f64 * h, (j + b) as f64 * h)
                    };
                    let u = [0, 1, 2, 3].map(|k| corner(k).0);
                    let v = [0, 1, 2, 3].map(|k| corner(k).1);
                    let cell = DivFreeCell::physical(u, v, h, h);
                    for ey in [-0.75, -0.25, 0.25, 0.75] {
                        for ex in [-0.75, -0.25, 0.25, 0.75] {
                            let (x, y) = (
                                (i as f64 + 0.5 * (ex + 1.0)) * h,
                                (j as f64 + 0.5 * (ey + 1.0)) * h,
                            );
                            let s = cell.eval(ex, ey, 0.0);
                            let (ue, ve) = tg(x, y);
                            e2 += (s.u - ue).powi(2) + (s.v - ve).powi(2);
                            let bil = super::super::rbf_mq::bilinear;
                            b2 += (bil(u, ex, ey) - ue).powi(2) + (bil(v, ex, ey) - ve).powi(2);
                            cnt += 1.0;
                        }
                    }
                }
            }
            let (l2, bl2) = ((e2 / cnt).sqrt(), (b2 / cnt).sqrt());
            assert!((l2 / expect - 1.0).abs() < 2e-3, "n={n}: {l2}");
            assert!((bl2 / bil_expect - 1.0).abs() < 5e-3, "n={n}: {bl2}");
        }
    }

    #[test]
    fn shared_eps_prediction() {
        let p = EpsParams::default();
        // uniform flow: the interpolant is not Galilean invariant, but the ring quadratic for
        // exactly uniform data has c0 = P0(0) - u_t = 0 -> eps = 0
        let e = predict_eps([1.0; 4], [0.5; 4], 1.0, 0.5, &p);
        assert_eq!(e, EpsChoice::Predicted(0.0));
        let e = predict_eps([1.0, f64::NAN, 1.0, 1.0], [0.0; 4], 1.0, 0.0, &p);
        assert_eq!(e, EpsChoice::Fallback(FallbackReason::NonFinite));
        let e = predict_eps(
            [0.1, -0.2, 0.05, 0.3],
            [0.0, 0.1, -0.1, 0.2],
            0.04,
            -0.01,
            &p,
        );
        assert!(e.eps().is_finite());
    }
}
