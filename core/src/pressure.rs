//! Pressure projection on the MAC grid (seed eq. 3 on the grid).
//!
//! Solves `lap phi = div u*` on the fluid cells with `phi = p dt / rho`, zero normal gradient at
//! walls, then corrects `u = u* - grad phi` (discretely divergence-free) and returns
//! `p = rho phi / dt`. The matrix `-lap` depends only on the cell flags and boundary kinds: it is
//! assembled and factorised (faer sparse Cholesky, LL^T) **once** and every step costs two
//! triangular solves.
//!
//! A closed (all-Neumann) domain makes `-lap` singular with the constants as null space. We make
//! the right-hand side compatible (subtract its mean over the fluid cells), add `1/dx^2` to the
//! first diagonal entry (a "pin" that leaves the solution of the compatible system unchanged up to
//! the gauge), and finally remove the mean of p.
//!
//! Owns: assembly, factorisation, solve, correction. Must not depend on particles.

use crate::grid::MacGrid;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{MatMut, Side};

/// Why the pressure operator could not be factorised.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PressureError {
    #[error("no fluid cells")]
    NoFluid,
    #[error("assembly failed: {0}")]
    Assembly(String),
    #[error("Cholesky factorisation failed: {0}")]
    Factorisation(String),
}

/// Result of one projection.
#[derive(Debug, Clone, Copy, Default)]
pub struct ProjectionInfo {
    /// max |div u*| before the projection, 1/T.
    pub div_before: f64,
    /// max |div u| after the projection, 1/T.
    pub div_after: f64,
}

/// The factorised pressure operator and its workspaces.
pub struct PressureSolver {
    llt: Llt<usize, f64>,
    /// Unknown number of each cell (`usize::MAX` for solid cells).
    index: Vec<usize>,
    /// Cell of each unknown.
    cells: Vec<usize>,
    singular: bool,
    rhs: Vec<f64>,
}

impl std::fmt::Debug for PressureSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PressureSolver")
            .field("unknowns", &self.cells.len())
            .field("singular", &self.singular)
            .finish()
    }
}

impl PressureSolver {
    /// Assemble `-lap` on the fluid cells of `grid` and factorise it.
    ///
    /// # Errors
    /// [`PressureError`] when there is no fluid or the factorisation fails.
    pub fn new(grid: &MacGrid) -> Result<PressureSolver, PressureError> {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut index = vec![usize::MAX; nx * ny];
        let mut cells = Vec::new();
        for (c, &solid) in grid.solid.iter().enumerate().take(nx * ny) {
            if !solid {
                index[c] = cells.len();
                cells.push(c);
            }
        }
        let n = cells.len();
        if n == 0 {
            return Err(PressureError::NoFluid);
        }
        let (ax, ay) = (1.0 / (grid.dx * grid.dx), 1.0 / (grid.dy * grid.dy));
        let mut trip = Vec::with_capacity(5 * n);
        // No Dirichlet boundaries exist yet, so the operator is singular (constants).
        let singular = true;
        for (row, &c) in cells.iter().enumerate() {
            let (i, j) = (c % nx, c / nx);
            let mut diag = 0.0;
            let mut nb = |ni: Option<usize>,
                          nj: Option<usize>,
                          a: f64,
                          trip: &mut Vec<Triplet<usize, usize, f64>>| {
                if let (Some(ni), Some(nj)) = (ni, nj) {
                    let k = index[nj * nx + ni];
                    if k != usize::MAX {
                        diag += a;
                        if k != row {
                            // lower triangle only (Side::Lower)
                            if k > row {
                                trip.push(Triplet::new(k, row, -a));
                            }
                        }
                    }
                }
            };
            let px = grid.periodic_x();
            let py = grid.periodic_y();
            let left = if i > 0 {
                Some(i - 1)
            } else if px {
                Some(nx - 1)
            } else {
                None
            };
            let right = if i + 1 < nx {
                Some(i + 1)
            } else if px {
                Some(0)
            } else {
                None
            };
            let down = if j > 0 {
                Some(j - 1)
            } else if py {
                Some(ny - 1)
            } else {
                None
            };
            let up = if j + 1 < ny {
                Some(j + 1)
            } else if py {
                Some(0)
            } else {
                None
            };
            nb(left, Some(j), ax, &mut trip);
            nb(right, Some(j), ax, &mut trip);
            nb(Some(i), down, ay, &mut trip);
            nb(Some(i), up, ay, &mut trip);
            if singular && row == 0 {
                diag += ax;
            }
            trip.push(Triplet::new(row, row, diag));
        }
        // A 2-cell periodic direction makes left == right: duplicate triplets are summed by faer,
        // which is the correct double coupling.
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
            .map_err(|e| PressureError::Assembly(format!("{e:?}")))?;
        let symbolic = SymbolicLlt::try_new(a.symbolic(), Side::Lower)
            .map_err(|e| PressureError::Factorisation(format!("{e:?}")))?;
        let llt = Llt::try_new_with_symbolic(symbolic, a.as_ref(), Side::Lower)
            .map_err(|e| PressureError::Factorisation(format!("{e:?}")))?;
        Ok(PressureSolver {
            llt,
            index,
            cells,
            singular,
            rhs: vec![0.0; n],
        })
    }

    /// Number of unknowns.
    pub fn unknowns(&self) -> usize {
        self.cells.len()
    }

    /// Project (u, v) in place onto discretely divergence-free fields and write the pressure
    /// `p` (per cell, NaN in solids; mean zero) for step `dt` and density `rho`.
    pub fn project(
        &mut self,
        grid: &MacGrid,
        u: &mut [f64],
        v: &mut [f64],
        p: &mut [f64],
        dt: f64,
        rho: f64,
    ) -> ProjectionInfo {
        use faer::linalg::solvers::Solve;
        let nx = grid.nx;
        let mut div_before: f64 = 0.0;
        for (row, &c) in self.cells.iter().enumerate() {
            let d = grid.divergence(u, v, c % nx, c / nx);
            div_before = div_before.max(d.abs());
            // -lap phi = -div u*
            self.rhs[row] = -d;
        }
        if self.singular {
            let mean = self.rhs.iter().sum::<f64>() / self.rhs.len() as f64;
            self.rhs.iter_mut().for_each(|r| *r -= mean);
        }
        let n = self.rhs.len();
        self.llt
            .solve_in_place(MatMut::from_column_major_slice_mut(&mut self.rhs, n, 1));
        let phi = &self.rhs;
        let mean = phi.iter().sum::<f64>() / n as f64;
        let phi_at = |c: usize| -> Option<f64> {
            let k = self.index[c];
            (k != usize::MAX).then(|| phi[k])
        };
        // correct u-faces between fluid cells
        let px = grid.periodic_x();
        for j in 0..grid.ny {
            for i in 0..grid.nux {
                if grid.u_face_on_wall(i) {
                    continue;
                }
                let il = if i == 0 { nx - 1 } else { i - 1 };
                let ir = if px { i % nx } else { i };
                if let (Some(a), Some(b)) = (phi_at(j * nx + il), phi_at(j * nx + ir)) {
                    u[j * grid.nux + i] -= (b - a) / grid.dx;
                }
            }
        }
        let py = grid.periodic_y();
        for j in 0..grid.nvy {
            if grid.v_face_on_wall(j) {
                continue;
            }
            let jd = if j == 0 { grid.ny - 1 } else { j - 1 };
            let ju = if py { j % grid.ny } else { j };
            for i in 0..nx {
                if let (Some(a), Some(b)) = (phi_at(jd * nx + i), phi_at(ju * nx + i)) {
                    v[j * nx + i] -= (b - a) / grid.dy;
                }
            }
        }
        for (c, pc) in p.iter_mut().enumerate().take(grid.n_cells()) {
            *pc = match phi_at(c) {
                Some(f) => rho * (f - mean) / dt,
                None => f64::NAN,
            };
        }
        ProjectionInfo {
            div_before,
            div_after: grid.max_divergence(u, v),
        }
    }
}

/// Add `scale * grad p` to the faces between two fluid cells (the faces and differences the
/// projection corrects; wall-normal faces and faces next to solids are left alone). With
/// `scale = -dt / rho` this is the projection's correction for pressure `p`.
pub fn add_gradient(grid: &MacGrid, p: &[f64], scale: f64, u: &mut [f64], v: &mut [f64]) {
    let nx = grid.nx;
    let fluid = |c: usize| !grid.solid[c] && p[c].is_finite();
    let px = grid.periodic_x();
    for j in 0..grid.ny {
        for i in 0..grid.nux {
            if grid.u_face_on_wall(i) {
                continue;
            }
            let il = if i == 0 { nx - 1 } else { i - 1 };
            let ir = if px { i % nx } else { i };
            let (a, b) = (j * nx + il, j * nx + ir);
            if fluid(a) && fluid(b) {
                u[j * grid.nux + i] += scale * (p[b] - p[a]) / grid.dx;
            }
        }
    }
    let py = grid.periodic_y();
    for j in 0..grid.nvy {
        if grid.v_face_on_wall(j) {
            continue;
        }
        let jd = if j == 0 { grid.ny - 1 } else { j - 1 };
        let ju = if py { j % grid.ny } else { j };
        for i in 0..nx {
            let (a, b) = (jd * nx + i, ju * nx + i);
            if fluid(a) && fluid(b) {
                v[j * nx + i] += scale * (p[b] - p[a]) / grid.dy;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::SplitMix64;
    use crate::scene::{Boundary, Scene};

    fn check_projection(scene: &Scene) {
        let grid = MacGrid::from_scene(scene).unwrap();
        let mut ps = PressureSolver::new(&grid).unwrap();
        let mut rng = SplitMix64(7);
        let mut u: Vec<f64> = (0..grid.n_u()).map(|_| rng.next_f64() - 0.5).collect();
        let mut v: Vec<f64> = (0..grid.n_v()).map(|_| rng.next_f64() - 0.5).collect();
        for j in 0..grid.ny {
            for i in 0..grid.nux {
                if grid.u_face_on_wall(i) {
                    u[j * grid.nux + i] = 0.0;
                }
            }
        }
        for j in 0..grid.nvy {
            if grid.v_face_on_wall(j) {
                for i in 0..grid.nx {
                    v[j * grid.nx + i] = 0.0;
                }
            }
        }
        let mut p = vec![0.0; grid.n_cells()];
        let (u0, v0) = (u.clone(), v.clone());
        let info = ps.project(&grid, &mut u, &mut v, &mut p, 0.01, 1.0);
        let umax = u.iter().chain(v.iter()).fold(0.0f64, |m, x| m.max(x.abs()));
        // relative divergence: |div u| h / |u|max
        let rel = info.div_after * grid.h() / umax;
        assert!(rel <= 1e-10, "relative divergence after projection {rel}");
        assert!(info.div_before * grid.h() / umax > 0.1);
        let mean: f64 = p.iter().sum::<f64>() / p.len() as f64;
        assert!(mean.abs() < 1e-9 * p.iter().fold(0.0f64, |m, x| m.max(x.abs())));
        // the correction the projection applied is -dt/rho grad p (add_gradient)
        let (mut u2, mut v2) = (u0.clone(), v0.clone());
        add_gradient(&grid, &p, -0.01, &mut u2, &mut v2);
        let diff = u2
            .iter()
            .zip(&u)
            .chain(v2.iter().zip(&v))
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(
            diff <= 1e-12 * umax.max(1.0),
            "add_gradient differs by {diff}"
        );
    }

    #[test]
    fn projection_is_divergence_free_in_a_closed_box() {
        let mut s = Scene::default();
        s.grid.nx = 24;
        s.grid.ny = 17;
        check_projection(&s);
    }

    #[test]
    fn projection_is_divergence_free_periodic_in_x() {
        let mut s = Scene::default();
        s.grid.nx = 20;
        s.grid.ny = 8;
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        check_projection(&s);
    }

    #[test]
    fn projection_is_divergence_free_fully_periodic() {
        let mut s = Scene::default();
        s.grid.nx = 16;
        s.grid.ny = 16;
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        s.boundaries.top = Boundary::Periodic;
        s.boundaries.bottom = Boundary::Periodic;
        check_projection(&s);
    }
}
