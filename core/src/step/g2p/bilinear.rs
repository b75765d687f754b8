//! G2P `bilinear`: each velocity component interpolated bilinearly on its own face grid
//! (the eps -> 0 limit of the 4-node MQ interpolant), with the FLIP/PIC blend
//!
//! `u_p <- flip (u_p + I_copy(u_g - u_g_before)) + (1 - flip) I_mirror(u_g)`.
//!
//! The increment uses copy (zero-gradient) ghosts beyond walls, as a pressure gradient would;
//! the velocity itself uses no-slip mirror ghosts (measured: what met Ghia in the prototype,
//! docs/derivations/prototype-findings.md §3; the odd extension -du of a no-slip increment doubled
//! the cavity error at 32^2: 0.020 vs 0.0087).

use super::nodes::{Comp, Loc};
use super::scalar::{Choice, ScalarRule, bilinear};
use super::{FacePair, G2p, G2pInfo, G2pInput, pointwise};
use crate::grid::{Ghost, MacGrid, Padded};
use crate::particles::Particles;
use crate::scene::G2pScheme;
use rayon::prelude::*;

/// Bilinear velocity at (x, y) with no-slip ghosts.
#[inline]
pub fn velocity_at(grid: &MacGrid, f: FacePair<'_>, x: f64, y: f64) -> [f64; 2] {
    [
        grid.sample_u(f.u, x, y, Ghost::Mirror),
        grid.sample_v(f.v, x, y, Ghost::Mirror),
    ]
}

/// The ghost-padded copies of the fields [`g2p`] samples, reused between steps.
#[derive(Debug, Clone, Default)]
pub struct G2pPads {
    new: Padded,
    delta: Padded,
    carried: Padded,
}

/// Update the particle velocities from the corrected grid field `new` and the increment `delta`
/// (= new - field before the viscous/pressure update), blend factor `flip` in [0, 1].
/// With `affine` (transfer `apic`) the particle's affine part `C_p` is set to the gradient of
/// the bilinear interpolant of `new` at the particle (no-slip ghosts). `carried` (pressure split
/// `midpoint`: the half impulse the particles carry) is added after the blend, odd beyond walls.
/// The fields are sampled from ghost-padded copies in `pads` (the same values as
/// [`MacGrid::eval_u`] / [`MacGrid::eval_v`], without the per-node boundary branches).
#[allow(clippy::too_many_arguments)]
pub fn g2p(
    grid: &MacGrid,
    parts: &mut Particles,
    new: FacePair<'_>,
    delta: FacePair<'_>,
    flip: f64,
    affine: bool,
    carried: Option<FacePair<'_>>,
    pads: &mut G2pPads,
) {
    let pic = 1.0 - flip;
    let with_delta = flip > 0.0;
    parts.ensure_affine();
    grid.pad(new.u, new.v, Ghost::Mirror, &mut pads.new);
    if with_delta {
        grid.pad(delta.u, delta.v, Ghost::Copy, &mut pads.delta);
    }
    if let Some(h) = carried {
        grid.pad(h.u, h.v, Ghost::Odd, &mut pads.carried);
    }
    let with_carried = carried.is_some();
    let (su, sv) = (grid.u_pad_stride(), grid.v_pad_stride());
    let (dx, dy) = (grid.dx, grid.dy);
    let G2pPads {
        new: pn,
        delta: pd,
        carried: pc,
    } = &*pads;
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
            let (st_u, st_v) = (grid.u_pad_stencil(x, y), grid.v_pad_stencil(x, y));
            let (gu, gv) = if affine {
                let gu = st_u.eval_grad(&pn.u, su, dx, dy);
                let gv = st_v.eval_grad(&pn.v, sv, dx, dy);
                *c = [gu[1], gu[2], gv[1], gv[2]];
                (gu[0], gv[0])
            } else {
                (st_u.eval(&pn.u, su), st_v.eval(&pn.v, sv))
            };
            let mut nu = pic * gu;
            let mut nv = pic * gv;
            if with_delta {
                nu += flip * (*u + st_u.eval(&pd.u, su));
                nv += flip * (*v + st_v.eval(&pd.v, sv));
            }
            if with_carried {
                nu += st_u.eval(&pc.u, su);
                nv += st_v.eval(&pc.v, sv);
            }
            *u = nu;
            *v = nv;
        });
}

/// The `bilinear` scheme (the default): the padded fast path [`g2p`] for the particle update,
/// the component-wise node-grid path for single points and the divergence diagnostic.
#[derive(Debug, Clone, Copy, Default)]
pub struct Bilinear;

impl ScalarRule for Bilinear {
    #[inline]
    fn eval<const G: bool>(&self, c: &Comp, l: &Loc, _ch: &Choice) -> [f64; 3] {
        bilinear::<G>(c, l, c.cell(l))
    }
}

impl G2p for Bilinear {
    fn scheme(&self) -> G2pScheme {
        G2pScheme::Bilinear
    }

    fn g2p(
        &self,
        grid: &MacGrid,
        parts: &mut Particles,
        input: G2pInput<'_>,
        pads: &mut G2pPads,
    ) -> G2pInfo {
        g2p(
            grid,
            parts,
            input.new,
            input.delta,
            input.flip,
            input.affine,
            input.carried,
            pads,
        );
        G2pInfo::default()
    }

    fn velocity_at(&self, grid: &MacGrid, new: FacePair<'_>, x: f64, y: f64) -> [f64; 2] {
        pointwise::velocity_at(self, grid, new, x, y)
    }

    fn max_divergence(&self, grid: &MacGrid, new: FacePair<'_>) -> f64 {
        pointwise::max_divergence(self, grid, new)
    }

    fn divergence_at(&self, grid: &MacGrid, new: FacePair<'_>, x: f64, y: f64) -> f64 {
        pointwise::divergence_at(self, grid, new, x, y)
    }
}
