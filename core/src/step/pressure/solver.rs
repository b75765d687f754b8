//! Pressure projection on the MAC grid (seed eq. 3 on the grid).
//!
//! Solves `lap phi = div u*` on the fluid cells with `phi = p dt / rho`, zero normal gradient at
//! (`cut` mode: each face coefficient and flux weighted by the face's fluid fraction f, the
//! variational form of Batty, Bertails & Bridson 2007; symmetric, still factorised once),
//! walls, solid surfaces and inflows, `phi = 0` on outflow faces (ghost `-phi`), then corrects `u = u* - grad phi` (discretely divergence-free) and returns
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

use crate::cholesky::{Factor, Symbolic};
use crate::grid::MacGrid;
use faer::sparse::{SparseColMat, Triplet};

/// `(u, v) -= scale * grad q` on the active faces, for a cell field given by `q_at` (None in
/// solid cells); beyond an outflow face `q = -q_inner` (`q = 0` on the face).
pub fn subtract_gradient(
    grid: &MacGrid,
    u: &mut [f64],
    v: &mut [f64],
    q_at: impl Fn(usize) -> Option<f64>,
    scale: f64,
) {
    let (nx, ny) = (grid.nx, grid.ny);
    for j in 0..ny {
        for i in 0..grid.nux {
            let k = j * grid.nux + i;
            if !grid.u_active(k) {
                continue;
            }
            // neighbours without integer division (this loop runs several times a step)
            let l = if i > 0 {
                Some(j * nx + i - 1)
            } else {
                grid.periodic_x().then_some(j * nx + nx - 1)
            };
            let r = if i < nx {
                Some(j * nx + i)
            } else {
                grid.periodic_x().then_some(j * nx)
            };
            if let Some((a, b)) = pair(l.and_then(&q_at), r.and_then(&q_at)) {
                u[k] -= scale * (b - a) / grid.dx;
            }
        }
    }
    for j in 0..grid.nvy {
        for i in 0..nx {
            let k = j * nx + i;
            if !grid.v_active(k) {
                continue;
            }
            let d = if j > 0 {
                Some((j - 1) * nx + i)
            } else {
                grid.periodic_y().then_some((ny - 1) * nx + i)
            };
            let t = if j < ny {
                Some(j * nx + i)
            } else {
                grid.periodic_y().then_some(i)
            };
            if let Some((a, b)) = pair(d.and_then(&q_at), t.and_then(&q_at)) {
                v[k] -= scale * (b - a) / grid.dy;
            }
        }
    }
}

/// Both neighbours' phi, with the Dirichlet ghost `-phi` where one is beyond an outflow face.
fn pair(a: Option<f64>, b: Option<f64>) -> Option<(f64, f64)> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a, b)),
        (Some(a), None) => Some((a, -a)),
        (None, Some(b)) => Some((-b, b)),
        (None, None) => None,
    }
}

/// True when u-face `k` lies on the (non-periodic) left or right side.
fn outside_u(grid: &MacGrid, k: usize) -> bool {
    let i = k % grid.nux;
    !grid.periodic_x() && (i == 0 || i == grid.nx)
}

/// True when v-face `k` lies on the (non-periodic) bottom or top side.
fn outside_v(grid: &MacGrid, k: usize) -> bool {
    let j = k / grid.nx;
    !grid.periodic_y() && (j == 0 || j == grid.ny)
}

fn right_face(grid: &MacGrid, i: usize) -> usize {
    if grid.periodic_x() {
        (i + 1) % grid.nx
    } else {
        i + 1
    }
}

fn top_face(grid: &MacGrid, j: usize) -> usize {
    if grid.periodic_y() {
        (j + 1) % grid.ny
    } else {
        j + 1
    }
}

fn left_cell(grid: &MacGrid, i: usize, j: usize) -> Option<usize> {
    let nx = grid.nx;
    (i > 0 || grid.periodic_x()).then(|| j * nx + (i + nx - 1) % nx)
}

fn right_cell(grid: &MacGrid, i: usize, j: usize) -> Option<usize> {
    let nx = grid.nx;
    (i + 1 < nx || grid.periodic_x()).then(|| j * nx + (i + 1) % nx)
}

fn below_cell(grid: &MacGrid, i: usize, j: usize) -> Option<usize> {
    let (nx, ny) = (grid.nx, grid.ny);
    (j > 0 || grid.periodic_y()).then(|| ((j + ny - 1) % ny) * nx + i)
}

fn above_cell(grid: &MacGrid, i: usize, j: usize) -> Option<usize> {
    let (nx, ny) = (grid.nx, grid.ny);
    (j + 1 < ny || grid.periodic_y()).then(|| ((j + 1) % ny) * nx + i)
}

/// Why the pressure operator could not be factorised.
#[derive(Debug, Clone, thiserror::Error)]
pub enum PressureError {
    /// The domain has no fluid cell.
    #[error("no fluid cells")]
    NoFluid,
    /// The operator could not be assembled.
    #[error("assembly failed: {0}")]
    Assembly(String),
    /// The Cholesky factorisation failed.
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
    llt: Factor,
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
        // Dirichlet p = 0 at outflow faces makes the operator definite; otherwise it is singular
        // (constants).
        let singular = !(0..grid.n_u()).any(|k| grid.u_active(k) && outside_u(grid, k))
            && !(0..grid.n_v()).any(|k| grid.v_active(k) && outside_v(grid, k));
        for (row, &c) in cells.iter().enumerate() {
            let (i, j) = (c % nx, c / nx);
            let mut diag = 0.0;
            // (face active?, neighbour cell or None = beyond an outflow face, coefficient)
            // the coefficient is weighted by the face's fluid fraction in `cut` mode (Batty,
            // Bertails & Bridson 2007; 1 for the staircase, an exact no-op)
            let (kl, kr) = (j * grid.nux + i, j * grid.nux + right_face(grid, i));
            let (kb, kt) = (j * nx + i, top_face(grid, j) * nx + i);
            let faces = [
                (
                    grid.u_active(kl),
                    left_cell(grid, i, j),
                    ax * grid.u_weight(kl),
                ),
                (
                    grid.u_active(kr),
                    right_cell(grid, i, j),
                    ax * grid.u_weight(kr),
                ),
                (
                    grid.v_active(kb),
                    below_cell(grid, i, j),
                    ay * grid.v_weight(kb),
                ),
                (
                    grid.v_active(kt),
                    above_cell(grid, i, j),
                    ay * grid.v_weight(kt),
                ),
            ];
            for (active, nbc, a) in faces {
                if !active {
                    continue; // Neumann: wall, solid surface or inflow
                }
                match nbc {
                    Some(nc) => {
                        let k = index[nc];
                        if k == usize::MAX {
                            continue;
                        }
                        diag += a;
                        // lower triangle only (Side::Lower)
                        if k > row {
                            trip.push(Triplet::new(k, row, -a));
                        }
                    }
                    // p = 0 on the outflow face: ghost -p
                    None => diag += 2.0 * a,
                }
            }
            if singular && row == 0 {
                diag += ax;
            }
            trip.push(Triplet::new(row, row, diag));
        }
        // A 2-cell periodic direction makes left == right: duplicate triplets are summed by faer,
        // which is the correct double coupling.
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
            .map_err(|e| PressureError::Assembly(format!("{e:?}")))?;
        let symbolic = Symbolic::new(&a).map_err(PressureError::Factorisation)?;
        let llt = Factor::new(&symbolic, &a).map_err(PressureError::Factorisation)?;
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
        self.llt.solve_in_place(&mut self.rhs);
        let phi = &self.rhs;
        // gauge: zero mean in closed domains; the outflow fixes p otherwise
        let mean = if self.singular {
            phi.iter().sum::<f64>() / n as f64
        } else {
            0.0
        };
        let phi_at = |c: usize| -> Option<f64> {
            let k = self.index[c];
            (k != usize::MAX).then(|| phi[k])
        };
        subtract_gradient(grid, u, v, phi_at, 1.0);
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
            let k = j * grid.nux + i;
            // cut cells: a face closed by a solid (fraction 0) between two cut cells is fixed
            if grid.cut.is_some() && !grid.u_active(k) {
                continue;
            }
            if fluid(a) && fluid(b) {
                u[k] += scale * (p[b] - p[a]) / grid.dx;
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
            if grid.cut.is_some() && !grid.v_active(j * nx + i) {
                continue;
            }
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
        grid.apply_fixed(&mut u, &mut v);
        grid.fill_ghosts(&mut u, &mut v, crate::grid::Ghost::Mirror);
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
