//! Small dense linear algebra for the interpolation stencils (private to `interp`).
//!
//! Owns a one-sided Jacobi SVD (Hestenes) with a pseudo-inverse solve, and a partial-pivot LU
//! solve. Sizes here are tiny (N <= ~40), so clarity beats blocking. Column-major storage.
//! In tests it also provides double-double arithmetic for independent high-precision checks.
//! Depends on nothing.

/// Singular value decomposition `A = U diag(s) V^T` of an `m x n` matrix, `m >= n`.
pub(crate) struct Svd {
    /// Rows of A.
    pub m: usize,
    /// Columns of A.
    pub n: usize,
    /// Left singular vectors, column-major `m x n` (zero columns where `s == 0`).
    pub u: Vec<f64>,
    /// Singular values (unsorted, `>= 0`).
    pub s: Vec<f64>,
    /// Right singular vectors, column-major `n x n`.
    pub v: Vec<f64>,
}

/// One-sided Jacobi SVD of the column-major `m x n` matrix `a` (`m >= n`).
///
/// Converges to relative orthogonality 1e-15 or stops after 60 sweeps (never reached for the
/// sizes used here). Non-finite input gives non-finite singular values; callers check.
pub(crate) fn svd(mut a: Vec<f64>, m: usize, n: usize) -> Svd {
    debug_assert!(m >= n && a.len() == m * n);
    let mut v = vec![0.0; n * n];
    for j in 0..n {
        v[j * n + j] = 1.0;
    }
    let mut norms: Vec<f64> = (0..n)
        .map(|j| a[j * m..(j + 1) * m].iter().map(|x| x * x).sum())
        .collect();
    let tol = 1e-15;
    for _sweep in 0..60 {
        let mut rotated = false;
        for p in 0..n {
            for q in p + 1..n {
                let (alpha, beta) = (norms[p], norms[q]);
                if alpha == 0.0 || beta == 0.0 {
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
                let (vp, vq) = col_pair(&mut v, n, p, q);
                for (x, y) in vp.iter_mut().zip(vq.iter_mut()) {
                    let (xp, yq) = (*x, *y);
                    *x = c * xp - s * yq;
                    *y = s * xp + c * yq;
                }
                norms[p] = cp.iter().map(|x| x * x).sum();
                norms[q] = cq.iter().map(|x| x * x).sum();
            }
        }
        if !rotated {
            break;
        }
    }
    let mut s = vec![0.0; n];
    for j in 0..n {
        let col = &mut a[j * m..(j + 1) * m];
        let nrm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        s[j] = nrm;
        if nrm > 0.0 {
            col.iter_mut().for_each(|x| *x /= nrm);
        }
    }
    Svd { m, n, u: a, s, v }
}

/// Two distinct columns `p < q` of a column-major matrix with `m` rows, mutably.
fn col_pair(a: &mut [f64], m: usize, p: usize, q: usize) -> (&mut [f64], &mut [f64]) {
    let (lo, hi) = a.split_at_mut(q * m);
    (&mut lo[p * m..(p + 1) * m], &mut hi[..m])
}

impl Svd {
    /// Largest singular value.
    pub fn max_sv(&self) -> f64 {
        self.s.iter().fold(0.0, |acc, &x| acc.max(x))
    }

    /// Numerical rank: singular values above `rel_tol * max_sv`.
    pub fn rank(&self, rel_tol: f64) -> usize {
        let cut = rel_tol * self.max_sv();
        self.s.iter().filter(|&&x| x > cut).count()
    }

    /// Minimum-norm least-squares solution `x = V diag(1/s) U^T b`, singular values below
    /// `rcond * max_sv` treated as zero.
    pub fn solve(&self, b: &[f64], rcond: f64) -> Vec<f64> {
        let cut = rcond * self.max_sv();
        let mut x = vec![0.0; self.n];
        for j in 0..self.n {
            if self.s[j] <= cut {
                continue;
            }
            let uj = &self.u[j * self.m..(j + 1) * self.m];
            let coef = uj.iter().zip(b).map(|(u, b)| u * b).sum::<f64>() / self.s[j];
            let vj = &self.v[j * self.n..(j + 1) * self.n];
            x.iter_mut().zip(vj).for_each(|(x, v)| *x += coef * v);
        }
        x
    }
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
        Dd { hi: s, lo: (a - (s - bb)) + (b - bb) }
    }

    fn quick(a: f64, b: f64) -> Dd {
        let s = a + b;
        Dd { hi: s, lo: b - (s - a) }
    }

    impl Dd {
        pub fn new(x: f64) -> Self {
            Dd { hi: x, lo: 0.0 }
        }
        pub fn to_f64(self) -> f64 {
            self.hi + self.lo
        }
        pub fn abs(self) -> Self {
            if self.hi < 0.0 { -self } else { self }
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
            Dd { hi: -self.hi, lo: -self.lo }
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
    fn svd_reconstructs_and_solves() {
        let (m, n) = (5, 4);
        let a: Vec<f64> = (0..m * n).map(|k| ((k * 7 + 3) % 11) as f64 - 5.0).collect();
        let d = svd(a.clone(), m, n);
        for i in 0..m {
            for j in 0..n {
                let r: f64 = (0..n)
                    .map(|k| d.u[k * m + i] * d.s[k] * d.v[k * n + j])
                    .sum();
                assert!((r - a[j * m + i]).abs() < 1e-12);
            }
        }
        // rank-deficient: duplicate column
        let mut b = a.clone();
        for i in 0..m {
            b[3 * m + i] = b[i];
        }
        assert_eq!(svd(b, m, n).rank(1e-10), 3);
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
