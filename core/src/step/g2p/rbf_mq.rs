//! G2P `rbf_mq`: the seed's 4-node multiquadric interpolant on each component's cell
//! ([`rbf_mq::eval`]), eps from the scene's policy. `fixed(v)`: `v` as given (the scene caps
//! `|v|` at the series radius 1/8; a non-finite value falls back). `optimum`: the seed ring
//! ([`shape::predict_eps`] with its default rules: fallback for no real root and
//! `|eps| > 0.01`) around the *test node*, the cell corner nearest to the particle among the
//! corners whose ring (`t +- 1` nodes) consists of real nodes (no ghosts: a ring leaving the
//! domain is not used), ties upper/right first (the rule of `interp::study`); no such corner =
//! fallback. `exact` needs the exact value, which G2P does not have: every stencil falls back
//! to eps = 0 (counted). At eps = 0 it is `bilinear` to rounding. One stencil per component per
//! particle is counted in [`super::G2pInfo`].

use super::nodes::{Comp, EpsRule, Loc};
use super::scalar::{Choice, ScalarRule, bilinear, physical};
use crate::interp::rbf_mq;
use crate::interp::shape::{self, EpsParams};
use crate::scene::{EpsSpec, G2pScheme};

/// The `rbf_mq` scheme with its eps rule.
#[derive(Debug, Clone, Copy)]
pub struct RbfMq {
    rule: EpsRule,
}

impl RbfMq {
    /// The scheme under eps policy `eps`.
    pub fn new(eps: EpsSpec) -> RbfMq {
        RbfMq {
            rule: EpsRule::new(eps),
        }
    }
}

impl ScalarRule for RbfMq {
    fn choose(&self, c: &Comp, l: &Loc) -> Choice {
        let (eps, fallback, tn) = match self.rule {
            EpsRule::Fixed(e) => (e, false, None),
            EpsRule::None => (0.0, true, None),
            EpsRule::Optimum => match c.test_node(l) {
                None => (0.0, true, None),
                Some(t) => {
                    let (ring, ft) = c.ring(t);
                    let ch = shape::predict_eps(ring, ft, &EpsParams::default());
                    (ch.eps(), ch.is_fallback(), Some(t))
                }
            },
        };
        Choice {
            eps,
            tn,
            stencil: true,
            fallback,
        }
    }

    #[inline]
    fn eval<const G: bool>(&self, c: &Comp, l: &Loc, ch: &Choice) -> [f64; 3] {
        let f = c.cell(l);
        if ch.eps == 0.0 {
            return bilinear::<G>(c, l, f);
        }
        let v = rbf_mq::eval(f, l.xi, l.eta, ch.eps);
        physical::<G>(c, v, || rbf_mq::eval_grad(f, l.xi, l.eta, ch.eps))
    }
}

super::point_g2p!(RbfMq, G2pScheme::RbfMq);
