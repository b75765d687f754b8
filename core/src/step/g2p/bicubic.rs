//! G2P `bicubic`: tensor cubic Lagrange ([`bicubic::bicubic`]) on the 4x4 node stencil of each
//! component, with ghosts (not shifted one-sided as in `interp::study`): with mirror ghosts the
//! interpolant takes the wall value at the wall (odd data about the wall, symmetric stencil).
//! C0 across cell edges (on a shared edge both cells' stencils reduce to the same 1-D cubic),
//! not C1. No fallback.

use super::nodes::{Comp, Loc};
use super::scalar::{Choice, ScalarRule};
use crate::interp::bicubic;
use crate::scene::G2pScheme;

/// The `bicubic` scheme.
#[derive(Debug, Clone, Copy, Default)]
pub struct Bicubic;

impl ScalarRule for Bicubic {
    #[inline]
    fn eval<const G: bool>(&self, c: &Comp, l: &Loc, _ch: &Choice) -> [f64; 3] {
        let g = c.block::<4>(l.ci - 1, l.cj - 1);
        let (tx, ty) = (1.5 + 0.5 * l.xi, 1.5 + 0.5 * l.eta);
        let v = bicubic::bicubic(&g, tx, ty);
        if G {
            // d/dt is d/d(x/h): one factor 1/h (not the 2/h of the [-1, 1] cell coordinates)
            let (gx, gy) = bicubic::bicubic_grad(&g, tx, ty);
            [v, gx * c.inv_h[0], gy * c.inv_h[1]]
        } else {
            [v, 0.0, 0.0]
        }
    }
}

super::point_g2p!(Bicubic, G2pScheme::Bicubic);
