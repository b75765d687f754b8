//! The implicit (backward-Euler) viscous step in `solids_method: cut`:
//! `(I - dt nu lap_cut) u* = u + dt f` with the Shortley-Weller no-slip rows of the curved wall
//! ([`crate::grid::cut_stencil`]). The matrix is not symmetric: faer sparse LU, symbolic
//! analysis once, one numeric factor per distinct dt on the same ladder as `grid_implicit`
//! (the cache keeps a few). The unknowns are the active faces whose centre lies in the fluid;
//! the other active faces (centre in a solid, fluid fraction > 0) get the wall velocity 0
//! before the projection corrects them.

use super::grid_implicit::ladder;
use super::lu::{LuFactor, LuSymbolic};
use crate::grid::MacGrid;
use crate::grid::cut_stencil::{Component, CutRow};
use faer::sparse::{SparseColMat, Triplet};

/// How many factorisations (per component) are kept.
const CACHE: usize = 6;

/// One component's rows, unknown numbering and factor cache.
#[derive(Debug)]
struct Rows {
    rows: Vec<CutRow>,
    /// Unknown number of each face (`usize::MAX` for the others).
    index: Vec<usize>,
    symbolic: Option<LuSymbolic>,
    cache: Vec<(f64, LuFactor)>,
    rhs: Vec<f64>,
}

impl Rows {
    fn new(rows: Vec<CutRow>, n_faces: usize) -> Rows {
        let mut index = vec![usize::MAX; n_faces];
        for (r, row) in rows.iter().enumerate() {
            index[row.face] = r;
        }
        let n = rows.len();
        Rows {
            rows,
            index,
            symbolic: None,
            cache: Vec::new(),
            rhs: vec![0.0; n],
        }
    }

    fn factor(&mut self, dt_nu: f64) -> Result<usize, String> {
        if let Some(k) = self.cache.iter().position(|(d, _)| *d == dt_nu) {
            return Ok(k);
        }
        let n = self.rows.len();
        let mut trip = Vec::with_capacity(5 * n);
        for (r, row) in self.rows.iter().enumerate() {
            if row.pinned {
                trip.push(Triplet::new(r, r, 1.0));
                continue;
            }
            trip.push(Triplet::new(r, r, 1.0 + dt_nu * row.diag));
            for &(f, a) in &row.cols {
                trip.push(Triplet::new(r, self.index[f], -dt_nu * a));
            }
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
            .map_err(|e| format!("{e:?}"))?;
        if self.symbolic.is_none() {
            self.symbolic = Some(LuSymbolic::new(&a)?);
        }
        let sym = self.symbolic.clone().ok_or("no symbolic analysis")?;
        let lu = LuFactor::new(&sym, &a)?;
        if self.cache.len() >= CACHE {
            self.cache.remove(0);
        }
        self.cache.push((dt_nu, lu));
        Ok(self.cache.len() - 1)
    }

    /// Solve for one component; `fixed`: the grid's current fixed values when a
    /// time-dependent inflow makes them differ from the rows' built `rhs`.
    fn solve(
        &mut self,
        input: &[f64],
        out: &mut [f64],
        dt_nu: f64,
        dt_f: f64,
        fixed: Option<&[f64]>,
    ) -> Result<(), String> {
        let k = self.factor(dt_nu)?;
        for (r, row) in self.rows.iter().enumerate() {
            let known = fixed.map_or(row.rhs, |f| row.rhs_at(f));
            self.rhs[r] = if row.pinned {
                0.0
            } else {
                input[row.face] + dt_f + dt_nu * known
            };
        }
        self.cache[k].1.solve_in_place(&mut self.rhs);
        out.iter_mut().for_each(|o| *o = 0.0);
        for (row, x) in self.rows.iter().zip(&self.rhs) {
            out[row.face] = *x;
        }
        Ok(())
    }
}

/// The `grid_implicit` scheme on a cut-cell grid.
#[derive(Debug)]
pub struct CutImplicit {
    u: Rows,
    v: Rows,
}

impl CutImplicit {
    /// The operator of `grid`, None in `staircase` mode.
    pub fn new(grid: &MacGrid) -> Option<CutImplicit> {
        let u = grid.cut_stencil(Component::U)?;
        let v = grid.cut_stencil(Component::V)?;
        Some(CutImplicit {
            u: Rows::new(u.rows, grid.n_u()),
            v: Rows::new(v.rows, grid.n_v()),
        })
    }
}

impl super::ViscousStep for CutImplicit {
    fn scheme(&self) -> crate::scene::ViscousScheme {
        crate::scene::ViscousScheme::GridImplicit
    }

    fn stable_dt(&self, _grid: &MacGrid, _nu: f64) -> f64 {
        f64::INFINITY
    }

    fn round_dt(&self, dt: f64, dt_ref: f64) -> f64 {
        ladder(dt, dt_ref)
    }

    fn incremental(&self) -> bool {
        true
    }

    fn old_impulse(&self) -> super::OldImpulse {
        super::OldImpulse::Input
    }

    fn grid(&mut self, grid: &MacGrid, io: super::GridInput<'_>) -> Result<(), String> {
        let (dt, nu, f) = (io.dt, io.nu, io.force);
        let varies = grid.inflow_varies();
        let (fu, fv) = (
            varies.then_some(&grid.u_fixed[..]),
            varies.then_some(&grid.v_fixed[..]),
        );
        let (ru, rv) = rayon::join(
            || self.u.solve(io.u, io.out_u, dt * nu, dt * f[0], fu),
            || self.v.solve(io.v, io.out_v, dt * nu, dt * f[1], fv),
        );
        ru.and(rv)
            .map_err(|e| format!("cut-cell viscous factorisation failed: {e}"))
    }
}
