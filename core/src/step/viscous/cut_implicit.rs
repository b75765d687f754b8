//! The implicit viscous steps (the theta method of [`super::grid_implicit`]) in
//! `solids_method: cut`:
//! `(I - theta dt nu lap_cut) u* = u + dt f + (1 - theta) dt nu lap_cut u_n` with the
//! Shortley-Weller no-slip rows of the curved wall
//! ([`crate::grid::cut_stencil`]). The matrix is not symmetric: faer sparse LU, symbolic
//! analysis once, one numeric factor per distinct dt on the same ladder as `grid_implicit`
//! (the cache keeps a few). The unknowns are the active faces whose centre lies in the fluid;
//! the other active faces (centre in a solid, fluid fraction > 0) get the wall velocity 0
//! before the projection corrects them.

use super::grid_implicit::{Theta, ladder};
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

    /// Solve `(I - theta dt nu lap) out = input + dt f + (1 - theta) dt nu lap base`;
    /// `fixed`: the grid's current fixed values when a time-dependent inflow makes them differ
    /// from the rows' built `rhs` (the explicit share then uses them too: first order in time
    /// at a varying inflow only).
    #[allow(clippy::too_many_arguments)]
    fn solve(
        &mut self,
        input: &[f64],
        base: &[f64],
        out: &mut [f64],
        theta: Theta,
        dt_nu: f64,
        dt_f: f64,
        fixed: Option<&[f64]>,
    ) -> Result<(), String> {
        let th = theta.value();
        let implicit = th * dt_nu;
        let explicit = (1.0 - th) * dt_nu;
        let k = self.factor(implicit)?;
        for (r, row) in self.rows.iter().enumerate() {
            let known = fixed.map_or(row.rhs, |f| row.rhs_at(f));
            self.rhs[r] = if row.pinned {
                0.0
            } else {
                let mut b = input[row.face] + dt_f + implicit * known;
                if theta != Theta::BackwardEuler {
                    // a pinned neighbour is the wall value 0, as in the implicit share
                    let nb: f64 = row
                        .cols
                        .iter()
                        .filter(|&&(f, _)| !self.rows[self.index[f]].pinned)
                        .map(|&(f, a)| a * base[f])
                        .sum();
                    b += explicit * (nb + known - row.diag * base[row.face]);
                }
                b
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

/// The `grid_implicit` and `crank_nicolson` schemes on a cut-cell grid.
#[derive(Debug)]
pub struct CutImplicit {
    u: Rows,
    v: Rows,
    theta: Theta,
}

impl CutImplicit {
    /// The operator of `grid` for `theta`, None in `staircase` mode.
    pub fn new(grid: &MacGrid, theta: Theta) -> Option<CutImplicit> {
        let u = grid.cut_stencil(Component::U)?;
        let v = grid.cut_stencil(Component::V)?;
        Some(CutImplicit {
            u: Rows::new(u.rows, grid.n_u()),
            v: Rows::new(v.rows, grid.n_v()),
            theta,
        })
    }
}

impl super::ViscousStep for CutImplicit {
    fn scheme(&self) -> crate::scene::ViscousScheme {
        self.theta.scheme()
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

    fn reads_start_field(&self) -> bool {
        self.theta != Theta::BackwardEuler
    }

    fn old_impulse(&self) -> super::OldImpulse {
        super::OldImpulse::Input
    }

    fn grid(&mut self, grid: &MacGrid, io: super::GridInput<'_>) -> Result<(), String> {
        let (dt, nu, f, th) = (io.dt, io.nu, io.force, self.theta);
        let varies = grid.inflow_varies();
        let (fu, fv) = (
            varies.then_some(&grid.u_fixed[..]),
            varies.then_some(&grid.v_fixed[..]),
        );
        let (ru, rv) = rayon::join(
            || {
                self.u
                    .solve(io.u, io.base_u, io.out_u, th, dt * nu, dt * f[0], fu)
            },
            || {
                self.v
                    .solve(io.v, io.base_v, io.out_v, th, dt * nu, dt * f[1], fv)
            },
        );
        ru.and(rv)
            .map_err(|e| format!("cut-cell viscous factorisation failed: {e}"))
    }
}
