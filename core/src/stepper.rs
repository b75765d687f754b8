//! One MLEMP step (DESIGN section 2), phases in order:
//!
//! 1. viscous step on the particles (`mps` only);
//! 2. P2G: particle velocities -> MAC faces (`kernel`; with transfer `apic` each particle sends
//!    its affine field `u_p + C_p (x_f - x_p)`);
//! 3. viscous step on the grid (`grid_implicit`, default) and the body force; with
//!    `grid_implicit` or the `midpoint` pressure split it starts from the old pressure impulse
//!    (incremental pressure correction);
//! 4. pressure projection (factorised once; the increment when incremental);
//! 5. G2P with the FLIP/PIC blend `u_p = flip (u_p + I(du)) + (1 - flip) I(u_g)` (`apic`: also
//!    `C_p = grad I(u_g)`); with the `midpoint` pressure split the particles also get half of
//!    this step's impulse of pressure and body force, so they carry and move with the mid-step
//!    velocity (see [`PressureSplit`]);
//! 6. advection `x += dt u_p` with the wall-hit rule (clamp, drop the wall-normal velocity);
//! 7. particle management: at most 2 k^2 per cell (extras removed), empty cells reseeded with
//!    the particle field of the grid; then the cell list is rebuilt.
//!
//! Workspaces are allocated once (in [`Workspace::new`], or on first use) and reused: after
//! warm-up a step allocates nothing (test `core/tests/allocation.rs`).

use crate::diagnostics::{Diagnostics, Reason};
use crate::grid::{Ghost, MacGrid, SideKind};
use crate::scene::{P2gScheme, PressureSplit, TransferScheme, ViscousScheme};
use crate::simulation::{Simulation, StepError};
use crate::transfer::g2p_bilinear::FacePair;
use crate::transfer::{g2p_interp, p2g_kernel, p2g_rbf};
use crate::viscous;
use rayon::prelude::*;
use std::time::Instant;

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
    keep: Vec<bool>,
    /// Empty fluid cells found by particle management.
    empty: Vec<usize>,
    /// MPS kernel constants (viscous scheme `mps`) and particle scratch.
    mps: viscous::mps::MpsConstants,
    pu: Vec<f64>,
    pv: Vec<f64>,
    /// Implicit viscous operator (viscous scheme `grid_implicit`), built on first use.
    implicit: Option<viscous::implicit::ImplicitViscous>,
    p2g: p2g_kernel::P2gWorkspace,
    g2p: crate::transfer::g2p_bilinear::G2pPads,
    /// Pressure increment of the incremental projection.
    p_inc: Vec<f64>,
}

impl Workspace {
    pub fn new(grid: &MacGrid, k: usize) -> Workspace {
        Workspace {
            u_p2g: vec![0.0; grid.n_u()],
            v_p2g: vec![0.0; grid.n_v()],
            u_new: vec![0.0; grid.n_u()],
            v_new: vec![0.0; grid.n_v()],
            du: vec![0.0; grid.n_u()],
            dv: vec![0.0; grid.n_v()],
            u_pre: vec![0.0; grid.n_u()],
            v_pre: vec![0.0; grid.n_v()],
            keep: Vec::new(),
            empty: Vec::with_capacity(grid.n_cells().min(1 << 12)),
            mps: viscous::mps::MpsConstants::new(grid.h() / k as f64),
            pu: Vec::new(),
            pv: Vec::new(),
            implicit: None,
            p2g: p2g_kernel::P2gWorkspace::default(),
            g2p: Default::default(),
            p_inc: vec![0.0; grid.n_cells()],
        }
    }
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

impl Simulation {
    /// The step size for the next step: fixed, or min(cfl h / |u|max, 0.5 x viscous limit),
    /// never past t_end.
    pub(crate) fn next_dt(&self) -> f64 {
        let left = self.scene.stop.t_end - self.clock.time;
        let dt = match self.scene.time.dt {
            Some(dt) => dt,
            None => {
                let umax = self
                    .max_particle_speed()
                    .max(self.u_ref.min(self.wall_speed_max()));
                let umax = if umax > 0.0 { umax } else { self.u_ref };
                let cfl_dt = self.scene.time.cfl * self.grid.h() / umax;
                let dt = cfl_dt.min(0.5 * self.viscous_limit());
                if self.scene.schemes.viscous == ViscousScheme::GridImplicit {
                    // few distinct implicit matrices: round down onto a ladder
                    viscous::implicit::ladder(dt, self.scene.time.cfl * self.grid.h() / self.u_ref)
                } else {
                    dt
                }
            }
        };
        // never past t_end (steps requested beyond it keep the regular size)
        if left > 1e-12 * self.scene.stop.t_end {
            dt.min(left)
        } else {
            dt
        }
    }

    /// Largest stable explicit viscous step for the scheme in use, T.
    pub(crate) fn viscous_limit(&self) -> f64 {
        let nu = self.scene.nu();
        match self.scene.schemes.viscous {
            ViscousScheme::Grid => viscous::grid::stable_dt(&self.grid, nu),
            ViscousScheme::GridImplicit => f64::INFINITY,
            ViscousScheme::Mps => viscous::mps::stable_dt(self.ws.mps.l0, nu),
        }
    }

    /// Area one particle of the initial lattice stands for, L^2.
    pub(crate) fn particle_area(&self) -> f64 {
        let k = self.k as f64;
        self.grid.dx * self.grid.dy / (k * k)
    }

    fn wall_speed_max(&self) -> f64 {
        use crate::scene::Side;
        Side::ALL
            .iter()
            .map(|&s| self.grid.wall_speed(s).abs())
            .fold(0.0, f64::max)
    }

    fn max_particle_speed(&self) -> f64 {
        self.parts
            .u
            .par_iter()
            .zip(self.parts.v.par_iter())
            .map(|(u, v)| u * u + v * v)
            .reduce(|| 0.0, f64::max)
            .sqrt()
    }

    /// max |div| of the G2P interpolant (the scene's scheme) of the grid field, sampled at the
    /// four points (+-1/4, +-1/4) of every fluid cell, 1/T.
    pub fn particle_divergence(&self) -> f64 {
        g2p_interp::max_divergence(
            &self.grid,
            FacePair {
                u: &self.u,
                v: &self.v,
            },
            self.scene.schemes.g2p,
            self.scene.schemes.eps,
        )
    }

    /// One step; `full` also computes the particle-divergence diagnostic.
    pub(crate) fn step_inner(&mut self, full: bool) -> Result<Diagnostics, StepError> {
        let dt = self.next_dt();
        let schemes = self.scene.schemes;
        let nu = self.scene.nu();
        let rho = self.scene.fluid.density;
        let force = self.scene.body_force;
        let step_no = self.clock.iteration + 1;

        // 1. viscous on particles (mps)
        let t0 = Instant::now();
        let mut ms_viscous = 0.0;
        if schemes.viscous == ViscousScheme::Mps {
            let Workspace { mps, pu, pv, .. } = &mut self.ws;
            viscous::mps::step(
                &self.grid,
                &mut self.parts,
                mps,
                &self.u,
                &self.v,
                nu,
                force,
                dt,
                pu,
                pv,
            );
        }
        ms_viscous += ms(t0);

        // 2. P2G (previous field kept on empty faces)
        let mut p2g_info: Option<(u64, u64)> = None;
        let t0 = Instant::now();
        self.ws.u_p2g.copy_from_slice(&self.u);
        self.ws.v_p2g.copy_from_slice(&self.v);
        match schemes.p2g {
            P2gScheme::Kernel => {
                p2g_kernel::p2g(
                    &self.grid,
                    &self.parts,
                    &mut self.ws.u_p2g,
                    &mut self.ws.v_p2g,
                    &mut self.ws.p2g,
                    schemes.transfer == TransferScheme::Apic,
                );
            }
            P2gScheme::RbfMq => {
                let (_, stencils, fallbacks) = p2g_rbf::p2g(
                    &self.grid,
                    &self.parts,
                    &mut self.ws.u_p2g,
                    &mut self.ws.v_p2g,
                );
                p2g_info = Some((stencils, fallbacks));
            }
        }
        let ms_p2g = ms(t0);

        // 3. viscous on the grid + body force
        let t0 = Instant::now();
        let midpoint = schemes.pressure_split == PressureSplit::Midpoint;
        // Incremental pressure correction: the predictor carries the last pressure gradient, so
        // a steady state satisfies nu lap u = grad p / rho for any dt (without it the
        // backward-Euler splitting error dt nu lap grad p at the walls flattened the open
        // Poiseuille profile by 2.9% at Re 12.5, CFL 1). Under the midpoint split the particles
        // carry half of the previous step's impulse, dt_old (f - grad p / rho) / 2: take it off.
        let incremental = midpoint || schemes.viscous == ViscousScheme::GridImplicit;
        let carried = if midpoint {
            0.5 * self.clock.last_dt
        } else {
            0.0
        };
        self.ws.u_pre.copy_from_slice(&self.ws.u_p2g);
        self.ws.v_pre.copy_from_slice(&self.ws.v_p2g);
        if carried > 0.0 {
            // the particles' velocity without the half impulse they carry
            self.old_impulse(-carried, rho, force, Field::Pre);
        }
        match schemes.viscous {
            ViscousScheme::Grid => {
                // explicit: the Laplacian acts on the velocity, the old pressure impulse is
                // added after it
                viscous::grid::step(
                    &self.grid,
                    &self.ws.u_pre,
                    &self.ws.v_pre,
                    &mut self.ws.u_new,
                    &mut self.ws.v_new,
                    nu,
                    force,
                    dt,
                );
                if incremental {
                    self.old_impulse(dt, rho, [0.0; 2], Field::New);
                }
            }
            ViscousScheme::GridImplicit => {
                // backward Euler: the old pressure impulse goes into the right-hand side
                self.old_impulse(dt, rho, [0.0; 2], Field::Pre);
                let Workspace {
                    implicit,
                    u_pre,
                    v_pre,
                    u_new,
                    v_new,
                    ..
                } = &mut self.ws;
                let iv = implicit
                    .get_or_insert_with(|| viscous::implicit::ImplicitViscous::new(&self.grid));
                iv.step(u_pre, v_pre, u_new, v_new, nu, force, dt)
                    .map_err(|e| StepError {
                        step: step_no,
                        reason: Reason::Internal,
                        message: e.to_string(),
                    })?;
            }
            ViscousScheme::Mps => {
                self.ws.u_new.copy_from_slice(&self.ws.u_pre);
                self.ws.v_new.copy_from_slice(&self.ws.v_pre);
                if incremental {
                    self.old_impulse(dt, rho, [0.0; 2], Field::New);
                }
            }
        }
        self.grid
            .apply_fixed(&mut self.ws.u_new, &mut self.ws.v_new);
        self.grid
            .fill_ghosts(&mut self.ws.u_new, &mut self.ws.v_new, Ghost::Mirror);
        ms_viscous += ms(t0);

        // 4. projection
        let t0 = Instant::now();
        let info = self.pressure.project(
            &self.grid,
            &mut self.ws.u_new,
            &mut self.ws.v_new,
            if incremental {
                &mut self.ws.p_inc
            } else {
                &mut self.p
            },
            dt,
            rho,
        );
        if incremental {
            for (p, q) in self.p.iter_mut().zip(&self.ws.p_inc) {
                *p += q;
            }
        }
        self.grid
            .fill_ghosts(&mut self.ws.u_new, &mut self.ws.v_new, Ghost::Mirror);
        let ms_pressure = ms(t0);

        // 5. G2P
        let t0 = Instant::now();
        for (d, (n, o)) in self
            .ws
            .du
            .iter_mut()
            .zip(self.ws.u_new.iter().zip(&self.ws.u_p2g))
        {
            *d = n - o;
        }
        for (d, (n, o)) in self
            .ws
            .dv
            .iter_mut()
            .zip(self.ws.v_new.iter().zip(&self.ws.v_p2g))
        {
            *d = n - o;
        }
        self.grid
            .fill_ghosts(&mut self.ws.du, &mut self.ws.dv, Ghost::Copy);
        if midpoint {
            self.half_impulse(dt, rho, force);
        }
        let g2p_info = g2p_interp::g2p(
            &self.grid,
            &mut self.parts,
            FacePair {
                u: &self.ws.u_new,
                v: &self.ws.v_new,
            },
            FacePair {
                u: &self.ws.du,
                v: &self.ws.dv,
            },
            schemes.flip,
            schemes.g2p,
            schemes.eps,
            schemes.transfer == TransferScheme::Apic,
            midpoint.then_some(FacePair {
                u: &self.ws.u_pre,
                v: &self.ws.v_pre,
            }),
            &mut self.ws.g2p,
        );
        // eps fallback fraction over the stencils that apply an eps/ring rule (G2P and P2G)
        let (st, fb) = p2g_info.unwrap_or((0, 0));
        let eps_fallback_fraction = (g2p_info.stencils + st > 0)
            .then(|| (g2p_info.fallbacks + fb) as f64 / (g2p_info.stencils + st) as f64);
        let ms_g2p = ms(t0);

        // steady residual and swap in the new field
        let steady_residual = self
            .ws
            .u_new
            .iter()
            .zip(&self.u)
            .chain(self.ws.v_new.iter().zip(&self.v))
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            / dt;
        std::mem::swap(&mut self.u, &mut self.ws.u_new);
        std::mem::swap(&mut self.v, &mut self.ws.v_new);

        // 6.-7. advection and particle management
        let t0 = Instant::now();
        self.advect(dt);
        self.injector.inject(&self.grid, &mut self.parts, dt);
        let empty_cells = self.manage_particles();
        let ms_particles = ms(t0);

        self.clock.time += dt;
        self.clock.iteration = step_no;
        self.clock.last_dt = dt;
        self.update_average(dt);

        let ke = 0.5
            * rho
            * self.grid.dx
            * self.grid.dy
            * (self.u.iter().map(|x| x * x).sum::<f64>()
                + self.v.iter().map(|x| x * x).sum::<f64>());
        let umax = self.max_particle_speed();
        let grid_umax = self
            .u
            .iter()
            .chain(&self.v)
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let cfl = dt * umax.max(grid_umax) / self.grid.h();
        let residual = match &self.averager {
            Some(a) => a.residual.unwrap_or(f64::NAN),
            None => steady_residual,
        };
        let d = Diagnostics {
            step: step_no,
            t: self.clock.time,
            dt,
            kinetic_energy: ke,
            div_grid_max: info.div_after,
            div_particle_max: if full {
                self.particle_divergence()
            } else {
                f64::NAN
            },
            steady_residual: residual,
            cfl,
            particles: self.parts.len() as u64,
            empty_cells: empty_cells as u64,
            eps_fallback_fraction,
            ms_viscous,
            ms_p2g,
            ms_pressure,
            ms_g2p,
            ms_particles,
            flux_in: self.grid.is_open().then(|| self.grid.inflow_flux()),
            flux_out: self
                .grid
                .is_open()
                .then(|| self.grid.outflow_flux(&self.u, &self.v)),
            particle_volume: self.parts.len() as f64 * self.particle_area()
                / self.grid.fluid_area(),
        };
        self.check_blowup(&d, umax.max(grid_umax))?;
        if full {
            self.last = Some(d);
        } else if let Some(last) = self.last.as_mut() {
            // keep the last full record's particle divergence, refresh the rest
            let keep = last.div_particle_max;
            *last = d;
            last.div_particle_max = keep;
        } else {
            self.last = Some(d);
        }
        Ok(d)
    }

    /// Fail the step as `diverged` when values are non-finite or exploding, naming the likely cause.
    fn check_blowup(&self, d: &Diagnostics, umax: f64) -> Result<(), StepError> {
        let finite = d.kinetic_energy.is_finite()
            && umax.is_finite()
            && (&self.parts.x, &self.parts.y, &self.parts.u, &self.parts.v)
                .into_par_iter()
                .all(|(x, y, u, v)| {
                    x.is_finite() && y.is_finite() && u.is_finite() && v.is_finite()
                })
            && self
                .p
                .iter()
                .zip(&self.grid.solid)
                .all(|(p, &s)| s || p.is_finite());
        let exploding = umax > 100.0 * self.u_ref;
        if finite && !exploding {
            return Ok(());
        }
        let visc = self.viscous_limit();
        let cause = if d.dt > visc {
            format!(
                "dt = {:.3e} exceeds the explicit viscous limit {:.3e}",
                d.dt, visc
            )
        } else if d.cfl > 1.0 {
            format!("CFL = {:.2} > 1", d.cfl)
        } else {
            format!(
                "velocity grew to {umax:.3e} (> 100 x the scene's velocity scale {:.3e}) at CFL {:.2}; \
                 likely particle noise or clustering",
                self.u_ref, d.cfl
            )
        };
        Err(StepError {
            step: d.step,
            reason: Reason::Diverged,
            message: format!(
                "diverged at t = {:.4}: {}{cause}",
                d.t,
                if finite { "" } else { "non-finite values; " }
            ),
        })
    }

    /// Add the impulse `tau (f - grad p / rho)` of the current (old) pressure and the force `f`
    /// to the active faces of the viscous input (`Pre`) or the predicted field (`New`).
    fn old_impulse(&mut self, tau: f64, rho: f64, force: [f64; 2], target: Field) {
        let ws = &mut self.ws;
        let (u, v) = match target {
            Field::Pre => (&mut ws.u_pre, &mut ws.v_pre),
            Field::New => (&mut ws.u_new, &mut ws.v_new),
        };
        let (grid, p) = (&self.grid, &self.p);
        crate::pressure::subtract_gradient(
            grid,
            u,
            v,
            |c| (!grid.solid[c]).then(|| p[c]),
            tau / rho,
        );
        add_active(grid, [tau * force[0], tau * force[1]], u, v);
    }

    /// Pressure split `midpoint`, after the projection: `u_pre` becomes the half impulse the
    /// particles will carry, `dt (f - grad p / rho) / 2` with the total pressure (with the body
    /// force, so that a pressure balancing it, e.g. hydrostatic, moves nothing); odd ghosts in
    /// solids.
    fn half_impulse(&mut self, dt: f64, rho: f64, force: [f64; 2]) {
        self.ws.u_pre.iter_mut().for_each(|q| *q = 0.0);
        self.ws.v_pre.iter_mut().for_each(|q| *q = 0.0);
        self.old_impulse(0.5 * dt, rho, force, Field::Pre);
        self.grid
            .fill_ghosts(&mut self.ws.u_pre, &mut self.ws.v_pre, Ghost::Odd);
    }

    /// x += dt u_p (with the `midpoint` pressure split u_p is the mid-step velocity). A particle that would cross a wall (or the wall part of an inflow side) is
    /// clamped just inside and loses its wall-normal velocity; one that would enter a solid cell
    /// is stopped at the solid's surface the same way; periodic sides wrap; a particle that
    /// leaves through an outflow (or back through an inflow) is removed.
    fn advect(&mut self, dt: f64) {
        let g = &self.grid;
        let (w, h) = (g.width, g.height);
        let (mx, my) = (1e-6 * g.dx, 1e-6 * g.dy);
        let (px, py) = (g.periodic_x(), g.periodic_y());
        let exits = |k: SideKind| matches!(k, SideKind::Outflow | SideKind::Inflow);
        let (out_l, out_r, out_b, out_t) =
            (exits(g.left), exits(g.right), exits(g.bottom), exits(g.top));
        let crate::particles::Particles { x, y, u, v, .. } = &mut self.parts;
        self.ws.keep.clear();
        // as much room as the particle arrays (their headroom): no reallocation per step
        self.ws.keep.reserve(x.capacity());
        self.ws.keep.resize(x.len(), true);
        let gone: usize = (
            x.par_iter_mut(),
            y.par_iter_mut(),
            u.par_iter_mut(),
            v.par_iter_mut(),
            self.ws.keep.par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(1024)
            .map(|(x, y, u, v, keep)| {
                let mut nx = *x + dt * *u;
                let mut ny = *y + dt * *v;
                if px {
                    nx = nx.rem_euclid(w);
                } else if (nx < 0.0 && out_l) || (nx > w && out_r) {
                    *keep = false;
                    return 1;
                } else if nx < mx || nx > w - mx {
                    nx = nx.clamp(mx, w - mx);
                    *u = 0.0;
                }
                if py {
                    ny = ny.rem_euclid(h);
                } else if (ny < 0.0 && out_b) || (ny > h && out_t) {
                    *keep = false;
                    return 1;
                } else if ny < my || ny > h - my {
                    ny = ny.clamp(my, h - my);
                    *v = 0.0;
                }
                if g.has_solids && g.solid[g.cell_of(nx, ny)] {
                    (nx, ny) = stop_at_solid(g, (*x, *y), (nx, ny), u, v);
                }
                *x = nx;
                *y = ny;
                0
            })
            .sum();
        if gone > 0 {
            self.parts.retain(&self.ws.keep);
        }
    }

    /// Per-cell cap 2 k^2 (the extras, last in cell order, are removed) and one particle with the
    /// grid velocity at the centre of every empty fluid cell; rebuilds the cell list (one sort,
    /// then the removals and the reseeded particles in a single gather). Returns the
    /// number of empty fluid cells found.
    fn manage_particles(&mut self) -> usize {
        let g = &self.grid;
        self.parts.sort_by_cell(g);
        let cap = 2 * self.k * self.k;
        let n = self.parts.len();
        self.ws.keep.clear();
        self.ws.keep.reserve(self.parts.x.capacity());
        self.ws.keep.resize(n, true);
        let mut removed = false;
        let mut empty = std::mem::take(&mut self.ws.empty);
        empty.clear();
        for c in 0..g.n_cells() {
            let r = self.parts.in_cell(c);
            if g.solid[c] {
                for p in r {
                    self.ws.keep[p] = false;
                    removed = true;
                }
                continue;
            }
            if r.is_empty() {
                empty.push(c);
            } else if r.len() > cap {
                for p in r.start + cap..r.end {
                    self.ws.keep[p] = false;
                }
                removed = true;
            }
        }
        let apic = self.scene.schemes.transfer == TransferScheme::Apic;
        let midpoint = self.scene.schemes.pressure_split == PressureSplit::Midpoint;
        // reseeded particles take the grid velocity (its gradient as the affine part under
        // apic) and, under the midpoint split, the carried half impulse
        for &c in &empty {
            let (i, j) = (c % g.nx, c / g.nx);
            let x = (i as f64 + 0.5) * g.dx;
            let y = (j as f64 + 0.5) * g.dy;
            let gu = g.eval_u_grad(&g.u_stencil(x, y), &self.u, Ghost::Mirror);
            let gv = g.eval_v_grad(&g.v_stencil(x, y), &self.v, Ghost::Mirror);
            let carried = if midpoint {
                [
                    g.sample_u(&self.ws.u_pre, x, y, Ghost::Odd),
                    g.sample_v(&self.ws.v_pre, x, y, Ghost::Odd),
                ]
            } else {
                [0.0, 0.0]
            };
            self.parts
                .push(x, y, gu[0] + carried[0], gv[0] + carried[1]);
            if apic && let Some(c) = self.parts.c.last_mut() {
                *c = [gu[1], gu[2], gv[1], gv[2]];
            }
        }
        if removed || !empty.is_empty() {
            // the reseeded particles were pushed in cell order: file them, drop the removed
            self.parts.compact_and_file(&self.ws.keep, &empty);
        }
        let n_empty = empty.len();
        self.ws.empty = empty;
        n_empty
    }

    /// Accumulate the window mean (when `output.average_over` is set). Each step's dt goes to the
    /// window its end time falls in; a window closes when a step ends on or beyond its end.
    fn update_average(&mut self, dt: f64) {
        let t = self.clock.time;
        let Some(a) = self.averager.as_mut() else {
            return;
        };
        let idx = ((t - 1e-9 * a.window) / a.window).floor().max(0.0) as u64;
        if idx > a.index && a.acc_t > 0.0 {
            close_window(a, (a.index + 1) as f64 * a.window);
        }
        a.index = a.index.max(idx);
        for (acc, x) in a.acc_u.iter_mut().zip(&self.u) {
            *acc += dt * x;
        }
        for (acc, x) in a.acc_v.iter_mut().zip(&self.v) {
            *acc += dt * x;
        }
        for (acc, x) in a.acc_p.iter_mut().zip(&self.p) {
            *acc += dt * x;
        }
        a.acc_t += dt;
        let end = (a.index + 1) as f64 * a.window;
        if t >= end - 1e-9 * a.window {
            close_window(a, end);
            a.index += 1;
        }
    }
}

/// Which face field [`Simulation::old_impulse`] updates.
#[derive(Clone, Copy)]
enum Field {
    Pre,
    New,
}

/// Add the constant `a` to every active face (the faces a body force acts on).
fn add_active(grid: &MacGrid, a: [f64; 2], u: &mut [f64], v: &mut [f64]) {
    if a[0] != 0.0 {
        for (k, x) in u.iter_mut().enumerate() {
            if grid.u_active(k) {
                *x += a[0];
            }
        }
    }
    if a[1] != 0.0 {
        for (k, x) in v.iter_mut().enumerate() {
            if grid.v_active(k) {
                *x += a[1];
            }
        }
    }
}

/// Stop a particle moving from `old` to the solid cell containing `new` at the solid's surface:
/// each blocked coordinate is clamped just inside the particle's old cell and its velocity
/// component zeroed.
fn stop_at_solid(
    g: &MacGrid,
    old: (f64, f64),
    new: (f64, f64),
    u: &mut f64,
    v: &mut f64,
) -> (f64, f64) {
    let (mx, my) = (1e-6 * g.dx, 1e-6 * g.dy);
    let c = g.cell_of(old.0, old.1);
    let (ci, cj) = (c % g.nx, c / g.nx);
    let (x0, x1) = (ci as f64 * g.dx + mx, (ci + 1) as f64 * g.dx - mx);
    let (y0, y1) = (cj as f64 * g.dy + my, (cj + 1) as f64 * g.dy - my);
    let (mut x, mut y) = new;
    if g.solid[g.cell_of(x, old.1)] {
        x = x.clamp(x0, x1);
        *u = 0.0;
    }
    if g.solid[g.cell_of(x, y)] {
        y = y.clamp(y0, y1);
        *v = 0.0;
    }
    if g.solid[g.cell_of(x, y)] {
        // a diagonal corner: stay in the old cell
        x = x.clamp(x0, x1);
        *u = 0.0;
    }
    (x, y)
}

/// Finish the current window: store its mean and the change against the previous mean (in
/// place: the previous mean's buffers are reused).
fn close_window(a: &mut crate::simulation::Averager, end: f64) {
    let inv = 1.0 / a.acc_t;
    match &mut a.last {
        Some((mu, mv, mp, t)) => {
            let mut r: f64 = 0.0;
            for (m, acc) in mu
                .iter_mut()
                .zip(&mut a.acc_u)
                .chain(mv.iter_mut().zip(&mut a.acc_v))
            {
                let new = *acc * inv;
                r = r.max((new - *m).abs());
                *m = new;
                *acc = 0.0;
            }
            for (m, acc) in mp.iter_mut().zip(&mut a.acc_p) {
                *m = *acc * inv;
                *acc = 0.0;
            }
            *t = end;
            a.residual = Some(r / a.window);
        }
        None => {
            let mean = |acc: &mut Vec<f64>| -> Vec<f64> {
                let m = acc.iter().map(|x| x * inv).collect();
                acc.iter_mut().for_each(|x| *x = 0.0);
                m
            };
            let (mu, mv, mp) = (mean(&mut a.acc_u), mean(&mut a.acc_v), mean(&mut a.acc_p));
            a.last = Some((mu, mv, mp, end));
        }
    }
    a.acc_t = 0.0;
}
