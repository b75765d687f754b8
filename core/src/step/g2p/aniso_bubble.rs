//! G2P `aniso_bubble`: the anisotropic third-order bubble ([`bubble::aniso_bubble`]) on the
//! 4x4 node stencil `i-1..=i+2` of each component: undivided central second differences
//! averaged over the 4 cell corners, ghosts beyond walls (this differs from `interp::study`'s
//! one-sided boundary rule, which has no ghosts). No fallback.

use super::nodes::{Comp, Loc};
use super::scalar::{Choice, ScalarRule, physical};
use crate::interp::bubble;
use crate::scene::G2pScheme;

/// The `aniso_bubble` scheme.
#[derive(Debug, Clone, Copy, Default)]
pub struct AnisoBubble;

impl ScalarRule for AnisoBubble {
    #[inline]
    fn eval<const G: bool>(&self, c: &Comp, l: &Loc, _ch: &Choice) -> [f64; 3] {
        let g = c.block::<4>(l.ci - 1, l.cj - 1);
        let (d2x, d2y) = bubble::corner_second_differences(&g);
        let f = [g[1][1], g[1][2], g[2][2], g[2][1]];
        let v = bubble::aniso_bubble(f, d2x, d2y, l.xi, l.eta);
        physical::<G>(c, v, || bubble::aniso_bubble_grad(f, d2x, d2y, l.xi, l.eta))
    }
}

super::point_g2p!(AnisoBubble, G2pScheme::AnisoBubble);
