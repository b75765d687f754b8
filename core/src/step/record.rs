//! The per-step diagnostics record (kinetic energy, divergence, CFL, fluxes, particle
//! volume, phase timings) and the blow-up check that fails a step as `diverged`, naming the
//! likely cause.

use super::{Params, StepError, dt::max_particle_speed};
use crate::model::Model;
use crate::output::diagnostics::{Diagnostics, Reason};
use crate::output::forces::{coefficient, forces_of_faces, volume::ForceWeights};
use rayon::prelude::*;

/// Wall-clock milliseconds per phase of one step.
#[derive(Debug, Clone, Copy)]
pub struct Timings {
    /// Viscous phases (particles and grid).
    pub ms_viscous: f64,
    /// P2G.
    pub ms_p2g: f64,
    /// Projection.
    pub ms_pressure: f64,
    /// G2P.
    pub ms_g2p: f64,
    /// Advection, injection and management.
    pub ms_particles: f64,
}

/// What the phases measured.
#[derive(Debug, Clone, Copy)]
pub struct StepInfo {
    /// Step size, T.
    pub dt: f64,
    /// max |div u_g| after the projection, 1/T.
    pub div_grid_max: f64,
    /// Particle divergence diagnostic (NaN when not computed), 1/T.
    pub div_particle_max: f64,
    /// max |u_new - u_old| / dt, L/T^2.
    pub steady_residual: f64,
    /// Empty fluid cells reseeded.
    pub empty_cells: usize,
    /// eps fallback fraction of the RBF stencils (None without such a scheme).
    pub eps_fallback_fraction: Option<f64>,
}

/// The record of the step that just ended, and the largest particle or grid speed (L/T).
/// `previous`: the grid faces `[u, v]` at the start of the step (the forces' rate term);
/// `weights`: the volume form's weights in `cut` mode.
pub fn record(
    m: &Model,
    previous: [&[f64]; 2],
    weights: Option<&ForceWeights>,
    pr: &Params,
    s: StepInfo,
    t: Timings,
) -> (Diagnostics, f64) {
    let ke = 0.5
        * pr.rho
        * m.grid.dx
        * m.grid.dy
        * (m.u.iter().map(|x| x * x).sum::<f64>() + m.v.iter().map(|x| x * x).sum::<f64>());
    let umax = max_particle_speed(m);
    let grid_umax = m.u.iter().chain(&m.v).fold(0.0f64, |a, x| a.max(x.abs()));
    let cfl = s.dt * umax.max(grid_umax) / m.grid.h();
    let residual = match &m.averager {
        Some(a) => a.residual.unwrap_or(f64::NAN),
        None => s.steady_residual,
    };
    let d = Diagnostics {
        step: m.clock.iteration,
        t: m.clock.time,
        dt: s.dt,
        kinetic_energy: ke,
        div_grid_max: s.div_grid_max,
        div_particle_max: s.div_particle_max,
        steady_residual: residual,
        cfl,
        particles: m.parts.len() as u64,
        empty_cells: s.empty_cells as u64,
        eps_fallback_fraction: s.eps_fallback_fraction,
        ms_viscous: t.ms_viscous,
        ms_p2g: t.ms_p2g,
        ms_pressure: t.ms_pressure,
        ms_g2p: t.ms_g2p,
        ms_particles: t.ms_particles,
        flux_in: m.grid.is_open().then(|| m.grid.inflow_flux()),
        flux_out: m.grid.is_open().then(|| m.grid.outflow_flux(&m.u, &m.v)),
        particle_volume: m.particle_volume(),
        drag: None,
        lift: None,
        cd: None,
        cl: None,
    };
    let d = with_forces(d, m, previous, weights, pr);
    (d, umax.max(grid_umax))
}

/// `d` with the drag and lift summed over the solids (when some solid blocks a cell) and
/// their coefficients (with `output.forces`), from the end-of-step fields
/// ([`crate::output::forces`]).
fn with_forces(
    mut d: Diagnostics,
    m: &Model,
    previous: [&[f64]; 2],
    weights: Option<&ForceWeights>,
    pr: &Params,
) -> Diagnostics {
    if m.grid.surface.is_empty() {
        return d;
    }
    let per_solid = forces_of_faces(
        &m.grid,
        weights,
        pr.rho,
        pr.rho * pr.nu,
        pr.force,
        [&m.u, &m.v, &m.p],
        Some((previous, d.dt)),
    );
    let (fx, fy) = per_solid
        .iter()
        .fold((0.0, 0.0), |(a, b), f| (a + f[0], b + f[1]));
    d.drag = Some(fx);
    d.lift = Some(fy);
    if let Some(r) = pr.forces {
        d.cd = Some(coefficient(fx, pr.rho, r.velocity, r.length));
        d.cl = Some(coefficient(fy, pr.rho, r.velocity, r.length));
    }
    d
}

/// Fail the step as `diverged` when values are non-finite or exploding (speed `umax` above 100
/// x the scene's velocity scale), naming the likely cause; `viscous_limit` is the scheme's
/// stable step (T).
///
/// # Errors
/// [`StepError`] with reason `diverged`.
pub fn check_blowup(
    m: &Model,
    pr: &Params,
    viscous_limit: f64,
    d: &Diagnostics,
    umax: f64,
) -> Result<(), StepError> {
    let finite = d.kinetic_energy.is_finite()
        && umax.is_finite()
        && (&m.parts.x, &m.parts.y, &m.parts.u, &m.parts.v)
            .into_par_iter()
            .all(|(x, y, u, v)| x.is_finite() && y.is_finite() && u.is_finite() && v.is_finite())
        && m.p
            .iter()
            .zip(&m.grid.solid)
            .all(|(p, &s)| s || p.is_finite());
    let exploding = umax > 100.0 * pr.u_ref;
    if finite && !exploding {
        return Ok(());
    }
    let visc = viscous_limit;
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
            pr.u_ref, d.cfl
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
