//! Small dense linear algebra for the interpolation stencils (private to `interp`).
//!
//! Owns a one-sided Jacobi SVD (Hestenes) with a pseudo-inverse solve, and a partial-pivot LU
//! solve. Sizes here are tiny (N <= ~40), so clarity beats blocking. Column-major storage.
//! In tests it also provides double-double arithmetic for independent high-precision checks.
//! Depends on nothing.

/// Singular values of the column-major `m x n` matrix `a` (`m >= n`) by one-sided Jacobi
/// (Hestenes), unsorted.
///
/// Rotates until every column pair is orthogonal to rounding level (`m * EPS`) or 60 sweeps;
/// columns below 1e-17 of the largest are treated as zero. Non-finite input gives
/// non-finite values; callers check.
fn jacobi_singular_values(mut a: Vec<f64>, m: usize, n: usize) -> Vec<f64> {
    debug_assert!(m >= n && a.len() == m * n);
    let mut norms: Vec<f64> = (0..n)
        .map(|j| a[j * m..(j + 1) * m].iter().map(|x| x * x).sum())
        .collect();
    let tol = (m as f64 * f64::EPSILON).max(1e-15);
    for _sweep in 0..60 {
        let floor = 1e-34 * norms.iter().fold(0.0f64, |acc, &b| acc.max(b));
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let (alpha, beta) = (norms[p], norms[q]);
                if alpha <= floor || beta <= floor {
                    continue;
                }
                let (cp, cq) = col_pair(&mut a, m, p, q);
                let gamma: f64 = cp.iter().zip(cq.iter()).map(|(x, y)| x * y).sum();
                if gamma.abs() <= tol * (alpha * beta).sqrt() || !gamma.is_finite() {
                    continue;
                }
                rotated = true;
                let zeta = (beta - alpha) / (2.0 * gamma);
                let t = zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for (x, y) in cp.iter_mut().zip(cq.iter_mut()) {
                    let (xp, yq) = (*x, *y);
                    *x = c * xp - s * yq;
                    *y = s * xp + c * yq;
                }
                norms[p] = (alpha - t * gamma).max(0.0);
                norms[q] = beta + t * gamma;
            }
        }
        if !rotated {
            break;
        }
        // refresh the updated norms against drift once per sweep
        for (j, nrm) in norms.iter_mut().enumerate() {
            *nrm = a[j * m..(j + 1) * m].iter().map(|x| x * x).sum();
        }
    }
    norms.iter().map(|x| x.sqrt()).collect()
}

/// Numerical rank: singular values above `rel_tol * max`.
pub(crate) fn rank(sv: &[f64], rel_tol: f64) -> usize {
    let cut = rel_tol * sv.iter().fold(0.0f64, |a, &b| a.max(b));
    sv.iter().filter(|&&x| x > cut).count()
}

/// Two distinct columns `p < q` of a column-major matrix with `m` rows, mutably.
fn col_pair(a: &mut [f64], m: usize, p: usize, q: usize) -> (&mut [f64], &mut [f64]) {
    let (lo, hi) = a.split_at_mut(q * m);
    (&mut lo[p * m..(p + 1) * m], &mut hi[..m])
}

/// Householder reflector of `x` in place: on return `x[0] = beta`, `x[1..]` = the vector part
/// (implicit leading 1); returns `tau` (0 when `x` is already zero below the first entry).
fn householder(x: &mut [f64]) -> f64 {
    let tail: f64 = x[1..].iter().map(|v| v * v).sum();
    if tail == 0.0 {
        return 0.0;
    }
    let alpha = x[0];
    let norm = (alpha * alpha + tail).sqrt();
    let beta = if alpha >= 0.0 { -norm } else { norm };
    let scale = 1.0 / (alpha - beta);
    x[1..].iter_mut().for_each(|v| *v *= scale);
    x[0] = beta;
    (beta - alpha) / beta
}

/// Applies `I - tau v v^T` (`v = [1, vt...]`) to `y` (same length as `v`).
#[inline]
fn apply_reflector(vt: &[f64], tau: f64, y: &mut [f64]) {
    if tau == 0.0 {
        return;
    }
    let w = y[0] + vt.iter().zip(&y[1..]).map(|(a, b)| a * b).sum::<f64>();
    let tw = tau * w;
    y[0] -= tw;
    y[1..].iter_mut().zip(vt).for_each(|(b, a)| *b -= tw * a);
}

/// Householder QR with column pivoting in place, `A P = Q R`, for `steps` columns: on return
/// the upper triangle of `a` holds R, the reflectors sit below it, `c` has been overwritten by
/// `Q^T c`. Returns the permutation (`perm[j]` = original column of column j).
fn qrcp_in_place(a: &mut [f64], m: usize, n: usize, steps: usize, c: &mut [f64]) -> Vec<usize> {
    let mut perm: Vec<usize> = (0..n).collect();
    let mut nrm = vec![0.0; n];
    for k in 0..steps.min(m).min(n) {
        for (j, nj) in nrm.iter_mut().enumerate().skip(k) {
            *nj = a[j * m + k..(j + 1) * m].iter().map(|v| v * v).sum();
        }
        let p = (k..n).fold(k, |best, j| if nrm[j] > nrm[best] { j } else { best });
        if p != k {
            for i in 0..m {
                a.swap(k * m + i, p * m + i);
            }
            perm.swap(k, p);
        }
        let (left, right) = a.split_at_mut((k + 1) * m);
        let col = &mut left[k * m + k..];
        let tau = householder(col);
        let vt = &col[1..];
        for j in k + 1..n {
            apply_reflector(vt, tau, &mut right[(j - k - 1) * m + k..(j - k) * m]);
        }
        if !c.is_empty() {
            apply_reflector(vt, tau, &mut c[k..]);
        }
    }
    perm
}

/// Singular values of the column-major `m x n` matrix `a` (`m >= n`): pivoted QR, then
/// one-sided Jacobi on `R^T` (the pivoted R is graded, so Jacobi converges in few sweeps and
/// keeps high relative accuracy).
pub(crate) fn singular_values(mut a: Vec<f64>, m: usize, n: usize) -> Vec<f64> {
    debug_assert!(m >= n && a.len() == m * n);
    if a.iter().any(|v| !v.is_finite()) {
        return vec![f64::NAN; n];
    }
    qrcp_in_place(&mut a, m, n, n, &mut []);
    // R^T, column-major n x n: column i = row i of R
    let mut rt = vec![0.0; n * n];
    for i in 0..n {
        for j in i..n {
            rt[i * n + j] = a[j * m + i];
        }
    }
    jacobi_singular_values(rt, n, n)
}

/// Minimum-norm solution of `A x = b` for the column-major `m x n` matrix `a` by a complete
/// orthogonal decomposition: Householder QR with column pivoting `A P = Q R`, truncation to
/// rank `r = min(max_rank, #{|r_kk| > rcond |r_00|})`, then an LQ factorisation of the kept
/// rows `[R11 R12]`. Returns `(x, r)`.
pub(crate) fn min_norm_solve(
    mut a: Vec<f64>,
    m: usize,
    n: usize,
    b: &[f64],
    max_rank: usize,
    rcond: f64,
) -> (Vec<f64>, usize) {
    let mut c = b.to_vec();
    let steps = max_rank.min(m).min(n);
    let perm = qrcp_in_place(&mut a, m, n, steps, &mut c);
    let r00 = a[0].abs();
    let r = (0..steps)
        .take_while(|&k| {
            let rkk = a[k * m + k].abs();
            rkk > rcond * r00 && rkk > 0.0 && rkk.is_finite()
        })
        .count();
    // R1 = first r rows of R (r x n); M = R1^T (n x r, column-major: column i = row i of R1)
    let mut mt = vec![0.0; n * r];
    for i in 0..r {
        for j in i..n {
            mt[i * n + j] = a[j * m + i];
        }
    }
    let mut tau2 = vec![0.0; r];
    for k in 0..r {
        let (left, right) = mt.split_at_mut((k + 1) * n);
        let col = &mut left[k * n + k..];
        tau2[k] = householder(col);
        let vt = &col[1..];
        for j in k + 1..r {
            apply_reflector(vt, tau2[k], &mut right[(j - k - 1) * n + k..(j - k) * n]);
        }
    }
    // R2^T w = c[..r] (R2 = upper r x r of mt), forward substitution
    let mut z = vec![0.0; n];
    for i in 0..r {
        let mut acc = c[i];
        for j in 0..i {
            acc -= mt[i * n + j] * z[j];
        }
        z[i] = acc / mt[i * n + i];
    }
    // z = H_1 ... H_r [w; 0]
    for k in (0..r).rev() {
        let vt = &mt[k * n + k + 1..(k + 1) * n];
        apply_reflector(vt, tau2[k], &mut z[k..]);
    }
    let mut x = vec![0.0; n];
    for (j, &pj) in perm.iter().enumerate() {
        x[pj] = z[j];
    }
    (x, r)
}

/// Solves `A x = b` for a row-major `n x n` matrix by LU with partial pivoting.
///
/// # Errors
/// `None` when a pivot is exactly zero or non-finite.
#[cfg_attr(not(test), allow(dead_code))]
pub(crate) fn lu_solve(mut a: Vec<f64>, mut b: Vec<f64>, n: usize) -> Option<Vec<f64>> {
    for k in 0..n {
        let p = (k..n).max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))?;
        let piv = a[p * n + k];
        if piv == 0.0 || !piv.is_finite() {
            return None;
        }
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        for i in k + 1..n {
            let l = a[i * n + k] / piv;
            for j in k..n {
                a[i * n + j] -= l * a[k * n + j];
            }
            b[i] -= l * b[k];
        }
    }
    for k in (0..n).rev() {
        let mut acc = b[k];
        for j in k + 1..n {
            acc -= a[k * n + j] * b[j];
        }
        b[k] = acc / a[k * n + k];
    }
    Some(b)
}

/// Double-double arithmetic (about 32 significant digits), for test references only.
#[cfg(test)]
pub(crate) mod dd {
    use std::ops::{Add, Div, Mul, Neg, Sub};

    /// An unevaluated sum `hi + lo`, `|lo| <= ulp(hi)/2`.
    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    pub struct Dd {
        pub hi: f64,
        pub lo: f64,
    }

    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd {
            hi: s,
            lo: (a - (s - bb)) + (b - bb),
        }
    }

    fn quick(a: f64, b: f64) -> Dd {
        let s = a + b;
        Dd {
            hi: s,
            lo: b - (s - a),
        }
    }

    impl Dd {
        pub fn new(x: f64) -> Self {
            Dd { hi: x, lo: 0.0 }
        }
        pub fn to_f64(self) -> f64 {
            self.hi + self.lo
        }
        pub fn sqrt(self) -> Self {
            if self.hi <= 0.0 {
                return Dd::new(0.0);
            }
            let y = Dd::new(self.hi.sqrt());
            y + (self - y * y) / (y + y)
        }
    }

    impl Add for Dd {
        type Output = Dd;
        fn add(self, o: Dd) -> Dd {
            let s = two_sum(self.hi, o.hi);
            let t = two_sum(self.lo, o.lo);
            let s = quick(s.hi, s.lo + t.hi);
            quick(s.hi, s.lo + t.lo)
        }
    }
    impl Neg for Dd {
        type Output = Dd;
        fn neg(self) -> Dd {
            Dd {
                hi: -self.hi,
                lo: -self.lo,
            }
        }
    }
    impl Sub for Dd {
        type Output = Dd;
        fn sub(self, o: Dd) -> Dd {
            self + (-o)
        }
    }
    impl Mul for Dd {
        type Output = Dd;
        fn mul(self, o: Dd) -> Dd {
            let p = self.hi * o.hi;
            let e = self.hi.mul_add(o.hi, -p);
            quick(p, e + (self.hi * o.lo + self.lo * o.hi))
        }
    }
    impl Div for Dd {
        type Output = Dd;
        fn div(self, o: Dd) -> Dd {
            let q1 = self.hi / o.hi;
            let r = self - o * Dd::new(q1);
            let q2 = r.hi / o.hi;
            let r = r - o * Dd::new(q2);
            let q3 = r.hi / o.hi;
            quick(q1, q2) + Dd::new(q3)
        }
    }

    /// Gaussian elimination with partial pivoting, row-major `n x n`.
    pub fn solve(mut a: Vec<Dd>, mut b: Vec<Dd>, n: usize) -> Vec<Dd> {
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| a[i * n + k].hi.abs().total_cmp(&a[j * n + k].hi.abs()))
                .unwrap_or(k);
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
            for i in k + 1..n {
                let l = a[i * n + k] / a[k * n + k];
                for j in k..n {
                    a[i * n + j] = a[i * n + j] - l * a[k * n + j];
                }
                b[i] = b[i] - l * b[k];
            }
        }
        for k in (0..n).rev() {
            let mut acc = b[k];
            for j in k + 1..n {
                acc = acc - a[k * n + j] * b[j];
            }
            b[k] = acc / a[k * n + k];
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn singular_values_and_min_norm_solve() {
        let (m, n) = (5, 4);
        let a: Vec<f64> = (0..m * n)
            .map(|k| ((k * 7 + 3) % 11) as f64 - 5.0)
            .collect();
        // sum of squares of singular values = Frobenius norm^2
        let sv = singular_values(a.clone(), m, n);
        let fro: f64 = a.iter().map(|x| x * x).sum();
        assert!((sv.iter().map(|x| x * x).sum::<f64>() - fro).abs() < 1e-10 * fro);
        // rank-deficient square system: duplicate column, consistent rhs
        let mut b = vec![0.0; 16];
        for j in 0..4 {
            for i in 0..4 {
                b[j * 4 + i] = ((i * 3 + j * 5) % 7) as f64 + if i == j { 2.0 } else { 0.0 };
            }
        }
        for i in 0..4 {
            b[3 * 4 + i] = b[i];
        }
        assert_eq!(rank(&singular_values(b.clone(), 4, 4), 1e-10), 3);
        let xs = [1.0, -2.0, 0.5, 3.0];
        let rhs: Vec<f64> = (0..4)
            .map(|i| (0..4).map(|j| b[j * 4 + i] * xs[j]).sum())
            .collect();
        let (x, r) = min_norm_solve(b.clone(), 4, 4, &rhs, 4, 1e-12);
        assert_eq!(r, 3);
        // minimum-norm: the duplicated columns share the weight equally
        assert!(
            (x[0] - x[3]).abs() < 1e-12 && (x[0] - 2.0).abs() < 1e-12,
            "{x:?}"
        );
        assert!((x[1] + 2.0).abs() < 1e-12 && (x[2] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn lu_solves() {
        let a = vec![2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0];
        let x = lu_solve(a, vec![3.0, 5.0, 5.0], 3).expect("regular");
        for (xi, e) in x.iter().zip([1.0, 1.0, 1.0]) {
            assert!((xi - e).abs() < 1e-14);
        }
        assert!(lu_solve(vec![1.0, 1.0, 1.0, 1.0], vec![1.0, 2.0], 2).is_none());
    }

    #[test]
    fn dd_sqrt_and_div() {
        let two = dd::Dd::new(2.0);
        let r = two.sqrt();
        let e = r * r - two;
        assert!(e.to_f64().abs() < 1e-30);
        let q = dd::Dd::new(1.0) / dd::Dd::new(3.0);
        assert!((q * dd::Dd::new(3.0) - dd::Dd::new(1.0)).to_f64().abs() < 1e-31);
    }
}
