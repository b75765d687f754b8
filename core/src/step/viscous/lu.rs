//! Sparse LU `P A Q = L U` (faer's low-level API) with the solve's scratch allocated once, for
//! the non-symmetric cut-cell viscous operator (the Shortley-Weller rows of
//! docs/design/cut-cells.md section 3): symbolic analysis once, one numeric factor per dt.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::SparseColMat;
use faer::sparse::linalg::lu::{LuRef, NumericLu, SymbolicLu, factorize_symbolic_lu};
use faer::{Conj, MatMut, Par};
use std::sync::Arc;

/// Ordering and structure of a sparsity pattern, shared by the numeric factors.
#[derive(Debug, Clone)]
pub struct LuSymbolic(Arc<SymbolicLu<usize>>);

impl LuSymbolic {
    /// Analyse the pattern of `a`.
    ///
    /// # Errors
    /// faer's message when the analysis fails.
    pub fn new(a: &SparseColMat<usize, f64>) -> Result<LuSymbolic, String> {
        factorize_symbolic_lu(a.symbolic(), Default::default())
            .map(|s| LuSymbolic(Arc::new(s)))
            .map_err(|e| format!("{e:?}"))
    }
}

/// A numeric LU factor with its solve scratch.
pub struct LuFactor {
    symbolic: Arc<SymbolicLu<usize>>,
    numeric: NumericLu<usize, f64>,
    scratch: MemBuffer,
    par: Par,
}

impl std::fmt::Debug for LuFactor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LuFactor")
            .field("n", &self.symbolic.nrows())
            .finish()
    }
}

impl LuFactor {
    /// Factorise `a` (the pattern of `symbolic`; partial pivoting).
    ///
    /// # Errors
    /// faer's message when `a` is singular or memory runs out.
    pub fn new(symbolic: &LuSymbolic, a: &SparseColMat<usize, f64>) -> Result<LuFactor, String> {
        let par = faer::get_global_parallelism();
        let s = &symbolic.0;
        let mut numeric = NumericLu::new();
        let mut buf =
            MemBuffer::try_new(s.factorize_numeric_lu_scratch::<f64>(par, Default::default()))
                .map_err(|e| format!("{e:?}"))?;
        s.factorize_numeric_lu::<f64>(
            &mut numeric,
            a.as_ref(),
            par,
            MemStack::new(&mut buf),
            Default::default(),
        )
        .map_err(|e| format!("{e:?}"))?;
        let scratch = MemBuffer::try_new(s.solve_in_place_scratch::<f64>(1, par))
            .map_err(|e| format!("{e:?}"))?;
        Ok(LuFactor {
            symbolic: s.clone(),
            numeric,
            scratch,
            par,
        })
    }

    /// Solve `A x = rhs` in place.
    pub fn solve_in_place(&mut self, rhs: &mut [f64]) {
        let n = rhs.len();
        LuRef::<usize, f64>::new_unchecked(&self.symbolic, &self.numeric).solve_in_place_with_conj(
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
    fn solves_a_non_symmetric_system() {
        // 3 x_i - x_{i-1} - 2 x_{i+1} = b_i (an M-matrix row, not symmetric)
        let n = 40;
        let mut t = Vec::new();
        for i in 0..n {
            t.push(Triplet::new(i, i, 3.0));
            if i > 0 {
                t.push(Triplet::new(i, i - 1, -1.0));
            }
            if i + 1 < n {
                t.push(Triplet::new(i, i + 1, -2.0));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &t).unwrap();
        let mut f = LuFactor::new(&LuSymbolic::new(&a).unwrap(), &a).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let mut x = b.clone();
        f.solve_in_place(&mut x);
        for i in 0..n {
            let ax = 3.0 * x[i]
                - if i > 0 { x[i - 1] } else { 0.0 }
                - if i + 1 < n { 2.0 * x[i + 1] } else { 0.0 };
            assert!((ax - b[i]).abs() < 1e-13, "{i}: {ax} vs {}", b[i]);
        }
    }
}
