//! The discrete operators' stencils on the MAC grid: the 5-point viscous neighbours of each
//! active face (with the ghost rules of walls and solids) and the cell divergence.

use super::{FaceKind, MacGrid, Nb, Tangential};
use crate::scene::Side;

impl MacGrid {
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

    /// Divergence of the face field in cell (i, j), 1/T; in `cut` mode each face flux is
    /// weighted by its fluid fraction ([`MacGrid::u_weight`]).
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
        if let Some(c) = &self.cut {
            // cut cells: the weighted flux balance sum f u L / (dx dy) (resting solids)
            let (l, r, b, t) = (
                j * self.nux + i,
                j * self.nux + ip,
                j * self.nx + i,
                jp * self.nx + i,
            );
            return (c.u_weight[r] * u[r] - c.u_weight[l] * u[l]) / self.dx
                + (c.v_weight[t] * v[t] - c.v_weight[b] * v[b]) / self.dy;
        }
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
