//! G2P `divfree`: the 4-node divergence-free matrix-valued MQ cell ([`divfree`]) needs
//! collocated vectors. The nodes are the **cell corners** `(i dx, j dy)`, the cell is the
//! pressure cell containing the particle. Corner values by the 4-point cubic midpoint rule along
//! the component's tangential direction: `u_c(i, j) = (9 (u(i, j-1) + u(i, j)) - u(i, j-2) -
//! u(i, j+1))/16`, `v_c` likewise in x (ghosts as in [`super::nodes`]). Exact for cubics, and on
//! a wall corner it gives exactly the wall velocity (normal 0; tangential `U_wall`, the mirror
//! ghosts being odd about it). Measured (Taylor-Green + uniform stream, 32^2 periodic, RMS):
//! 2-point averaging `(u(i, j-1) + u(i, j))/2` gave 0.82x bilinear's error (its O(h^2) data
//! error swamps the kernel's gain), the cubic rule 0.14x. The field is divergence-free inside
//! each pressure cell for any data and eps; its normal flux jumps across cell edges. One shared
//! eps for u and v: `fixed`, or `optimum` = [`divfree::predict_eps`] on the corner ring of the
//! nearest corner with `1 <= i <= nx-1` (all ring corners are then real, wall corners
//! included; every corner is eligible on periodic axes), ring data scaled to local units
//! (u/dx, v/dy) so the rule is consistent for `dx != dy`. One stencil per particle is counted
//! in [`super::G2pInfo`] (fallback: eps = 0).

use super::G2pInfo;
use super::nodes::{Comp, EpsRule, Loc, nearest_corner, pressure_cell};
use super::pointwise::{Faces, PointScheme};
use crate::grid::MacGrid;
use crate::interp::divfree::{self, DivFreeCell};
use crate::interp::shape::{EpsChoice, EpsParams};
use crate::scene::{EpsSpec, G2pScheme};

/// The `divfree` scheme with its eps rule.
#[derive(Debug, Clone, Copy)]
pub struct Divfree {
    rule: EpsRule,
}

impl Divfree {
    /// The scheme under eps policy `eps`.
    pub fn new(eps: EpsSpec) -> Divfree {
        Divfree {
            rule: EpsRule::new(eps),
        }
    }
}

/// Collocated corner velocity `(u, v)` at corner `(i, j)` (`(i dx, j dy)`).
#[inline]
fn corner(u: &Comp, v: &Comp, i: isize, j: isize) -> (f64, f64) {
    let mid = |a: f64, b: f64, c: f64, d: f64| (9.0 * (b + c) - a - d) / 16.0;
    (
        mid(u.at(i, j - 2), u.at(i, j - 1), u.at(i, j), u.at(i, j + 1)),
        mid(v.at(i - 2, j), v.at(i - 1, j), v.at(i, j), v.at(i + 1, j)),
    )
}

/// The 4 corner vectors of pressure cell `l` in `rbf_mq` order.
#[inline]
fn corners(u: &Comp, v: &Comp, l: &Loc) -> ([f64; 4], [f64; 4]) {
    let mut cu = [0.0; 4];
    let mut cv = [0.0; 4];
    for (k, (a, b)) in [(0, 0), (1, 0), (1, 1), (0, 1)].into_iter().enumerate() {
        (cu[k], cv[k]) = corner(u, v, l.ci + a, l.cj + b);
    }
    (cu, cv)
}

/// The shared divfree eps of pressure cell `l` from the `new` corners; `(eps, fallback)`.
fn divfree_eps(grid: &MacGrid, u: &Comp, v: &Comp, l: &Loc, rule: EpsRule) -> (f64, bool) {
    match rule {
        EpsRule::Fixed(e) => (e, false),
        EpsRule::None => (0.0, true),
        EpsRule::Optimum => match divfree_test_corner(grid, l) {
            Some((ti, tj)) => divfree_eps_at(grid, u, v, ti, tj),
            None => (0.0, true),
        },
    }
}

/// The test corner of the optimum-eps rule for a point of pressure cell `l`: the nearest of
/// the cell's corners with a full ring of neighbours.
fn divfree_test_corner(grid: &MacGrid, l: &Loc) -> Option<(isize, isize)> {
    let ok = |k: isize, n: usize, periodic: bool| periodic || (k >= 1 && k < n as isize);
    nearest_corner(l, |a, b| {
        ok(l.ci + a, grid.nx, grid.periodic_x()) && ok(l.cj + b, grid.ny, grid.periodic_y())
    })
}

/// The optimum eps predicted at test corner `(ti, tj)` from its ring of corners.
fn divfree_eps_at(grid: &MacGrid, u: &Comp, v: &Comp, ti: isize, tj: isize) -> (f64, bool) {
    let (sx, sy) = (1.0 / grid.dx, 1.0 / grid.dy);
    let mut ru = [0.0; 4];
    let mut rv = [0.0; 4];
    for (k, (a, b)) in [(-1, -1), (1, -1), (1, 1), (-1, 1)].into_iter().enumerate() {
        let (cu, cv) = corner(u, v, ti + a, tj + b);
        (ru[k], rv[k]) = (cu * sx, cv * sy);
    }
    let (ut, vt) = corner(u, v, ti, tj);
    let ch: EpsChoice = divfree::predict_eps(ru, rv, ut * sx, vt * sy, &EpsParams::default());
    (ch.eps(), ch.is_fallback())
}

/// Per-thread memo of the divfree G2P: the corner velocities of the last pressure cell and the
/// eps of its (up to four) test corners. Particles come in cell order, so most lookups hit;
/// the values are exactly those computed without it.
#[derive(Default)]
pub(super) struct DivfreeCache {
    cell: Option<(isize, isize)>,
    new: ([f64; 4], [f64; 4]),
    delta: ([f64; 4], [f64; 4]),
    eps: [Option<(f64, bool)>; 4],
}

impl PointScheme for Divfree {
    type Memo = DivfreeCache;

    fn sample(
        &self,
        f: &Faces,
        x: f64,
        y: f64,
        with_delta: bool,
        cache: &mut DivfreeCache,
    ) -> ([f64; 2], [f64; 2], G2pInfo) {
        let g = f.grid;
        let l = pressure_cell(g, x, y);
        if cache.cell != Some((l.ci, l.cj)) {
            cache.cell = Some((l.ci, l.cj));
            cache.new = corners(&f.un, &f.vn, &l);
            if with_delta {
                cache.delta = corners(&f.ud, &f.vd, &l);
            }
            cache.eps = [None; 4];
        }
        let (eps, fallback) = match self.rule {
            EpsRule::Optimum => match divfree_test_corner(g, &l) {
                Some((ti, tj)) => {
                    let slot = ((ti - l.ci) + 2 * (tj - l.cj)) as usize;
                    *cache.eps[slot].get_or_insert_with(|| divfree_eps_at(g, &f.un, &f.vn, ti, tj))
                }
                None => (0.0, true),
            },
            rule => divfree_eps(g, &f.un, &f.vn, &l, rule),
        };
        let b = divfree::basis_at(l.xi, l.eta, if eps == 0.0 { 0 } else { 2 });
        let (cu, cv) = cache.new;
        let n = divfree::combine(&b, cu, cv, g.dx, g.dy, eps);
        let d = if with_delta {
            let (du, dv) = cache.delta;
            divfree::combine(&b, du, dv, g.dx, g.dy, eps)
        } else {
            [0.0; 2]
        };
        (
            n,
            d,
            G2pInfo {
                stencils: 1,
                fallbacks: u64::from(fallback),
            },
        )
    }

    fn divergence(&self, f: &Faces, x: f64, y: f64) -> f64 {
        let g = f.grid;
        let l = pressure_cell(g, x, y);
        let (eps, _) = divfree_eps(g, &f.un, &f.vn, &l, self.rule);
        let (cu, cv) = corners(&f.un, &f.vn, &l);
        DivFreeCell::physical(cu, cv, g.dx, g.dy)
            .eval(l.xi, l.eta, eps)
            .div()
    }
}

super::point_g2p!(Divfree, G2pScheme::Divfree);
