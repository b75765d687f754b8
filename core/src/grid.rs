//! The MAC (staggered) grid: p at cell centres, u on x-faces, v on y-faces.
//!
//! Cell (i, j) covers `[i dx, (i+1) dx] x [j dy, (j+1) dy]`. `u(i, j)` sits at `(i dx, (j+1/2) dy)`,
//! `v(i, j)` at `((i+1/2) dx, j dy)`. Without periodicity in x there are `nx + 1` u-faces per row
//! (faces 0 and nx on the walls); with it, `nx` (face nx is face 0). Likewise for v in y.
//!
//! Owns: indexing, boundary kinds per side, cell flags, and bilinear sampling of face fields with
//! ghost values. Must not depend on particles or the solver.

use crate::scene::{Boundary, InflowProfile, Scene, Side};

/// `x.floor()` without the libm call (x86-64 without SSE4.1 has no rounding instruction; this
/// was 6% of a cavity step). Exact for finite |x| < 2^63; NaN gives 0, as `NaN as isize` does.
#[inline]
pub fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x { t - 1.0 } else { t }
}

/// What a side of the grid is, as the solver sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SideKind {
    /// No-slip wall moving tangentially at `tangential` (L/T).
    Wall {
        /// Tangential wall speed, L/T.
        tangential: f64,
    },
    /// Prescribed inflow on a span of the side (no-slip wall at rest elsewhere on the side);
    /// the tangential velocity is zero along the whole side. The normal velocity of each face is
    /// in [`MacGrid::u_fixed`] / [`MacGrid::v_fixed`].
    Inflow,
    /// Outflow: zero normal gradient of both velocity components, p = 0 on the side.
    Outflow,
    /// Periodic (the opposite side is periodic too).
    Periodic,
}

/// The condition on the tangential velocity component at a side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tangential {
    /// No-slip at the given wall speed (L/T): ghost = 2 U_wall - inner.
    NoSlip(f64),
    /// Zero normal gradient (outflow): ghost = inner.
    Free,
}

/// Role of one MAC face in the solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaceKind {
    /// An unknown: set by P2G, updated by the viscous step and the pressure correction.
    Active,
    /// Prescribed normal velocity (walls, solid surfaces: 0; inflow: the profile), never updated.
    Fixed,
    /// Touches no fluid cell (inside a solid): holds a ghost value for stencils that reach in.
    Inactive,
}

/// A neighbour of an active face in the 5-point viscous stencil.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Nb {
    /// An unknown face (index into the component's face array).
    Face(usize),
    /// A known value (fixed face).
    Value(f64),
    /// A ghost `sign * centre + c` (no-slip mirror: sign -1, c = 2 U_wall; zero gradient: sign 1).
    Ghost {
        /// Factor on the centre value (-1 mirror, 1 zero gradient).
        sign: f64,
        /// Constant term, L/T.
        c: f64,
    },
}

/// How values beyond a wall are extrapolated when sampling a face field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ghost {
    /// No-slip mirror: ghost = 2 U_wall - inner (velocities).
    Mirror,
    /// Zero normal gradient: ghost = inner (pressure gradients).
    Copy,
    /// Zero at the wall: ghost = -inner (increments of a no-slip velocity).
    Odd,
}

/// A face-field pair with its ghost values laid around it (one node on every side), for
/// branch-free bilinear sampling: u-faces `(ny + 2) x (nux + 2)`, v-faces `(nvy + 2) x (nx + 2)`,
/// row-major, logical node (i, j) at `(j + 1) * stride + i + 1`. Ghost rows and columns hold
/// what [`MacGrid::eval_u`] / [`MacGrid::eval_v`] would use there (wrapped when periodic), so a
/// [`PadStencil`] gives the same value to the last bit.
#[derive(Debug, Clone, Default)]
pub struct Padded {
    /// u-faces with ghosts, `(ny + 2) x (nux + 2)`, L/T.
    pub u: Vec<f64>,
    /// v-faces with ghosts, `(nvy + 2) x (nx + 2)`, L/T.
    pub v: Vec<f64>,
}

/// A bilinear stencil on a [`Padded`] field: the lower-left node `k` and the weights along x
/// and y (the same for u and v grids: +1 steps in x, + stride in y).
#[derive(Debug, Clone, Copy)]
pub struct PadStencil {
    /// Index of the lower-left node in the padded array.
    pub k: usize,
    /// Weight along x, in [0, 1].
    pub tx: f64,
    /// Weight along y, in [0, 1].
    pub ty: f64,
}

impl PadStencil {
    /// The bilinear value.
    #[inline]
    pub fn eval(&self, p: &[f64], stride: usize) -> f64 {
        let (r0, r1) = (
            &p[self.k..self.k + 2],
            &p[self.k + stride..self.k + stride + 2],
        );
        let a = r0[0] * (1.0 - self.tx) + r0[1] * self.tx;
        let b = r1[0] * (1.0 - self.tx) + r1[1] * self.tx;
        a * (1.0 - self.ty) + b * self.ty
    }

    /// Value and gradient `[f, df/dx, df/dy]` of the bilinear interpolant.
    #[inline]
    pub fn eval_grad(&self, p: &[f64], stride: usize, dx: f64, dy: f64) -> [f64; 3] {
        let (r0, r1) = (
            &p[self.k..self.k + 2],
            &p[self.k + stride..self.k + stride + 2],
        );
        let (a0, a1, b0, b1) = (r0[0], r0[1], r1[0], r1[1]);
        let a = a0 * (1.0 - self.tx) + a1 * self.tx;
        let b = b0 * (1.0 - self.tx) + b1 * self.tx;
        [
            a * (1.0 - self.ty) + b * self.ty,
            ((a1 - a0) * (1.0 - self.ty) + (b1 - b0) * self.ty) / dx,
            (b - a) / dy,
        ]
    }
}

/// A bilinear stencil on one face grid: nodes `a0, a1` with weight `ta` along the face's own
/// axis (never a ghost), and the first node `b0` (may be a ghost: -1 or n) with weight `tb`
/// across it.
#[derive(Debug, Clone, Copy)]
pub struct Stencil {
    /// First node along the face's own axis.
    pub a0: usize,
    /// Second node along the face's own axis.
    pub a1: usize,
    /// Weight of `a1` along the face's own axis.
    pub ta: f64,
    /// First node across the face's axis (-1 or n for a ghost).
    pub b0: isize,
    /// Weight of the second node across the face's axis.
    pub tb: f64,
}

/// The staggered grid and its boundary description.
#[derive(Debug, Clone)]
pub struct MacGrid {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// Cell width dx, L.
    pub dx: f64,
    /// Cell height dy, L.
    pub dy: f64,
    /// Domain width `nx dx`, L.
    pub width: f64,
    /// Domain height `ny dy`, L.
    pub height: f64,
    /// u-faces per row: nx (periodic x) or nx + 1.
    pub nux: usize,
    /// v-face rows: ny (periodic y) or ny + 1.
    pub nvy: usize,
    /// Kind of the left side (x = 0).
    pub left: SideKind,
    /// Kind of the right side (x = width).
    pub right: SideKind,
    /// Kind of the bottom side (y = 0).
    pub bottom: SideKind,
    /// Kind of the top side (y = height).
    pub top: SideKind,
    /// Solid flag per cell, index `j * nx + i`.
    pub solid: Vec<bool>,
    /// Role of each u-face (index `j * nux + i`) and v-face (index `j * nx + i`).
    pub u_kind: Vec<FaceKind>,
    /// Role of each v-face (index `j * nx + i`).
    pub v_kind: Vec<FaceKind>,
    /// Prescribed normal velocity of fixed faces (0 on other faces), L/T.
    pub u_fixed: Vec<f64>,
    /// Prescribed normal velocity of fixed v-faces (0 on other faces), L/T.
    pub v_fixed: Vec<f64>,
    /// Ghost sources of inactive faces: (face, source face); the ghost is -source (velocity,
    /// no-slip at a resting solid) or +source (increments). Faces without a source hold 0.
    u_ghosts: Vec<(usize, usize)>,
    v_ghosts: Vec<(usize, usize)>,
    /// True when some face is inactive (a solid blocks part of the domain).
    pub has_solids: bool,
}

/// Inflow speed (normal, into the domain, L/T) at `s` along a side for a profile with mean
/// `mean` on the span `[from, to]` (0 outside it).
///
/// uniform: `U`; parabolic: `6 U (s - f)(t - s) / (t - f)^2`; linear: `2 U (s - f) / (t - f)`
/// (zero at `from`, `2 U` at `to`: a Couette profile).
pub fn inflow_speed(profile: InflowProfile, mean: f64, from: f64, to: f64, s: f64) -> f64 {
    if s < from || s > to {
        return 0.0;
    }
    let l = to - from;
    match profile {
        InflowProfile::Uniform => mean,
        InflowProfile::Parabolic => 6.0 * mean * (s - from) * (to - s) / (l * l),
        InflowProfile::Linear => 2.0 * mean * (s - from) / l,
    }
}

/// Integral of [`inflow_speed`] over `[a, b]`, L^2/T (3-point Gauss-Legendre on the overlap,
/// exact for the quadratic profiles).
pub fn inflow_flux(profile: InflowProfile, mean: f64, from: f64, to: f64, a: f64, b: f64) -> f64 {
    let (lo, hi) = (a.max(from), b.min(to));
    if hi <= lo {
        return 0.0;
    }
    let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    let r = (0.6f64).sqrt();
    let f = |s: f64| inflow_speed(profile, mean, from, to, s);
    h * (5.0 * f(c - r * h) + 8.0 * f(c) + 5.0 * f(c + r * h)) / 9.0
}

/// Why a scene cannot be turned into a grid: it breaks a rule of the compatibility table
/// ([`crate::scene::compat::RULES`]) that [`Scene::validate`] checks, so only a scene that
/// skipped validation is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{pointer}: {message}")]
pub struct Unsupported {
    /// JSON pointer of the offending scene member.
    pub pointer: String,
    /// What is not supported there.
    pub message: String,
}

/// The rows of the compatibility table the grid itself depends on.
const GRID_RULES: [&str; 2] = ["mps_closed_box", "rbf_mq_p2g_closed_box"];

impl MacGrid {
    /// Build the grid of a validated scene.
    ///
    /// # Errors
    /// [`Unsupported`] when the scene breaks the compatibility rules `mps_closed_box` or
    /// `rbf_mq_p2g_closed_box` (same pointer and message as [`Scene::validate`]).
    pub fn from_scene(scene: &Scene) -> Result<MacGrid, Unsupported> {
        if let Some(rule) = crate::scene::compat::RULES
            .iter()
            .find(|r| GRID_RULES.contains(&r.id) && (r.broken)(scene))
        {
            return Err(Unsupported {
                pointer: rule.pointer.into(),
                message: rule.message.into(),
            });
        }
        let (nx, ny) = (scene.grid.nx, scene.grid.ny);
        let side = |s: Side| -> SideKind {
            match scene.boundaries.get(s) {
                Boundary::Wall { velocity } => SideKind::Wall {
                    tangential: velocity[1 - s.normal_axis()],
                },
                Boundary::Periodic => SideKind::Periodic,
                Boundary::Inflow { .. } => SideKind::Inflow,
                Boundary::Outflow => SideKind::Outflow,
            }
        };
        let (left, right, bottom, top) = (
            side(Side::Left),
            side(Side::Right),
            side(Side::Bottom),
            side(Side::Top),
        );
        let periodic_x = matches!(left, SideKind::Periodic);
        let periodic_y = matches!(bottom, SideKind::Periodic);
        let solid: Vec<bool> = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| scene.cell_is_solid(i, j))
            .collect();
        let mut g = MacGrid {
            nx,
            ny,
            dx: scene.domain.width / nx as f64,
            dy: scene.domain.height / ny as f64,
            width: scene.domain.width,
            height: scene.domain.height,
            nux: if periodic_x { nx } else { nx + 1 },
            nvy: if periodic_y { ny } else { ny + 1 },
            left,
            right,
            bottom,
            top,
            has_solids: solid.iter().any(|&s| s),
            solid,
            u_kind: Vec::new(),
            v_kind: Vec::new(),
            u_fixed: Vec::new(),
            v_fixed: Vec::new(),
            u_ghosts: Vec::new(),
            v_ghosts: Vec::new(),
        };
        g.classify_faces(scene);
        Ok(g)
    }

    /// Fill `u_kind`, `v_kind`, the fixed values (inflow profiles averaged over each face, so
    /// the discrete inflow equals `velocity x span`) and the ghost sources of inactive faces.
    fn classify_faces(&mut self, scene: &Scene) {
        let (nx, ny, nux, nvy) = (self.nx, self.ny, self.nux, self.nvy);
        let fluid = |i: isize, j: isize| -> Option<bool> {
            let i = if self.periodic_x() {
                i.rem_euclid(nx as isize)
            } else {
                i
            };
            let j = if self.periodic_y() {
                j.rem_euclid(ny as isize)
            } else {
                j
            };
            ((0..nx as isize).contains(&i) && (0..ny as isize).contains(&j))
                .then(|| !self.solid[j as usize * nx + i as usize])
        };
        // Normal velocity of a boundary face on `side` covering [a, b] along the side.
        let boundary = |side: Side, a: f64, b: f64| -> (FaceKind, f64) {
            match scene.boundaries.get(side) {
                Boundary::Outflow => (FaceKind::Active, 0.0),
                Boundary::Inflow {
                    profile,
                    velocity,
                    from,
                    to,
                } => {
                    let len = match side {
                        Side::Left | Side::Right => self.height,
                        Side::Bottom | Side::Top => self.width,
                    };
                    let (f, t) = (from.unwrap_or(0.0), to.unwrap_or(len));
                    let inward = match side {
                        Side::Left | Side::Bottom => 1.0,
                        Side::Right | Side::Top => -1.0,
                    };
                    let q = inflow_flux(*profile, *velocity, f, t, a, b);
                    (FaceKind::Fixed, inward * q / (b - a))
                }
                _ => (FaceKind::Fixed, 0.0),
            }
        };
        let mut u_kind = vec![FaceKind::Inactive; nux * ny];
        let mut u_fixed = vec![0.0; nux * ny];
        for j in 0..ny {
            for i in 0..nux {
                let k = j * nux + i;
                let (l, r) = (
                    fluid(i as isize - 1, j as isize),
                    fluid(i as isize, j as isize),
                );
                let (a, b) = (j as f64 * self.dy, (j + 1) as f64 * self.dy);
                (u_kind[k], u_fixed[k]) = match (l, r) {
                    (Some(true), Some(true)) => (FaceKind::Active, 0.0),
                    (Some(true), Some(false)) | (Some(false), Some(true)) => (FaceKind::Fixed, 0.0),
                    (None, Some(true)) => boundary(Side::Left, a, b),
                    (Some(true), None) => boundary(Side::Right, a, b),
                    _ => (FaceKind::Inactive, 0.0),
                };
            }
        }
        let mut v_kind = vec![FaceKind::Inactive; nx * nvy];
        let mut v_fixed = vec![0.0; nx * nvy];
        for j in 0..nvy {
            for i in 0..nx {
                let k = j * nx + i;
                let (d, t) = (
                    fluid(i as isize, j as isize - 1),
                    fluid(i as isize, j as isize),
                );
                let (a, b) = (i as f64 * self.dx, (i + 1) as f64 * self.dx);
                (v_kind[k], v_fixed[k]) = match (d, t) {
                    (Some(true), Some(true)) => (FaceKind::Active, 0.0),
                    (Some(true), Some(false)) | (Some(false), Some(true)) => (FaceKind::Fixed, 0.0),
                    (None, Some(true)) => boundary(Side::Bottom, a, b),
                    (Some(true), None) => boundary(Side::Top, a, b),
                    _ => (FaceKind::Inactive, 0.0),
                };
            }
        }
        self.u_kind = u_kind;
        self.u_fixed = u_fixed;
        self.v_kind = v_kind;
        self.v_fixed = v_fixed;
        // ghost sources: mirror across the nearest solid surface along the tangential axis
        let ghosts = |kind: &[FaceKind],
                      n_along: usize,
                      n_across: usize,
                      idx: &dyn Fn(usize, usize) -> usize| {
            let mut out = Vec::new();
            for b in 0..n_across {
                for a in 0..n_along {
                    if kind[idx(a, b)] != FaceKind::Inactive {
                        continue;
                    }
                    let live = |bb: isize| -> bool {
                        (0..n_across as isize).contains(&bb)
                            && kind[idx(a, bb as usize)] != FaceKind::Inactive
                    };
                    let mut src = None;
                    for d in 1..=3isize {
                        let (up, down) = (b as isize + d, b as isize - d);
                        if live(up) {
                            // surface between up - 1 and up: mirror row 2 up - 1 - b
                            let m = 2 * up - 1 - b as isize;
                            src = Some(if live(m) { m } else { up });
                            break;
                        }
                        if live(down) {
                            let m = 2 * down + 1 - b as isize;
                            src = Some(if live(m) { m } else { down });
                            break;
                        }
                    }
                    if let Some(m) = src {
                        out.push((idx(a, b), idx(a, m as usize)));
                    }
                }
            }
            out
        };
        // u: tangential axis y (rows), v: tangential axis x (columns)
        self.u_ghosts = ghosts(&self.u_kind, nux, ny, &|i, j| j * nux + i);
        self.v_ghosts = ghosts(&self.v_kind, nvy, nx, &|j, i| j * nx + i);
    }

    /// Overwrite the inactive faces of (u, v) with their ghost values: `ghost` = Mirror for
    /// velocities (no-slip at resting solids), Copy for increments. No-op without solids.
    pub fn fill_ghosts(&self, u: &mut [f64], v: &mut [f64], ghost: Ghost) {
        if !self.has_solids {
            return;
        }
        let sign = match ghost {
            Ghost::Mirror | Ghost::Odd => -1.0,
            Ghost::Copy => 1.0,
        };
        for (f, kinds, ghosts) in [
            (&mut *u, &self.u_kind, &self.u_ghosts),
            (&mut *v, &self.v_kind, &self.v_ghosts),
        ] {
            for (k, kind) in kinds.iter().enumerate() {
                if *kind == FaceKind::Inactive {
                    f[k] = 0.0;
                }
            }
            for &(k, s) in ghosts.iter() {
                f[k] = sign * f[s];
            }
        }
    }

    /// Set every fixed face of (u, v) to its prescribed value.
    pub fn apply_fixed(&self, u: &mut [f64], v: &mut [f64]) {
        for (f, kinds, vals) in [
            (&mut *u, &self.u_kind, &self.u_fixed),
            (&mut *v, &self.v_kind, &self.v_fixed),
        ] {
            for ((x, kind), val) in f.iter_mut().zip(kinds.iter()).zip(vals.iter()) {
                if *kind == FaceKind::Fixed {
                    *x = *val;
                }
            }
        }
    }

    /// Tangential condition of `side` (periodic sides never ask).
    pub fn tangential(&self, side: Side) -> Tangential {
        match self.side_kind(side) {
            SideKind::Wall { tangential } => Tangential::NoSlip(tangential),
            SideKind::Inflow | SideKind::Periodic => Tangential::NoSlip(0.0),
            SideKind::Outflow => Tangential::Free,
        }
    }

    /// The kind of `side`.
    pub fn side_kind(&self, side: Side) -> SideKind {
        match side {
            Side::Left => self.left,
            Side::Right => self.right,
            Side::Bottom => self.bottom,
            Side::Top => self.top,
        }
    }

    /// True when some side is an inflow or an outflow.
    pub fn is_open(&self) -> bool {
        [self.left, self.right, self.bottom, self.top]
            .iter()
            .any(|k| matches!(k, SideKind::Inflow | SideKind::Outflow))
    }

    /// The 5-point viscous neighbours of active u-face `k`: [left, right, below, above].
    pub fn u_neighbours(&self, k: usize) -> [Nb; 4] {
        let (nx, ny, nux) = (self.nx, self.ny, self.nux);
        let (i, j) = (k % nux, k / nux);
        let face = |kk: usize, centre_sign: f64| -> Nb {
            match self.u_kind[kk] {
                FaceKind::Active => Nb::Face(kk),
                FaceKind::Fixed => Nb::Value(self.u_fixed[kk]),
                // resting solid surface halfway: mirror ghost -centre
                FaceKind::Inactive => Nb::Ghost {
                    sign: centre_sign,
                    c: 0.0,
                },
            }
        };
        let along = |di: isize| -> Nb {
            let ii = i as isize + di;
            if self.periodic_x() {
                face(j * nux + ii.rem_euclid(nx as isize) as usize, -1.0)
            } else if (0..nux as isize).contains(&ii) {
                face(j * nux + ii as usize, -1.0)
            } else {
                // beyond an outflow face: zero gradient
                Nb::Ghost { sign: 1.0, c: 0.0 }
            }
        };
        let across = |dj: isize, side: Side| -> Nb {
            let jj = j as isize + dj;
            if self.periodic_y() {
                face(jj.rem_euclid(ny as isize) as usize * nux + i, -1.0)
            } else if (0..ny as isize).contains(&jj) {
                face(jj as usize * nux + i, -1.0)
            } else {
                match self.tangential(side) {
                    Tangential::NoSlip(w) => Nb::Ghost {
                        sign: -1.0,
                        c: 2.0 * w,
                    },
                    Tangential::Free => Nb::Ghost { sign: 1.0, c: 0.0 },
                }
            }
        };
        [
            along(-1),
            along(1),
            across(-1, Side::Bottom),
            across(1, Side::Top),
        ]
    }

    /// The 5-point viscous neighbours of active v-face `k`: [left, right, below, above].
    pub fn v_neighbours(&self, k: usize) -> [Nb; 4] {
        let (nx, ny, nvy) = (self.nx, self.ny, self.nvy);
        let (i, j) = (k % nx, k / nx);
        let face = |kk: usize| -> Nb {
            match self.v_kind[kk] {
                FaceKind::Active => Nb::Face(kk),
                FaceKind::Fixed => Nb::Value(self.v_fixed[kk]),
                FaceKind::Inactive => Nb::Ghost { sign: -1.0, c: 0.0 },
            }
        };
        let along = |dj: isize| -> Nb {
            let jj = j as isize + dj;
            if self.periodic_y() {
                face(jj.rem_euclid(ny as isize) as usize * nx + i)
            } else if (0..nvy as isize).contains(&jj) {
                face(jj as usize * nx + i)
            } else {
                Nb::Ghost { sign: 1.0, c: 0.0 }
            }
        };
        let across = |di: isize, side: Side| -> Nb {
            let ii = i as isize + di;
            if self.periodic_x() {
                face(j * nx + ii.rem_euclid(nx as isize) as usize)
            } else if (0..nx as isize).contains(&ii) {
                face(j * nx + ii as usize)
            } else {
                match self.tangential(side) {
                    Tangential::NoSlip(w) => Nb::Ghost {
                        sign: -1.0,
                        c: 2.0 * w,
                    },
                    Tangential::Free => Nb::Ghost { sign: 1.0, c: 0.0 },
                }
            }
        };
        [
            across(-1, Side::Left),
            across(1, Side::Right),
            along(-1),
            along(1),
        ]
    }

    /// True when the left and right sides are periodic.
    pub fn periodic_x(&self) -> bool {
        matches!(self.left, SideKind::Periodic)
    }

    /// True when the bottom and top sides are periodic.
    pub fn periodic_y(&self) -> bool {
        matches!(self.bottom, SideKind::Periodic)
    }

    /// Number of u-faces.
    pub fn n_u(&self) -> usize {
        self.nux * self.ny
    }

    /// Number of v-faces.
    pub fn n_v(&self) -> usize {
        self.nx * self.nvy
    }

    /// Number of cells, `nx * ny`.
    pub fn n_cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Smallest cell size, L.
    pub fn h(&self) -> f64 {
        self.dx.min(self.dy)
    }

    /// True when u-faces in column `i` lie on a non-periodic left/right side (for the schemes
    /// that model closed and periodic boxes only; see [`MacGrid::u_active`] in general).
    pub fn u_face_on_wall(&self, i: usize) -> bool {
        !self.periodic_x() && (i == 0 || i == self.nx)
    }

    /// True when v-faces in row `j` lie on a non-periodic bottom/top side.
    pub fn v_face_on_wall(&self, j: usize) -> bool {
        !self.periodic_y() && (j == 0 || j == self.ny)
    }

    /// True when u-face `k` is an unknown (see [`FaceKind`]).
    #[inline]
    pub fn u_active(&self, k: usize) -> bool {
        self.u_kind[k] == FaceKind::Active
    }

    /// True when v-face `k` is an unknown.
    #[inline]
    pub fn v_active(&self, k: usize) -> bool {
        self.v_kind[k] == FaceKind::Active
    }

    /// Volume flux through the inflow faces, L^2/T (positive into the domain).
    pub fn inflow_flux(&self) -> f64 {
        self.boundary_flux(|kind| kind == SideKind::Inflow)
    }

    /// Volume flux of (u, v) out through the outflow faces, L^2/T.
    pub fn outflow_flux(&self, u: &[f64], v: &[f64]) -> f64 {
        let mut q = 0.0;
        for side in Side::ALL {
            if self.side_kind(side) != SideKind::Outflow {
                continue;
            }
            q += self.side_faces(side, u, v);
        }
        q
    }

    fn boundary_flux(&self, pick: impl Fn(SideKind) -> bool) -> f64 {
        let mut q = 0.0;
        for side in Side::ALL {
            if pick(self.side_kind(side)) {
                q -= self.side_faces(side, &self.u_fixed, &self.v_fixed);
            }
        }
        q
    }

    /// Outward flux through the faces of `side` for the field (u, v), L^2/T.
    fn side_faces(&self, side: Side, u: &[f64], v: &[f64]) -> f64 {
        match side {
            Side::Left => -(0..self.ny).map(|j| u[j * self.nux]).sum::<f64>() * self.dy,
            Side::Right => (0..self.ny).map(|j| u[j * self.nux + self.nx]).sum::<f64>() * self.dy,
            Side::Bottom => -(0..self.nx).map(|i| v[i]).sum::<f64>() * self.dx,
            Side::Top => (0..self.nx).map(|i| v[self.ny * self.nx + i]).sum::<f64>() * self.dx,
        }
    }

    /// Fluid area, L^2.
    pub fn fluid_area(&self) -> f64 {
        self.solid.iter().filter(|s| !**s).count() as f64 * self.dx * self.dy
    }

    /// Tangential wall speed of `side` (0 for periodic sides).
    pub fn wall_speed(&self, side: Side) -> f64 {
        let k = match side {
            Side::Left => self.left,
            Side::Right => self.right,
            Side::Bottom => self.bottom,
            Side::Top => self.top,
        };
        match k {
            SideKind::Wall { tangential } => tangential,
            _ => 0.0,
        }
    }

    /// Wrap or clamp a position into the domain (periodic sides wrap).
    #[inline]
    pub fn wrap_x(&self, x: f64) -> f64 {
        if self.periodic_x() {
            x.rem_euclid(self.width)
        } else {
            x
        }
    }

    /// `y` wrapped into `[0, height)` when periodic in y, else unchanged, L.
    #[inline]
    pub fn wrap_y(&self, y: f64) -> f64 {
        if self.periodic_y() {
            y.rem_euclid(self.height)
        } else {
            y
        }
    }

    /// Cell index containing (x, y) (clamped to the grid).
    #[inline]
    pub fn cell_of(&self, x: f64, y: f64) -> usize {
        let i = (floor(x / self.dx).max(0.0) as usize).min(self.nx - 1);
        let j = (floor(y / self.dy).max(0.0) as usize).min(self.ny - 1);
        j * self.nx + i
    }

    /// Row stride of the padded u-face field.
    #[inline]
    pub fn u_pad_stride(&self) -> usize {
        self.nux + 2
    }

    /// Row stride of the padded v-face field.
    #[inline]
    pub fn v_pad_stride(&self) -> usize {
        self.nx + 2
    }

    /// Lay `u`, `v` and their `ghost` values into `out` (see [`Padded`]).
    pub fn pad(&self, u: &[f64], v: &[f64], ghost: Ghost, out: &mut Padded) {
        use rayon::prelude::*;
        let (su, sv) = (self.u_pad_stride(), self.v_pad_stride());
        out.u.resize(su * (self.ny + 2), 0.0);
        out.v.resize(sv * (self.nvy + 2), 0.0);
        let (nux, nvy) = (self.nux as isize, self.nvy as isize);
        let (px, py) = (self.periodic_x(), self.periodic_y());
        out.u
            .par_chunks_mut(su)
            .with_min_len(64)
            .enumerate()
            .for_each(|(r, row)| {
                let j = r as isize - 1;
                for (c, o) in row.iter_mut().enumerate() {
                    let i = c as isize - 1;
                    let i = if px {
                        i.rem_euclid(nux)
                    } else {
                        i.clamp(0, nux - 1)
                    };
                    *o = self.u_row_value(u, i as usize, j, ghost);
                }
            });
        out.v
            .par_chunks_mut(sv)
            .with_min_len(64)
            .enumerate()
            .for_each(|(r, row)| {
                let j = r as isize - 1;
                let j = if py {
                    j.rem_euclid(nvy)
                } else {
                    j.clamp(0, nvy - 1)
                } as usize;
                for (c, o) in row.iter_mut().enumerate() {
                    *o = self.v_col_value(v, c as isize - 1, j, ghost);
                }
            });
    }

    /// The bilinear stencil of the padded u-grid at (x, y): the nodes and weights of
    /// [`MacGrid::u_stencil`].
    #[inline]
    pub fn u_pad_stencil(&self, x: f64, y: f64) -> PadStencil {
        let (i0, _, tx) = self.axis_nodes(x / self.dx, self.nx, self.periodic_x(), true);
        let fy = y / self.dy - 0.5;
        let jf = floor(fy);
        let j0 = (jf as isize).clamp(-1, self.ny as isize - 1);
        PadStencil {
            k: (j0 + 1) as usize * self.u_pad_stride() + i0 + 1,
            tx,
            ty: fy - jf,
        }
    }

    /// The bilinear stencil of the padded v-grid at (x, y): the nodes and weights of
    /// [`MacGrid::v_stencil`].
    #[inline]
    pub fn v_pad_stencil(&self, x: f64, y: f64) -> PadStencil {
        let (j0, _, ty) = self.axis_nodes(y / self.dy, self.ny, self.periodic_y(), true);
        let fx = x / self.dx - 0.5;
        let if_ = floor(fx);
        let i0 = (if_ as isize).clamp(-1, self.nx as isize - 1);
        PadStencil {
            k: (j0 + 1) * self.v_pad_stride() + (i0 + 1) as usize,
            tx: fx - if_,
            ty,
        }
    }

    /// Bilinear sample of the u-face field at (x, y), with `ghost` rows beyond bottom/top walls.
    #[inline]
    pub fn sample_u(&self, u: &[f64], x: f64, y: f64, ghost: Ghost) -> f64 {
        self.eval_u(&self.u_stencil(x, y), u, ghost)
    }

    /// The bilinear stencil of the u-grid at (x, y) (reusable for several u-face fields).
    #[inline]
    pub fn u_stencil(&self, x: f64, y: f64) -> Stencil {
        let (i0, i1, tx) = self.axis_nodes(x / self.dx, self.nx, self.periodic_x(), true);
        let fy = y / self.dy - 0.5;
        let jf = floor(fy);
        Stencil {
            a0: i0,
            a1: i1,
            ta: tx,
            b0: jf as isize,
            tb: fy - jf,
        }
    }

    /// Evaluate a u-face field on a stencil from [`MacGrid::u_stencil`].
    #[inline]
    pub fn eval_u(&self, st: &Stencil, u: &[f64], ghost: Ghost) -> f64 {
        let (i0, i1, tx, j0, ty) = (st.a0, st.a1, st.ta, st.b0, st.tb);
        let a = self.u_row_value(u, i0, j0, ghost) * (1.0 - tx)
            + self.u_row_value(u, i1, j0, ghost) * tx;
        let b = self.u_row_value(u, i0, j0 + 1, ghost) * (1.0 - tx)
            + self.u_row_value(u, i1, j0 + 1, ghost) * tx;
        a * (1.0 - ty) + b * ty
    }

    /// Value and gradient `[u, du/dx, du/dy]` of the bilinear u interpolant on a stencil from
    /// [`MacGrid::u_stencil`] (the gradient of the same piecewise-bilinear function).
    #[inline]
    pub fn eval_u_grad(&self, st: &Stencil, u: &[f64], ghost: Ghost) -> [f64; 3] {
        let (i0, i1, tx, j0, ty) = (st.a0, st.a1, st.ta, st.b0, st.tb);
        let a0 = self.u_row_value(u, i0, j0, ghost);
        let a1 = self.u_row_value(u, i1, j0, ghost);
        let b0 = self.u_row_value(u, i0, j0 + 1, ghost);
        let b1 = self.u_row_value(u, i1, j0 + 1, ghost);
        let a = a0 * (1.0 - tx) + a1 * tx;
        let b = b0 * (1.0 - tx) + b1 * tx;
        [
            a * (1.0 - ty) + b * ty,
            ((a1 - a0) * (1.0 - ty) + (b1 - b0) * ty) / self.dx,
            (b - a) / self.dy,
        ]
    }

    /// Value of u at face column `i`, row `j` (j may be -1 or ny: ghost rows).
    #[inline]
    fn u_row_value(&self, u: &[f64], i: usize, j: isize, ghost: Ghost) -> f64 {
        let ny = self.ny as isize;
        if (0..ny).contains(&j) {
            return u[j as usize * self.nux + i];
        }
        if self.periodic_y() {
            let jj = j.rem_euclid(ny) as usize;
            return u[jj * self.nux + i];
        }
        let (inner, side) = if j < 0 {
            (0usize, Side::Bottom)
        } else {
            (self.ny - 1, Side::Top)
        };
        let vin = u[inner * self.nux + i];
        match (ghost, self.tangential(side)) {
            (Ghost::Mirror, Tangential::NoSlip(wall)) => 2.0 * wall - vin,
            (Ghost::Odd, Tangential::NoSlip(_)) => -vin,
            _ => vin,
        }
    }

    /// Bilinear sample of the v-face field at (x, y), with `ghost` columns beyond left/right walls.
    #[inline]
    pub fn sample_v(&self, v: &[f64], x: f64, y: f64, ghost: Ghost) -> f64 {
        self.eval_v(&self.v_stencil(x, y), v, ghost)
    }

    /// The bilinear stencil of the v-grid at (x, y): `a` = rows (y), `b` = columns (x).
    #[inline]
    pub fn v_stencil(&self, x: f64, y: f64) -> Stencil {
        let (j0, j1, ty) = self.axis_nodes(y / self.dy, self.ny, self.periodic_y(), true);
        let fx = x / self.dx - 0.5;
        let if_ = floor(fx);
        Stencil {
            a0: j0,
            a1: j1,
            ta: ty,
            b0: if_ as isize,
            tb: fx - if_,
        }
    }

    /// Evaluate a v-face field on a stencil from [`MacGrid::v_stencil`].
    #[inline]
    pub fn eval_v(&self, st: &Stencil, v: &[f64], ghost: Ghost) -> f64 {
        let (j0, j1, ty, i0, tx) = (st.a0, st.a1, st.ta, st.b0, st.tb);
        let a = self.v_col_value(v, i0, j0, ghost) * (1.0 - tx)
            + self.v_col_value(v, i0 + 1, j0, ghost) * tx;
        let b = self.v_col_value(v, i0, j1, ghost) * (1.0 - tx)
            + self.v_col_value(v, i0 + 1, j1, ghost) * tx;
        a * (1.0 - ty) + b * ty
    }

    /// Value and gradient `[v, dv/dx, dv/dy]` of the bilinear v interpolant on a stencil from
    /// [`MacGrid::v_stencil`].
    #[inline]
    pub fn eval_v_grad(&self, st: &Stencil, v: &[f64], ghost: Ghost) -> [f64; 3] {
        let (j0, j1, ty, i0, tx) = (st.a0, st.a1, st.ta, st.b0, st.tb);
        let a0 = self.v_col_value(v, i0, j0, ghost);
        let a1 = self.v_col_value(v, i0 + 1, j0, ghost);
        let b0 = self.v_col_value(v, i0, j1, ghost);
        let b1 = self.v_col_value(v, i0 + 1, j1, ghost);
        let a = a0 * (1.0 - tx) + a1 * tx;
        let b = b0 * (1.0 - tx) + b1 * tx;
        [
            a * (1.0 - ty) + b * ty,
            ((a1 - a0) * (1.0 - ty) + (b1 - b0) * ty) / self.dx,
            (b - a) / self.dy,
        ]
    }

    #[inline]
    fn v_col_value(&self, v: &[f64], i: isize, j: usize, ghost: Ghost) -> f64 {
        let nx = self.nx as isize;
        if (0..nx).contains(&i) {
            return v[j * self.nx + i as usize];
        }
        if self.periodic_x() {
            let ii = i.rem_euclid(nx) as usize;
            return v[j * self.nx + ii];
        }
        let (inner, side) = if i < 0 {
            (0usize, Side::Left)
        } else {
            (self.nx - 1, Side::Right)
        };
        let vin = v[j * self.nx + inner];
        match (ghost, self.tangential(side)) {
            (Ghost::Mirror, Tangential::NoSlip(wall)) => 2.0 * wall - vin,
            (Ghost::Odd, Tangential::NoSlip(_)) => -vin,
            _ => vin,
        }
    }

    /// Node indices and weight along an axis whose nodes sit at integer `f` (faces): returns
    /// (i0, i1, t) with value = (1 - t) a[i0] + t a[i1].
    #[inline]
    fn axis_nodes(&self, f: f64, n: usize, periodic: bool, _faces: bool) -> (usize, usize, f64) {
        if periodic {
            let fl = floor(f);
            let t = f - fl;
            let i0 = (fl as isize).rem_euclid(n as isize) as usize;
            let i1 = (i0 + 1) % n;
            (i0, i1, t)
        } else {
            // nodes 0..=n
            let fc = f.clamp(0.0, n as f64);
            let i0 = (floor(fc) as usize).min(n - 1);
            (i0, i0 + 1, fc - i0 as f64)
        }
    }

    /// Divergence of the face field in cell (i, j), 1/T.
    #[inline]
    pub fn divergence(&self, u: &[f64], v: &[f64], i: usize, j: usize) -> f64 {
        let ip = if self.periodic_x() {
            (i + 1) % self.nx
        } else {
            i + 1
        };
        let jp = if self.periodic_y() {
            (j + 1) % self.ny
        } else {
            j + 1
        };
        (u[j * self.nux + ip] - u[j * self.nux + i]) / self.dx
            + (v[jp * self.nx + i] - v[j * self.nx + i]) / self.dy
    }

    /// Maximum |div u| over fluid cells, 1/T.
    pub fn max_divergence(&self, u: &[f64], v: &[f64]) -> f64 {
        let mut m: f64 = 0.0;
        for j in 0..self.ny {
            for i in 0..self.nx {
                if !self.solid[j * self.nx + i] {
                    m = m.max(self.divergence(u, v, i, j).abs());
                }
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn padded_stencils_reproduce_the_boundary_aware_ones_bit_for_bit() {
        use crate::particles::SplitMix64;
        let mut scenes = Vec::new();
        let mut s = Scene::default();
        s.grid.nx = 9;
        s.grid.ny = 7;
        s.boundaries.top = Boundary::Wall {
            velocity: [0.7, 0.0],
        };
        s.boundaries.left = Boundary::Wall {
            velocity: [0.0, -0.3],
        };
        scenes.push(s.clone());
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        scenes.push(s.clone());
        s.boundaries.top = Boundary::Periodic;
        s.boundaries.bottom = Boundary::Periodic;
        scenes.push(s.clone());
        let mut s = Scene::default();
        s.grid.nx = 10;
        s.grid.ny = 6;
        s.boundaries.right = Boundary::Outflow;
        s.boundaries.top = Boundary::Outflow;
        scenes.push(s);
        let mut r = SplitMix64(3);
        for sc in &scenes {
            let g = MacGrid::from_scene(sc).unwrap();
            let u: Vec<f64> = (0..g.n_u()).map(|_| r.next_f64() - 0.5).collect();
            let v: Vec<f64> = (0..g.n_v()).map(|_| r.next_f64() - 0.5).collect();
            for ghost in [Ghost::Mirror, Ghost::Copy, Ghost::Odd] {
                let mut pad = Padded::default();
                g.pad(&u, &v, ghost, &mut pad);
                let mut pts = vec![(0.0, 0.0), (g.width, g.height), (g.width, 0.0)];
                pts.extend((0..500).map(|_| (g.width * r.next_f64(), g.height * r.next_f64())));
                for (x, y) in pts {
                    let (su, sv) = (g.u_stencil(x, y), g.v_stencil(x, y));
                    let (pu, pv) = (g.u_pad_stencil(x, y), g.v_pad_stencil(x, y));
                    let gu = g.eval_u_grad(&su, &u, ghost);
                    let gv = g.eval_v_grad(&sv, &v, ghost);
                    let (dx, dy) = (g.dx, g.dy);
                    assert_eq!(
                        gu,
                        pu.eval_grad(&pad.u, g.u_pad_stride(), dx, dy),
                        "{x} {y}"
                    );
                    assert_eq!(
                        gv,
                        pv.eval_grad(&pad.v, g.v_pad_stride(), dx, dy),
                        "{x} {y}"
                    );
                    assert_eq!(g.eval_u(&su, &u, ghost), pu.eval(&pad.u, g.u_pad_stride()));
                    assert_eq!(g.eval_v(&sv, &v, ghost), pv.eval(&pad.v, g.v_pad_stride()));
                }
            }
        }
    }

    #[test]
    fn fast_floor_equals_std_floor() {
        let mut vals = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            2.999999999,
            -2.000000001,
            1e15 + 0.5,
            -1e15 - 0.5,
            4.5e18,
            -4.5e18,
            1e-300,
            -1e-300,
        ];
        let mut x = 0.123_f64;
        for _ in 0..10_000 {
            x = (x * 9301.0 + 0.49297) % 1.0;
            vals.push((x - 0.5) * 1e4);
        }
        for v in vals {
            assert_eq!(floor(v), v.floor(), "{v}");
        }
        assert_eq!(floor(f64::NAN), 0.0);
    }

    fn box_grid(nx: usize, ny: usize, lid: f64) -> MacGrid {
        let mut s = Scene::default();
        s.grid.nx = nx;
        s.grid.ny = ny;
        s.boundaries.top = Boundary::Wall {
            velocity: [lid, 0.0],
        };
        MacGrid::from_scene(&s).unwrap()
    }

    #[test]
    fn sampling_reproduces_linear_fields() {
        let g = box_grid(8, 6, 0.0);
        let mut u = vec![0.0; g.n_u()];
        for j in 0..g.ny {
            for i in 0..g.nux {
                let (x, y) = (i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
                u[j * g.nux + i] = 1.0 + 2.0 * x - 3.0 * y;
            }
        }
        for &(x, y) in &[(0.3, 0.4), (0.01, 0.5), (0.99, 0.2), (0.5, 0.5)] {
            let s = g.sample_u(&u, x, y, Ghost::Copy);
            assert!((s - (1.0 + 2.0 * x - 3.0 * y)).abs() < 1e-12, "{x} {y} {s}");
        }
    }

    #[test]
    fn mirror_ghost_gives_wall_velocity_at_the_wall() {
        let g = box_grid(4, 4, 1.0);
        let u = vec![0.3; g.n_u()];
        let at_lid = g.sample_u(&u, 0.5, 1.0, Ghost::Mirror);
        assert!((at_lid - 1.0).abs() < 1e-14);
        let at_bottom = g.sample_u(&u, 0.5, 0.0, Ghost::Mirror);
        assert!(at_bottom.abs() < 1e-14);
    }
}
