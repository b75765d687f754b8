//! The MQ flat-limit expansion of one stencil: scale the nodes, build the blocks
//! `A_k = c_k (r_ij^2)^k`, solve for the Laurent coefficients ([`super::laurent`]) and evaluate
//! `P_{-s}..P_K` at a point, with the validity checks of the module docs ([`super`]).

use super::laurent::laurent_solve;
use super::{FlatLimitError, FlatLimitParams};

/// The expansion coefficients of one stencil; evaluate with [`FlatLimitExpansion::series_at`].
#[derive(Clone, Debug)]
pub struct FlatLimitExpansion {
    /// Node coordinates relative to the centre, scaled to `max r^2 = 1`.
    nodes: Vec<[f64; 2]>,
    centre: [f64; 2],
    /// `1 / sqrt(max r_ij^2)` (physical -> internal).
    inv_scale: f64,
    pole_order: usize,
    terms: usize,
    /// `alpha_{-s}..alpha_K`, block `m + s` at `[(m+s) N .. (m+s+1) N]`.
    alpha: Vec<f64>,
    fmax: f64,
}

/// The Laurent coefficients at one point, local units.
#[derive(Clone, Debug, PartialEq)]
pub struct FlatLimitSeries {
    /// Pole order s of `A(eps)^{-1}`.
    pub pole_order: usize,
    /// `P_{-s}..P_{-1}` (zero in exact arithmetic for every set tested, D §3.1).
    pub singular: Vec<f64>,
    /// `P_0..P_K`.
    pub regular: Vec<f64>,
}

impl FlatLimitSeries {
    /// `sum_{m=0}^{K} eps^m P_m` (Horner), eps in local units; singular parts dropped.
    pub fn value(&self, eps: f64) -> f64 {
        self.regular.iter().rev().fold(0.0, |acc, p| acc * eps + p)
    }

    /// `R_est = min(|P1/P2|, |P2/P3|)` (local units; infinite when undetermined).
    pub fn radius_estimate(&self) -> f64 {
        let r = &self.regular;
        let mut est = f64::INFINITY;
        for k in 1..r.len().saturating_sub(1).min(3) {
            if r[k + 1] != 0.0 {
                est = est.min((r[k] / r[k + 1]).abs());
            }
        }
        est
    }
}

/// Value and diagnostics of one flat-limit interpolation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatLimitValue {
    /// Interpolated value `P0 + eps P1 + ... + eps^K P_K`.
    pub value: f64,
    /// Pole order found.
    pub pole_order: usize,
    /// Estimated radius of convergence in eps (local units).
    pub radius: f64,
}

/// Binomial coefficients `c_j = binom(1/2, j)`, `j < n`: 1, 1/2, -1/8, 1/16, -5/128, ...
fn mq_coefficients(n: usize) -> Vec<f64> {
    let mut c = vec![1.0; n.max(1)];
    for j in 1..n {
        c[j] = c[j - 1] * (0.5 - (j as f64 - 1.0)) / j as f64;
    }
    c
}

/// Expands the MQ interpolant of `values` on `nodes` (physical coordinates) about `centre`.
///
/// # Errors
/// [`FlatLimitError`]: too few nodes, length mismatch, non-finite input, coincident nodes,
/// pole order not found.
pub fn expand(
    nodes: &[[f64; 2]],
    values: &[f64],
    centre: [f64; 2],
    params: &FlatLimitParams,
) -> Result<FlatLimitExpansion, FlatLimitError> {
    let n = nodes.len();
    if n == 0 {
        return Err(FlatLimitError::TooFewNodes);
    }
    if values.len() != n {
        return Err(FlatLimitError::LengthMismatch);
    }
    let finite = nodes.iter().all(|p| p[0].is_finite() && p[1].is_finite())
        && values.iter().all(|v| v.is_finite())
        && centre[0].is_finite()
        && centre[1].is_finite();
    if !finite {
        return Err(FlatLimitError::NonFiniteInput);
    }
    let rel: Vec<[f64; 2]> = nodes
        .iter()
        .map(|p| [p[0] - centre[0], p[1] - centre[1]])
        .collect();
    let d2 = |p: [f64; 2], q: [f64; 2]| (p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2);
    let mut rmax2: f64 = 0.0;
    let mut rmin2 = f64::INFINITY;
    for i in 0..n {
        for j in i + 1..n {
            let r2 = d2(rel[i], rel[j]);
            rmax2 = rmax2.max(r2);
            rmin2 = rmin2.min(r2);
        }
    }
    if n > 1 && (rmax2 == 0.0 || rmin2 < 1e-20 * rmax2 || !rmax2.is_finite()) {
        return Err(FlatLimitError::CoincidentNodes);
    }
    let inv_scale = if n > 1 { 1.0 / rmax2.sqrt() } else { 1.0 };
    let pts: Vec<[f64; 2]> = rel
        .iter()
        .map(|p| [p[0] * inv_scale, p[1] * inv_scale])
        .collect();
    let k_terms = params.terms;
    let c = mq_coefficients(k_terms + 2 * params.max_pole_order + 1);
    let mut r2 = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            r2[i * n + j] = d2(pts[i], pts[j]);
        }
    }
    // A_k = c_k (r^2)^k, row-major
    let blocks = |k: usize| -> Vec<f64> { r2.iter().map(|&x| c[k] * x.powi(k as i32)).collect() };
    let (s, alpha) = laurent_solve(&blocks, n, values, params)?;
    let fmax = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    Ok(FlatLimitExpansion {
        nodes: pts,
        centre,
        inv_scale,
        pole_order: s,
        terms: k_terms,
        alpha,
        fmax,
    })
}

impl FlatLimitExpansion {
    /// Pole order s of `A(eps)^{-1}` found by the rank-increment rule.
    pub fn pole_order(&self) -> usize {
        self.pole_order
    }

    /// The Laurent coefficients `P_{-s}..P_K` at the physical point `x`, local units.
    pub fn series_at(&self, x: [f64; 2]) -> FlatLimitSeries {
        let n = self.nodes.len();
        let s = self.pole_order;
        let xi = [
            (x[0] - self.centre[0]) * self.inv_scale,
            (x[1] - self.centre[1]) * self.inv_scale,
        ];
        let jmax = self.terms + s + 1;
        let c = mq_coefficients(jmax);
        // phi_j(x)_i = c_j rho_i^{2j}
        let mut phi = vec![0.0; jmax * n];
        for (i, p) in self.nodes.iter().enumerate() {
            let rho2 = (xi[0] - p[0]).powi(2) + (xi[1] - p[1]).powi(2);
            let mut pw = 1.0;
            for j in 0..jmax {
                phi[j * n + i] = c[j] * pw;
                pw *= rho2;
            }
        }
        // P_m = sum_{j=0}^{m+s} phi_j . alpha_{m-j}; internal -> local: times 8^m
        let mut singular = Vec::with_capacity(s);
        let mut regular = Vec::with_capacity(self.terms + 1);
        for m in -(s as isize)..=(self.terms as isize) {
            let mut acc = 0.0;
            for j in 0..=((m + s as isize) as usize) {
                let blk = (m - j as isize + s as isize) as usize;
                let al = &self.alpha[blk * n..(blk + 1) * n];
                let ph = &phi[j * n..(j + 1) * n];
                acc += al.iter().zip(ph).map(|(a, p)| a * p).sum::<f64>();
            }
            let v = acc * 8f64.powi(m as i32);
            if m < 0 {
                singular.push(v);
            } else {
                regular.push(v);
            }
        }
        FlatLimitSeries {
            pole_order: s,
            singular,
            regular,
        }
    }

    /// Validated value at `x` for `eps` (local units).
    ///
    /// # Errors
    /// `SingularPart`, `EpsBeyondRadius`, `NonFiniteResult`, `NonFiniteInput` (see module docs).
    pub fn value_at(
        &self,
        x: [f64; 2],
        eps: f64,
        params: &FlatLimitParams,
    ) -> Result<FlatLimitValue, FlatLimitError> {
        if !(eps.is_finite() && x[0].is_finite() && x[1].is_finite()) {
            return Err(FlatLimitError::NonFiniteInput);
        }
        let ser = self.series_at(x);
        if ser
            .singular
            .iter()
            .chain(&ser.regular)
            .any(|v| !v.is_finite())
        {
            return Err(FlatLimitError::NonFiniteResult);
        }
        let sing = ser.singular.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        if sing > params.singular_tol * self.fmax {
            return Err(FlatLimitError::SingularPart {
                ratio: sing / self.fmax,
            });
        }
        let radius = ser.radius_estimate();
        if eps != 0.0 && eps.abs() > params.radius_safety * radius {
            return Err(FlatLimitError::EpsBeyondRadius { eps, radius });
        }
        let value = ser.value(eps);
        if !value.is_finite() {
            return Err(FlatLimitError::NonFiniteResult);
        }
        Ok(FlatLimitValue {
            value,
            pole_order: ser.pole_order,
            radius,
        })
    }
}

/// Expands about `x` and evaluates there: the flat-limit interpolant of `values` on `nodes`
/// at the physical point `x`, for `eps` in local units (0 = flat limit).
///
/// # Errors
/// Any [`FlatLimitError`] of [`expand`] or [`FlatLimitExpansion::value_at`].
pub fn interpolate(
    nodes: &[[f64; 2]],
    values: &[f64],
    x: [f64; 2],
    eps: f64,
    params: &FlatLimitParams,
) -> Result<FlatLimitValue, FlatLimitError> {
    expand(nodes, values, x, params)?.value_at(x, eps, params)
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::super::super::rbf_mq;
    use super::super::super::test_rng::Rng;
    use super::super::SQUARE;
    use super::*;

    /// Independent check of the rbf_mq closed forms (and of this code): on the square the
    /// Toeplitz expansion gives pole order 2, zero singular parts and P0..P2 of `cell_series`.
    #[test]
    fn square_matches_closed_forms() {
        let f = [0.3, -1.2, 0.7, 2.0];
        let p = FlatLimitParams::default();
        for centre in [[0.0, 0.0], [0.4, -0.3]] {
            let e = expand(&SQUARE, &f, centre, &p).expect("expand");
            assert_eq!(e.pole_order(), 2);
            for x in [[0.37, -0.61], [-0.75, 0.25], [0.0, 0.0], [1.0, 1.0]] {
                let ser = e.series_at(x);
                let cf = rbf_mq::cell_series(f, x[0], x[1]);
                for k in 0..3 {
                    assert!((ser.regular[k] - cf[k]).abs() < 1e-11, "{x:?} P{k}");
                }
                assert!(ser.singular.iter().all(|v| v.abs() < 1e-11));
            }
        }
        // scale invariance of the local units: a square of half-width 0.01 far from 0
        let small: Vec<[f64; 2]> = SQUARE
            .iter()
            .map(|q| [5.0 + 0.01 * q[0], -3.0 + 0.01 * q[1]])
            .collect();
        let x = [5.0 + 0.01 * 0.37, -3.0 - 0.01 * 0.61];
        let ser = expand(&small, &f, x, &p).expect("expand").series_at(x);
        let cf = rbf_mq::cell_series(f, 0.37, -0.61);
        for k in 0..3 {
            assert!((ser.regular[k] - cf[k]).abs() < 1e-9, "P{k}");
        }
    }

    /// D §3.1 table: pole orders of lattice / special sets.
    #[test]
    fn pole_orders_match_report() {
        let p = FlatLimitParams::default();
        let grid = |nx: usize, ny: usize| -> Vec<[f64; 2]> {
            let mut v = Vec::new();
            for j in 0..ny {
                for i in 0..nx {
                    v.push([i as f64, j as f64]);
                }
            }
            v
        };
        let plus5 = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]];
        let circle8: Vec<[f64; 2]> = (0..8)
            .map(|k| {
                let t = k as f64 * std::f64::consts::FRAC_PI_4;
                [t.cos(), t.sin()]
            })
            .collect();
        for (set, s) in [
            (grid(2, 2), 2),
            (plus5, 2),
            (grid(3, 2), 3),
            (grid(3, 3), 4),
            (circle8, 4),
        ] {
            let f: Vec<f64> = set.iter().map(|q| (q[0] - 0.3 * q[1]).exp()).collect();
            let e = expand(&set, &f, [0.4, 0.3], &p).expect("expand");
            assert_eq!(e.pole_order(), s, "{set:?}");
            let ser = e.series_at([0.4, 0.3]);
            assert!(ser.singular.iter().all(|v| v.abs() < 1e-8), "{ser:?}");
        }
    }

    /// Full 4-node MQ solve in double at eps vs the series through P3: remainder O(eps^4).
    #[test]
    fn random_four_node_series_vs_direct_solve() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        let p = FlatLimitParams::default();
        for _ in 0..20 {
            let nodes: Vec<[f64; 2]> = (0..4)
                .map(|_| [2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0])
                .collect();
            let f: Vec<f64> = (0..4).map(|_| rng.next()).collect();
            let x = [0.1, -0.2];
            let e = expand(&nodes, &f, x, &p).expect("expand");
            let ser = e.series_at(x);
            let mut rmax2: f64 = 0.0;
            for a in &nodes {
                for b in &nodes {
                    rmax2 = rmax2.max((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2));
                }
            }
            let l2 = rmax2 / 8.0;
            if ser.radius_estimate() < 0.5 {
                continue; // near-degenerate draw: the direct solve is not a clean reference
            }
            for eps_loc in [1e-2, 1e-3] {
                let eps_phys = eps_loc / l2;
                let phi = |a: [f64; 2], b: [f64; 2]| {
                    (1.0 + eps_phys * ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2))).sqrt()
                };
                let am = nalgebra::Matrix4::from_fn(|i, j| phi(nodes[i], nodes[j]));
                let fv = nalgebra::Vector4::from_column_slice(&f);
                let al = am.lu().solve(&fv).expect("regular");
                let direct: f64 = (0..4).map(|k| al[k] * phi(x, nodes[k])).sum();
                let diff = (direct - ser.value(eps_loc)).abs();
                let bound = 1e-9 + 50.0 * (eps_loc / ser.radius_estimate().min(1.0)).powi(4);
                assert!(diff < bound, "eps {eps_loc}: {diff} > {bound}");
            }
        }
    }

    #[test]
    fn reproduces_linear_fields_and_interpolates() {
        let mut rng = Rng(12345);
        let p = FlatLimitParams::default();
        for _ in 0..50 {
            let nodes: Vec<[f64; 2]> = (0..4)
                .map(|_| [2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0])
                .collect();
            let lin = |q: [f64; 2]| 0.7 - 1.3 * q[0] + 2.1 * q[1];
            let f: Vec<f64> = nodes.iter().map(|&q| lin(q)).collect();
            let x = [rng.next() - 0.5, rng.next() - 0.5];
            match interpolate(&nodes, &f, x, 0.0, &p) {
                Ok(v) => assert!((v.value - lin(x)).abs() < 1e-8, "{}", v.value - lin(x)),
                Err(e) => panic!("{e:?}"),
            }
            // interpolation at a node
            let v = interpolate(&nodes, &f, nodes[2], 0.0, &p).expect("node");
            assert!((v.value - f[2]).abs() < 1e-8);
        }
    }
}
