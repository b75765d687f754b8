//! Flat-limit (Laurent series) MQ interpolation for N scattered nodes
//! (docs/derivations/rbf-flat-limit.md §3.3 and §6.4).
//!
//! `s(x; eps) = sum_{m >= -s} eps^m P_m(x)` for the MQ interpolant `phi = sqrt(1 + eps r^2)`
//! on arbitrary distinct nodes, computed by the **block-Toeplitz SVD** method: with
//! `A(eps) = sum_k eps^k A_k`, `A_k = c_k (r_ij^2)^k`, `c_k = binom(1/2, k)`, and
//! `alpha(eps) = sum_{m >= -s} eps^m alpha_m`, matching powers gives the lower
//! block-triangular Toeplitz system `sum_{m <= n} A_{n-m} y_m = f delta_{n,s}`, `n < L`,
//! `y_m = alpha_{m-s}`; any solution has exact leading blocks, so `L = K + 2s + 1` yields
//! `alpha_{-s}..alpha_K`. The pole order `s` is found by rank increments:
//! `s = min{L - 1 : rank(T_L) - rank(T_{L-1}) = N}` (SVD rank, relative tolerance 1e-10).
//! The minimum-norm solution is the truncated-SVD pseudo-inverse `y = V_r S_r^-1 U_r^T b` at
//! the known rank `r = rank(T_{s+1}) + (L - s - 1) N` (faer's dense SVD throughout). Then `P_m(x) = sum_{j=0}^{m+s} c_j sum_i rho_i(x)^{2j} alpha_{m-j,i}`.
//!
//! **Units.** eps and the returned `P_m` are in *local* units: `L^2 = max_ij r_ij^2 / 8`, so a
//! square stencil of half-width a has `L = a` and the result matches
//! [`crate::interp::rbf_mq::cell_series`]; `eps_local = eps_phys L^2`. Internally coordinates are
//! scaled to `max r^2 = 1` (D §3.3 "cancellation pitfall").
//!
//! **Use for P2G** (D §6.4): a 4-node stencil, the nearest particle per quadrant around the
//! target grid node ([`quadrant_stencil`], [`p2g`]). Near-lattice stencils with N > 5 have
//! poles of `s(eps)` at tiny `|eps|` (D §3.2): do not feed them here.
//!
//! **Validity / fallback** (every error means: use the kernel scheme and count a fallback):
//! empty quadrant; fewer than 1 node or non-finite input; coincident nodes; pole order not
//! found up to `max_pole_order`; singular parts `max_k |P_-k| > 1e-8 max|f|`;
//! `|eps| > 0.1 R_est`, `R_est = min(|P1/P2|, |P2/P3|)`; a non-finite result. No function
//! here returns a non-finite value in `Ok`.
//!
//! The optimum-eps ring for scattered particles (D §6.4 step 5) is not implemented here;
//! callers pass eps (0 = flat limit). Depends only on faer's dense SVD.

use faer::MatRef;

/// Parameters of the expansion. See the module docs for the rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatLimitParams {
    /// Number K of positive-order terms kept (`P_0..P_K`). Default: 3 (P3 feeds `R_est`).
    pub terms: usize,
    /// Relative SVD rank tolerance for the pole-order rule. Default: 1e-10.
    pub rank_tol: f64,
    /// Relative cut-off `|r_kk| > rcond |r_00|` of the minimum-norm solve (never above the
    /// rank implied by the pole order). Default: 1e-14.
    pub rcond: f64,
    /// Largest pole order searched. Default: 6 (4x4 lattice).
    pub max_pole_order: usize,
    /// Singular parts must satisfy `|P_-k| <= singular_tol * max|f|`. Default: 1e-8.
    pub singular_tol: f64,
    /// Accept `|eps_local| <= radius_safety * R_est`. Default: 0.1.
    pub radius_safety: f64,
}

impl Default for FlatLimitParams {
    fn default() -> Self {
        Self {
            terms: 3,
            rank_tol: 1e-10,
            rcond: 1e-14,
            max_pole_order: 6,
            singular_tol: 1e-8,
            radius_safety: 0.1,
        }
    }
}

/// Why the flat-limit interpolant was not used (the caller falls back to the kernel scheme).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlatLimitError {
    /// No nodes.
    TooFewNodes,
    /// `nodes` and `values` lengths differ.
    LengthMismatch,
    /// A coordinate, value, target or eps is NaN or infinite.
    NonFiniteInput,
    /// Two nodes coincide (relative distance below 1e-10) or all nodes coincide.
    CoincidentNodes,
    /// No particle in this quadrant (0: x<0,y<0; 1: x>=0,y<0; 2: x>=0,y>=0; 3: x<0,y>=0,
    /// relative to the target) within the search radius.
    EmptyQuadrant {
        /// The empty quadrant.
        quadrant: usize,
    },
    /// The rank-increment rule found no pole order up to the limit (degenerate geometry).
    PoleOrderNotFound {
        /// The limit searched.
        max_pole_order: usize,
    },
    /// Singular parts do not vanish: `max_k |P_-k| / max|f|` is this ratio.
    SingularPart {
        /// The offending ratio.
        ratio: f64,
    },
    /// `|eps|` beyond `radius_safety * R_est`.
    EpsBeyondRadius {
        /// eps asked for (local units).
        eps: f64,
        /// Estimated radius of convergence `R_est` (local units).
        radius: f64,
    },
    /// The computation produced a non-finite number.
    NonFiniteResult,
    /// The 4 nodes of [`four_node_limit`] lie on a line (no unique linear part).
    CollinearNodes,
}

impl FlatLimitError {
    /// Stable snake_case code for diagnostics and JSON.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::TooFewNodes => "too_few_nodes",
            Self::LengthMismatch => "length_mismatch",
            Self::NonFiniteInput => "non_finite_input",
            Self::CoincidentNodes => "coincident_nodes",
            Self::EmptyQuadrant { .. } => "empty_quadrant",
            Self::PoleOrderNotFound { .. } => "pole_order_not_found",
            Self::SingularPart { .. } => "singular_part",
            Self::EpsBeyondRadius { .. } => "eps_beyond_radius",
            Self::NonFiniteResult => "non_finite_result",
            Self::CollinearNodes => "collinear_nodes",
        }
    }
}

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

/// Column-major lower block-triangular Toeplitz matrix of blocks `A_0..A_{l-1}`.
fn toeplitz(a: &[Vec<f64>], n: usize, l: usize) -> Vec<f64> {
    let dim = n * l;
    let mut t = vec![0.0; dim * dim];
    for bm in 0..l {
        for bn in bm..l {
            let blk = &a[bn - bm];
            for j in 0..n {
                let col = (bm * n + j) * dim + bn * n;
                for i in 0..n {
                    t[col + i] = blk[i * n + j];
                }
            }
        }
    }
    t
}

/// Singular values (nonincreasing) of the column-major `dim x dim` matrix `t` (faer's SVD).
///
/// # Errors
/// `None` for non-finite entries or when the SVD does not converge.
fn singular_values(t: &[f64], dim: usize) -> Option<Vec<f64>> {
    if t.iter().any(|v| !v.is_finite()) {
        return None;
    }
    MatRef::from_column_major_slice(t, dim, dim)
        .singular_values()
        .ok()
}

/// Numerical rank: singular values above `rel_tol * max`.
fn rank(sv: &[f64], rel_tol: f64) -> usize {
    let cut = rel_tol * sv.iter().fold(0.0f64, |a, &b| a.max(b));
    sv.iter().filter(|&&x| x > cut).count()
}

/// Minimum-norm solution of `T y = b` (`T` column-major `dim x dim`) by the truncated SVD
/// pseudo-inverse `y = sum_{k < r} v_k (u_k . b) / s_k`, `r = min(max_rank,
/// #{s_k > rcond s_0})`.
///
/// # Errors
/// `None` for non-finite entries or when faer's SVD does not converge.
fn min_norm_solve(
    t: &[f64],
    dim: usize,
    b: &[f64],
    max_rank: usize,
    rcond: f64,
) -> Option<Vec<f64>> {
    if t.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let svd = MatRef::from_column_major_slice(t, dim, dim)
        .thin_svd()
        .ok()?;
    let (u, v, s) = (svd.U(), svd.V(), svd.S().column_vector());
    let s0 = s[0];
    let r = (0..max_rank.min(dim))
        .take_while(|&k| s[k] > rcond * s0 && s[k].is_finite())
        .count();
    let mut y = vec![0.0; dim];
    for k in 0..r {
        let c = u.col(k).iter().zip(b).map(|(ui, bi)| ui * bi).sum::<f64>() / s[k];
        for (yi, vi) in y.iter_mut().zip(v.col(k).iter()) {
            *yi += c * vi;
        }
    }
    Some(y)
}

/// Block-Toeplitz Laurent solve: for `A(eps) = sum_k eps^k A_k` (`blocks(k)` gives the
/// row-major `n x n` block `A_k`, `A_0` included) finds the pole order `s` by rank increments
/// and returns `(s, [alpha_{-s}, ..., alpha_K])` (blocks of length n, `K = params.terms`) of
/// `A(eps)^{-1} f`, from the minimum-norm solution of `T_L y = f e_s`, `L = K + 2s + 1`.
///
/// Works for any kernel with a power-series matrix (the divergence-free kernel's tests use it).
///
/// # Errors
/// `PoleOrderNotFound` when no increment reaches n up to `params.max_pole_order`;
/// `NonFiniteResult`.
pub(crate) fn laurent_solve(
    blocks: &dyn Fn(usize) -> Vec<f64>,
    n: usize,
    f: &[f64],
    params: &FlatLimitParams,
) -> Result<(usize, Vec<f64>), FlatLimitError> {
    let max_s = params.max_pole_order;
    let mut a: Vec<Vec<f64>> = Vec::new();
    let grow = |a: &mut Vec<Vec<f64>>, upto: usize| {
        while a.len() < upto {
            a.push(blocks(a.len()));
        }
    };
    // pole order by rank increments
    let mut prev_rank = 0usize;
    let mut pole = None;
    for l in 1..=max_s + 1 {
        grow(&mut a, l);
        let t = toeplitz(&a, n, l);
        let sv = singular_values(&t, n * l).ok_or(FlatLimitError::NonFiniteResult)?;
        let rank = rank(&sv, params.rank_tol);
        if rank.saturating_sub(prev_rank) >= n {
            pole = Some(l - 1);
            break;
        }
        prev_rank = rank;
    }
    let s = pole.ok_or(FlatLimitError::PoleOrderNotFound {
        max_pole_order: max_s,
    })?;
    let l = params.terms + 2 * s + 1;
    grow(&mut a, l);
    let dim = n * l;
    let fmax = f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let keep = (params.terms + s + 1) * n;
    if fmax == 0.0 {
        return Ok((s, vec![0.0; keep]));
    }
    // scale data to unit size for the solve, undo afterwards
    let mut b = vec![0.0; dim];
    for (bi, fi) in b[s * n..(s + 1) * n].iter_mut().zip(f) {
        *bi = fi / fmax;
    }
    // rank(T_L) = rank(T_{s+1}) + (L - s - 1) n once the increments have reached n
    let rank_l = prev_rank + (l - s) * n;
    let y = min_norm_solve(&toeplitz(&a, n, l), dim, &b, rank_l, params.rcond)
        .ok_or(FlatLimitError::NonFiniteResult)?;
    let alpha: Vec<f64> = y[..keep].iter().map(|v| v * fmax).collect();
    if alpha.iter().any(|v| !v.is_finite()) {
        return Err(FlatLimitError::NonFiniteResult);
    }
    Ok((s, alpha))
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

/// The flat limit (eps -> 0) of the MQ interpolant on 4 nodes in closed form: the interpolant
/// from `span{1, x, y, q}` with
///
/// `q(x) = sum_j w_j (|x_j|^2 |x|^2 + (x . x_j)^2)`, `w` the null vector of `[1, x_j, y_j]^T`
/// (`sum w_j = sum w_j x_j = 0`).
///
/// Derivation: with `phi = a0 + a1 eps r^2 + a2 eps^2 r^4 + ...` the coefficients behave as
/// `lambda = c w / eps^2 + O(1 / eps)`; the bounded part of the interpolant is a linear
/// polynomial plus `c [(2 a2 - a1^2 / a0) (w . |x_j|^2) |x|^2 + 4 a2 sum_j w_j (x . x_j)^2]`,
/// and for MQ (`a0, a1, a2 = 1, 1/2, -1/8`) both coefficients are `-c / 2`. (For the Gaussian the
/// first vanishes: de Boor and Ron's least interpolant, the known flat limit of GA.) The
/// quadratic part of `q` has `sum_i w_i q(x_i) = (w . |x|^2)^2 + |sum_i w_i x_i x_i^T|_F^2 > 0`
/// for non-collinear nodes, so the limit exists and is unique for every such stencil; on the
/// unit square `q` is `8 xy` and the limit is the bilinear interpolant (`rbf_mq`'s P0). Checked
/// against the general expansion [`interpolate`] at eps = 0 on random clouds (tests). About
/// 60 flops, no allocation.
///
/// # Errors
/// `NonFiniteInput`, `CoincidentNodes`, `CollinearNodes`, `NonFiniteResult`.
pub fn four_node_limit(
    nodes: &[[f64; 2]; 4],
    values: &[f64; 4],
    x: [f64; 2],
) -> Result<f64, FlatLimitError> {
    let finite = nodes.iter().all(|p| p[0].is_finite() && p[1].is_finite())
        && values.iter().all(|v| v.is_finite())
        && x[0].is_finite()
        && x[1].is_finite();
    if !finite {
        return Err(FlatLimitError::NonFiniteInput);
    }
    // coordinates relative to x, scaled to a unit largest node distance
    let mut rmax2: f64 = 0.0;
    let mut rmin2 = f64::INFINITY;
    for i in 0..4 {
        for j in i + 1..4 {
            let d = (nodes[i][0] - nodes[j][0]).powi(2) + (nodes[i][1] - nodes[j][1]).powi(2);
            rmax2 = rmax2.max(d);
            rmin2 = rmin2.min(d);
        }
    }
    if rmax2 == 0.0 || rmin2 < 1e-20 * rmax2 || !rmax2.is_finite() {
        return Err(FlatLimitError::CoincidentNodes);
    }
    let inv = 1.0 / rmax2.sqrt();
    let p = nodes.map(|n| [(n[0] - x[0]) * inv, (n[1] - x[1]) * inv]);
    // w_i = (-1)^i det(rows [1, x_k, y_k], k != i): twice the signed triangle areas
    let tri = |a: usize, b: usize, c: usize| -> f64 {
        (p[b][0] - p[a][0]) * (p[c][1] - p[a][1]) - (p[c][0] - p[a][0]) * (p[b][1] - p[a][1])
    };
    let w = [tri(1, 2, 3), -tri(0, 2, 3), tri(0, 1, 3), -tri(0, 1, 2)];
    let wmax = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // the largest triangle of 4 points within unit distance has area <= 0.43; demand a
    // non-degenerate one (relative area 1e-10)
    if wmax < 1e-10 {
        return Err(FlatLimitError::CollinearNodes);
    }
    let r2 = p.map(|n| n[0] * n[0] + n[1] * n[1]);
    let w2: f64 = (0..4).map(|j| w[j] * r2[j]).sum();
    let q = |y: [f64; 2]| -> f64 {
        let ry = y[0] * y[0] + y[1] * y[1];
        w2 * ry
            + (0..4)
                .map(|j| {
                    let d = y[0] * p[j][0] + y[1] * p[j][1];
                    w[j] * d * d
                })
                .sum::<f64>()
    };
    let qn = p.map(q);
    let wq: f64 = (0..4).map(|i| w[i] * qn[i]).sum();
    let wf: f64 = (0..4).map(|i| w[i] * values[i]).sum();
    let c3 = wf / wq;
    // the residual f - c3 q is linear on the nodes; fit it on the largest triangle (the nodes
    // other than argmax |w_i|) and evaluate at x (the origin, where q = 0)
    let drop = (0..4).fold(0, |b, i| if w[i].abs() > w[b].abs() { i } else { b });
    let k: Vec<usize> = (0..4).filter(|&i| i != drop).collect();
    let (a, b, c) = (k[0], k[1], k[2]);
    let g = |i: usize| values[i] - c3 * qn[i];
    // barycentric weights of the origin in triangle (a, b, c)
    let area = tri(a, b, c);
    let o = [0.0, 0.0];
    let sub = |u: [f64; 2], v: [f64; 2], z: [f64; 2]| -> f64 {
        (v[0] - u[0]) * (z[1] - u[1]) - (z[0] - u[0]) * (v[1] - u[1])
    };
    let la = sub(o, p[b], p[c]) / area;
    let lb = sub(p[a], o, p[c]) / area;
    let lc = sub(p[a], p[b], o) / area;
    let value = la * g(a) + lb * g(b) + lc * g(c);
    if value.is_finite() {
        Ok(value)
    } else {
        Err(FlatLimitError::NonFiniteResult)
    }
}

/// Quadrant of `d = p - target`: 0: (-,-), 1: (+,-), 2: (+,+), 3: (-,+) (`>= 0` counts as +),
/// matching the 4-node order of [`crate::interp::rbf_mq`].
#[inline]
fn quadrant(dx: f64, dy: f64) -> usize {
    match (dx >= 0.0, dy >= 0.0) {
        (false, false) => 0,
        (true, false) => 1,
        (true, true) => 2,
        (false, true) => 3,
    }
}

/// Indices of the nearest point in each quadrant around `target` within distance `max_dist`
/// (physical units), in quadrant order (see [`FlatLimitError::EmptyQuadrant`]). Non-finite
/// points are skipped.
///
/// # Errors
/// `NonFiniteInput` for a non-finite target; `EmptyQuadrant` for the first empty quadrant.
pub fn quadrant_stencil(
    points: &[[f64; 2]],
    target: [f64; 2],
    max_dist: f64,
) -> Result<[usize; 4], FlatLimitError> {
    if !(target[0].is_finite() && target[1].is_finite()) || max_dist.is_nan() {
        return Err(FlatLimitError::NonFiniteInput);
    }
    let lim = max_dist * max_dist;
    let mut best = [(f64::INFINITY, usize::MAX); 4];
    for (k, p) in points.iter().enumerate() {
        let (dx, dy) = (p[0] - target[0], p[1] - target[1]);
        let r2 = dx * dx + dy * dy;
        if !r2.is_finite() || r2 > lim {
            continue;
        }
        let q = quadrant(dx, dy);
        if r2 < best[q].0 {
            best[q] = (r2, k);
        }
    }
    let mut out = [0usize; 4];
    for (q, &(_, k)) in best.iter().enumerate() {
        if k == usize::MAX {
            return Err(FlatLimitError::EmptyQuadrant { quadrant: q });
        }
        out[q] = k;
    }
    Ok(out)
}

/// Particle -> grid: the flat-limit MQ value at grid node `target` from the nearest particle
/// per quadrant (within `max_dist`), eps in local units of that 4-node stencil.
///
/// # Errors
/// Any [`FlatLimitError`]; the caller then uses its kernel scheme and counts a fallback.
pub fn p2g(
    points: &[[f64; 2]],
    values: &[f64],
    target: [f64; 2],
    max_dist: f64,
    eps: f64,
    params: &FlatLimitParams,
) -> Result<FlatLimitValue, FlatLimitError> {
    if points.len() != values.len() {
        return Err(FlatLimitError::LengthMismatch);
    }
    let idx = quadrant_stencil(points, target, max_dist)?;
    let nodes = idx.map(|k| points[k]);
    let vals = idx.map(|k| values[k]);
    interpolate(&nodes, &vals, target, eps, params)
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::super::rbf_mq;
    use super::*;

    const SQUARE: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

    /// faer's SVD behind the rank rule and the minimum-norm solve: the singular values keep
    /// the Frobenius norm, and a rank-deficient consistent system (a duplicated column) gets
    /// its minimum-norm solution (the duplicated columns share the weight equally).
    #[test]
    fn singular_values_and_min_norm_solve() {
        let (m, n) = (5, 5);
        let a: Vec<f64> = (0..m * n)
            .map(|k| ((k * 7 + 3) % 11) as f64 - 5.0)
            .collect();
        let sv = singular_values(&a, n).expect("finite");
        let fro: f64 = a.iter().map(|x| x * x).sum();
        assert!((sv.iter().map(|x| x * x).sum::<f64>() - fro).abs() < 1e-12 * fro);
        assert!(sv.windows(2).all(|w| w[0] >= w[1]), "{sv:?}");
        let mut b = vec![0.0; 16];
        for j in 0..4 {
            for i in 0..4 {
                b[j * 4 + i] = ((i * 3 + j * 5) % 7) as f64 + if i == j { 2.0 } else { 0.0 };
            }
        }
        for i in 0..4 {
            b[3 * 4 + i] = b[i];
        }
        assert_eq!(rank(&singular_values(&b, 4).expect("finite"), 1e-10), 3);
        let xs = [1.0, -2.0, 0.5, 3.0];
        let rhs: Vec<f64> = (0..4)
            .map(|i| (0..4).map(|j| b[j * 4 + i] * xs[j]).sum())
            .collect();
        let x = min_norm_solve(&b, 4, &rhs, 4, 1e-12).expect("finite");
        assert!(
            (x[0] - x[3]).abs() < 1e-12 && (x[0] - 2.0).abs() < 1e-12,
            "{x:?}"
        );
        assert!(
            (x[1] + 2.0).abs() < 1e-12 && (x[2] - 0.5).abs() < 1e-12,
            "{x:?}"
        );
        let mut bad = b.clone();
        bad[5] = f64::NAN;
        assert!(singular_values(&bad, 4).is_none());
        assert!(min_norm_solve(&bad, 4, &rhs, 4, 1e-12).is_none());
    }

    /// Deterministic xorshift64* PRNG in [0, 1).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// The closed-form 4-node limit against the general Laurent expansion at eps = 0, on
    /// random clouds (one node per quadrant, as P2G picks them) and on the unit square.
    #[test]
    fn four_node_closed_form_matches_the_expansion() {
        let p = FlatLimitParams {
            terms: 0,
            ..FlatLimitParams::default()
        };
        let f = [0.3, -1.2, 0.7, 2.0];
        for x in [[0.37, -0.61], [-0.75, 0.25], [0.0, 0.0]] {
            let c = four_node_limit(&SQUARE, &f, x).unwrap();
            let b = rbf_mq::cell_series(f, x[0], x[1])[0];
            assert!((c - b).abs() < 1e-14, "square {x:?}: {c} vs bilinear {b}");
        }
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut n, mut worst) = (0, 0.0f64);
        for _ in 0..20_000 {
            let q = |sx: f64, sy: f64, r: &mut Rng| [sx * r.next(), sy * r.next()];
            let nodes = [
                q(-1.0, -1.0, &mut rng),
                q(1.0, -1.0, &mut rng),
                q(1.0, 1.0, &mut rng),
                q(-1.0, 1.0, &mut rng),
            ];
            let vals = [rng.next(), rng.next() - 0.5, 2.0 * rng.next(), -rng.next()];
            let (Ok(c), Ok(e)) = (
                four_node_limit(&nodes, &vals, [0.0, 0.0]),
                interpolate(&nodes, &vals, [0.0, 0.0], 0.0, &p),
            ) else {
                continue;
            };
            let scale = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let d = (c - e.value).abs() / scale;
            worst = worst.max(d);
            n += 1;
        }
        println!("closed form vs expansion: {n} stencils, worst relative difference {worst:.2e}");
        assert!(n > 15_000, "{n}");
        assert!(worst < 1e-8, "worst {worst}");
        // exact on linear data, translation invariant, and degenerate sets are refused
        let nodes = [[-0.3, -0.8], [0.9, -0.2], [0.4, 0.7], [-0.6, 0.5]];
        let lin = nodes.map(|n| 1.5 - 2.0 * n[0] + 0.25 * n[1]);
        let v = four_node_limit(&nodes, &lin, [0.1, -0.05]).unwrap();
        assert!((v - (1.5 - 0.2 - 0.0125)).abs() < 1e-13, "{v}");
        let shifted = nodes.map(|n| [n[0] + 1e3, n[1] - 7.0]);
        let (a, b) = (
            four_node_limit(&nodes, &f, [0.1, 0.2]).unwrap(),
            four_node_limit(&shifted, &f, [1e3 + 0.1, -6.8]).unwrap(),
        );
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]];
        assert_eq!(
            four_node_limit(&line, &f, [0.5, 0.5]),
            Err(FlatLimitError::CollinearNodes)
        );
        let twin = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            four_node_limit(&twin, &f, [0.5, 0.5]),
            Err(FlatLimitError::CoincidentNodes)
        );
    }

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

    #[test]
    fn quadrant_selection_and_errors() {
        let pts = [
            [0.5, 0.5],
            [-0.2, 0.1],
            [0.3, -0.4],
            [-0.6, -0.6],
            [0.1, 0.1],
            [-0.1, -0.1],
        ];
        assert_eq!(quadrant_stencil(&pts, [0.0, 0.0], 1.0), Ok([5, 2, 4, 1]));
        assert_eq!(
            quadrant_stencil(&pts[..2], [0.0, 0.0], 1.0),
            Err(FlatLimitError::EmptyQuadrant { quadrant: 0 })
        );
        assert_eq!(
            quadrant_stencil(&pts, [0.0, 0.0], 0.05),
            Err(FlatLimitError::EmptyQuadrant { quadrant: 0 })
        );
        let p = FlatLimitParams::default();
        assert_eq!(
            interpolate(&[], &[], [0.0, 0.0], 0.0, &p).err(),
            Some(FlatLimitError::TooFewNodes)
        );
        let dup = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            interpolate(&dup, &[1.0; 4], [0.2, 0.2], 0.0, &p).err(),
            Some(FlatLimitError::CoincidentNodes)
        );
        let one = interpolate(&[[0.3, 0.3]], &[2.5], [0.0, 0.0], 0.0, &p).expect("one");
        assert_eq!(one.value, 2.5);
        assert_eq!(
            interpolate(&SQUARE, &[1.0, 2.0, f64::NAN, 0.0], [0.0, 0.0], 0.0, &p).err(),
            Some(FlatLimitError::NonFiniteInput)
        );
        let big = interpolate(&SQUARE, &[1.0, 2.0, 3.0, 0.0], [0.0, 0.0], 0.05, &p);
        assert!(
            matches!(big, Err(FlatLimitError::EpsBeyondRadius { .. })),
            "{big:?}"
        );
    }

    /// Property test: 1e5 random particle clouds (degenerate draws mixed in) through the P2G
    /// path never give a non-finite value; fallbacks are counted by reason.
    #[test]
    fn random_clouds_never_non_finite() {
        let mut rng = Rng(0xDEAD_BEEF_CAFE_F00D);
        let p = FlatLimitParams::default();
        let n_clouds = 100_000;
        let mut fallbacks = std::collections::BTreeMap::<&str, usize>::new();
        let (mut ok, mut worst) = (0usize, 0.0f64);
        for c in 0..n_clouds {
            let scale = 10f64.powf(6.0 * rng.next() - 3.0);
            let mut u = |lo: f64, hi: f64| scale * (lo + (hi - lo) * rng.next());
            // 80 %: one particle per quadrant plus up to 5 extra; 20 %: 2..9 uniform particles
            let mut pts: Vec<[f64; 2]> = if c % 5 != 0 {
                let mut v = vec![
                    [u(-1.0, 0.0), u(-1.0, 0.0)],
                    [u(0.0, 1.0), u(-1.0, 0.0)],
                    [u(0.0, 1.0), u(0.0, 1.0)],
                    [u(-1.0, 0.0), u(0.0, 1.0)],
                ];
                let extra = (c / 5) % 6;
                v.extend((0..extra).map(|_| [u(-1.0, 1.0), u(-1.0, 1.0)]));
                v
            } else {
                (0..2 + (c / 5) % 8)
                    .map(|_| [u(-1.0, 1.0), u(-1.0, 1.0)])
                    .collect()
            };
            let k = pts.len();
            match c % 20 {
                // duplicate inside one quadrant (the nearest-per-quadrant rule drops one)
                3 => pts[k - 1] = pts[2],
                // near-collinear
                7 => pts
                    .iter_mut()
                    .for_each(|q| q[1] = 1e-9 * q[0] + 1e-12 * scale * q[1].signum()),
                // nearly coincident pair straddling the quadrant boundary x = 0
                11 => {
                    pts[0] = [-1e-14 * scale, -0.5 * scale];
                    pts[1] = [1e-14 * scale, -0.5 * scale];
                }
                // near-lattice
                13 => {
                    for (m, q) in pts.iter_mut().enumerate() {
                        let (i, j) = ((m % 3) as f64 - 1.0, (m / 3 % 3) as f64 - 1.0);
                        q[0] = scale * (i + 0.5 + 1e-3 * rng.next());
                        q[1] = scale * (j + 0.5 + 1e-3 * rng.next());
                    }
                }
                _ => {}
            }
            let vals: Vec<f64> = pts.iter().map(|_| 2.0 * rng.next() - 1.0).collect();
            let eps = if c % 2 == 0 {
                0.0
            } else {
                4e-3 * (2.0 * rng.next() - 1.0)
            };
            match p2g(&pts, &vals, [0.0, 0.0], 3.0 * scale, eps, &p) {
                Ok(v) => {
                    assert!(v.value.is_finite(), "cloud {c}: {v:?}");
                    worst = worst.max(v.value.abs());
                    ok += 1;
                }
                Err(e) => *fallbacks.entry(e.as_str()).or_default() += 1,
            }
        }
        let total_fb: usize = fallbacks.values().sum();
        eprintln!(
            "flat_limit 1e5 clouds: ok {ok}, fallbacks {total_fb} {fallbacks:?}, max |value| {worst:.3e}"
        );
        assert_eq!(ok + total_fb, n_clouds);
        assert!(ok > n_clouds / 2, "too many fallbacks: {fallbacks:?}");
    }
}
