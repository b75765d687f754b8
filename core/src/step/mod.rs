//! One MLEMP step (DESIGN section 2) as a pipeline; [`Stepper::step`] runs the phases in order:
//!
//! 1. [`viscous`] on the particles (`mps` only);
//! 2. [`p2g`]: particle velocities -> MAC faces (with transfer `apic` each particle sends its
//!    affine field `u_p + C_p (x_f - x_p)`; with `semi_lagrangian` the last step's field at
//!    each face's departure point through the particle's flow map);
//! 3. [`viscous`] on the grid and the body force; with `grid_implicit`, `crank_nicolson` or
//!    the `midpoint` pressure split it starts from the old pressure impulse ([`impulse`]:
//!    incremental pressure correction);
//! 4. [`pressure`]: the projection (factorised once; the increment when incremental);
//! 5. [`g2p`] with the FLIP/PIC blend `u_p = flip (u_p + I(du)) + (1 - flip) I(u_g)` (`apic`:
//!    also `C_p = grad I(u_g)`); under the `midpoint` split the particles also get half of this
//!    step's impulse of pressure and body force ([`impulse::half`]);
//! 6. [`advect`]: `x += dt u_p` with the wall/solid hit rule and outflow removal; injection at
//!    inflows;
//! 7. [`manage`]: at most 2 k^2 particles per cell, empty cells reseeded;
//! 8. [`averaging`]: the window means of `output.average_over`;
//! 9. [`record`]: the diagnostics record and the blow-up check.
//!
//! The scheme families (viscous, P2G, G2P) are traits resolved once in [`Stepper::new`].
//! Workspaces are allocated once and reused: after warm-up a step allocates nothing (test
//! `core/tests/allocation.rs`). Depends on the model, grid, particles and the output record
//! types; never on the run controller.

pub mod advect;
pub mod averaging;
pub mod dt;
pub mod g2p;
pub mod impulse;
pub mod manage;
pub mod p2g;
pub mod pressure;
pub mod record;
pub mod viscous;

use crate::grid::{Ghost, MacGrid};
use crate::model::Model;
use crate::output::diagnostics::{Diagnostics, Reason};
use crate::output::forces::volume::ForceWeights;
use crate::scene::{PressureSplit, Scene, SurfaceP2g, TimeSpec, TransferScheme};
use g2p::{FacePair, G2p, G2pInput};
use p2g::P2g;
use pressure::solver::{PressureError, PressureSolver};
use std::time::Instant;
use viscous::{GridInput, OldImpulse, ViscousStep};

/// A failed step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("step {step}: {message}")]
pub struct StepError {
    /// The step that failed (1-based).
    pub step: u64,
    /// Typed cause.
    pub reason: Reason,
    /// Human-readable cause.
    pub message: String,
}

/// The scene's physical and control parameters one step reads.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    /// Kinematic viscosity nu, L^2/T.
    pub nu: f64,
    /// Density rho, M/L^3.
    pub rho: f64,
    /// Body force per unit mass, L/T^2.
    pub force: [f64; 2],
    /// FLIP fraction in [0, 1].
    pub flip: f64,
    /// When the particles receive the pressure impulse.
    pub split: PressureSplit,
    /// Transfer `apic` (particles carry C_p).
    pub apic: bool,
    /// Transfer `semi_lagrangian` (P2G from the last step's field at departure points).
    pub semi_lagrangian: bool,
    /// `surface_p2g: mirrored` (P2G images across the cut-cell surfaces).
    pub mirrored_surface: bool,
    /// Step control.
    pub time: TimeSpec,
    /// End time, T.
    pub t_end: f64,
    /// Characteristic velocity of the scene, L/T.
    pub u_ref: f64,
    /// Reference length and velocity of the force coefficients (`output.forces`).
    pub forces: Option<crate::scene::Forces>,
}

impl Params {
    fn midpoint(&self) -> bool {
        self.split == PressureSplit::Midpoint
    }

    /// The half impulse `dt (f - grad p / rho) / 2` the particles carry under `midpoint`
    /// ([`impulse::half`]) into `u`, `v`.
    fn half_impulse(&self, grid: &MacGrid, p: &[f64], dt: f64, u: &mut [f64], v: &mut [f64]) {
        impulse::half(grid, p, dt, self.rho, self.force, u, v);
    }
}

/// Reused per-step buffers.
#[derive(Debug)]
pub struct Workspace {
    /// Field after P2G (u_g before the viscous/pressure update).
    u_p2g: Vec<f64>,
    v_p2g: Vec<f64>,
    /// Predicted (then corrected) field.
    u_new: Vec<f64>,
    v_new: Vec<f64>,
    /// Increment u_new - u_p2g.
    du: Vec<f64>,
    dv: Vec<f64>,
    /// The viscous step's input (the transferred field, less the half impulse the particles
    /// carried under the `midpoint` split, plus the old pressure impulse when incremental);
    /// after the projection, under `midpoint`, the half impulse `dt (f - grad p / rho) / 2` the
    /// particles will carry.
    u_pre: Vec<f64>,
    v_pre: Vec<f64>,
    /// The field at the start of the step `u_n`: the transferred field less the carried half
    /// impulse, without the old pressure impulse (the explicit share of `crank_nicolson`).
    u_base: Vec<f64>,
    v_base: Vec<f64>,
    /// Particle keep flags (advection, management).
    keep: Vec<bool>,
    /// Empty fluid cells found by particle management.
    empty: Vec<usize>,
    /// The cell of each reseeded particle (ascending).
    added: Vec<usize>,
    g2p: g2p::G2pPads,
    /// Pressure increment of the incremental projection.
    p_inc: Vec<f64>,
    /// Transfer `semi_lagrangian`: its deposits and accumulators.
    sl: p2g::semi_lagrangian::SlWorkspace,
}

impl Workspace {
    fn new(grid: &MacGrid) -> Workspace {
        Workspace {
            u_p2g: vec![0.0; grid.n_u()],
            v_p2g: vec![0.0; grid.n_v()],
            u_new: vec![0.0; grid.n_u()],
            v_new: vec![0.0; grid.n_v()],
            du: vec![0.0; grid.n_u()],
            dv: vec![0.0; grid.n_v()],
            u_pre: vec![0.0; grid.n_u()],
            v_pre: vec![0.0; grid.n_v()],
            u_base: vec![0.0; grid.n_u()],
            v_base: vec![0.0; grid.n_v()],
            keep: Vec::new(),
            empty: Vec::with_capacity(grid.n_cells().min(1 << 12)),
            added: Vec::with_capacity(4 * grid.n_cells().min(1 << 12)),
            g2p: Default::default(),
            p_inc: vec![0.0; grid.n_cells()],
            sl: Default::default(),
        }
    }
}

/// The step: the resolved schemes, the factorised pressure operator, the parameters and the
/// workspace.
#[derive(Debug)]
pub struct Stepper {
    viscous: Box<dyn ViscousStep>,
    p2g: Box<dyn P2g>,
    g2p: Box<dyn G2p>,
    pressure: PressureSolver,
    params: Params,
    ws: Workspace,
    /// The volume form's weights of the forces in `cut` mode (a function of the grid).
    force_weights: Option<ForceWeights>,
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

impl Stepper {
    /// Resolve the scene's schemes and factorise the pressure operator of `grid`; `k` is the
    /// lattice size of the seeding, `u_ref` the scene's velocity scale (L/T).
    ///
    /// # Errors
    /// [`PressureError`] when the pressure operator cannot be factorised.
    pub fn new(
        scene: &Scene,
        grid: &MacGrid,
        k: usize,
        u_ref: f64,
    ) -> Result<Stepper, PressureError> {
        let s = &scene.schemes;
        Ok(Stepper {
            viscous: viscous::resolve(s.viscous, grid, grid.h() / k as f64),
            p2g: p2g::resolve(s),
            g2p: g2p::resolve(s.g2p, s.eps),
            pressure: PressureSolver::new(grid)?,
            params: Params {
                nu: scene.nu(),
                rho: scene.fluid.density,
                force: scene.body_force,
                flip: s.flip,
                split: s.pressure_split,
                apic: s.transfer == TransferScheme::Apic,
                semi_lagrangian: s.transfer == TransferScheme::SemiLagrangian,
                mirrored_surface: s.surface_p2g == SurfaceP2g::Mirrored,
                time: scene.time,
                t_end: scene.stop.t_end,
                u_ref,
                forces: scene.output.forces,
            },
            ws: Workspace::new(grid),
            force_weights: grid.cut.as_ref().map(|cut| ForceWeights::new(grid, cut)),
        })
    }

    /// The scheme-family objects' G2P (for the particle-divergence diagnostic and probes).
    pub fn g2p(&self) -> &dyn G2p {
        self.g2p.as_ref()
    }

    /// max |div| of the G2P interpolant of the model's grid field, sampled at the four points
    /// (+-1/4, +-1/4) of every fluid cell, 1/T.
    pub fn particle_divergence(&self, m: &Model) -> f64 {
        self.g2p
            .max_divergence(&m.grid, FacePair { u: &m.u, v: &m.v })
    }

    /// One step of `m`; `full` also computes the particle-divergence diagnostic.
    ///
    /// # Errors
    /// [`StepError`] (`diverged`) when the state blows up, (`internal`) when a viscous
    /// factorisation fails.
    pub fn step(&mut self, m: &mut Model, full: bool) -> Result<Diagnostics, StepError> {
        let dt = self.next_dt(m);
        let step_no = m.clock.iteration + 1;

        let t0 = Instant::now();
        let pr = self.params;
        let grid_fields = (&m.u[..], &m.v[..]);
        self.viscous.particles(
            &m.grid,
            &mut m.parts,
            grid_fields.0,
            grid_fields.1,
            pr.nu,
            pr.force,
            dt,
        );
        let mut ms_viscous = ms(t0);

        let t0 = Instant::now();
        let p2g_info = self.transfer_to_grid(m);
        let ms_p2g = ms(t0);

        // time-dependent inflows: the implicit solve and the projection see U(t + dt)
        m.grid.set_inflow_time(m.clock.time + dt);
        let t0 = Instant::now();
        self.viscous_grid(m, dt, step_no)?;
        ms_viscous += ms(t0);

        let t0 = Instant::now();
        let projection = self.project(m, dt);
        let ms_pressure = ms(t0);

        let t0 = Instant::now();
        let g2p_info = self.transfer_to_particles(m, dt);
        let (st, fb) = p2g_info.map_or((0, 0), |i| (i.stencils, i.fallbacks));
        // eps fallback fraction over the stencils that apply an eps/ring rule (G2P and P2G)
        let eps_fallback_fraction = (g2p_info.stencils + st > 0)
            .then(|| (g2p_info.fallbacks + fb) as f64 / (g2p_info.stencils + st) as f64);
        let ms_g2p = ms(t0);

        let steady_residual = self.swap_in(m, dt);

        let t0 = Instant::now();
        advect::advect(m, &mut self.ws.keep, dt);
        m.injector.inject(&m.grid, &mut m.parts, m.clock.time, dt);
        let carried = pr.midpoint().then_some(FacePair {
            u: &self.ws.u_pre,
            v: &self.ws.v_pre,
        });
        let empty_cells = manage::manage(
            m,
            &mut self.ws.keep,
            &mut self.ws.empty,
            &mut self.ws.added,
            pr.apic,
            carried,
        );
        let ms_particles = ms(t0);

        m.clock.time += dt;
        m.clock.iteration = step_no;
        m.clock.last_dt = dt;
        averaging::update(m, dt);

        let timings = record::Timings {
            ms_viscous,
            ms_p2g,
            ms_pressure,
            ms_g2p,
            ms_particles,
        };
        let div_particle_max = if full {
            self.particle_divergence(m)
        } else {
            f64::NAN
        };
        // after swap_in, u_new / v_new hold the faces the step started from
        let (d, umax) = record::record(
            m,
            [&self.ws.u_new, &self.ws.v_new],
            self.force_weights.as_ref(),
            &pr,
            record::StepInfo {
                dt,
                div_grid_max: projection.div_after,
                div_particle_max,
                steady_residual,
                empty_cells,
                eps_fallback_fraction,
            },
            timings,
        );
        record::check_blowup(m, &pr, self.viscous_limit(m), &d, umax)?;
        Ok(d)
    }

    /// Phase 2: P2G into `u_p2g` (the previous field kept on empty faces).
    fn transfer_to_grid(&mut self, m: &Model) -> Option<p2g::P2gInfo> {
        self.ws.u_p2g.copy_from_slice(&m.u);
        self.ws.v_p2g.copy_from_slice(&m.v);
        if self.params.semi_lagrangian {
            self.semi_lagrangian_p2g(m);
            return None;
        }
        // `surface_p2g: mirrored` under `midpoint`: the images reflect the carried half
        // impulse (recomputed from the pressure, in `u_base`, free until the viscous step) as
        // an even part
        let pr = self.params;
        let carried = if pr.midpoint() && pr.mirrored_surface {
            let ws = &mut self.ws;
            pr.half_impulse(
                &m.grid,
                &m.p,
                m.clock.last_dt,
                &mut ws.u_base,
                &mut ws.v_base,
            );
            Some(FacePair {
                u: &self.ws.u_base,
                v: &self.ws.v_base,
            })
        } else {
            None
        };
        self.p2g.p2g(
            &m.grid,
            &m.parts,
            carried,
            &mut self.ws.u_p2g,
            &mut self.ws.v_p2g,
        )
    }

    /// Transfer `semi_lagrangian`: the field the particles were given at the end of the last
    /// step (the grid field, plus the half impulse under `midpoint`, recomputed from the
    /// pressure so a restored checkpoint gives the same), built in `u_base` (free until the
    /// viscous step), then [`p2g::semi_lagrangian::p2g`] over the last step.
    fn semi_lagrangian_p2g(&mut self, m: &Model) {
        let pr = self.params;
        let dt = m.clock.last_dt;
        let ws = &mut self.ws;
        if pr.midpoint() {
            pr.half_impulse(&m.grid, &m.p, dt, &mut ws.u_base, &mut ws.v_base);
        } else {
            ws.u_base.fill(0.0);
            ws.v_base.fill(0.0);
        }
        for (b, u) in ws.u_base.iter_mut().zip(&m.u) {
            *b += u;
        }
        for (b, v) in ws.v_base.iter_mut().zip(&m.v) {
            *b += v;
        }
        p2g::semi_lagrangian::p2g(
            &m.grid,
            &m.parts,
            FacePair {
                u: &ws.u_base,
                v: &ws.v_base,
            },
            dt,
            &mut ws.u_p2g,
            &mut ws.v_p2g,
            &mut ws.sl,
        );
    }

    /// The projection is incremental (the predictor carries the old pressure impulse).
    fn incremental(&self) -> bool {
        self.params.midpoint() || self.viscous.incremental()
    }

    /// Phase 3: the grid viscous step and the body force, `u_p2g` -> `u_new`.
    ///
    /// Incremental pressure correction: the predictor carries the last pressure gradient, so a
    /// steady state satisfies nu lap u = grad p / rho for any dt (without it the backward-Euler
    /// splitting error dt nu lap grad p at the walls flattened the open Poiseuille profile by
    /// 2.9% at Re 12.5, CFL 1). Under the midpoint split the particles carry half of the
    /// previous step's impulse, dt_old (f - grad p / rho) / 2: it is taken off first.
    fn viscous_grid(&mut self, m: &Model, dt: f64, step_no: u64) -> Result<(), StepError> {
        let pr = self.params;
        let incremental = self.incremental();
        let ws = &mut self.ws;
        ws.u_pre.copy_from_slice(&ws.u_p2g);
        ws.v_pre.copy_from_slice(&ws.v_p2g);
        if pr.midpoint() && m.clock.last_dt > 0.0 {
            impulse::add_old(
                &m.grid,
                &m.p,
                -0.5 * m.clock.last_dt,
                pr.rho,
                pr.force,
                &mut ws.u_pre,
                &mut ws.v_pre,
            );
        }
        let explicit_share = self.viscous.reads_start_field();
        if explicit_share {
            ws.u_base.copy_from_slice(&ws.u_pre);
            ws.v_base.copy_from_slice(&ws.v_pre);
        }
        let at = self.viscous.old_impulse();
        if incremental && at == OldImpulse::Input {
            impulse::add_old(
                &m.grid,
                &m.p,
                dt,
                pr.rho,
                [0.0; 2],
                &mut ws.u_pre,
                &mut ws.v_pre,
            );
        }
        let io = GridInput {
            u: &ws.u_pre,
            v: &ws.v_pre,
            // schemes without an explicit share never read it: the input stands in
            base_u: if explicit_share {
                &ws.u_base
            } else {
                &ws.u_pre
            },
            base_v: if explicit_share {
                &ws.v_base
            } else {
                &ws.v_pre
            },
            out_u: &mut ws.u_new,
            out_v: &mut ws.v_new,
            nu: pr.nu,
            force: pr.force,
            dt,
        };
        self.viscous
            .grid(&m.grid, io)
            .map_err(|message| StepError {
                step: step_no,
                reason: Reason::Internal,
                message,
            })?;
        if incremental && at == OldImpulse::Output {
            impulse::add_old(
                &m.grid,
                &m.p,
                dt,
                pr.rho,
                [0.0; 2],
                &mut ws.u_new,
                &mut ws.v_new,
            );
        }
        m.grid.apply_fixed(&mut ws.u_new, &mut ws.v_new);
        m.grid
            .fill_ghosts(&mut ws.u_new, &mut ws.v_new, Ghost::Mirror);
        Ok(())
    }

    /// Phase 4: project `u_new` (the pressure increment when incremental, added to `p`).
    fn project(&mut self, m: &mut Model, dt: f64) -> pressure::solver::ProjectionInfo {
        let incremental = self.incremental();
        let ws = &mut self.ws;
        let p = if incremental { &mut ws.p_inc } else { &mut m.p };
        let info = pressure::project(
            &mut self.pressure,
            &m.grid,
            &mut ws.u_new,
            &mut ws.v_new,
            p,
            dt,
            self.params.rho,
        );
        if incremental {
            for (p, q) in m.p.iter_mut().zip(&ws.p_inc) {
                *p += q;
            }
        }
        m.grid
            .fill_ghosts(&mut ws.u_new, &mut ws.v_new, Ghost::Mirror);
        info
    }

    /// Phase 5: the increment `du = u_new - u_p2g`, the carried half impulse (`midpoint`),
    /// then G2P.
    fn transfer_to_particles(&mut self, m: &mut Model, dt: f64) -> g2p::G2pInfo {
        let pr = self.params;
        let ws = &mut self.ws;
        for (d, (n, o)) in ws.du.iter_mut().zip(ws.u_new.iter().zip(&ws.u_p2g)) {
            *d = n - o;
        }
        for (d, (n, o)) in ws.dv.iter_mut().zip(ws.v_new.iter().zip(&ws.v_p2g)) {
            *d = n - o;
        }
        m.grid.fill_ghosts(&mut ws.du, &mut ws.dv, Ghost::Copy);
        if pr.midpoint() {
            pr.half_impulse(&m.grid, &m.p, dt, &mut ws.u_pre, &mut ws.v_pre);
        }
        let input = G2pInput {
            new: FacePair {
                u: &ws.u_new,
                v: &ws.v_new,
            },
            delta: FacePair {
                u: &ws.du,
                v: &ws.dv,
            },
            flip: pr.flip,
            affine: pr.apic,
            carried: pr.midpoint().then_some(FacePair {
                u: &ws.u_pre,
                v: &ws.v_pre,
            }),
        };
        self.g2p.g2p(&m.grid, &mut m.parts, input, &mut ws.g2p)
    }

    /// The steady residual max |u_new - u| / dt, then `u_new` becomes the model's field.
    fn swap_in(&mut self, m: &mut Model, dt: f64) -> f64 {
        let ws = &mut self.ws;
        let r = ws
            .u_new
            .iter()
            .zip(&m.u)
            .chain(ws.v_new.iter().zip(&m.v))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / dt;
        std::mem::swap(&mut m.u, &mut ws.u_new);
        std::mem::swap(&mut m.v, &mut ws.v_new);
        r
    }
}

#[cfg(test)]
mod tests {
    use crate::Simulation;
    use crate::scene::{Boundary, PressureSplit, Scene, TransferScheme, ViscousScheme};

    fn cavity() -> Scene {
        let mut s = Scene::default();
        s.grid.nx = 12;
        s.grid.ny = 12;
        s.boundaries.top = Boundary::Wall {
            velocity: [1.0, 0.0],
        };
        s.schemes.transfer = TransferScheme::Flip;
        s.schemes.flip = 0.95;
        s
    }

    /// Three cavity steps, each projected field discretely divergence-free and finite.
    fn three_steps(s: &Scene, what: &str) {
        assert!(s.validate().is_empty(), "{what}: {:?}", s.validate());
        let mut sim = Simulation::new(s).expect("setup");
        for _ in 0..3 {
            let d = sim.step().unwrap_or_else(|e| panic!("{what}: {e}"));
            assert!(
                d.kinetic_energy.is_finite() && d.kinetic_energy > 0.0,
                "{what}: {d:?}"
            );
            assert!(d.div_grid_max < 1e-9, "{what}: div {}", d.div_grid_max);
            assert!(d.div_particle_max.is_finite(), "{what}: {d:?}");
        }
    }

    /// Every entry of every scheme registry (G2P, P2G, viscous) runs a lid-driven cavity.
    #[test]
    fn every_registered_scheme_runs_a_cavity() {
        for e in super::g2p::ALL {
            let mut s = cavity();
            s.schemes.g2p = e.scheme;
            three_steps(&s, e.name);
        }
        for e in super::p2g::ALL {
            let mut s = cavity();
            s.schemes.p2g = e.scheme;
            three_steps(&s, e.name);
        }
        for e in super::viscous::ALL {
            let mut s = cavity();
            s.schemes.viscous = e.scheme;
            if e.scheme == ViscousScheme::Mps {
                s.schemes.pressure_split = PressureSplit::End;
            }
            three_steps(&s, e.name);
        }
    }
}
