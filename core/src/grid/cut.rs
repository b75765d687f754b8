//! The cut-cell geometry of `solids_method: cut` (docs/design/cut-cells.md sections 2-3): the
//! exact fluid fractions of the cells and faces ([`FractionRule::Exact`]), the face weights of
//! the variational projection (Batty, Bertails & Bridson 2007) in the grid's face indexing,
//! and the signed distance of the solids for the wall crossings of the viscous stencil.
//!
//! Cell and face rules in `cut` mode (resting solids, U_s = 0):
//! - a cell is solid when all four of its faces have fluid fraction 0 (no flux can enter it);
//! - a face between two non-solid cells is `Active` when its fraction f > 0 (weight f in the
//!   projection), `Fixed` at 0 when f = 0 (it lies in or on a solid);
//! - the weighted divergence of a cell is `sum_faces +-f u L / (dx dy)`
//!   ([`MacGrid::divergence`]).
//!
//! Owns: the geometry the cut-cell numerics read. Must not depend on the solver.

use super::{FaceKind, MacGrid};
use crate::geometry::fraction::{FractionRule, Fractions, UniformGrid, solid_intervals};
use crate::geometry::shape::{Point, Union};

/// Sub-cell geometry of a grid in `cut` mode.
#[derive(Debug, Clone)]
pub struct CutGeometry {
    /// The solids (signed distance, normal, projection onto the surface).
    pub solids: Union,
    /// Exact cell and face fractions and the cut segments.
    pub fractions: Fractions,
    /// Fluid fraction of each u-face in the grid's indexing (`j * nux + i`; periodic x: face 0
    /// is face nx).
    pub u_weight: Vec<f64>,
    /// Fluid fraction of each v-face (`j * nx + i`).
    pub v_weight: Vec<f64>,
    /// Ghost values of the u-faces beyond the wall ([`super::cut_stencil`]).
    pub u_ghosts: Vec<super::cut_stencil::GhostStencil>,
    /// Ghost values of the v-faces beyond the wall.
    pub v_ghosts: Vec<super::cut_stencil::GhostStencil>,
}

impl CutGeometry {
    /// The geometry of `solids` on an `nx x ny` grid of `dx x dy` cells from the origin, with
    /// `nux` u-faces per row and `nvy` v-face rows (the grid's periodic layout).
    pub fn new(
        solids: Union,
        (nx, ny, dx, dy): (usize, usize, f64, f64),
        nux: usize,
        nvy: usize,
    ) -> CutGeometry {
        let ug = UniformGrid::new(nx, ny, dx, dy, [0.0, 0.0]);
        let fractions = Fractions::compute(&solids, &ug, FractionRule::Exact);
        let u_weight = (0..ny)
            .flat_map(|j| (0..nux).map(move |i| (i, j)))
            .map(|(i, j)| fractions.u_at(i, j))
            .collect();
        let v_weight = (0..nvy)
            .flat_map(|j| (0..nx).map(move |i| (i, j)))
            .map(|(i, j)| fractions.v_at(i, j))
            .collect();
        CutGeometry {
            solids,
            fractions,
            u_weight,
            v_weight,
            u_ghosts: Vec::new(),
            v_ghosts: Vec::new(),
        }
    }

    /// Signed distance of the solids at `p`, L (negative inside).
    pub fn distance(&self, p: Point) -> f64 {
        self.solids.distance(p)
    }

    /// Where the segment `a -> b` first enters a solid, as the fraction `t` in (0, 1] of its
    /// length (exact: [`solid_intervals`]); None when it stays in the fluid.
    pub fn first_hit(&self, a: Point, b: Point) -> Option<f64> {
        self.solids
            .shapes
            .iter()
            .flat_map(|s| solid_intervals(s, a, b))
            .map(|(t0, _)| t0)
            .filter(|t| *t >= 0.0)
            .min_by(f64::total_cmp)
    }
}

impl MacGrid {
    /// Projection weight of u-face `k`: its fluid fraction in `cut` mode, 1 otherwise.
    #[inline]
    pub fn u_weight(&self, k: usize) -> f64 {
        match &self.cut {
            Some(c) => c.u_weight[k],
            None => 1.0,
        }
    }

    /// Projection weight of v-face `k`: its fluid fraction in `cut` mode, 1 otherwise.
    #[inline]
    pub fn v_weight(&self, k: usize) -> f64 {
        match &self.cut {
            Some(c) => c.v_weight[k],
            None => 1.0,
        }
    }

    /// Position of u-face `k` (its centre), L.
    pub fn u_position(&self, k: usize) -> Point {
        let (i, j) = (k % self.nux, k / self.nux);
        [i as f64 * self.dx, (j as f64 + 0.5) * self.dy]
    }

    /// Position of v-face `k` (its centre), L.
    pub fn v_position(&self, k: usize) -> Point {
        let (i, j) = (k % self.nx, k / self.nx);
        [(i as f64 + 0.5) * self.dx, j as f64 * self.dy]
    }
}

impl MacGrid {
    /// `cut` mode: an active face with fluid fraction 0 (in or on a solid) becomes `Fixed` at
    /// the resting solid's normal velocity 0. No-op in `staircase` mode.
    pub(super) fn close_cut_faces(&mut self) {
        let Some(c) = &self.cut else { return };
        for (kind, (fixed, w)) in self
            .u_kind
            .iter_mut()
            .zip(self.u_fixed.iter_mut().zip(&c.u_weight))
            .chain(
                self.v_kind
                    .iter_mut()
                    .zip(self.v_fixed.iter_mut().zip(&c.v_weight)),
            )
        {
            if *kind == FaceKind::Active && *w == 0.0 {
                *kind = FaceKind::Fixed;
                *fixed = 0.0;
            }
        }
        self.has_solids = true;
        let (u, v) = (
            self.cut_stencil(super::cut_stencil::Component::U),
            self.cut_stencil(super::cut_stencil::Component::V),
        );
        if let (Some(c), Some(u), Some(v)) = (self.cut.as_mut(), u, v) {
            c.u_ghosts = u.ghosts;
            c.v_ghosts = v.ghosts;
        }
    }
}
