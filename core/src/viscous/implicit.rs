//! Implicit (backward-Euler) viscous step on the MAC grid: `(I - dt nu lap_h) u* = u + dt f`.
//!
//! Same 5-point operator and wall treatment as [`super::grid`] (tangential mirror ghost
//! `2 U_wall - u`, wall-normal faces fixed at zero, periodic wrap), but unconditionally stable,
//! so the step is limited by the CFL number only. The matrix depends on dt: it is factorised
//! (faer sparse Cholesky, symbolic analysis once) per distinct dt and the factors are cached;
//! the adaptive step is rounded down onto the ladder `dt_ref 2^(-k/4)` so that only a handful
//! of distinct values ever occur.

use crate::grid::MacGrid;
use crate::scene::Side;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMat, Triplet};
use faer::{MatMut, Side as FaerSide};

/// How many factorisations (per component) are kept.
const CACHE: usize = 6;

/// One velocity component's system: unknown faces and their neighbour structure.
#[derive(Debug)]
struct Component {
    /// Face index of each unknown.
    faces: Vec<usize>,
    /// (row, col, coefficient a / h^2) for each off-diagonal coupling, row > col stored once.
    couplings: Vec<(usize, usize, f64)>,
    /// Sum of the coupling coefficients per unknown (including ghost terms).
    diag_coef: Vec<f64>,
    /// Wall-ghost right-hand side per unknown: 2 U_wall a / h^2 (times dt nu at solve time).
    ghost_rhs: Vec<f64>,
    symbolic: Option<SymbolicLlt<usize>>,
    cache: Vec<(f64, Llt<usize, f64>)>,
    rhs: Vec<f64>,
}

/// Error of the implicit viscous solve.
#[derive(Debug, Clone, thiserror::Error)]
#[error("implicit viscous factorisation failed: {0}")]
pub struct ImplicitError(String);

impl Component {
    fn factor(&mut self, dt_nu: f64) -> Result<usize, ImplicitError> {
        if let Some(k) = self.cache.iter().position(|(d, _)| *d == dt_nu) {
            return Ok(k);
        }
        let n = self.faces.len();
        let mut trip = Vec::with_capacity(n + self.couplings.len());
        for (r, &d) in self.diag_coef.iter().enumerate() {
            trip.push(Triplet::new(r, r, 1.0 + dt_nu * d));
        }
        for &(r, c, a) in &self.couplings {
            trip.push(Triplet::new(r, c, -dt_nu * a));
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(n, n, &trip)
            .map_err(|e| ImplicitError(format!("{e:?}")))?;
        if self.symbolic.is_none() {
            self.symbolic = Some(
                SymbolicLlt::try_new(a.symbolic(), FaerSide::Lower)
                    .map_err(|e| ImplicitError(format!("{e:?}")))?,
            );
        }
        let sym = self
            .symbolic
            .clone()
            .ok_or_else(|| ImplicitError("no symbolic".into()))?;
        let llt = Llt::try_new_with_symbolic(sym, a.as_ref(), FaerSide::Lower)
            .map_err(|e| ImplicitError(format!("{e:?}")))?;
        if self.cache.len() >= CACHE {
            self.cache.remove(0);
        }
        self.cache.push((dt_nu, llt));
        Ok(self.cache.len() - 1)
    }

    fn solve(
        &mut self,
        input: &[f64],
        out: &mut [f64],
        dt_nu: f64,
        dt_f: f64,
    ) -> Result<(), ImplicitError> {
        use faer::linalg::solvers::Solve;
        let k = self.factor(dt_nu)?;
        for (r, &f) in self.faces.iter().enumerate() {
            self.rhs[r] = input[f] + dt_f + dt_nu * self.ghost_rhs[r];
        }
        let n = self.rhs.len();
        self.cache[k]
            .1
            .solve_in_place(MatMut::from_column_major_slice_mut(&mut self.rhs, n, 1));
        out.iter_mut().for_each(|o| *o = 0.0);
        for (r, &f) in self.faces.iter().enumerate() {
            out[f] = self.rhs[r];
        }
        Ok(())
    }
}

/// The implicit viscous operator for both components.
#[derive(Debug)]
pub struct ImplicitViscous {
    u: Component,
    v: Component,
}

impl ImplicitViscous {
    /// Build the operator structure of `grid` (factorisations happen lazily per dt).
    pub fn new(grid: &MacGrid) -> ImplicitViscous {
        let (ax, ay) = (1.0 / (grid.dx * grid.dx), 1.0 / (grid.dy * grid.dy));
        let (nx, ny, nux) = (grid.nx, grid.ny, grid.nux);
        // u faces
        let mut u_index = vec![usize::MAX; grid.n_u()];
        let mut u_faces = Vec::new();
        for j in 0..ny {
            for i in 0..nux {
                if !grid.u_face_on_wall(i) {
                    u_index[j * nux + i] = u_faces.len();
                    u_faces.push(j * nux + i);
                }
            }
        }
        let mut u = Component {
            faces: u_faces.clone(),
            couplings: Vec::new(),
            diag_coef: vec![0.0; u_faces.len()],
            ghost_rhs: vec![0.0; u_faces.len()],
            symbolic: None,
            cache: Vec::new(),
            rhs: vec![0.0; u_faces.len()],
        };
        let (ub, ut) = (grid.wall_speed(Side::Bottom), grid.wall_speed(Side::Top));
        for (r, &f) in u_faces.iter().enumerate() {
            let (i, j) = (f % nux, f / nux);
            // x neighbours: faces i +- 1 (wall faces are known zeros)
            let xn = if grid.periodic_x() {
                [Some((i + nx - 1) % nx), Some((i + 1) % nx)]
            } else {
                [Some(i - 1), Some(i + 1)]
            };
            for ni in xn.into_iter().flatten() {
                u.diag_coef[r] += ax;
                let k = u_index[j * nux + ni];
                // each pair once, from its higher row (lower triangle)
                if k != usize::MAX && k < r {
                    u.couplings.push((r, k, ax));
                }
            }
            for (dj, wall) in [(-1isize, ub), (1, ut)] {
                let nj = j as isize + dj;
                if (0..ny as isize).contains(&nj) || grid.periodic_y() {
                    let nj = nj.rem_euclid(ny as isize) as usize;
                    u.diag_coef[r] += ay;
                    let k = u_index[nj * nux + i];
                    if k < r {
                        u.couplings.push((r, k, ay));
                    }
                } else {
                    // ghost 2 U - u: (ghost - u) = 2U - 2u
                    u.diag_coef[r] += 2.0 * ay;
                    u.ghost_rhs[r] += 2.0 * wall * ay;
                }
            }
        }
        // v faces
        let mut v_index = vec![usize::MAX; grid.n_v()];
        let mut v_faces = Vec::new();
        for j in 0..grid.nvy {
            if grid.v_face_on_wall(j) {
                continue;
            }
            for i in 0..nx {
                v_index[j * nx + i] = v_faces.len();
                v_faces.push(j * nx + i);
            }
        }
        let mut v = Component {
            faces: v_faces.clone(),
            couplings: Vec::new(),
            diag_coef: vec![0.0; v_faces.len()],
            ghost_rhs: vec![0.0; v_faces.len()],
            symbolic: None,
            cache: Vec::new(),
            rhs: vec![0.0; v_faces.len()],
        };
        let (vl, vr) = (grid.wall_speed(Side::Left), grid.wall_speed(Side::Right));
        for (r, &f) in v_faces.iter().enumerate() {
            let (i, j) = (f % nx, f / nx);
            let yn = if grid.periodic_y() {
                [Some((j + ny - 1) % ny), Some((j + 1) % ny)]
            } else {
                [Some(j - 1), Some(j + 1)]
            };
            for nj in yn.into_iter().flatten() {
                v.diag_coef[r] += ay;
                let k = v_index[nj * nx + i];
                // each pair once, from its higher row (lower triangle)
                if k != usize::MAX && k < r {
                    v.couplings.push((r, k, ay));
                }
            }
            for (di, wall) in [(-1isize, vl), (1, vr)] {
                let ni = i as isize + di;
                if (0..nx as isize).contains(&ni) || grid.periodic_x() {
                    let ni = ni.rem_euclid(nx as isize) as usize;
                    v.diag_coef[r] += ax;
                    let k = v_index[j * nx + ni];
                    if k < r {
                        v.couplings.push((r, k, ax));
                    }
                } else {
                    v.diag_coef[r] += 2.0 * ax;
                    v.ghost_rhs[r] += 2.0 * wall * ax;
                }
            }
        }
        // In a 2-cell periodic direction both neighbours are the same face; duplicate triplets
        // are summed by faer, which is the right double coupling. A 1-cell direction would
        // couple a face to itself: excluded by validation (nx, ny >= 2).
        ImplicitViscous { u, v }
    }

    /// Solve `(I - dt nu lap) out = in + dt f` for both components.
    ///
    /// # Errors
    /// [`ImplicitError`] if a factorisation fails (not expected: the matrix is SPD).
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &mut self,
        u: &[f64],
        v: &[f64],
        out_u: &mut [f64],
        out_v: &mut [f64],
        nu: f64,
        force: [f64; 2],
        dt: f64,
    ) -> Result<(), ImplicitError> {
        self.u.solve(u, out_u, dt * nu, dt * force[0])?;
        self.v.solve(v, out_v, dt * nu, dt * force[1])
    }
}

/// Round `dt` down onto the ladder `dt_ref 2^(-k/4)`, k = 0, 1, ... (keeps the number of
/// distinct implicit matrices small).
pub fn ladder(dt: f64, dt_ref: f64) -> f64 {
    if dt >= dt_ref {
        return dt_ref;
    }
    if dt.is_nan() || dt <= 0.0 {
        return dt;
    }
    let mut k = (4.0 * (dt_ref / dt).log2()).ceil();
    while dt_ref * (-k / 4.0).exp2() > dt {
        k += 1.0;
    }
    dt_ref * (-k / 4.0).exp2()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Boundary, Scene};

    #[test]
    fn ladder_rounds_down() {
        assert_eq!(ladder(1.0, 1.0), 1.0);
        let d = ladder(0.7, 1.0);
        assert!(d <= 0.7 && d > 0.7 / 2f64.powf(0.25), "{d}");
        assert_eq!(ladder(2.0, 1.0), 1.0);
    }

    #[test]
    fn couette_steady_profile_is_a_fixed_point() {
        // linear u = U y / H satisfies lap u = 0 with the mirror ghosts: unchanged by the solve
        let mut s = Scene::default();
        s.grid.nx = 6;
        s.grid.ny = 8;
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        s.boundaries.top = Boundary::Wall {
            velocity: [1.0, 0.0],
        };
        let g = MacGrid::from_scene(&s).unwrap();
        let mut iv = ImplicitViscous::new(&g);
        let u: Vec<f64> = (0..g.n_u())
            .map(|f| ((f / g.nux) as f64 + 0.5) * g.dy)
            .collect();
        let v = vec![0.0; g.n_v()];
        let (mut ou, mut ov) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
        iv.step(&u, &v, &mut ou, &mut ov, 0.1, [0.0, 0.0], 10.0)
            .unwrap();
        for (a, b) in ou.iter().zip(&u) {
            assert!((a - b).abs() < 1e-12, "{a} {b}");
        }
        assert!(ov.iter().all(|x| x.abs() < 1e-14));
    }
}

#[cfg(test)]
mod agreement {
    use super::*;
    use crate::particles::SplitMix64;
    use crate::scene::{Boundary, Scene};

    #[test]
    fn small_steps_agree_with_the_explicit_operator() {
        let mut s = Scene::default();
        s.grid.nx = 7;
        s.grid.ny = 5;
        s.boundaries.top = Boundary::Wall {
            velocity: [1.0, 0.0],
        };
        s.boundaries.left = Boundary::Wall {
            velocity: [0.0, 0.5],
        };
        let g = MacGrid::from_scene(&s).unwrap();
        let mut rng = SplitMix64(3);
        let mut u: Vec<f64> = (0..g.n_u()).map(|_| rng.next_f64()).collect();
        let mut v: Vec<f64> = (0..g.n_v()).map(|_| rng.next_f64()).collect();
        for j in 0..g.ny {
            for i in 0..g.nux {
                if g.u_face_on_wall(i) {
                    u[j * g.nux + i] = 0.0;
                }
            }
        }
        for j in 0..g.nvy {
            if g.v_face_on_wall(j) {
                (0..g.nx).for_each(|i| v[j * g.nx + i] = 0.0);
            }
        }
        let dt = 1e-6;
        let (mut eu, mut ev) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
        super::super::grid::step(&g, &u, &v, &mut eu, &mut ev, 1.0, [0.3, 0.2], dt);
        let (mut iu, mut iv) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
        ImplicitViscous::new(&g)
            .step(&u, &v, &mut iu, &mut iv, 1.0, [0.3, 0.2], dt)
            .unwrap();
        // the two agree to O(dt^2): the difference is tiny against the O(dt) change itself
        let change = eu
            .iter()
            .zip(&u)
            .chain(ev.iter().zip(&v))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        for (k, (a, b)) in eu.iter().zip(&iu).chain(ev.iter().zip(&iv)).enumerate() {
            assert!(
                (a - b).abs() < 1e-3 * change,
                "face {k}: {a} {b} (change {change})"
            );
        }
    }
}
