//! Sparse Cholesky `A = L L^T` (faer's low-level API) with the solve's scratch memory allocated
//! once: the pressure and implicit viscous operators are factorised once and solved every
//! step, and a step allocates nothing (faer's high-level `Llt::solve_in_place` allocates its
//! scratch on every call; test `core/tests/allocation.rs`).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SparseColMat;
use faer::sparse::linalg::cholesky::{LltRef, SymbolicCholesky, factorize_symbolic_cholesky};
use faer::{Conj, MatMut, Par, Side};
use std::sync::Arc;

/// Ordering and elimination structure of a symmetric sparsity pattern (shared by the numeric
/// factors of matrices with that pattern).
#[derive(Debug, Clone)]
pub struct Symbolic(Arc<SymbolicCholesky<usize>>);

impl Symbolic {
    /// Analyse the lower triangle of `a`.
    ///
    /// # Errors
    /// faer's message when the analysis fails.
    pub fn new(a: &SparseColMat<usize, f64>) -> Result<Symbolic, String> {
        factorize_symbolic_cholesky(
            a.symbolic(),
            Side::Lower,
            Default::default(),
            Default::default(),
        )
        .map(|s| Symbolic(Arc::new(s)))
        .map_err(|e| format!("{e:?}"))
    }
}

/// A numeric factor `L` of a symmetric positive definite matrix, with its solve scratch.
pub struct Factor {
    symbolic: Arc<SymbolicCholesky<usize>>,
    values: Vec<f64>,
    scratch: MemBuffer,
    par: Par,
}

impl std::fmt::Debug for Factor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Factor")
            .field("n", &self.symbolic.nrows())
            .field("nnz_l", &self.values.len())
            .finish()
    }
}

impl Factor {
    /// Factorise `a` (lower triangle; the pattern of `symbolic`).
    ///
    /// # Errors
    /// faer's message when `a` is not positive definite or memory runs out.
    pub fn new(symbolic: &Symbolic, a: &SparseColMat<usize, f64>) -> Result<Factor, String> {
        let par = faer::get_global_parallelism();
        let s = &symbolic.0;
        let mut values = vec![0.0; s.len_val()];
        let mut buf =
            MemBuffer::try_new(s.factorize_numeric_llt_scratch::<f64>(par, Default::default()))
                .map_err(|e| format!("{e:?}"))?;
        s.factorize_numeric_llt::<f64>(
            &mut values,
            a.as_ref(),
            Side::Lower,
            Default::default(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|e| format!("{e:?}"))?;
        let scratch = MemBuffer::try_new(s.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| format!("{e:?}"))?;
        Ok(Factor {
            symbolic: s.clone(),
            values,
            scratch,
            par,
        })
    }

    /// Solve `A x = rhs` in place (two triangular solves with the stored factor).
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        let n = rhs.len();
        LltRef::<usize, f64>::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(rhs, n, 1),
            self.par,
            MemStack::new(&mut self.scratch),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::sparse::Triplet;

    #[test]
    fn solves_a_tridiagonal_system() {
        // -x_{i-1} + 3 x_i - x_{i+1} = b_i; check A x = b
        let n = 50;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 3.0));
            if i > 0 {
                t.push(Triplet::new(i, i - 1, -1.0));
                t.push(Triplet::new(i - 1, i, -1.0));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let mut f = Factor::new(&Symbolic::new(&a).unwrap(), &a).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        for i in 0..n {
            let ax = 3.0 * x[i]
                - if i > 0 { x[i - 1] } else { 0.0 }
                - if i + 1 < n { x[i + 1] } else { 0.0 };
            assert!((ax - b[i]).abs() < 1e-13, "{i}: {ax} vs {}", b[i]);
        }
    }
}
