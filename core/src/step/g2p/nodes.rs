//! The MAC node grids G2P samples: each velocity component on its own node grid with the
//! ghost rules beyond walls (module docs of [`super`]), locating a point in a cell, the test
//! node of the ring rules, and the eps policy. Shared by every G2P scheme; no scheme logic.

use crate::grid::{Ghost, MacGrid, Tangential, floor};
use crate::scene::{EPS_SERIES_RADIUS, EpsSpec, Side};

/// How an axis of a component's node grid ends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Axis {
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
pub(super) struct Comp<'a> {
    pub(super) d: &'a [f64],
    pub(super) axis: [Axis; 2],
    pub(super) cells: [usize; 2],
    /// Real nodes per axis.
    pub(super) n: [usize; 2],
    /// Row length (x nodes per row).
    pub(super) row: usize,
    /// Node offset in cells along x, y (node k at `(k + shift) h`).
    pub(super) shift: [f64; 2],
    pub(super) inv_h: [f64; 2],
    pub(super) ghost: Ghost,
}

/// A node value as `c + w0 d[k0] + w1 d[k1]` along one axis.
#[derive(Clone, Copy)]
pub(super) struct Res {
    pub(super) k0: usize,
    pub(super) w0: f64,
    pub(super) k1: usize,
    pub(super) w1: f64,
    pub(super) c: f64,
}

impl Res {
    #[inline]
    pub(super) fn real(k: usize) -> Res {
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
pub(super) struct Loc {
    pub(super) ci: isize,
    pub(super) cj: isize,
    pub(super) xi: f64,
    pub(super) eta: f64,
}

impl<'a> Comp<'a> {
    pub(super) fn u(grid: &MacGrid, d: &'a [f64], ghost: Ghost) -> Comp<'a> {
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

    pub(super) fn v(grid: &MacGrid, d: &'a [f64], ghost: Ghost) -> Comp<'a> {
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
    pub(super) fn resolve(&self, ax: usize, k: isize) -> Res {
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
    pub(super) fn at(&self, i: isize, j: isize) -> f64 {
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
    pub(super) fn block<const W: usize>(&self, i0: isize, j0: isize) -> [[f64; W]; W] {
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
    pub(super) fn cell(&self, l: &Loc) -> [f64; 4] {
        let g = self.block::<2>(l.ci, l.cj);
        [g[0][0], g[0][1], g[1][1], g[1][0]]
    }

    /// Ring around node `(ti, tj)` (nodes `t +- 1`, `rbf_mq` order) and the node value.
    #[inline]
    pub(super) fn ring(&self, t: (isize, isize)) -> ([f64; 4], f64) {
        let g = self.block::<3>(t.0 - 1, t.1 - 1);
        ([g[0][0], g[0][2], g[2][2], g[2][0]], g[1][1])
    }

    pub(super) fn locate(&self, x: f64, y: f64) -> Loc {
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
    pub(super) fn ring_ok(&self, ax: usize, k: isize) -> bool {
        match self.axis[ax] {
            Axis::Periodic => true,
            _ => k >= 1 && k + 2 <= self.n[ax] as isize,
        }
    }

    /// The test node: the nearest cell corner whose ring is real, upper/right first on ties.
    #[inline]
    pub(super) fn test_node(&self, l: &Loc) -> Option<(isize, isize)> {
        nearest_corner(l, |a, b| {
            self.ring_ok(0, l.ci + a) && self.ring_ok(1, l.cj + b)
        })
    }
}

/// Nearest of the 4 corners `(ci + a, cj + b)` accepted by `ok(a, b)` (study's tie rule).
#[inline]
pub(super) fn nearest_corner(l: &Loc, ok: impl Fn(isize, isize) -> bool) -> Option<(isize, isize)> {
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
pub(super) enum EpsRule {
    Fixed(f64),
    Optimum,
    /// No usable eps (`exact` policy, or a non-finite fixed value): every stencil falls back.
    None,
}

impl EpsRule {
    pub(super) fn new(spec: EpsSpec) -> EpsRule {
        match spec {
            EpsSpec::Fixed { value } if value.is_finite() && value.abs() <= EPS_SERIES_RADIUS => {
                EpsRule::Fixed(value)
            }
            EpsSpec::Fixed { .. } | EpsSpec::Exact => EpsRule::None,
            EpsSpec::Optimum => EpsRule::Optimum,
        }
    }
}

/// Particle's pressure cell and local coordinates.
#[inline]
pub(super) fn pressure_cell(grid: &MacGrid, x: f64, y: f64) -> Loc {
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
