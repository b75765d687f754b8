//! The block-Toeplitz Laurent solve behind the flat-limit expansion (D §3.3): the pole order
//! `s = min{L - 1 : rank(T_L) - rank(T_{L-1}) = N}` by SVD rank increments (relative tolerance
//! `rank_tol`, 1e-10), then the minimum-norm solution of `T_L y = f e_s` at the known rank
//! `r = rank(T_{s+1}) + (L - s - 1) N` by the truncated-SVD pseudo-inverse
//! `y = V_r S_r^-1 U_r^T b` (faer's dense SVD throughout, sequential: [`svd`]).
//!
//! Kernel-agnostic: the caller supplies the blocks `A_k` of `A(eps) = sum_k eps^k A_k`.
//! Depends on faer's dense SVD only.

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::svd::{ComputeSvdVectors, svd as faer_svd, svd_scratch};
use faer::{Mat, MatRef, Par};

use super::{FlatLimitError, FlatLimitParams};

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

/// The singular vectors `(U, V)` of [`svd`], column-major `dim x dim`.
type Vectors = (Mat<f64>, Mat<f64>);

/// The SVD of the column-major `dim x dim` matrix `t` by faer's dense routine, on the calling
/// thread (`Par::Seq`: these matrices are at most a few hundred wide, and the solver calls
/// this from rayon workers, where nested parallelism only adds hand-offs): the singular values
/// (nonincreasing) and, with `vectors`, `U` and `V` (column-major, `dim x dim`).
///
/// # Errors
/// `None` for non-finite entries or when the SVD does not converge.
fn svd(t: &[f64], dim: usize, vectors: bool) -> Option<(Vec<f64>, Option<Vectors>)> {
    if t.iter().any(|v| !v.is_finite()) {
        return None;
    }
    let a = MatRef::from_column_major_slice(t, dim, dim);
    let which = if vectors {
        ComputeSvdVectors::Thin
    } else {
        ComputeSvdVectors::No
    };
    let mut buf = MemBuffer::try_new(svd_scratch::<f64>(
        dim,
        dim,
        which,
        which,
        Par::Seq,
        Default::default(),
    ))
    .ok()?;
    let mut s = Diag::<f64>::zeros(dim);
    let mut uv = vectors.then(|| (Mat::<f64>::zeros(dim, dim), Mat::<f64>::zeros(dim, dim)));
    let (u, v) = match uv.as_mut() {
        Some((u, v)) => (Some(u.as_mut()), Some(v.as_mut())),
        None => (None, None),
    };
    faer_svd(
        a,
        s.as_mut(),
        u,
        v,
        Par::Seq,
        MemStack::new(&mut buf),
        Default::default(),
    )
    .ok()?;
    let sv: Vec<f64> = s.column_vector().iter().copied().collect();
    Some((sv, uv))
}

/// Singular values (nonincreasing) of the column-major `dim x dim` matrix `t` ([`svd`]).
///
/// # Errors
/// `None` for non-finite entries or when the SVD does not converge.
fn singular_values(t: &[f64], dim: usize) -> Option<Vec<f64>> {
    svd(t, dim, false).map(|(s, _)| s)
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
    let (s, uv) = svd(t, dim, true)?;
    let (u, v) = uv?;
    let s0 = s[0];
    let r = (0..max_rank.min(dim))
        .take_while(|&k| s[k] > rcond * s0 && s[k].is_finite())
        .count();
    let mut y = vec![0.0; dim];
    for (k, sk) in s.iter().enumerate().take(r) {
        let c = u.col(k).iter().zip(b).map(|(ui, bi)| ui * bi).sum::<f64>() / sk;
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
