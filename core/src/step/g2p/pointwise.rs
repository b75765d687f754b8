//! The per-particle driver shared by the G2P schemes other than the padded `bilinear` fast
//! path: the FLIP/PIC blend `u_p <- flip (u_p + I_copy(delta)) + (1 - flip) I_mirror(new)`
//! (plus the carried half impulse under the `midpoint` split), a single point, and the
//! particle-divergence diagnostic, generic over a [`PointScheme`] (monomorphised: no scheme
//! dispatch per particle).

use super::nodes::Comp;
use super::{FacePair, G2pInfo, G2pInput};
use crate::grid::{Ghost, MacGrid};
use crate::particles::Particles;
use rayon::prelude::*;

/// The face fields of one call on their node grids: `new` with no-slip mirror ghosts, `delta`
/// with copy (zero-gradient) ghosts.
pub(super) struct Faces<'a> {
    pub(super) un: Comp<'a>,
    pub(super) vn: Comp<'a>,
    pub(super) ud: Comp<'a>,
    pub(super) vd: Comp<'a>,
    pub(super) grid: &'a MacGrid,
}

impl<'a> Faces<'a> {
    pub(super) fn new(grid: &'a MacGrid, new: FacePair<'a>, delta: FacePair<'a>) -> Self {
        Faces {
            un: Comp::u(grid, new.u, Ghost::Mirror),
            vn: Comp::v(grid, new.v, Ghost::Mirror),
            ud: Comp::u(grid, delta.u, Ghost::Copy),
            vd: Comp::v(grid, delta.v, Ghost::Copy),
            grid,
        }
    }

    /// A position wrapped on periodic axes and clamped onto the domain on the others.
    #[inline]
    fn wrap(&self, x: f64, y: f64) -> (f64, f64) {
        let g = self.grid;
        let x = if g.periodic_x() {
            x.rem_euclid(g.width)
        } else {
            x.clamp(0.0, g.width)
        };
        let y = if g.periodic_y() {
            y.rem_euclid(g.height)
        } else {
            y.clamp(0.0, g.height)
        };
        (x, y)
    }
}

/// A G2P interpolant evaluated point by point.
pub(super) trait PointScheme: Sync {
    /// Per-thread memo between consecutive particles (any memo gives the same values).
    type Memo: Default + Send;
    /// `(I_mirror(new), I_copy(delta), counts)` at a point inside the domain; `delta` only if
    /// `with_delta`.
    fn sample(
        &self,
        f: &Faces,
        x: f64,
        y: f64,
        with_delta: bool,
        memo: &mut Self::Memo,
    ) -> ([f64; 2], [f64; 2], G2pInfo);
    /// Analytic divergence of the interpolant of `new` at `(x, y)` (inside the domain), 1/T.
    fn divergence(&self, f: &Faces, x: f64, y: f64) -> f64;
}

/// The blended particle update of [`super::G2p::g2p`] for scheme `s`.
pub(super) fn g2p<S: PointScheme>(
    s: &S,
    grid: &MacGrid,
    parts: &mut Particles,
    input: G2pInput<'_>,
) -> G2pInfo {
    let f = Faces::new(grid, input.new, input.delta);
    let flip = input.flip;
    let carried = input.carried;
    let pic = 1.0 - flip;
    let with_delta = flip > 0.0;
    let Particles { x, y, u, v, .. } = parts;
    (
        x.par_iter(),
        y.par_iter(),
        u.par_iter_mut(),
        v.par_iter_mut(),
    )
        .into_par_iter()
        .with_min_len(1024)
        .map_init(S::Memo::default, |memo, (&x, &y, u, v)| {
            let (wx, wy) = f.wrap(x, y);
            let (n, d, info) = s.sample(&f, wx, wy, with_delta, memo);
            let mut nu = pic * n[0];
            let mut nv = pic * n[1];
            if with_delta {
                nu += flip * (*u + d[0]);
                nv += flip * (*v + d[1]);
            }
            if let Some(h) = carried {
                nu += grid.sample_u(h.u, x, y, Ghost::Odd);
                nv += grid.sample_v(h.v, x, y, Ghost::Odd);
            }
            *u = nu;
            *v = nv;
            info
        })
        .reduce(G2pInfo::default, |a, b| a + b)
}

/// The interpolant of `new` (no-slip mirror ghosts) at one point: `[u, v]`.
pub(super) fn velocity_at<S: PointScheme>(
    s: &S,
    grid: &MacGrid,
    new: FacePair<'_>,
    x: f64,
    y: f64,
) -> [f64; 2] {
    let f = Faces::new(grid, new, new);
    let (x, y) = f.wrap(x, y);
    s.sample(&f, x, y, false, &mut S::Memo::default()).0
}

/// max |div| of the interpolant of `new` at the 4 points (+-1/4, +-1/4) (offsets from the
/// centre, in cells) of every fluid cell, 1/T (within a cell the eps / test node of the point
/// is held fixed).
pub(super) fn max_divergence<S: PointScheme>(s: &S, grid: &MacGrid, new: FacePair<'_>) -> f64 {
    let f = Faces::new(grid, new, new);
    let (dx, dy) = (grid.dx, grid.dy);
    (0..grid.ny)
        .into_par_iter()
        .map(|j| {
            let mut m: f64 = 0.0;
            for i in 0..grid.nx {
                if grid.solid[j * grid.nx + i] {
                    continue;
                }
                for (a, b) in [(0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)] {
                    let d = s.divergence(&f, (i as f64 + a) * dx, (j as f64 + b) * dy);
                    m = m.max(d.abs());
                }
            }
            m
        })
        .reduce(|| 0.0, f64::max)
}

/// The analytic divergence of the interpolant of `new` at one point inside the domain, 1/T.
pub(super) fn divergence_at<S: PointScheme>(
    s: &S,
    grid: &MacGrid,
    new: FacePair<'_>,
    x: f64,
    y: f64,
) -> f64 {
    s.divergence(&Faces::new(grid, new, new), x, y)
}
