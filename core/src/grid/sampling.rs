//! Bilinear sampling of face fields: padded copies with their ghost values, the stencils on
//! them, and the boundary-aware stencils they reproduce bit for bit.

use super::{Ghost, MacGrid, Tangential, floor};
use crate::scene::Side;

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

impl MacGrid {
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
}
