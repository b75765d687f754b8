//! G2P for the non-bilinear schemes of [`G2pScheme`] (`rbf_mq`, `rbf_bubble`, `aniso_bubble`,
//! `bicubic`, `divfree`, `mac_linear`), and the particle-divergence diagnostic of each scheme.
//!
//! # Blend
//! Exactly the semantics of [`g2p_bilinear::g2p`]:
//! `u_p <- flip (u_p + I_copy(delta)) + (1 - flip) I_mirror(new)`, with the same operation
//! order (so `rbf_mq` at eps = 0 equals `bilinear` to rounding). `I_mirror` sees no-slip
//! mirror ghosts beyond walls, `I_copy` zero-gradient ghosts; periodic sides wrap.
//! [`G2pScheme::Bilinear`] is delegated to [`g2p_bilinear::g2p`].
//!
//! **Same operator for `new` and `delta`.** Every scheme here is linear in the data once its
//! eps is fixed. The data-dependent eps of `rbf_mq` / `divfree` (policy `optimum`) is
//! predicted from `new` and reused for `delta`, so `I(delta) = I(new) - I(old)` holds for the
//! FLIP increment (an eps predicted from the near-zero increment itself would be meaningless:
//! the seed rule is not invariant under `f -> f + C`, report 5.4). The test node (and so the
//! `rbf_bubble` ring) depends on geometry only and is shared too.
//!
//! # Stencils on the MAC grid
//! Scalar schemes (`rbf_mq`, `rbf_bubble`, `aniso_bubble`, `bicubic`) interpolate each
//! component on its own face grid: u-nodes at `(i dx, (j + 1/2) dy)`, v-nodes at
//! `((i + 1/2) dx, j dy)`. The particle's cell on that grid has lower-left node
//! `(floor(x/dx - sx), floor(y/dy - sy))` (`s = 0` along the component's normal axis, 1/2
//! along the tangential one), local `xi = 2 t - 1`. Along the component's normal axis a
//! position is clamped onto `[0, n]` (the wall faces are nodes), as the bilinear sampler does.
//! Positions outside a wall side are clamped onto the wall (periodic sides wrap).
//!
//! Ghost nodes beyond a wall (any depth, so 4x4 stencils and rings work at walls):
//! * tangential direction (u rows beyond the bottom/top walls, v columns beyond left/right):
//!   reflected about the wall, which sits half a cell beyond the last row: row `-1-k` is the
//!   image of row `k`. `Mirror` (velocity): `2 U_wall - f_k`; `Copy` (increment): `f_k`. The
//!   first ghost row is exactly the bilinear sampler's.
//! * normal direction (u beyond the left/right walls, v beyond bottom/top), both ghost modes:
//!   odd reflection about the wall node, `f_{-k} = 2 f_0 - f_k` (f_0 = 0 on a wall: the
//!   normal velocity and, by the Neumann pressure condition, its increment vanish there; and
//!   it keeps linear data linear). The bilinear sampler never needs these.
//! * corners beyond two walls compose both rules (they commute).
//!
//! Per scheme:
//! * `rbf_mq`: `rbf_mq::eval` on the 4 nodes of the cell. eps policy `fixed(v)`: `v` as given
//!   (the scene caps `|v|` at the series radius 1/8; a non-finite value falls back).
//!   `optimum`: the seed ring (recipe 6.1, [`shape::predict_eps`] with its default rules:
//!   fallback for no real root and `|eps| > 0.01`) around the *test node*: the cell corner
//!   nearest to the particle among the corners whose ring (`t +- 1` nodes) consists of real
//!   nodes (no ghosts: a ring leaving the domain is not used), ties upper/right first (the
//!   rule of `interp::study`); no such corner = fallback `ring_outside_domain`. `exact` needs
//!   the exact value, which G2P does not have: every stencil falls back to eps = 0 (counted).
//! * `rbf_bubble`: report 6.2 (C), same test node and ring; no eligible corner -> bilinear
//!   (counted as a fallback).
//! * `aniso_bubble`: report 6.2 (D) on the 4x4 stencil (nodes `i-1..=i+2`): undivided
//!   central second differences averaged over the 4 cell corners, ghosts beyond walls (this
//!   differs from `interp::study`'s one-sided boundary rule, which has no ghosts).
//! * `bicubic`: tensor cubic Lagrange on the same 4x4 stencil with ghosts (not shifted
//!   one-sided as in `interp::study`): with mirror ghosts the interpolant takes the wall value
//!   at the wall (odd data about the wall, symmetric stencil).
//! * `divfree`: the 4-node divergence-free MQ cell ([`divfree`]) needs collocated vectors. The
//!   nodes are the **cell corners** `(i dx, j dy)`, the cell is the pressure cell containing
//!   the particle. Corner values by the 4-point cubic midpoint rule along the component's
//!   tangential direction: `u_c(i, j) = (9 (u(i, j-1) + u(i, j)) - u(i, j-2) - u(i, j+1))/16`,
//!   `v_c` likewise in x (ghosts as above). Exact for cubics, and on a wall corner it gives
//!   exactly the wall velocity (normal 0; tangential `U_wall`, the mirror ghosts being odd
//!   about it). Measured (Taylor-Green + uniform stream, 32^2 periodic, RMS): 2-point
//!   averaging `(u(i, j-1) + u(i, j))/2` gave 0.82x bilinear's error (its O(h^2) data error
//!   swamps the kernel's gain), the cubic rule 0.14x (the report's ~7x). The field is
//!   divergence-free inside each pressure cell for any data and eps. One shared eps for u and
//!   v: `fixed`, or `optimum` = [`divfree::predict_eps`] on the corner ring of the nearest
//!   corner with `1 <= i <= nx-1` (all ring corners are then real, wall corners included;
//!   every corner is eligible on periodic axes), ring data scaled to local units (u/dx,
//!   v/dy) so the rule is consistent for `dx != dy`.
//! * `mac_linear`: [`divfree::mac_linear`] on the particle's pressure cell's own four faces
//!   (no ghosts): u linear in x, v linear in y, divergence = the cell's discrete divergence.
//!
//! Continuity across cell edges: `rbf_mq` (eps != 0), the bubbles and `divfree` (its normal
//! flux jumps, report 4) are discontinuous; `bicubic` is C0 (on a shared edge both cells'
//! tensor-Lagrange stencils reduce to the same 1-D cubic) but not C1; `mac_linear` is
//! continuous in the normal component only.
//!
//! # Diagnostics
//! [`G2pInfo`] counts stencils and fallbacks for the schemes that can fall back: `rbf_mq`
//! (one stencil per component per particle), `rbf_bubble` (same; fallback = no eligible ring)
//! and `divfree` (one per particle). The others report zero stencils;
//! [`G2pInfo::fallback_fraction`] is then `None`.
//!
//! # Cost
//! Deterministic (integer counters, no reductions over floats), rayon over particles as in
//! `g2p_bilinear`, no allocation. Per-particle work, not per-node precomputation: the ring
//! eps is recomputed per particle (5 loads and a square root), which avoids a per-step
//! buffer. No solids: the grid rejects them, so `ring_touches_solid` never occurs.

use crate::grid::{Ghost, MacGrid, Tangential, floor};
use crate::interp::divfree::{self, DivFreeCell, MacFaces};
use crate::interp::shape::{self, EpsChoice, EpsParams};
use crate::interp::{bicubic, bubble, rbf_mq};
use crate::particles::Particles;
use crate::scene::{EPS_SERIES_RADIUS, EpsSpec, G2pScheme, Side};
use crate::transfer::g2p_bilinear::{self, FacePair};
use rayon::prelude::*;

/// Stencil and fallback counts of one G2P call (for the `eps_fallback_fraction` diagnostic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct G2pInfo {
    /// Stencils whose eps (or ring) rule was applied; 0 for schemes without one.
    pub stencils: u64,
    /// Of those, how many fell back to bilinear (`rbf_mq`, `rbf_bubble`) or to eps = 0
    /// (`divfree`).
    pub fallbacks: u64,
}

impl G2pInfo {
    /// `fallbacks / stencils`, or `None` when the scheme has no fallback rule.
    pub fn fallback_fraction(&self) -> Option<f64> {
        (self.stencils > 0).then(|| self.fallbacks as f64 / self.stencils as f64)
    }
}

impl std::ops::Add for G2pInfo {
    type Output = G2pInfo;
    fn add(self, o: G2pInfo) -> G2pInfo {
        G2pInfo {
            stencils: self.stencils + o.stencils,
            fallbacks: self.fallbacks + o.fallbacks,
        }
    }
}

/// How an axis of a component's node grid ends.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Axis {
    /// Wraps: `n` nodes.
    Periodic,
    /// The component's normal axis between walls: nodes `0..=cells` (walls at both ends).
    Normal,
    /// Tangential axis between walls: nodes `0..cells` at cell centres, the walls half a cell
    /// beyond the end nodes, with the condition `lo` / `hi` on this component.
    Tangential { lo: Tangential, hi: Tangential },
}

/// One velocity component on its node grid, with its ghost rule. Index `(i, j)` is (x, y).
#[derive(Clone, Copy)]
struct Comp<'a> {
    d: &'a [f64],
    axis: [Axis; 2],
    cells: [usize; 2],
    /// Real nodes per axis.
    n: [usize; 2],
    /// Row length (x nodes per row).
    row: usize,
    /// Node offset in cells along x, y (node k at `(k + shift) h`).
    shift: [f64; 2],
    inv_h: [f64; 2],
    ghost: Ghost,
}

/// A node value as `c + w0 d[k0] + w1 d[k1]` along one axis.
#[derive(Clone, Copy)]
struct Res {
    k0: usize,
    w0: f64,
    k1: usize,
    w1: f64,
    c: f64,
}

impl Res {
    #[inline]
    fn real(k: usize) -> Res {
        Res {
            k0: k,
            w0: 1.0,
            k1: k,
            w1: 0.0,
            c: 0.0,
        }
    }
}

/// A particle located in a cell of a node grid: lower-left node and local coordinates.
#[derive(Clone, Copy, Debug)]
struct Loc {
    ci: isize,
    cj: isize,
    xi: f64,
    eta: f64,
}

impl<'a> Comp<'a> {
    fn u(grid: &MacGrid, d: &'a [f64], ghost: Ghost) -> Comp<'a> {
        Comp {
            d,
            axis: [
                if grid.periodic_x() {
                    Axis::Periodic
                } else {
                    Axis::Normal
                },
                if grid.periodic_y() {
                    Axis::Periodic
                } else {
                    Axis::Tangential {
                        lo: grid.tangential(Side::Bottom),
                        hi: grid.tangential(Side::Top),
                    }
                },
            ],
            cells: [grid.nx, grid.ny],
            n: [grid.nux, grid.ny],
            row: grid.nux,
            shift: [0.0, 0.5],
            inv_h: [1.0 / grid.dx, 1.0 / grid.dy],
            ghost,
        }
    }

    fn v(grid: &MacGrid, d: &'a [f64], ghost: Ghost) -> Comp<'a> {
        Comp {
            d,
            axis: [
                if grid.periodic_x() {
                    Axis::Periodic
                } else {
                    Axis::Tangential {
                        lo: grid.tangential(Side::Left),
                        hi: grid.tangential(Side::Right),
                    }
                },
                if grid.periodic_y() {
                    Axis::Periodic
                } else {
                    Axis::Normal
                },
            ],
            cells: [grid.nx, grid.ny],
            n: [grid.nx, grid.nvy],
            row: grid.nx,
            shift: [0.5, 0.0],
            inv_h: [1.0 / grid.dx, 1.0 / grid.dy],
            ghost,
        }
    }

    #[inline]
    fn resolve(&self, ax: usize, k: isize) -> Res {
        let n = self.n[ax] as isize;
        if (0..n).contains(&k) {
            return Res::real(k as usize);
        }
        match self.axis[ax] {
            Axis::Periodic => Res::real(k.rem_euclid(n) as usize),
            Axis::Normal => {
                let (wall, m) = if k < 0 {
                    (0, -k)
                } else {
                    (n - 1, 2 * (n - 1) - k)
                };
                Res {
                    k0: wall as usize,
                    w0: 2.0,
                    k1: m.clamp(0, n - 1) as usize,
                    w1: -1.0,
                    c: 0.0,
                }
            }
            Axis::Tangential { lo, hi } => {
                let (m, uw) = if k < 0 {
                    (-1 - k, lo)
                } else {
                    (2 * n - 1 - k, hi)
                };
                let m = m.clamp(0, n - 1) as usize;
                match (self.ghost, uw) {
                    (Ghost::Mirror, Tangential::NoSlip(uw)) => Res {
                        k0: m,
                        w0: -1.0,
                        k1: m,
                        w1: 0.0,
                        c: 2.0 * uw,
                    },
                    (Ghost::Odd, Tangential::NoSlip(_)) => Res {
                        k0: m,
                        w0: -1.0,
                        k1: m,
                        w1: 0.0,
                        c: 0.0,
                    },
                    _ => Res::real(m),
                }
            }
        }
    }

    /// Node value with ghosts (any integer index).
    #[inline]
    fn at(&self, i: isize, j: isize) -> f64 {
        if (0..self.n[0] as isize).contains(&i) && (0..self.n[1] as isize).contains(&j) {
            return self.d[j as usize * self.row + i as usize];
        }
        let (rx, ry) = (self.resolve(0, i), self.resolve(1, j));
        let d = self.d;
        let col =
            |a: usize| ry.c + ry.w0 * d[ry.k0 * self.row + a] + ry.w1 * d[ry.k1 * self.row + a];
        rx.c + rx.w0 * col(rx.k0) + rx.w1 * col(rx.k1)
    }

    /// The `W x W` node block with lower-left node `(i0, j0)`, `g[j][i]` (row = y).
    #[inline]
    fn block<const W: usize>(&self, i0: isize, j0: isize) -> [[f64; W]; W] {
        let mut g = [[0.0; W]; W];
        let fast = i0 >= 0
            && j0 >= 0
            && i0 + W as isize <= self.n[0] as isize
            && j0 + W as isize <= self.n[1] as isize;
        if fast {
            let (i0, j0) = (i0 as usize, j0 as usize);
            for (b, row) in g.iter_mut().enumerate() {
                let base = (j0 + b) * self.row + i0;
                row.copy_from_slice(&self.d[base..base + W]);
            }
        } else {
            for (b, row) in g.iter_mut().enumerate() {
                for (a, v) in row.iter_mut().enumerate() {
                    *v = self.at(i0 + a as isize, j0 + b as isize);
                }
            }
        }
        g
    }

    /// The cell's 4 node values in `rbf_mq` order.
    #[inline]
    fn cell(&self, l: &Loc) -> [f64; 4] {
        let g = self.block::<2>(l.ci, l.cj);
        [g[0][0], g[0][1], g[1][1], g[1][0]]
    }

    /// Ring around node `(ti, tj)` (nodes `t +- 1`, `rbf_mq` order) and the node value.
    #[inline]
    fn ring(&self, t: (isize, isize)) -> ([f64; 4], f64) {
        let g = self.block::<3>(t.0 - 1, t.1 - 1);
        ([g[0][0], g[0][2], g[2][2], g[2][0]], g[1][1])
    }

    fn locate(&self, x: f64, y: f64) -> Loc {
        let mut c = [0isize; 2];
        let mut t = [0.0; 2];
        for (ax, p) in [x, y].into_iter().enumerate() {
            let f = p * self.inv_h[ax] - self.shift[ax];
            match self.axis[ax] {
                Axis::Normal => {
                    let cells = self.cells[ax] as f64;
                    let fc = f.clamp(0.0, cells);
                    let k = (floor(fc) as isize).min(self.cells[ax] as isize - 1);
                    c[ax] = k;
                    t[ax] = fc - k as f64;
                }
                _ => {
                    let k = floor(f);
                    c[ax] = k as isize;
                    t[ax] = f - k;
                }
            }
        }
        Loc {
            ci: c[0],
            cj: c[1],
            xi: 2.0 * t[0] - 1.0,
            eta: 2.0 * t[1] - 1.0,
        }
    }

    /// Node `k` along `ax` can centre a ring of real nodes.
    #[inline]
    fn ring_ok(&self, ax: usize, k: isize) -> bool {
        match self.axis[ax] {
            Axis::Periodic => true,
            _ => k >= 1 && k + 2 <= self.n[ax] as isize,
        }
    }

    /// The test node: the nearest cell corner whose ring is real, upper/right first on ties.
    #[inline]
    fn test_node(&self, l: &Loc) -> Option<(isize, isize)> {
        nearest_corner(l, |a, b| {
            self.ring_ok(0, l.ci + a) && self.ring_ok(1, l.cj + b)
        })
    }
}

/// Nearest of the 4 corners `(ci + a, cj + b)` accepted by `ok(a, b)` (study's tie rule).
#[inline]
fn nearest_corner(l: &Loc, ok: impl Fn(isize, isize) -> bool) -> Option<(isize, isize)> {
    let mut best: Option<(f64, isize, isize)> = None;
    for (a, b) in [(1isize, 1isize), (0, 1), (1, 0), (0, 0)] {
        if !ok(a, b) {
            continue;
        }
        let (cx, cy) = (2.0 * a as f64 - 1.0, 2.0 * b as f64 - 1.0);
        let d = (l.xi - cx).powi(2) + (l.eta - cy).powi(2);
        if best.is_none_or(|(bd, _, _)| d < bd) {
            best = Some((d, l.ci + a, l.cj + b));
        }
    }
    best.map(|(_, a, b)| (a, b))
}

/// The eps policy, resolved once per call.
#[derive(Clone, Copy, Debug, PartialEq)]
enum EpsRule {
    Fixed(f64),
    Optimum,
    /// No usable eps (`exact` policy, or a non-finite fixed value): every stencil falls back.
    None,
}

impl EpsRule {
    fn new(spec: EpsSpec) -> EpsRule {
        match spec {
            EpsSpec::Fixed { value } if value.is_finite() && value.abs() <= EPS_SERIES_RADIUS => {
                EpsRule::Fixed(value)
            }
            EpsSpec::Fixed { .. } | EpsSpec::Exact => EpsRule::None,
            EpsSpec::Optimum => EpsRule::Optimum,
        }
    }
}

/// The scalar schemes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    Bilinear,
    Mq,
    Bubble,
    Aniso,
    Bicubic,
}

/// Per-component choice shared by `new` and `delta`: eps (Mq) and test node (Mq, Bubble).
#[derive(Clone, Copy)]
struct Choice {
    eps: f64,
    tn: Option<(isize, isize)>,
    stencil: bool,
    fallback: bool,
}

fn choose(c: &Comp, l: &Loc, s: Scalar, rule: EpsRule) -> Choice {
    let none = Choice {
        eps: 0.0,
        tn: None,
        stencil: false,
        fallback: false,
    };
    match s {
        Scalar::Mq => {
            let (eps, fallback, tn) = match rule {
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
        Scalar::Bubble => {
            let tn = c.test_node(l);
            Choice {
                eps: 0.0,
                tn,
                stencil: true,
                fallback: tn.is_none(),
            }
        }
        _ => none,
    }
}

/// Value and physical gradient `[f, df/dx, df/dy]` of scheme `s` (gradient only if `G`).
#[inline]
fn eval<const G: bool>(c: &Comp, l: &Loc, s: Scalar, ch: &Choice) -> [f64; 3] {
    let (sx, sy) = (2.0 * c.inv_h[0], 2.0 * c.inv_h[1]);
    let (xi, eta) = (l.xi, l.eta);
    let bil = |f: [f64; 4]| -> [f64; 3] {
        let v = rbf_mq::bilinear(f, xi, eta);
        if G {
            let (gx, gy) = rbf_mq::cell_series_grad(f, xi, eta);
            [v, sx * gx[0], sy * gy[0]]
        } else {
            [v, 0.0, 0.0]
        }
    };
    match s {
        Scalar::Bilinear => bil(c.cell(l)),
        Scalar::Mq => {
            let f = c.cell(l);
            if ch.eps == 0.0 {
                return bil(f);
            }
            let v = rbf_mq::eval(f, xi, eta, ch.eps);
            if G {
                let (gx, gy) = rbf_mq::eval_grad(f, xi, eta, ch.eps);
                [v, sx * gx, sy * gy]
            } else {
                [v, 0.0, 0.0]
            }
        }
        Scalar::Bubble => {
            let f = c.cell(l);
            let Some(t) = ch.tn else { return bil(f) };
            let (ring, ft) = c.ring(t);
            let v = bubble::rbf_bubble(f, ring, ft, xi, eta);
            if G {
                let (gx, gy) = bubble::rbf_bubble_grad(f, ring, ft, xi, eta);
                [v, sx * gx, sy * gy]
            } else {
                [v, 0.0, 0.0]
            }
        }
        Scalar::Aniso => {
            let g = c.block::<4>(l.ci - 1, l.cj - 1);
            let (d2x, d2y) = bubble::corner_second_differences(&g);
            let f = [g[1][1], g[1][2], g[2][2], g[2][1]];
            let v = bubble::aniso_bubble(f, d2x, d2y, xi, eta);
            if G {
                let (gx, gy) = bubble::aniso_bubble_grad(f, d2x, d2y, xi, eta);
                [v, sx * gx, sy * gy]
            } else {
                [v, 0.0, 0.0]
            }
        }
        Scalar::Bicubic => {
            let g = c.block::<4>(l.ci - 1, l.cj - 1);
            let (tx, ty) = (1.5 + 0.5 * xi, 1.5 + 0.5 * eta);
            let v = bicubic::bicubic(&g, tx, ty);
            if G {
                let (gx, gy) = bicubic::bicubic_grad(&g, tx, ty);
                [v, gx * c.inv_h[0], gy * c.inv_h[1]]
            } else {
                [v, 0.0, 0.0]
            }
        }
    }
}

/// Everything one call needs, built once.
struct Ctx<'a> {
    un: Comp<'a>,
    vn: Comp<'a>,
    ud: Comp<'a>,
    vd: Comp<'a>,
    scheme: G2pScheme,
    rule: EpsRule,
    grid: &'a MacGrid,
}

/// Particle's pressure cell and local coordinates.
#[inline]
fn pressure_cell(grid: &MacGrid, x: f64, y: f64) -> Loc {
    let axis = |p: f64, inv_h: f64, n: usize, periodic: bool| -> (isize, f64) {
        let f = p * inv_h;
        if periodic {
            let k = floor(f);
            (k as isize, f - k)
        } else {
            let fc = f.clamp(0.0, n as f64);
            let k = (floor(fc) as isize).min(n as isize - 1);
            (k, fc - k as f64)
        }
    };
    let (ci, tx) = axis(x, 1.0 / grid.dx, grid.nx, grid.periodic_x());
    let (cj, ty) = axis(y, 1.0 / grid.dy, grid.ny, grid.periodic_y());
    Loc {
        ci,
        cj,
        xi: 2.0 * tx - 1.0,
        eta: 2.0 * ty - 1.0,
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
struct DivfreeCache {
    cell: Option<(isize, isize)>,
    new: ([f64; 4], [f64; 4]),
    delta: ([f64; 4], [f64; 4]),
    eps: [Option<(f64, bool)>; 4],
}

impl<'a> Ctx<'a> {
    fn new(
        grid: &'a MacGrid,
        new: FacePair<'a>,
        delta: FacePair<'a>,
        scheme: G2pScheme,
        eps: EpsSpec,
    ) -> Self {
        Ctx {
            un: Comp::u(grid, new.u, Ghost::Mirror),
            vn: Comp::v(grid, new.v, Ghost::Mirror),
            ud: Comp::u(grid, delta.u, Ghost::Copy),
            vd: Comp::v(grid, delta.v, Ghost::Copy),
            scheme,
            rule: EpsRule::new(eps),
            grid,
        }
    }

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

    /// `(I_mirror(new), I_copy(delta), info)` at a particle; `delta` only if `with_delta`.
    /// `memo` carries the divfree scheme's per-cell work between calls (any memo gives the same
    /// values; a fresh one for a single point).
    #[inline]
    fn sample(
        &self,
        x: f64,
        y: f64,
        with_delta: bool,
        memo: &mut DivfreeCache,
    ) -> ([f64; 2], [f64; 2], G2pInfo) {
        let (x, y) = self.wrap(x, y);
        let scalar = match self.scheme {
            G2pScheme::Bilinear => Scalar::Bilinear,
            G2pScheme::RbfMq => Scalar::Mq,
            G2pScheme::RbfBubble => Scalar::Bubble,
            G2pScheme::AnisoBubble => Scalar::Aniso,
            G2pScheme::Bicubic => Scalar::Bicubic,
            G2pScheme::Divfree => return self.sample_divfree(x, y, with_delta, memo),
            G2pScheme::MacLinear => {
                let g = self.grid;
                let l = pressure_cell(g, x, y);
                let faces = |u: &Comp, v: &Comp| MacFaces {
                    u_w: u.at(l.ci, l.cj),
                    u_e: u.at(l.ci + 1, l.cj),
                    v_s: v.at(l.ci, l.cj),
                    v_n: v.at(l.ci, l.cj + 1),
                };
                let s = divfree::mac_linear(faces(&self.un, &self.vn), l.xi, l.eta, g.dx, g.dy);
                let d = if with_delta {
                    let s = divfree::mac_linear(faces(&self.ud, &self.vd), l.xi, l.eta, g.dx, g.dy);
                    [s.u, s.v]
                } else {
                    [0.0; 2]
                };
                return ([s.u, s.v], d, G2pInfo::default());
            }
        };
        let mut nv = [0.0; 2];
        let mut dv = [0.0; 2];
        let mut info = G2pInfo::default();
        for (k, (cn, cd)) in [(&self.un, &self.ud), (&self.vn, &self.vd)]
            .into_iter()
            .enumerate()
        {
            let l = cn.locate(x, y);
            let ch = choose(cn, &l, scalar, self.rule);
            nv[k] = eval::<false>(cn, &l, scalar, &ch)[0];
            if with_delta {
                dv[k] = eval::<false>(cd, &l, scalar, &ch)[0];
            }
            info.stencils += u64::from(ch.stencil);
            info.fallbacks += u64::from(ch.fallback);
        }
        (nv, dv, info)
    }

    fn sample_divfree(
        &self,
        x: f64,
        y: f64,
        with_delta: bool,
        cache: &mut DivfreeCache,
    ) -> ([f64; 2], [f64; 2], G2pInfo) {
        let g = self.grid;
        let l = pressure_cell(g, x, y);
        if cache.cell != Some((l.ci, l.cj)) {
            cache.cell = Some((l.ci, l.cj));
            cache.new = corners(&self.un, &self.vn, &l);
            if with_delta {
                cache.delta = corners(&self.ud, &self.vd, &l);
            }
            cache.eps = [None; 4];
        }
        let (eps, fallback) = match self.rule {
            EpsRule::Optimum => match divfree_test_corner(g, &l) {
                Some((ti, tj)) => {
                    let slot = ((ti - l.ci) + 2 * (tj - l.cj)) as usize;
                    *cache.eps[slot]
                        .get_or_insert_with(|| divfree_eps_at(g, &self.un, &self.vn, ti, tj))
                }
                None => (0.0, true),
            },
            rule => divfree_eps(g, &self.un, &self.vn, &l, rule),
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

    /// Analytic divergence of the scheme's interpolant of `new` at `(x, y)` (inside the domain).
    fn divergence(&self, x: f64, y: f64) -> f64 {
        let g = self.grid;
        let scalar = match self.scheme {
            G2pScheme::Bilinear => Scalar::Bilinear,
            G2pScheme::RbfMq => Scalar::Mq,
            G2pScheme::RbfBubble => Scalar::Bubble,
            G2pScheme::AnisoBubble => Scalar::Aniso,
            G2pScheme::Bicubic => Scalar::Bicubic,
            G2pScheme::Divfree => {
                let l = pressure_cell(g, x, y);
                let (eps, _) = divfree_eps(g, &self.un, &self.vn, &l, self.rule);
                let (cu, cv) = corners(&self.un, &self.vn, &l);
                return DivFreeCell::physical(cu, cv, g.dx, g.dy)
                    .eval(l.xi, l.eta, eps)
                    .div();
            }
            G2pScheme::MacLinear => {
                let l = pressure_cell(g, x, y);
                let (u, v) = (&self.un, &self.vn);
                let faces = MacFaces {
                    u_w: u.at(l.ci, l.cj),
                    u_e: u.at(l.ci + 1, l.cj),
                    v_s: v.at(l.ci, l.cj),
                    v_n: v.at(l.ci, l.cj + 1),
                };
                return divfree::mac_linear(faces, l.xi, l.eta, g.dx, g.dy).div();
            }
        };
        let lu = self.un.locate(x, y);
        let chu = choose(&self.un, &lu, scalar, self.rule);
        let lv = self.vn.locate(x, y);
        let chv = choose(&self.vn, &lv, scalar, self.rule);
        eval::<true>(&self.un, &lu, scalar, &chu)[1] + eval::<true>(&self.vn, &lv, scalar, &chv)[2]
    }
}

/// Update the particle velocities from the corrected grid field `new` and the increment
/// `delta` (= new - field before the viscous/pressure update) with scheme `scheme`, blend
/// `flip` in [0, 1] (module docs); `affine` (transfer `apic`, which scene validation allows with
/// `bilinear` only) also sets the particles' affine parts there; `carried` (pressure split
/// `midpoint`) is added after the blend, odd beyond walls.
/// Returns the stencil/fallback counts.
#[allow(clippy::too_many_arguments)]
pub fn g2p(
    grid: &MacGrid,
    parts: &mut Particles,
    new: FacePair<'_>,
    delta: FacePair<'_>,
    flip: f64,
    scheme: G2pScheme,
    eps: EpsSpec,
    affine: bool,
    carried: Option<FacePair<'_>>,
    pads: &mut g2p_bilinear::G2pPads,
) -> G2pInfo {
    if scheme == G2pScheme::Bilinear {
        g2p_bilinear::g2p(grid, parts, new, delta, flip, affine, carried, pads);
        return G2pInfo::default();
    }
    let ctx = Ctx::new(grid, new, delta, scheme, eps);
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
        .map_init(DivfreeCache::default, |cache, (&x, &y, u, v)| {
            let (n, d, info) = ctx.sample(x, y, with_delta, cache);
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

/// The scheme's interpolant of `new` (no-slip mirror ghosts) at one point: `[u, v]`.
/// For tests, studies and probes; the eps rule as in [`g2p`].
pub fn velocity_at(
    grid: &MacGrid,
    new: FacePair<'_>,
    x: f64,
    y: f64,
    scheme: G2pScheme,
    eps: EpsSpec,
) -> [f64; 2] {
    let ctx = Ctx::new(grid, new, new, scheme, eps);
    ctx.sample(x, y, false, &mut DivfreeCache::default()).0
}

/// max |div| of the scheme's interpolant of `new` at the 4 points (+-1/4, +-1/4) (offsets
/// from the centre, in cells) of every fluid cell, 1/T. Analytic derivatives of each scheme
/// (within the cell the eps / test node of the point is held fixed).
pub fn max_divergence(grid: &MacGrid, new: FacePair<'_>, scheme: G2pScheme, eps: EpsSpec) -> f64 {
    let ctx = Ctx::new(grid, new, new, scheme, eps);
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
                    let d = ctx.divergence((i as f64 + a) * dx, (j as f64 + b) * dy);
                    m = m.max(d.abs());
                }
            }
            m
        })
        .reduce(|| 0.0, f64::max)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::particles::SplitMix64;
    use crate::pressure::PressureSolver;
    use crate::scene::{Boundary, Scene};

    pub(crate) const ALL: [G2pScheme; 7] = [
        G2pScheme::Bilinear,
        G2pScheme::RbfMq,
        G2pScheme::RbfBubble,
        G2pScheme::AnisoBubble,
        G2pScheme::Bicubic,
        G2pScheme::Divfree,
        G2pScheme::MacLinear,
    ];

    /// `box`: walls, lid speed `lid`; `channel`: periodic x, both walls moving at `lid`;
    /// `periodic`: both directions.
    pub(crate) fn grid(kind: &str, nx: usize, ny: usize, width: f64, lid: f64) -> MacGrid {
        let mut s = Scene::default();
        s.grid.nx = nx;
        s.grid.ny = ny;
        s.domain.width = width;
        match kind {
            "box" => {
                s.boundaries.top = Boundary::Wall {
                    velocity: [lid, 0.0],
                }
            }
            "channel" => {
                s.boundaries.left = Boundary::Periodic;
                s.boundaries.right = Boundary::Periodic;
                s.boundaries.top = Boundary::Wall {
                    velocity: [lid, 0.0],
                };
                s.boundaries.bottom = Boundary::Wall {
                    velocity: [lid, 0.0],
                };
            }
            _ => {
                s.boundaries.left = Boundary::Periodic;
                s.boundaries.right = Boundary::Periodic;
                s.boundaries.top = Boundary::Periodic;
                s.boundaries.bottom = Boundary::Periodic;
            }
        }
        MacGrid::from_scene(&s).expect("grid")
    }

    pub(crate) fn faces(
        g: &MacGrid,
        fu: impl Fn(f64, f64) -> f64,
        fv: impl Fn(f64, f64) -> f64,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut u = vec![0.0; g.n_u()];
        for j in 0..g.ny {
            for i in 0..g.nux {
                u[j * g.nux + i] = fu(i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
            }
        }
        let mut v = vec![0.0; g.n_v()];
        for j in 0..g.nvy {
            for i in 0..g.nx {
                v[j * g.nx + i] = fv((i as f64 + 0.5) * g.dx, j as f64 * g.dy);
            }
        }
        (u, v)
    }

    /// `n` particles uniformly in `[x0, x1] x [y0, y1]` (plus the 4 corners of that box).
    pub(crate) fn cloud(n: usize, b: [f64; 4], seed: u64) -> Particles {
        let mut r = SplitMix64(seed);
        let mut p = Particles::default();
        for (x, y) in [(b[0], b[1]), (b[2], b[1]), (b[2], b[3]), (b[0], b[3])] {
            p.push(x, y, 0.0, 0.0);
        }
        for _ in 0..n {
            let x = b[0] + (b[2] - b[0]) * r.next_f64();
            let y = b[1] + (b[3] - b[1]) * r.next_f64();
            p.push(x, y, 2.0 * r.next_f64() - 1.0, 2.0 * r.next_f64() - 1.0);
        }
        p
    }

    fn specs(s: G2pScheme) -> Vec<EpsSpec> {
        match s {
            G2pScheme::RbfMq => vec![EpsSpec::Optimum, EpsSpec::Fixed { value: 0.0 }],
            G2pScheme::Divfree => vec![EpsSpec::Optimum, EpsSpec::Fixed { value: 0.0 }],
            _ => vec![EpsSpec::Optimum],
        }
    }

    /// Run g2p with PIC (flip 0) and pure FLIP (flip 1) and check against `exact` / `exact + delta`.
    fn check_reproduction(
        g: &MacGrid,
        parts: &Particles,
        schemes: &[G2pScheme],
        fu: &dyn Fn(f64, f64) -> [f64; 2],
        tol: f64,
        what: &str,
    ) {
        let (u, v) = faces(g, |x, y| fu(x, y)[0], |x, y| fu(x, y)[1]);
        // increment: another linear field of the same kind (only sampled with copy ghosts)
        let (du, dv) = faces(
            g,
            |x, y| 0.5 * fu(x, y)[0] - 0.1,
            |x, y| 0.5 * fu(x, y)[1] + 0.2,
        );
        let new = FacePair { u: &u, v: &v };
        let delta = FacePair { u: &du, v: &dv };
        for &s in schemes {
            for eps in specs(s) {
                let mut p = parts.clone();
                g2p(
                    g,
                    &mut p,
                    new,
                    delta,
                    0.0,
                    s,
                    eps,
                    false,
                    None,
                    &mut Default::default(),
                );
                let mut q = parts.clone();
                g2p(
                    g,
                    &mut q,
                    new,
                    delta,
                    1.0,
                    s,
                    eps,
                    false,
                    None,
                    &mut Default::default(),
                );
                for k in 0..p.len() {
                    let e = fu(p.x[k], p.y[k]);
                    let (x, y) = (p.x[k], p.y[k]);
                    assert!(
                        (p.u[k] - e[0]).abs() < tol && (p.v[k] - e[1]).abs() < tol,
                        "{what} {s:?} {eps:?} PIC at ({x}, {y}): {} {} vs {e:?}",
                        p.u[k],
                        p.v[k]
                    );
                    let (eu, ev) = (parts.u[k] + 0.5 * e[0] - 0.1, parts.v[k] + 0.5 * e[1] + 0.2);
                    assert!(
                        (q.u[k] - eu).abs() < tol && (q.v[k] - ev).abs() < tol,
                        "{what} {s:?} {eps:?} FLIP at ({x}, {y}): {} {} vs {eu} {ev}",
                        q.u[k],
                        q.v[k]
                    );
                }
            }
        }
    }

    #[test]
    fn every_scheme_reproduces_a_uniform_field() {
        // periodic: any uniform field; channel: the walls move with the stream, so the mirror
        // ghosts are uniform too (and the wall-normal v = 0 is odd-reflected).
        let pg = grid("periodic", 12, 10, 1.3, 0.0);
        let parts = cloud(400, [0.0, 0.0, pg.width, pg.height], 1);
        check_reproduction(&pg, &parts, &ALL, &|_, _| [1.3, -0.7], 1e-12, "periodic");
        let cg = grid("channel", 12, 10, 1.0, 1.5);
        let parts = cloud(400, [0.0, 0.0, cg.width, cg.height], 2);
        check_reproduction(&cg, &parts, &ALL, &|_, _| [1.5, 0.0], 1e-12, "channel");
    }

    #[test]
    fn every_scheme_reproduces_a_linear_divergence_free_field() {
        // u = a + b x + c y, v = d + e x - b y; points at least 3 cells away from the walls,
        // so no ghost (which would impose the wall velocity) enters any stencil.
        // `mac_linear` is constant along each component's tangential direction within a cell
        // (first order there): it reproduces only the strain part u = a + b x, v = d - b y.
        let f = |x: f64, y: f64| [0.7 + 0.3 * x - 0.4 * y, -0.2 + 0.5 * x - 0.3 * y];
        let strain = |x: f64, y: f64| [0.7 + 0.3 * x, -0.2 - 0.3 * y];
        for (nx, ny, w) in [(16, 16, 1.0), (20, 12, 1.6)] {
            let g = grid("box", nx, ny, w, 0.0);
            let (mx, my) = (3.0 * g.dx, 3.0 * g.dy);
            let parts = cloud(400, [mx, my, g.width - mx, g.height - my], 3);
            check_reproduction(&g, &parts, &ALL[..6], &f, 1e-12, "box");
            check_reproduction(&g, &parts, &ALL, &strain, 1e-12, "box strain");
        }
    }

    fn random_faces(g: &MacGrid, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut r = SplitMix64(seed);
        let mut u: Vec<f64> = (0..g.n_u()).map(|_| 2.0 * r.next_f64() - 1.0).collect();
        let mut v: Vec<f64> = (0..g.n_v()).map(|_| 2.0 * r.next_f64() - 1.0).collect();
        for j in 0..g.ny {
            for i in 0..g.nux {
                if g.u_face_on_wall(i) {
                    u[j * g.nux + i] = 0.0;
                }
            }
        }
        for j in 0..g.nvy {
            if g.v_face_on_wall(j) {
                v[j * g.nx..(j + 1) * g.nx]
                    .iter_mut()
                    .for_each(|x| *x = 0.0);
            }
        }
        (u, v)
    }

    #[test]
    fn rbf_mq_at_eps_zero_is_bilinear_with_the_same_blend() {
        for (kind, lid) in [("box", 1.0), ("channel", 0.4), ("periodic", 0.0)] {
            let g = grid(kind, 10, 8, 1.2, lid);
            let (u, v) = random_faces(&g, 11);
            let (du, dv) = random_faces(&g, 12);
            let new = FacePair { u: &u, v: &v };
            let delta = FacePair { u: &du, v: &dv };
            let parts = cloud(2000, [0.0, 0.0, g.width, g.height], 13);
            for flip in [0.0, 0.95, 1.0] {
                let mut a = parts.clone();
                g2p_bilinear::g2p(
                    &g,
                    &mut a,
                    new,
                    delta,
                    flip,
                    false,
                    None,
                    &mut Default::default(),
                );
                let mut b = parts.clone();
                let info = g2p(
                    &g,
                    &mut b,
                    new,
                    delta,
                    flip,
                    G2pScheme::RbfMq,
                    EpsSpec::Fixed { value: 0.0 },
                    false,
                    None,
                    &mut Default::default(),
                );
                assert_eq!(
                    info,
                    G2pInfo {
                        stencils: 2 * parts.len() as u64,
                        fallbacks: 0
                    }
                );
                let mut c = parts.clone();
                let none = g2p(
                    &g,
                    &mut c,
                    new,
                    delta,
                    flip,
                    G2pScheme::Bilinear,
                    EpsSpec::Optimum,
                    false,
                    None,
                    &mut Default::default(),
                );
                assert_eq!(none.fallback_fraction(), None);
                let mut m: f64 = 0.0;
                for k in 0..parts.len() {
                    m = m.max((a.u[k] - b.u[k]).abs()).max((a.v[k] - b.v[k]).abs());
                    assert!(a.u[k] == c.u[k] && a.v[k] == c.v[k]);
                }
                assert!(m < 1e-14, "{kind} flip {flip}: {m}");
            }
            // `exact` has no value to be exact to in G2P: eps = 0 everywhere, all counted
            let mut e = parts.clone();
            let info = g2p(
                &g,
                &mut e,
                new,
                delta,
                0.5,
                G2pScheme::RbfMq,
                EpsSpec::Exact,
                false,
                None,
                &mut Default::default(),
            );
            assert_eq!(info.fallback_fraction(), Some(1.0));
        }
    }

    #[test]
    fn ring_outside_the_domain_falls_back() {
        // 2 x 2 box: no u-row or v-column can centre a ring of real nodes in y resp. x
        let g = grid("box", 2, 2, 1.0, 0.0);
        let (u, v) = faces(&g, |x, y| 1.0 + x * y, |x, y| 1.0 + x - y * y);
        let new = FacePair { u: &u, v: &v };
        let mut p = cloud(100, [0.0, 0.0, 1.0, 1.0], 5);
        let n = p.len() as u64;
        let info = g2p(
            &g,
            &mut p,
            new,
            new,
            0.0,
            G2pScheme::RbfMq,
            EpsSpec::Optimum,
            false,
            None,
            &mut Default::default(),
        );
        assert_eq!(
            info,
            G2pInfo {
                stencils: 2 * n,
                fallbacks: 2 * n
            }
        );
        let info = g2p(
            &g,
            &mut p,
            new,
            new,
            0.0,
            G2pScheme::RbfBubble,
            EpsSpec::Optimum,
            false,
            None,
            &mut Default::default(),
        );
        assert_eq!(
            info,
            G2pInfo {
                stencils: 2 * n,
                fallbacks: 2 * n
            }
        );
        // divfree: the corner ring of the centre corner (1, 1) is all real
        let info = g2p(
            &g,
            &mut p,
            new,
            new,
            0.0,
            G2pScheme::Divfree,
            EpsSpec::Optimum,
            false,
            None,
            &mut Default::default(),
        );
        assert_eq!(info.stencils, n);
        assert!(p.u.iter().chain(&p.v).all(|x| x.is_finite()));
    }

    /// A discretely divergence-free MAC field: a random field projected by the solver.
    pub(crate) fn projected(g: &MacGrid, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let (mut u, mut v) = random_faces(g, seed);
        let mut p = vec![0.0; g.n_cells()];
        let mut solver = PressureSolver::new(g).expect("solver");
        solver.project(g, &mut u, &mut v, &mut p, 1.0, 1.0);
        (u, v)
    }

    #[test]
    fn divergence_free_schemes_on_a_projected_field() {
        for (kind, nx, ny, w) in [
            ("box", 24, 20, 1.0),
            ("periodic", 16, 16, 1.0),
            ("box", 20, 12, 1.5),
        ] {
            let g = grid(kind, nx, ny, w, 1.0);
            let (u, v) = projected(&g, 7);
            let new = FacePair { u: &u, v: &v };
            let scale = u.iter().chain(&v).fold(0.0f64, |m, x| m.max(x.abs())) / g.h();
            let disc = g.max_divergence(&u, &v) / scale;
            assert!(disc < 1e-12, "discrete {disc}");
            let rel = |s, e| max_divergence(&g, new, s, e) / scale;
            let bil = rel(G2pScheme::Bilinear, EpsSpec::Optimum);
            let mac = rel(G2pScheme::MacLinear, EpsSpec::Optimum);
            let dfo = rel(G2pScheme::Divfree, EpsSpec::Optimum);
            let df0 = rel(G2pScheme::Divfree, EpsSpec::Fixed { value: 0.0 });
            let dff = rel(G2pScheme::Divfree, EpsSpec::Fixed { value: 0.01 });
            eprintln!(
                "{kind} {nx}x{ny}: relative max div: bilinear {bil:.3e}, mac_linear {mac:.3e}, divfree optimum {dfo:.3e}, \
                 flat {df0:.3e}, eps 0.01 {dff:.3e}; bilinear/divfree = {:.2e}",
                bil / dfo.max(f64::MIN_POSITIVE)
            );
            for d in [mac, dfo, df0, dff] {
                assert!(d <= 1e-12, "{d}");
            }
            assert!(bil > 1e-2, "{bil}");
            for s in [
                G2pScheme::RbfMq,
                G2pScheme::RbfBubble,
                G2pScheme::AnisoBubble,
                G2pScheme::Bicubic,
            ] {
                let d = rel(s, EpsSpec::Optimum);
                assert!(d.is_finite() && d > 1e-3, "{s:?} {d}");
            }
        }
    }

    /// Analytic gradients used by `max_divergence` agree with finite differences of the
    /// sampled field (also checks the component grids' local coordinates).
    #[test]
    fn divergence_matches_finite_differences() {
        let g = grid("box", 12, 10, 1.2, 1.0);
        let (u, v) = faces(
            &g,
            |x, y| (3.0 * x).sin() * (2.0 * y).cos() + 1.2,
            |x, y| (x * y).cos() - 0.5,
        );
        let new = FacePair { u: &u, v: &v };
        let mut r = SplitMix64(9);
        for s in ALL {
            let ctx = Ctx::new(&g, new, new, s, EpsSpec::Optimum);
            for _ in 0..200 {
                let (x, y) = (0.05 + 1.1 * r.next_f64(), 0.05 + 0.9 * r.next_f64());
                let h = 1e-6;
                let at = |x, y| ctx.sample(x, y, false, &mut DivfreeCache::default()).0;
                let fd = (at(x + h, y)[0] - at(x - h, y)[0]) / (2.0 * h)
                    + (at(x, y + h)[1] - at(x, y - h)[1]) / (2.0 * h);
                let an = ctx.divergence(x, y);
                // skip points within h of a cell edge of either component grid or a ring switch
                if (an - fd).abs() > 1e-5 * (1.0 + an.abs()) {
                    let near_edge = |p: f64, h0: f64| {
                        let f = p / h0;
                        (f - f.round()).abs() < 1e-4 || (f - 0.5 - (f - 0.5).round()).abs() < 1e-4
                    };
                    assert!(
                        near_edge(x, g.dx) || near_edge(y, g.dy),
                        "{s:?} ({x},{y}): {an} vs {fd}"
                    );
                }
            }
        }
    }

    /// Accuracy on a smooth field, RMS over random points (printed; orderings asserted where
    /// the theory is unambiguous).
    #[test]
    fn smooth_field_accuracy() {
        let tau = std::f64::consts::TAU;
        let fu = move |x: f64, y: f64| 1.0 + (tau * x).sin() * (tau * y).cos();
        let fv = move |x: f64, y: f64| 0.5 - (tau * x).cos() * (tau * y).sin();
        let g = grid("periodic", 32, 32, 1.0, 0.0);
        let (u, v) = faces(&g, fu, fv);
        let new = FacePair { u: &u, v: &v };
        let parts = cloud(4000, [0.0, 0.0, 1.0, 1.0], 21);
        let mut err = Vec::new();
        for s in ALL {
            let mut se = 0.0;
            for k in 0..parts.len() {
                let (x, y) = (parts.x[k], parts.y[k]);
                let w = velocity_at(&g, new, x, y, s, EpsSpec::Optimum);
                se += (w[0] - fu(x, y)).powi(2) + (w[1] - fv(x, y)).powi(2);
            }
            err.push((se / (2 * parts.len()) as f64).sqrt());
        }
        eprintln!("Taylor-Green + (1, 0.5), 32^2 periodic, RMS error per component:");
        for (s, e) in ALL.iter().zip(&err) {
            eprintln!("  {s:?}: {e:.3e} ({:.2}x bilinear)", e / err[0]);
        }
        assert!(err[4] < 0.1 * err[0], "bicubic");
        // cubic corner reconstruction (module docs): the report's ~7x over bilinear
        assert!(err[5] < 0.25 * err[0], "divfree");
        assert!(err[3] < 0.5 * err[0], "aniso");
        assert!(err.iter().all(|e| e.is_finite()));
    }
}
