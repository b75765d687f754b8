//! The MAC (staggered) grid: p at cell centres, u on x-faces, v on y-faces.
//!
//! Cell (i, j) covers `[i dx, (i+1) dx] x [j dy, (j+1) dy]`. `u(i, j)` sits at `(i dx, (j+1/2) dy)`,
//! `v(i, j)` at `((i+1/2) dx, j dy)`. Without periodicity in x there are `nx + 1` u-faces per row
//! (faces 0 and nx on the walls); with it, `nx` (face nx is face 0). Likewise for v in y.
//!
//! Owns: indexing, boundary kinds per side, cell flags, and bilinear sampling of face fields with
//! ghost values. Must not depend on particles or the solver.
//!
//! Layout: this file (the face kinds, construction from the scene, ghosts, side queries),
//! `stencil` (the 5-point viscous neighbours and the divergence), `sampling` (padded fields
//! and bilinear stencils).

mod cut;
pub mod cut_stencil;
mod sampling;
mod stencil;
mod surface;
#[cfg(test)]
mod tests;

pub use cut::CutGeometry;
pub use sampling::{PadStencil, Padded, Stencil};
pub use surface::WallFace;

use crate::scene::{Amplitude, Boundary, InflowProfile, Scene, Side};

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
    /// Free-slip wall at rest: zero normal velocity (fixed faces), zero normal gradient of the
    /// tangential velocity (ghost = inner, [`Tangential::Free`]).
    Slip,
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
    /// Zero normal gradient (outflow, free-slip wall): ghost = inner.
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
    /// Number of solids of the scene (some may cover no cell centre).
    pub n_solids: usize,
    /// The staircase faces between fluid and solid cells ([`WallFace`]).
    pub surface: Vec<WallFace>,
    /// The cut-cell geometry (`solids_method: cut` with at least one solid), else None.
    pub cut: Option<CutGeometry>,
    /// The inflow sides whose amplitude depends on time ([`MacGrid::set_inflow_time`]).
    inflows: Vec<InflowFaces>,
}

/// The fixed faces of one time-dependent inflow side: face `k` covering `[a, b]` along the
/// side holds `inward inflow_flux(profile, U(t), from, to, a, b) / (b - a)` (L/T), the
/// profile's mean over the face at the amplitude of time t.
#[derive(Debug, Clone)]
struct InflowFaces {
    amplitude: Amplitude,
    profile: InflowProfile,
    /// The inflow span `[from, to]` along the side, L.
    span: (f64, f64),
    /// +1 on the left and bottom sides, -1 on the right and top (the normal into the domain).
    inward: f64,
    /// The faces are v-faces (bottom, top), else u-faces.
    v: bool,
    /// (face index, a, b) of each fixed face on the side.
    faces: Vec<(usize, f64, f64)>,
}

/// The fixed normal velocity (L/T, positive along +x / +y) of a face covering `[a, b]` of an
/// inflow side at amplitude `u`: the profile averaged over the face, so that the discrete
/// inflow is `u x span`.
fn inflow_face_value(
    profile: InflowProfile,
    u: f64,
    (from, to): (f64, f64),
    inward: f64,
    a: f64,
    b: f64,
) -> f64 {
    inward * inflow_flux(profile, u, from, to, a, b) / (b - a)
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
const GRID_RULES: [&str; 5] = [
    "mps_closed_box",
    "rbf_mq_p2g_closed_box",
    "mps_slip",
    "rbf_mq_p2g_slip",
    "cut_cells_schemes",
];

impl MacGrid {
    /// Build the grid of a validated scene.
    ///
    /// # Errors
    /// [`Unsupported`] when the scene breaks the compatibility rules `mps_closed_box`,
    /// `rbf_mq_p2g_closed_box`, `mps_slip`, `rbf_mq_p2g_slip` or `cut_cells_schemes` (same pointer and message as
    /// [`Scene::validate`]).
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
                Boundary::Slip => SideKind::Slip,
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
        let (dx, dy) = (
            scene.domain.width / nx as f64,
            scene.domain.height / ny as f64,
        );
        let (nux, nvy) = (
            if periodic_x { nx } else { nx + 1 },
            if periodic_y { ny } else { ny + 1 },
        );
        let cut = (scene.solids_method == crate::scene::SolidsMethod::Cut
            && !scene.solids.is_empty())
        .then(|| {
            let union = crate::geometry::shape::Union::new(
                scene.solids.iter().map(|s| s.shape.clone()).collect(),
            );
            CutGeometry::new(union, (nx, ny, dx, dy), nux, nvy)
        });
        let owner: Vec<Option<usize>> = match &cut {
            None => (0..ny)
                .flat_map(|j| (0..nx).map(move |i| (i, j)))
                .map(|(i, j)| scene.solid_at_cell(i, j))
                .collect(),
            // cut: solid when no face of the cell has fluid; owned by the nearest solid
            Some(c) => (0..ny)
                .flat_map(|j| (0..nx).map(move |i| (i, j)))
                .map(|(i, j)| {
                    let f = &c.fractions;
                    let closed = f.u_at(i, j) == 0.0
                        && f.u_at(i + 1, j) == 0.0
                        && f.v_at(i, j) == 0.0
                        && f.v_at(i, j + 1) == 0.0;
                    let centre = [(i as f64 + 0.5) * dx, (j as f64 + 0.5) * dy];
                    closed.then(|| c.solids.nearest(centre).1.unwrap_or(0))
                })
                .collect(),
        };
        let solid: Vec<bool> = owner.iter().map(Option::is_some).collect();
        let mut g = MacGrid {
            nx,
            ny,
            dx,
            dy,
            width: scene.domain.width,
            height: scene.domain.height,
            nux,
            nvy,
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
            n_solids: scene.solids.len(),
            surface: Vec::new(),
            cut,
            inflows: Vec::new(),
        };
        g.classify_faces(scene);
        g.close_cut_faces();
        g.surface = g.staircase_surface(&owner);
        Ok(g)
    }

    /// Fill `u_kind`, `v_kind`, the fixed values (inflow profiles averaged over each face, so
    /// the discrete inflow equals `velocity x span`, at the amplitude of t = 0), the faces of
    /// the time-dependent inflows and the ghost sources of inactive faces.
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
        // The time-dependent inflow sides (their faces are filled in below).
        let mut inflows: Vec<(Side, InflowFaces)> = Vec::new();
        for side in Side::ALL {
            if let Boundary::Inflow {
                profile,
                velocity,
                from,
                to,
            } = scene.boundaries.get(side)
                && velocity.varies()
            {
                let len = match side {
                    Side::Left | Side::Right => self.height,
                    Side::Bottom | Side::Top => self.width,
                };
                inflows.push((
                    side,
                    InflowFaces {
                        amplitude: velocity.clone(),
                        profile: *profile,
                        span: (from.unwrap_or(0.0), to.unwrap_or(len)),
                        inward: match side {
                            Side::Left | Side::Bottom => 1.0,
                            Side::Right | Side::Top => -1.0,
                        },
                        v: matches!(side, Side::Bottom | Side::Top),
                        faces: Vec::new(),
                    },
                ));
            }
        }
        let mut record = |side: Side, k: usize, a: f64, b: f64| {
            if let Some((_, f)) = inflows.iter_mut().find(|(s, _)| *s == side) {
                f.faces.push((k, a, b));
            }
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
                    let u = inflow_face_value(*profile, velocity.at(0.0), (f, t), inward, a, b);
                    (FaceKind::Fixed, u)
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
                    (None, Some(true)) => {
                        record(Side::Left, k, a, b);
                        boundary(Side::Left, a, b)
                    }
                    (Some(true), None) => {
                        record(Side::Right, k, a, b);
                        boundary(Side::Right, a, b)
                    }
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
                    (None, Some(true)) => {
                        record(Side::Bottom, k, a, b);
                        boundary(Side::Bottom, a, b)
                    }
                    (Some(true), None) => {
                        record(Side::Top, k, a, b);
                        boundary(Side::Top, a, b)
                    }
                    _ => (FaceKind::Inactive, 0.0),
                };
            }
        }
        self.inflows = inflows.into_iter().map(|(_, f)| f).collect();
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
        // cut cells: the faces beyond the curved wall extrapolate the fluid (zero at the wall)
        if ghost != Ghost::Copy {
            self.fill_cut_ghosts(u, v);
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

    /// True when some inflow amplitude depends on time: the fixed inflow faces change with
    /// [`MacGrid::set_inflow_time`], and operators that cached them must re-read them.
    pub fn inflow_varies(&self) -> bool {
        !self.inflows.is_empty()
    }

    /// Set the fixed faces of the time-dependent inflows to their values at time `t` (T):
    /// the profile's face mean at amplitude `U(t)` (the same expression as at setup, so an
    /// amplitude equal to a constant gives the constant's faces bit for bit). No-op without
    /// time-dependent inflows. The step calls it with the end of the step, `t_n + dt`, before
    /// the viscous solve: the implicit solve and the projection enforce the inflow there.
    pub fn set_inflow_time(&mut self, t: f64) {
        for side in &self.inflows {
            let u = side.amplitude.at(t);
            let fixed = if side.v {
                &mut self.v_fixed
            } else {
                &mut self.u_fixed
            };
            for &(k, a, b) in &side.faces {
                fixed[k] = inflow_face_value(side.profile, u, side.span, side.inward, a, b);
            }
        }
    }

    /// Tangential condition of `side` (periodic sides never ask).
    pub fn tangential(&self, side: Side) -> Tangential {
        match self.side_kind(side) {
            SideKind::Wall { tangential } => Tangential::NoSlip(tangential),
            SideKind::Inflow | SideKind::Periodic => Tangential::NoSlip(0.0),
            SideKind::Outflow | SideKind::Slip => Tangential::Free,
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
        match &self.cut {
            Some(c) => c.fractions.fluid_area(),
            None => self.solid.iter().filter(|s| !**s).count() as f64 * self.dx * self.dy,
        }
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
}
