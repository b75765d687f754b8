//! One MLEMP step (DESIGN section 2), phases in order:
//!
//! 1. viscous step on the particles (`mps` only);
//! 2. P2G: particle velocities -> MAC faces (`kernel`; with transfer `apic` each particle sends
//!    its affine field `u_p + C_p (x_f - x_p)`);
//! 3. viscous step on the grid (`grid_implicit`, default) and the body force;
//! 4. pressure projection (factorised once);
//! 5. G2P with the FLIP/PIC blend `u_p = flip (u_p + I(du)) + (1 - flip) I(u_g)` (`apic`: also
//!    `C_p = grad I(u_g)`); with the `midpoint` pressure split the particles also get half of
//!    this step's impulse of pressure and body force, so they carry and move with the mid-step
//!    velocity, and phase 3 starts from the old pressure impulse (see [`PressureSplit`]);
//! 6. advection `x += dt u_p` with the wall-hit rule (clamp, drop the wall-normal velocity);
//! 7. particle management: at most 2 k^2 per cell (extras removed), empty cells reseeded with
//!    the particle field of the grid; then the cell list is rebuilt.
//!
//! Workspaces are allocated once (in [`Workspace::new`]) and reused.

use crate::diagnostics::{Diagnostics, Reason};
use crate::grid::{Ghost, MacGrid};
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
    /// Pressure split `midpoint`: the viscous step's input (the transferred field completed to
    /// the old pressure impulse), then the half impulse -dt grad p / (2 rho) the particles carry.
    u_pre: Vec<f64>,
    v_pre: Vec<f64>,
    /// The previous step's pressure.
    p_old: Vec<f64>,
    keep: Vec<bool>,
    /// MPS kernel constants (viscous scheme `mps`) and particle scratch.
    mps: viscous::mps::MpsConstants,
    pu: Vec<f64>,
    pv: Vec<f64>,
    /// Implicit viscous operator (viscous scheme `grid_implicit`), built on first use.
    implicit: Option<viscous::implicit::ImplicitViscous>,
    p2g: p2g_kernel::P2gWorkspace,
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
            p_old: vec![0.0; grid.n_cells()],
            keep: Vec::new(),
            mps: viscous::mps::MpsConstants::new(grid.h() / k as f64),
            pu: Vec::new(),
            pv: Vec::new(),
            implicit: None,
            p2g: p2g_kernel::P2gWorkspace::default(),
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
        if midpoint {
            // Incremental pressure correction. The particles carry half of the previous step's
            // impulse of pressure and body force, dt_old (f - grad p_old / rho) / 2: take it off
            // and start from the whole old pressure impulse of this step, -dt grad p_old / rho;
            // the projection then only finds the increment (zero at steady state, so the
            // steady state does not depend on dt).
            self.ws.u_pre.copy_from_slice(&self.ws.u_p2g);
            self.ws.v_pre.copy_from_slice(&self.ws.v_p2g);
            self.ws.p_old.copy_from_slice(&self.p);
            let dt_old = self.clock.last_dt;
            if dt_old > 0.0 {
                crate::pressure::add_gradient(
                    &self.grid,
                    &self.p,
                    (0.5 * dt_old - dt) / rho,
                    &mut self.ws.u_pre,
                    &mut self.ws.v_pre,
                );
                add_interior(
                    &self.grid,
                    [-0.5 * dt_old * force[0], -0.5 * dt_old * force[1]],
                    &mut self.ws.u_pre,
                    &mut self.ws.v_pre,
                );
            }
        }
        let (w_u, w_v) = if midpoint {
            (&self.ws.u_pre, &self.ws.v_pre)
        } else {
            (&self.ws.u_p2g, &self.ws.v_p2g)
        };
        match schemes.viscous {
            ViscousScheme::Grid => viscous::grid::step(
                &self.grid,
                w_u,
                w_v,
                &mut self.ws.u_new,
                &mut self.ws.v_new,
                nu,
                force,
                dt,
            ),
            ViscousScheme::GridImplicit => {
                let iv = self
                    .ws
                    .implicit
                    .get_or_insert_with(|| viscous::implicit::ImplicitViscous::new(&self.grid));
                iv.step(
                    w_u,
                    w_v,
                    &mut self.ws.u_new,
                    &mut self.ws.v_new,
                    nu,
                    force,
                    dt,
                )
                .map_err(|e| StepError {
                    step: step_no,
                    reason: Reason::Internal,
                    message: e.to_string(),
                })?;
            }
            ViscousScheme::Mps => {
                self.ws.u_new.copy_from_slice(w_u);
                self.ws.v_new.copy_from_slice(w_v);
            }
        }
        ms_viscous += ms(t0);

        // 4. projection
        let t0 = Instant::now();
        let info = self.pressure.project(
            &self.grid,
            &mut self.ws.u_new,
            &mut self.ws.v_new,
            &mut self.p,
            dt,
            rho,
        );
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
        if midpoint {
            self.split_impulse(dt, rho, force);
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
        );
        if midpoint {
            self.add_carried_impulse();
        }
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

    /// Pressure split `midpoint`, after the projection (`p_old` holds the previous step's
    /// pressure, `self.p` the increment the projection found): the pressure becomes
    /// `p_old + increment` (the step started from the old impulse), and `u_pre` the half
    /// impulse the particles will carry, `dt (f - grad p / rho) / 2` (with the body force, so
    /// that a pressure balancing it, e.g. hydrostatic, moves nothing).
    fn split_impulse(&mut self, dt: f64, rho: f64, force: [f64; 2]) {
        let ws = &mut self.ws;
        if self.clock.last_dt > 0.0 {
            for (p, o) in self.p.iter_mut().zip(&ws.p_old) {
                *p += o;
            }
        }
        ws.u_pre.iter_mut().for_each(|q| *q = 0.0);
        ws.v_pre.iter_mut().for_each(|q| *q = 0.0);
        crate::pressure::add_gradient(
            &self.grid,
            &self.p,
            -0.5 * dt / rho,
            &mut ws.u_pre,
            &mut ws.v_pre,
        );
        add_interior(
            &self.grid,
            [0.5 * dt * force[0], 0.5 * dt * force[1]],
            &mut ws.u_pre,
            &mut ws.v_pre,
        );
    }

    /// Pressure split `midpoint`, after G2P: every particle also gets the half impulse in
    /// `u_pre`, so that it moves with (and carries) the mid-step velocity. Beyond a wall the
    /// half impulse is odd (zero at the wall: the mid-step velocity keeps the no-slip value;
    /// the same parity P2G's mirror images give it). The G2P update `du = u_new - u_p2g` has
    /// already taken off the half carried before.
    fn add_carried_impulse(&mut self) {
        let g = &self.grid;
        let (eu, ev) = (&self.ws.u_pre, &self.ws.v_pre);
        let crate::particles::Particles { x, y, u, v, .. } = &mut self.parts;
        (
            x.par_iter(),
            y.par_iter(),
            u.par_iter_mut(),
            v.par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(1024)
            .for_each(|(&x, &y, u, v)| {
                *u += g.sample_u(eu, x, y, Ghost::Odd);
                *v += g.sample_v(ev, x, y, Ghost::Odd);
            });
    }

    /// x += dt u_p (with the `midpoint` pressure split u_p is the mid-step velocity); a particle
    /// that would cross a wall is clamped just inside and loses its wall-normal velocity;
    /// periodic sides wrap.
    fn advect(&mut self, dt: f64) {
        let g = &self.grid;
        let (w, h) = (g.width, g.height);
        let (mx, my) = (1e-6 * g.dx, 1e-6 * g.dy);
        let (px, py) = (g.periodic_x(), g.periodic_y());
        let crate::particles::Particles { x, y, u, v, .. } = &mut self.parts;
        (
            x.par_iter_mut(),
            y.par_iter_mut(),
            u.par_iter_mut(),
            v.par_iter_mut(),
        )
            .into_par_iter()
            .with_min_len(1024)
            .for_each(|(x, y, u, v)| {
                let mut nx = *x + dt * *u;
                let mut ny = *y + dt * *v;
                if px {
                    nx = nx.rem_euclid(w);
                } else if nx < mx || nx > w - mx {
                    nx = nx.clamp(mx, w - mx);
                    *u = 0.0;
                }
                if py {
                    ny = ny.rem_euclid(h);
                } else if ny < my || ny > h - my {
                    ny = ny.clamp(my, h - my);
                    *v = 0.0;
                }
                *x = nx;
                *y = ny;
            });
    }

    /// Per-cell cap 2 k^2 (the extras, last in cell order, are removed) and one particle with the
    /// grid velocity at the centre of every empty fluid cell; rebuilds the cell list. Returns the
    /// number of empty fluid cells found.
    fn manage_particles(&mut self) -> usize {
        let g = &self.grid;
        self.parts.sort_by_cell(g);
        let cap = 2 * self.k * self.k;
        let n = self.parts.len();
        self.ws.keep.clear();
        self.ws.keep.resize(n, true);
        let mut removed = false;
        let mut empty = Vec::new();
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
        if removed {
            self.parts.retain(&self.ws.keep);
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
            self.parts.sort_by_cell(g);
        }
        empty.len()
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

/// Add the constant `a` to every face that is not on a wall (the faces a body force acts on).
fn add_interior(grid: &MacGrid, a: [f64; 2], u: &mut [f64], v: &mut [f64]) {
    if a[0] != 0.0 {
        for (k, x) in u.iter_mut().enumerate() {
            if !grid.u_face_on_wall(k % grid.nux) {
                *x += a[0];
            }
        }
    }
    if a[1] != 0.0 {
        for (k, x) in v.iter_mut().enumerate() {
            if !grid.v_face_on_wall(k / grid.nx) {
                *x += a[1];
            }
        }
    }
}

/// Finish the current window: store its mean and the change against the previous mean.
fn close_window(a: &mut crate::simulation::Averager, end: f64) {
    let inv = 1.0 / a.acc_t;
    let mean = |acc: &mut Vec<f64>| -> Vec<f64> {
        let m = acc.iter().map(|x| x * inv).collect();
        acc.iter_mut().for_each(|x| *x = 0.0);
        m
    };
    let (mu, mv, mp) = (mean(&mut a.acc_u), mean(&mut a.acc_v), mean(&mut a.acc_p));
    if let Some((pu, pv, _, _)) = &a.last {
        let r = mu
            .iter()
            .zip(pu)
            .chain(mv.iter().zip(pv))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / a.window;
        a.residual = Some(r);
    }
    a.last = Some((mu, mv, mp, end));
    a.acc_t = 0.0;
}
