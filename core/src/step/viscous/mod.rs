//! The viscous step, one file per scheme of [`ViscousScheme`], each a [`ViscousStep`]:
//! `grid` (explicit 5-point on the MAC grid), `grid_implicit` (backward Euler on the MAC grid,
//! CFL-limited only; the default), `crank_nicolson` (the same operator with theta = 1/2:
//! second order in dt; [`grid_implicit`] holds the theta method, [`cut_implicit`] its cut-cell
//! rows) and `mps` (the seed's MPS Laplacian on the particles, before P2G). The scene's scheme
//! is resolved once at setup through the registry [`ALL`].

pub mod cut_implicit;
pub mod grid;
pub mod grid_implicit;
pub mod lu;
pub mod mps;

use crate::grid::MacGrid;
use crate::particles::Particles;
use crate::scene::ViscousScheme;

/// Where the incremental projection's old pressure impulse `dt (-grad p / rho)` enters.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OldImpulse {
    /// Into the viscous step's input (its right-hand side, backward Euler).
    Input,
    /// Onto its output (explicit schemes: the Laplacian acts on the velocity alone).
    Output,
}

/// The grid fields of the grid viscous phase.
#[derive(Debug)]
pub struct GridInput<'a> {
    /// The viscous step's input on the faces, L/T.
    pub u: &'a [f64],
    /// v faces of the input, L/T.
    pub v: &'a [f64],
    /// u faces of the field at the start of the step `u_n` (the input without the old pressure
    /// impulse), which the explicit share of `crank_nicolson` acts on, L/T.
    pub base_u: &'a [f64],
    /// v faces of `u_n`, L/T.
    pub base_v: &'a [f64],
    /// Predicted u faces (output), L/T.
    pub out_u: &'a mut [f64],
    /// Predicted v faces (output), L/T.
    pub out_v: &'a mut [f64],
    /// Kinematic viscosity nu, L^2/T.
    pub nu: f64,
    /// Body force per unit mass, L/T^2.
    pub force: [f64; 2],
    /// Step, T.
    pub dt: f64,
}

/// A viscous scheme.
pub trait ViscousStep: std::fmt::Debug + Send {
    /// The scene name of the scheme.
    fn scheme(&self) -> ViscousScheme;
    /// Largest stable step of the scheme, T (infinite when unconditionally stable).
    fn stable_dt(&self, grid: &MacGrid, nu: f64) -> f64;
    /// The adaptive step actually taken for the candidate `dt` (the implicit scheme rounds it
    /// down onto a ladder below `dt_ref` to reuse few factorisations). Default: `dt`.
    fn round_dt(&self, dt: f64, _dt_ref: f64) -> f64 {
        dt
    }
    /// The scheme always uses the incremental projection (the old pressure impulse enters the
    /// predictor). Default: false.
    fn incremental(&self) -> bool {
        false
    }
    /// The grid phase reads `GridInput::base_u` / `base_v` (the field at the start of the
    /// step: an explicit share of the operator). Default: false.
    fn reads_start_field(&self) -> bool {
        false
    }
    /// Where the old pressure impulse enters when incremental.
    fn old_impulse(&self) -> OldImpulse {
        OldImpulse::Output
    }
    /// The particle phase (before P2G): `u_p += dt (nu lap u_p + f)` on the particles, with the
    /// previous grid field `grid_u`, `grid_v` for the wall particles. Default: nothing.
    #[allow(clippy::too_many_arguments)]
    fn particles(
        &mut self,
        _grid: &MacGrid,
        _parts: &mut Particles,
        _grid_u: &[f64],
        _grid_v: &[f64],
        _nu: f64,
        _force: [f64; 2],
        _dt: f64,
    ) {
    }
    /// The grid phase (after P2G): the predicted field from the input.
    ///
    /// # Errors
    /// A message when a factorisation fails (not expected: the matrices are SPD).
    fn grid(&mut self, grid: &MacGrid, io: GridInput<'_>) -> Result<(), String>;
}

/// A registry entry: the scheme and its constructor from the grid and the lattice spacing l0.
#[derive(Clone, Copy)]
pub struct Entry {
    /// The scheme's name in a scene (`schemes.viscous`).
    pub name: &'static str,
    /// The scheme.
    pub scheme: ViscousScheme,
    /// Build it for `grid` and the initial particle spacing `l0` (L).
    pub make: fn(&MacGrid, f64) -> Box<dyn ViscousStep>,
}

/// The theta-method schemes on `g`: the Shortley-Weller rows of the curved wall in
/// `solids_method: cut` (LU), the symmetric 5-point operator otherwise (Cholesky).
fn theta_scheme(g: &MacGrid, theta: grid_implicit::Theta) -> Box<dyn ViscousStep> {
    match cut_implicit::CutImplicit::new(g, theta) {
        Some(c) => Box::new(c),
        None => Box::new(grid_implicit::Implicit::new(g, theta)),
    }
}

/// Every viscous scheme.
pub const ALL: [Entry; 4] = [
    Entry {
        name: "grid",
        scheme: ViscousScheme::Grid,
        make: |_, _| Box::new(grid::Explicit),
    },
    Entry {
        name: "grid_implicit",
        scheme: ViscousScheme::GridImplicit,
        make: |g, _| theta_scheme(g, grid_implicit::Theta::BackwardEuler),
    },
    Entry {
        name: "crank_nicolson",
        scheme: ViscousScheme::CrankNicolson,
        make: |g, _| theta_scheme(g, grid_implicit::Theta::CrankNicolson),
    },
    Entry {
        name: "mps",
        scheme: ViscousScheme::Mps,
        make: |_, l0| Box::new(mps::Mps::new(l0)),
    },
];

/// The scene's viscous scheme, from [`ALL`].
pub fn resolve(scheme: ViscousScheme, grid: &MacGrid, l0: f64) -> Box<dyn ViscousStep> {
    let entry = ALL
        .iter()
        .find(|e| e.scheme == scheme)
        .expect("every ViscousScheme has an entry in ALL (test viscous registry)");
    (entry.make)(grid, l0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    /// Every registered scheme's grid phase keeps a fluid at rest at rest (no force, walls at
    /// rest), under half its own stable step, and reports a positive stable step.
    #[test]
    fn every_scheme_keeps_a_fluid_at_rest() {
        let mut s = Scene::default();
        s.grid.nx = 8;
        s.grid.ny = 8;
        let g = MacGrid::from_scene(&s).expect("grid");
        for e in ALL {
            let parsed: ViscousScheme =
                serde_json::from_value(serde_json::json!(e.name)).expect("name");
            assert_eq!(parsed, e.scheme);
            let mut sch = resolve(e.scheme, &g, g.h() / 2.0);
            assert_eq!(sch.scheme(), e.scheme);
            let dt = (0.5 * sch.stable_dt(&g, 0.01)).min(0.01);
            assert!(dt > 0.0 && dt.is_finite(), "{}: dt {dt}", e.name);
            let (u, v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
            let (mut ou, mut ov) = (vec![9.0; g.n_u()], vec![9.0; g.n_v()]);
            let io = GridInput {
                u: &u,
                v: &v,
                base_u: &u,
                base_v: &v,
                out_u: &mut ou,
                out_v: &mut ov,
                nu: 0.01,
                force: [0.0; 2],
                dt,
            };
            sch.grid(&g, io).expect("viscous step");
            for (k, x) in ou.iter().enumerate() {
                if g.u_active(k) {
                    assert_eq!(*x, 0.0, "{} u[{k}]", e.name);
                }
            }
            for (k, x) in ov.iter().enumerate() {
                if g.v_active(k) {
                    assert_eq!(*x, 0.0, "{} v[{k}]", e.name);
                }
            }
        }
    }
}
