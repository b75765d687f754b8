//! The cardinal basis of the divergence-free cell interpolant at a point (the G2P hot path):
//! the table's nonzero coefficients as sparse runs, combined with the corner data of any
//! number of fields without building a [`super::DivFreeCell`].

use std::sync::OnceLock;

use super::table::{DEG, powers, table};

/// Nonzero coefficients of the table as `(monomial, c)` runs, one run per `(poly, data var)`
/// (about 500 terms in all; the dense table holds 3072 slots); monomial `DEG px + py` is
/// `x^px y^py`.
struct SparseTable {
    terms: Vec<(u16, f64)>,
    /// Run of `(poly, var)` is `terms[start[8 poly + var]..start[8 poly + var + 1]]`.
    start: [usize; 49],
}

fn sparse_table() -> &'static SparseTable {
    static SPARSE: OnceLock<SparseTable> = OnceLock::new();
    SPARSE.get_or_init(|| {
        let tab = table();
        let mut terms = Vec::new();
        let mut start = [0usize; 49];
        for (poly, tp) in tab.iter().enumerate() {
            for (var, tv) in tp.iter().enumerate() {
                for (px, row) in tv.iter().enumerate() {
                    for (py, &c) in row.iter().enumerate() {
                        if c != 0.0 {
                            terms.push(((DEG * px + py) as u16, c));
                        }
                    }
                }
                start[8 * poly + var + 1] = terms.len();
            }
        }
        SparseTable { terms, start }
    })
}

/// Cardinal basis of the series at local `(x, y)`: `b[k][comp][var]` is the value of the
/// eps^k coefficient of component `comp` (0: u = P, 1: v = Q) for unit data in variable `var`
/// (`u1..u4, v1..v4`, node order of `rbf_mq`), for `k <= order` (higher orders are 0;
/// `order` is capped at 2).
///
/// Allocation-free and about 6x cheaper than building a [`DivFreeCell`]: the G2P hot path
/// combines it with the data of several fields (e.g. a velocity and its increment). The
/// value for local-unit data `d` is `u = sum_k eps^k sum_var b[k][0][var] d[var]` (use
/// `d = (u_k / hx, v_k / hy)` and multiply back by `hx`, `hy` for a physical `dx x dy` cell,
/// as [`DivFreeCell::physical`] does).
pub fn basis_at(x: f64, y: f64, order: usize) -> [[[f64; 8]; 2]; 3] {
    let st = sparse_table();
    let (xp, yp) = (powers(x), powers(y));
    let mut mono = [0.0; DEG * DEG];
    for (px, row) in mono.chunks_exact_mut(DEG).enumerate() {
        for (m, y) in row.iter_mut().zip(&yp) {
            *m = xp[px] * y;
        }
    }
    let mut b = [[[0.0; 8]; 2]; 3];
    for (k, bk) in b.iter_mut().enumerate().take(order.min(2) + 1) {
        for (comp, bc) in bk.iter_mut().enumerate() {
            let poly = 2 * k + comp;
            for (var, out) in bc.iter_mut().enumerate() {
                let run = &st.terms[st.start[8 * poly + var]..st.start[8 * poly + var + 1]];
                *out = run.iter().map(|&(m, c)| c * mono[m as usize]).sum();
            }
        }
    }
    b
}

/// Physical velocity `(u, v)` at local `(x, y)` of a `dx x dy` cell with corner velocities
/// `u`, `v` (node order of `rbf_mq`) for the shared eps (local units), from a basis of
/// [`basis_at`] (with `order >= 2` unless `eps == 0`). Equals
/// `DivFreeCell::physical(u, v, dx, dy).eval(x, y, eps)` up to rounding.
#[inline]
pub fn combine(
    b: &[[[f64; 8]; 2]; 3],
    u: [f64; 4],
    v: [f64; 4],
    dx: f64,
    dy: f64,
    eps: f64,
) -> [f64; 2] {
    let (hx, hy) = (0.5 * dx, 0.5 * dy);
    let mut d = [0.0; 8];
    for k in 0..4 {
        d[k] = u[k] / hx;
        d[k + 4] = v[k] / hy;
    }
    let mut out = [0.0; 2];
    for (comp, o) in out.iter_mut().enumerate() {
        let s = |k: usize| -> f64 { b[k][comp].iter().zip(&d).map(|(a, c)| a * c).sum() };
        let val = if eps == 0.0 {
            s(0)
        } else {
            s(0) + eps * (s(1) + eps * s(2))
        };
        *o = val * if comp == 0 { hx } else { hy };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::super::test_rng::Rng;
    use super::super::DivFreeCell;
    use super::*;

    #[test]
    fn sparse_basis_matches_cell_eval() {
        let mut r = Rng(0x1234_5678_9abc_def1);
        for _ in 0..200 {
            let u = [0; 4].map(|_| 2.0 * r.next() - 1.0);
            let v = [0; 4].map(|_| 2.0 * r.next() - 1.0);
            let (x, y) = (2.0 * r.next() - 1.0, 2.0 * r.next() - 1.0);
            let (dx, dy) = (0.5 + r.next(), 0.5 + r.next());
            let eps = 0.02 * (r.next() - 0.5);
            let cell = DivFreeCell::physical(u, v, dx, dy).eval(x, y, eps);
            let b = basis_at(x, y, 2);
            let [bu, bv] = combine(&b, u, v, dx, dy, eps);
            assert!((bu - cell.u).abs() < 1e-13 && (bv - cell.v).abs() < 1e-13);
            let flat = DivFreeCell::physical(u, v, dx, dy).eval(x, y, 0.0);
            let [fu, fv] = combine(&basis_at(x, y, 0), u, v, dx, dy, 0.0);
            assert!((fu - flat.u).abs() < 1e-13 && (fv - flat.v).abs() < 1e-13);
        }
    }
}
