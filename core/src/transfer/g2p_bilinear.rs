//! G2P `bilinear`: each velocity component interpolated bilinearly on its own face grid
//! (the eps -> 0 limit of the 4-node MQ interpolant), with the FLIP/PIC blend
//!
//! `u_p <- flip (u_p + I_copy(u_g - u_g_before)) + (1 - flip) I_mirror(u_g)`.
//!
//! The increment uses copy (zero-gradient) ghosts beyond walls, as a pressure gradient would;
//! the velocity itself uses no-slip mirror ghosts (measured: what met Ghia in the prototype; the
//! odd extension -du of a no-slip increment doubled the cavity error at 32^2: 0.020 vs 0.0087).

use crate::grid::{Ghost, MacGrid};
use crate::particles::Particles;
use rayon::prelude::*;

/// Grid field pair (u-faces, v-faces).
#[derive(Debug, Clone, Copy)]
pub struct FacePair<'a> {
    pub u: &'a [f64],
    pub v: &'a [f64],
}

/// Bilinear velocity at (x, y) with no-slip ghosts.
#[inline]
pub fn velocity_at(grid: &MacGrid, f: FacePair<'_>, x: f64, y: f64) -> [f64; 2] {
    [
        grid.sample_u(f.u, x, y, Ghost::Mirror),
        grid.sample_v(f.v, x, y, Ghost::Mirror),
    ]
}

/// Update the particle velocities from the corrected grid field `new` and the increment `delta`
/// (= new - field before the viscous/pressure update), blend factor `flip` in [0, 1].
/// With `affine` (transfer `apic`) the particle's affine part `C_p` is set to the gradient of
/// the bilinear interpolant of `new` at the particle (no-slip ghosts). `carried` (pressure split
/// `midpoint`: the half impulse the particles carry) is added after the blend, odd beyond walls.
pub fn g2p(
    grid: &MacGrid,
    parts: &mut Particles,
    new: FacePair<'_>,
    delta: FacePair<'_>,
    flip: f64,
    affine: bool,
    carried: Option<FacePair<'_>>,
) {
    let pic = 1.0 - flip;
    parts.ensure_affine();
    let Particles { x, y, u, v, c, .. } = parts;
    (
        x.par_iter(),
        y.par_iter(),
        u.par_iter_mut(),
        v.par_iter_mut(),
        c.par_iter_mut(),
    )
        .into_par_iter()
        .with_min_len(1024)
        .for_each(|(&x, &y, u, v, c)| {
            let (su, sv) = (grid.u_stencil(x, y), grid.v_stencil(x, y));
            let (gu, gv) = if affine {
                let gu = grid.eval_u_grad(&su, new.u, Ghost::Mirror);
                let gv = grid.eval_v_grad(&sv, new.v, Ghost::Mirror);
                *c = [gu[1], gu[2], gv[1], gv[2]];
                (gu[0], gv[0])
            } else {
                (
                    grid.eval_u(&su, new.u, Ghost::Mirror),
                    grid.eval_v(&sv, new.v, Ghost::Mirror),
                )
            };
            let mut nu = pic * gu;
            let mut nv = pic * gv;
            if flip > 0.0 {
                nu += flip * (*u + grid.eval_u(&su, delta.u, Ghost::Copy));
                nv += flip * (*v + grid.eval_v(&sv, delta.v, Ghost::Copy));
            }
            if let Some(h) = carried {
                nu += grid.eval_u(&su, h.u, Ghost::Odd);
                nv += grid.eval_v(&sv, h.v, Ghost::Odd);
            }
            *u = nu;
            *v = nv;
        });
}
