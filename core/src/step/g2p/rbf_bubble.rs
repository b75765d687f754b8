//! G2P `rbf_bubble`: the root-free translation-invariant limit of the seed scheme
//! ([`bubble::rbf_bubble`]) on each component's cell, with the ring around the same test node
//! as `rbf_mq` (geometry only). No eligible corner: bilinear, counted as a fallback.

use super::nodes::{Comp, Loc};
use super::scalar::{Choice, ScalarRule, bilinear, physical};
use crate::interp::bubble;
use crate::scene::G2pScheme;

/// The `rbf_bubble` scheme.
#[derive(Debug, Clone, Copy, Default)]
pub struct RbfBubble;

impl ScalarRule for RbfBubble {
    fn choose(&self, c: &Comp, l: &Loc) -> Choice {
        let tn = c.test_node(l);
        Choice {
            eps: 0.0,
            tn,
            stencil: true,
            fallback: tn.is_none(),
        }
    }

    #[inline]
    fn eval<const G: bool>(&self, c: &Comp, l: &Loc, ch: &Choice) -> [f64; 3] {
        let f = c.cell(l);
        let Some(t) = ch.tn else {
            return bilinear::<G>(c, l, f);
        };
        let (ring, ft) = c.ring(t);
        let v = bubble::rbf_bubble(f, ring, ft, l.xi, l.eta);
        physical::<G>(c, v, || bubble::rbf_bubble_grad(f, ring, ft, l.xi, l.eta))
    }
}

super::point_g2p!(RbfBubble, G2pScheme::RbfBubble);
