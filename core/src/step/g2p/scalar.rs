//! Component-wise ("scalar") G2P schemes: each velocity component interpolated on its own node
//! grid by a [`ScalarRule`] (`bilinear`, `rbf_mq`, `rbf_bubble`, `aniso_bubble`, `bicubic`).
//! The per-component choice (eps, test node) is made once from `new` and reused for `delta`,
//! so `I(delta) = I(new) - I(old)` holds for the FLIP increment.

use super::G2pInfo;
use super::nodes::{Comp, Loc};
use super::pointwise::{Faces, PointScheme};
use crate::interp::rbf_mq;

/// Per-component choice shared by `new` and `delta`: eps (`rbf_mq`) and test node
/// (`rbf_mq`, `rbf_bubble`), and whether an eps/ring rule was applied and fell back.
#[derive(Clone, Copy)]
pub(super) struct Choice {
    pub(super) eps: f64,
    pub(super) tn: Option<(isize, isize)>,
    pub(super) stencil: bool,
    pub(super) fallback: bool,
}

impl Choice {
    /// No eps and no ring rule (the schemes without a fallback).
    pub(super) const NONE: Choice = Choice {
        eps: 0.0,
        tn: None,
        stencil: false,
        fallback: false,
    };
}

/// One scalar interpolant on a component's node grid.
pub(super) trait ScalarRule: Sync {
    /// The choice for a point located at `l` of component `c` (from the `new` data).
    fn choose(&self, _c: &Comp, _l: &Loc) -> Choice {
        Choice::NONE
    }
    /// Value and physical gradient `[f, df/dx, df/dy]` (gradient only if `G`).
    fn eval<const G: bool>(&self, c: &Comp, l: &Loc, ch: &Choice) -> [f64; 3];
}

/// The bilinear interpolant of the cell values `f` (`rbf_mq` order) at `l`, with its
/// physical gradient if `G`: the fallback of the ring rules.
#[inline]
pub(super) fn bilinear<const G: bool>(c: &Comp, l: &Loc, f: [f64; 4]) -> [f64; 3] {
    let (sx, sy) = (2.0 * c.inv_h[0], 2.0 * c.inv_h[1]);
    let v = rbf_mq::bilinear(f, l.xi, l.eta);
    if G {
        let (gx, gy) = rbf_mq::cell_series_grad(f, l.xi, l.eta);
        [v, sx * gx[0], sy * gy[0]]
    } else {
        [v, 0.0, 0.0]
    }
}

/// Scale a local-coordinate gradient `(d/dxi, d/deta)` to physical units.
#[inline]
pub(super) fn physical<const G: bool>(
    c: &Comp,
    v: f64,
    grad: impl FnOnce() -> (f64, f64),
) -> [f64; 3] {
    if G {
        let (sx, sy) = (2.0 * c.inv_h[0], 2.0 * c.inv_h[1]);
        let (gx, gy) = grad();
        [v, sx * gx, sy * gy]
    } else {
        [v, 0.0, 0.0]
    }
}

impl<R: ScalarRule> PointScheme for R {
    type Memo = ();

    #[inline]
    fn sample(
        &self,
        f: &Faces,
        x: f64,
        y: f64,
        with_delta: bool,
        _memo: &mut (),
    ) -> ([f64; 2], [f64; 2], G2pInfo) {
        let mut nv = [0.0; 2];
        let mut dv = [0.0; 2];
        let mut info = G2pInfo::default();
        for (k, (cn, cd)) in [(&f.un, &f.ud), (&f.vn, &f.vd)].into_iter().enumerate() {
            let l = cn.locate(x, y);
            let ch = self.choose(cn, &l);
            nv[k] = self.eval::<false>(cn, &l, &ch)[0];
            if with_delta {
                dv[k] = self.eval::<false>(cd, &l, &ch)[0];
            }
            info.stencils += u64::from(ch.stencil);
            info.fallbacks += u64::from(ch.fallback);
        }
        (nv, dv, info)
    }

    fn divergence(&self, f: &Faces, x: f64, y: f64) -> f64 {
        let lu = f.un.locate(x, y);
        let chu = self.choose(&f.un, &lu);
        let lv = f.vn.locate(x, y);
        let chv = self.choose(&f.vn, &lv);
        self.eval::<true>(&f.un, &lu, &chu)[1] + self.eval::<true>(&f.vn, &lv, &chv)[2]
    }
}
