//! Implicit viscous steps on the MAC grid, the theta method
//! `(I - theta dt nu lap_h) u* = u + dt f + (1 - theta) dt nu lap_h u_n`: backward Euler
//! (`grid_implicit`, theta = 1, first order in dt, L-stable) and Crank-Nicolson
//! (`crank_nicolson`, theta = 1/2, second order; the explicit half acts on `u_n`, the field at
//! the start of the step without the old pressure impulse, so the incremental projection stays
//! second order in velocity: Van Kan 1986, Brown, Cortez & Minion 2001).
//!
//! Same 5-point operator and wall treatment as [`super::grid`] (tangential mirror ghost
//! `2 U_wall - u`, wall-normal faces fixed at zero, periodic wrap), but unconditionally stable,
//! so the step is limited by the CFL number only. The matrix depends on dt: it is factorised
//! (faer sparse Cholesky, symbolic analysis once) per distinct dt and the factors are cached;
//! the adaptive step is rounded down onto the ladder `dt_ref 2^(-k/4)` so that only a handful
//! of distinct values ever occur.

use crate::cholesky::{Factor, Symbolic};
use crate::grid::{MacGrid, Nb};
use faer::sparse::{SparseColMat, Triplet};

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
    symbolic: Option<Symbolic>,
    cache: Vec<(f64, Factor)>,
    rhs: Vec<f64>,
}

/// The theta of the theta method: the implicit share of the viscous operator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Theta {
    /// theta = 1: first order, L-stable (damps every mode).
    BackwardEuler,
    /// theta = 1/2: second order, A-stable (the stiffest modes are not damped: amplification
    /// `(1 - x/2) / (1 + x/2)` tends to -1 as `x = dt nu lambda` grows).
    CrankNicolson,
}

impl Theta {
    /// The implicit share theta.
    pub fn value(self) -> f64 {
        match self {
            Theta::BackwardEuler => 1.0,
            Theta::CrankNicolson => 0.5,
        }
    }

    /// The scene name of the scheme.
    pub fn scheme(self) -> crate::scene::ViscousScheme {
        match self {
            Theta::BackwardEuler => crate::scene::ViscousScheme::GridImplicit,
            Theta::CrankNicolson => crate::scene::ViscousScheme::CrankNicolson,
        }
    }
}

/// Error of the implicit viscous solve.
#[derive(Debug, Clone, thiserror::Error)]
#[error("implicit viscous factorisation failed: {0}")]
pub struct ImplicitError(String);

impl Component {
    /// The system of one component: unknowns are the active faces; neighbours from
    /// [`MacGrid::u_neighbours`] (fixed faces are Dirichlet values, ghosts `sign u + c`).
    fn build(
        n_faces: usize,
        active: impl Fn(usize) -> bool,
        neighbours: impl Fn(usize) -> [Nb; 4],
        coef: [f64; 4],
    ) -> Component {
        let mut index = vec![usize::MAX; n_faces];
        let mut faces = Vec::new();
        for (k, ix) in index.iter_mut().enumerate() {
            if active(k) {
                *ix = faces.len();
                faces.push(k);
            }
        }
        let n = faces.len();
        let mut c = Component {
            faces: faces.clone(),
            couplings: Vec::new(),
            diag_coef: vec![0.0; n],
            ghost_rhs: vec![0.0; n],
            symbolic: None,
            cache: Vec::new(),
            rhs: vec![0.0; n],
        };
        for (r, &f) in faces.iter().enumerate() {
            for (nb, a) in neighbours(f).into_iter().zip(coef) {
                match nb {
                    Nb::Face(kk) => {
                        c.diag_coef[r] += a;
                        let k = index[kk];
                        // each pair once, from its higher row (lower triangle)
                        if k < r {
                            c.couplings.push((r, k, a));
                        }
                    }
                    // (value - u) a
                    Nb::Value(x) => {
                        c.diag_coef[r] += a;
                        c.ghost_rhs[r] += x * a;
                    }
                    // (sign u + c - u) a
                    Nb::Ghost { sign, c: g } => {
                        c.diag_coef[r] += (1.0 - sign) * a;
                        c.ghost_rhs[r] += g * a;
                    }
                }
            }
        }
        c
    }

    /// Recompute the boundary right-hand side from the grid's current fixed values (a
    /// time-dependent inflow, [`MacGrid::set_inflow_time`]): the same sums as [`Component::build`],
    /// so unchanged values give the same bits; the matrix does not depend on them.
    fn refresh_boundary(&mut self, neighbours: impl Fn(usize) -> [Nb; 4], coef: [f64; 4]) {
        for (g, &f) in self.ghost_rhs.iter_mut().zip(&self.faces) {
            let mut sum = 0.0;
            for (nb, a) in neighbours(f).into_iter().zip(coef) {
                match nb {
                    Nb::Face(_) => {}
                    Nb::Value(x) => sum += x * a,
                    Nb::Ghost { c, .. } => sum += c * a,
                }
            }
            *g = sum;
        }
    }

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
            self.symbolic = Some(Symbolic::new(&a).map_err(ImplicitError)?);
        }
        let sym = self
            .symbolic
            .clone()
            .ok_or_else(|| ImplicitError("no symbolic".into()))?;
        let llt = Factor::new(&sym, &a).map_err(ImplicitError)?;
        if self.cache.len() >= CACHE {
            self.cache.remove(0);
        }
        self.cache.push((dt_nu, llt));
        Ok(self.cache.len() - 1)
    }

    /// `rhs += c lap_h x` over the unknowns (ghost and fixed-face terms included), `x` on the
    /// faces.
    fn add_laplacian(&mut self, x: &[f64], c: f64) {
        for (r, &f) in self.faces.iter().enumerate() {
            self.rhs[r] += c * (self.ghost_rhs[r] - self.diag_coef[r] * x[f]);
        }
        for &(r, k, a) in &self.couplings {
            let (fr, fk) = (self.faces[r], self.faces[k]);
            self.rhs[r] += c * a * x[fk];
            self.rhs[k] += c * a * x[fr];
        }
    }

    /// Solve `(I - theta dt nu lap) out = input + dt f + (1 - theta) dt nu lap base` (`base`
    /// only when theta < 1).
    fn solve(
        &mut self,
        input: &[f64],
        base: &[f64],
        out: &mut [f64],
        theta: Theta,
        dt_nu: f64,
        dt_f: f64,
    ) -> Result<(), ImplicitError> {
        let th = theta.value();
        let implicit = th * dt_nu;
        let k = self.factor(implicit)?;
        for (r, &f) in self.faces.iter().enumerate() {
            self.rhs[r] = input[f] + dt_f + implicit * self.ghost_rhs[r];
        }
        if theta != Theta::BackwardEuler {
            self.add_laplacian(base, (1.0 - th) * dt_nu);
        }
        self.cache[k].1.solve_in_place(&mut self.rhs);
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
        let u = Component::build(
            grid.n_u(),
            |k| grid.u_active(k),
            |k| grid.u_neighbours(k),
            [ax, ax, ay, ay],
        );
        let v = Component::build(
            grid.n_v(),
            |k| grid.v_active(k),
            |k| grid.v_neighbours(k),
            [ax, ax, ay, ay],
        );
        // In a 2-cell periodic direction both neighbours are the same face; duplicate triplets
        // are summed by faer, which is the right double coupling. A 1-cell direction would
        // couple a face to itself: excluded by validation (nx, ny >= 2).
        ImplicitViscous { u, v }
    }

    /// Re-read the fixed face values of `grid` into the right-hand sides (call after
    /// [`MacGrid::set_inflow_time`] when [`MacGrid::inflow_varies`]).
    pub fn refresh_boundary(&mut self, grid: &MacGrid) {
        let (ax, ay) = (1.0 / (grid.dx * grid.dx), 1.0 / (grid.dy * grid.dy));
        self.u
            .refresh_boundary(|k| grid.u_neighbours(k), [ax, ax, ay, ay]);
        self.v
            .refresh_boundary(|k| grid.v_neighbours(k), [ax, ax, ay, ay]);
    }

    /// Solve `(I - dt nu lap) out = in + dt f` for both components (backward Euler).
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
        self.theta_step(
            Theta::BackwardEuler,
            super::GridInput {
                u,
                v,
                base_u: u,
                base_v: v,
                out_u,
                out_v,
                nu,
                force,
                dt,
            },
        )
    }

    /// The theta step of both components.
    ///
    /// # Errors
    /// [`ImplicitError`] if a factorisation fails (not expected: the matrix is SPD).
    pub fn theta_step(
        &mut self,
        theta: Theta,
        io: super::GridInput<'_>,
    ) -> Result<(), ImplicitError> {
        let (dt, nu, f) = (io.dt, io.nu, io.force);
        // the two components are independent systems: solve them side by side
        let (ru, rv) = rayon::join(
            || {
                self.u
                    .solve(io.u, io.base_u, io.out_u, theta, dt * nu, dt * f[0])
            },
            || {
                self.v
                    .solve(io.v, io.base_v, io.out_v, theta, dt * nu, dt * f[1])
            },
        );
        ru.and(rv)
    }
}

/// The `grid_implicit` (backward Euler, the default) and `crank_nicolson` schemes: no viscous
/// step limit, always with the incremental projection (the old pressure impulse in the
/// right-hand side); the operator is built at setup, factorised per distinct dt (the
/// [`ladder`] keeps them few).
#[derive(Debug)]
pub struct Implicit {
    op: ImplicitViscous,
    theta: Theta,
}

impl Implicit {
    /// The scheme `theta` on `grid`.
    pub fn new(grid: &MacGrid, theta: Theta) -> Implicit {
        Implicit {
            op: ImplicitViscous::new(grid),
            theta,
        }
    }
}

impl super::ViscousStep for Implicit {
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
        if grid.inflow_varies() {
            self.op.refresh_boundary(grid);
        }
        self.op
            .theta_step(self.theta, io)
            .map_err(|e| e.to_string())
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

    /// One step of a discrete eigenmode of the periodic 5-point Laplacian,
    /// `u = sin(2 pi y)` on the u faces (eigenvalue `lambda = -(2 - 2 cos(2 pi dy)) / dy^2`),
    /// is the mode times the theta method's amplification factor
    /// `(1 + (1 - theta) x) / (1 - theta x)`, `x = dt nu lambda`: backward Euler `1 / (1 - x)`,
    /// Crank-Nicolson `(1 + x/2) / (1 - x/2)`, to round-off.
    #[test]
    fn an_eigenmode_is_amplified_by_the_theta_factor() {
        let mut s = Scene::default();
        s.grid.nx = 4;
        s.grid.ny = 16;
        for side in [&mut s.boundaries.left, &mut s.boundaries.right] {
            *side = Boundary::Periodic;
        }
        for side in [&mut s.boundaries.bottom, &mut s.boundaries.top] {
            *side = Boundary::Periodic;
        }
        let g = MacGrid::from_scene(&s).unwrap();
        let k = 2.0 * std::f64::consts::PI;
        let u: Vec<f64> = (0..g.n_u())
            .map(|f| (k * ((f / g.nux) as f64 + 0.5) * g.dy).sin())
            .collect();
        let v = vec![0.0; g.n_v()];
        let lambda = -(2.0 - 2.0 * (k * g.dy).cos()) / (g.dy * g.dy);
        let (nu, dt) = (0.01, 0.37);
        let x = dt * nu * lambda;
        for (theta, factor) in [
            (Theta::BackwardEuler, 1.0 / (1.0 - x)),
            (Theta::CrankNicolson, (1.0 + 0.5 * x) / (1.0 - 0.5 * x)),
        ] {
            let mut iv = ImplicitViscous::new(&g);
            let (mut ou, mut ov) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
            let io = crate::step::viscous::GridInput {
                u: &u,
                v: &v,
                base_u: &u,
                base_v: &v,
                out_u: &mut ou,
                out_v: &mut ov,
                nu,
                force: [0.0; 2],
                dt,
            };
            iv.theta_step(theta, io).unwrap();
            for (f, (a, b)) in ou.iter().zip(&u).enumerate() {
                if g.u_active(f) {
                    assert!(
                        (a - factor * b).abs() < 1e-13,
                        "{theta:?} face {f}: {a} {}",
                        factor * b
                    );
                }
            }
            assert!(ov.iter().all(|q| q.abs() < 1e-14));
        }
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
        g.apply_fixed(&mut u, &mut v);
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
