//! The MAC (staggered) grid: p at cell centres, u on x-faces, v on y-faces.
//!
//! Cell (i, j) covers `[i dx, (i+1) dx] x [j dy, (j+1) dy]`. `u(i, j)` sits at `(i dx, (j+1/2) dy)`,
//! `v(i, j)` at `((i+1/2) dx, j dy)`. Without periodicity in x there are `nx + 1` u-faces per row
//! (faces 0 and nx on the walls); with it, `nx` (face nx is face 0). Likewise for v in y.
//!
//! Owns: indexing, boundary kinds per side, cell flags, and bilinear sampling of face fields with
//! ghost values. Must not depend on particles or the solver.

use crate::scene::{Boundary, Scene, Side};

/// What a side of the grid is, as the solver sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SideKind {
    /// No-slip wall moving tangentially at `tangential` (L/T).
    Wall { tangential: f64 },
    /// Periodic (the opposite side is periodic too).
    Periodic,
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

/// A bilinear stencil on one face grid: nodes `a0, a1` with weight `ta` along the face's own
/// axis (never a ghost), and the first node `b0` (may be a ghost: -1 or n) with weight `tb`
/// across it.
#[derive(Debug, Clone, Copy)]
pub struct Stencil {
    pub a0: usize,
    pub a1: usize,
    pub ta: f64,
    pub b0: isize,
    pub tb: f64,
}

/// The staggered grid and its boundary description.
#[derive(Debug, Clone)]
pub struct MacGrid {
    pub nx: usize,
    pub ny: usize,
    pub dx: f64,
    pub dy: f64,
    pub width: f64,
    pub height: f64,
    /// u-faces per row: nx (periodic x) or nx + 1.
    pub nux: usize,
    /// v-face rows: ny (periodic y) or ny + 1.
    pub nvy: usize,
    pub left: SideKind,
    pub right: SideKind,
    pub bottom: SideKind,
    pub top: SideKind,
    /// Solid flag per cell, index `j * nx + i`.
    pub solid: Vec<bool>,
}

/// Why a scene cannot be turned into a grid yet.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{pointer}: {message}")]
pub struct Unsupported {
    pub pointer: String,
    pub message: String,
}

impl MacGrid {
    /// Build the grid of a validated scene.
    ///
    /// # Errors
    /// [`Unsupported`] for boundary kinds or solids this build does not model yet.
    pub fn from_scene(scene: &Scene) -> Result<MacGrid, Unsupported> {
        let (nx, ny) = (scene.grid.nx, scene.grid.ny);
        let side = |s: Side| -> Result<SideKind, Unsupported> {
            match scene.boundaries.get(s) {
                Boundary::Wall { velocity } => Ok(SideKind::Wall {
                    tangential: velocity[1 - s.normal_axis()],
                }),
                Boundary::Periodic => Ok(SideKind::Periodic),
                Boundary::Inflow { .. } | Boundary::Outflow => Err(Unsupported {
                    pointer: format!("/boundaries/{}/type", s.key()),
                    message: "inflow/outflow boundaries are not implemented in this build".into(),
                }),
            }
        };
        let (left, right, bottom, top) = (
            side(Side::Left)?,
            side(Side::Right)?,
            side(Side::Bottom)?,
            side(Side::Top)?,
        );
        if !scene.solids.is_empty() {
            return Err(Unsupported {
                pointer: "/solids".into(),
                message: "solid obstacles are not implemented in this build".into(),
            });
        }
        let periodic_x = matches!(left, SideKind::Periodic);
        let periodic_y = matches!(bottom, SideKind::Periodic);
        let solid = (0..ny)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| scene.cell_is_solid(i, j))
            .collect();
        Ok(MacGrid {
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
            solid,
        })
    }

    pub fn periodic_x(&self) -> bool {
        matches!(self.left, SideKind::Periodic)
    }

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

    pub fn n_cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Smallest cell size, L.
    pub fn h(&self) -> f64 {
        self.dx.min(self.dy)
    }

    /// True when u-face (i, j) lies on a (non-periodic) wall: its value is the wall's normal
    /// velocity (zero) and is never updated.
    pub fn u_face_on_wall(&self, i: usize) -> bool {
        !self.periodic_x() && (i == 0 || i == self.nx)
    }

    /// True when v-face (i, j) lies on a (non-periodic) wall.
    pub fn v_face_on_wall(&self, j: usize) -> bool {
        !self.periodic_y() && (j == 0 || j == self.ny)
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
            SideKind::Periodic => 0.0,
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
        let i = ((x / self.dx).floor().max(0.0) as usize).min(self.nx - 1);
        let j = ((y / self.dy).floor().max(0.0) as usize).min(self.ny - 1);
        j * self.nx + i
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
        let jf = fy.floor();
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
        let (inner, wall) = if j < 0 {
            (0usize, self.wall_speed(Side::Bottom))
        } else {
            (self.ny - 1, self.wall_speed(Side::Top))
        };
        let vin = u[inner * self.nux + i];
        match ghost {
            Ghost::Mirror => 2.0 * wall - vin,
            Ghost::Copy => vin,
            Ghost::Odd => -vin,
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
        let if_ = fx.floor();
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
        let (inner, wall) = if i < 0 {
            (0usize, self.wall_speed(Side::Left))
        } else {
            (self.nx - 1, self.wall_speed(Side::Right))
        };
        let vin = v[j * self.nx + inner];
        match ghost {
            Ghost::Mirror => 2.0 * wall - vin,
            Ghost::Copy => vin,
            Ghost::Odd => -vin,
        }
    }

    /// Node indices and weight along an axis whose nodes sit at integer `f` (faces): returns
    /// (i0, i1, t) with value = (1 - t) a[i0] + t a[i1].
    #[inline]
    fn axis_nodes(&self, f: f64, n: usize, periodic: bool, _faces: bool) -> (usize, usize, f64) {
        if periodic {
            let fl = f.floor();
            let t = f - fl;
            let i0 = (fl as isize).rem_euclid(n as isize) as usize;
            let i1 = (i0 + 1) % n;
            (i0, i1, t)
        } else {
            // nodes 0..=n
            let fc = f.clamp(0.0, n as f64);
            let i0 = (fc.floor() as usize).min(n - 1);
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
