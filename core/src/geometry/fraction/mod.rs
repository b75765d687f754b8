//! Fluid fractions of the cells and faces of a uniform MAC grid, and the cut surface in each
//! cut cell, for solids given as a [`Union`] of [`Shape`]s.
//!
//! - Cell fraction `c(i, j)` (dimensionless, in [0, 1]): fluid area of the cell / (dx dy).
//! - Face fraction `f` (dimensionless, in [0, 1]): fluid length of the face segment / its
//!   length (dy for a u-face, dx for a v-face): the weight of the face in the variational
//!   pressure projection of Batty, Bertails & Bridson (2007).
//! - Cut segments: the surface inside each cut cell as straight pieces (endpoints, unit outward
//!   normal pointing into the fluid, length), for the surface integral of the forces.
//!
//! Two rules ([`FractionRule`]):
//! - [`FractionRule::Exact`]: cell areas exact (rectangles and polygons by clipping the solid
//!   to the cell, Sutherland-Hodgman; circles by the closed-form integral of the chord length);
//!   face lengths exact (the solid intervals of the face segment: roots of the circle's
//!   quadratic, crossings with the polygon's edges); cut segments are the polygon edges clipped
//!   to the cell, and for circles the chords between the exact points where the circle crosses
//!   the cell edges (arcs longer than pi/4 split), so their total length converges to 2 pi r at
//!   second order; where two surfaces cross inside a cell, the two cut chords are joined by a
//!   short connector (O(h^2 / r)) so the cell stays closed. Cells cut by two or more solids
//!   are split recursively (quadrants, depth [`UNION_DEPTH`]) until one solid cuts each
//!   piece: exact unless two surfaces cross inside a piece of the last level, which is then
//!   classified by its centre.
//! - [`FractionRule::NodeDistance`]: everything from the signed distance at the grid nodes
//!   (cell corners = face end nodes) with linear interpolation along the edges: face fraction
//!   `phi+ / (phi+ - phi-)` on a face whose end nodes have opposite signs, as in Batty et al.
//!   (2007); the cell's fluid region is the polygon of its fluid corners and the edge crossings
//!   (marching squares, a saddle joined through the fluid), cut segments its edges inside the
//!   cell. Second order in h; the discrete geometry Basilisk's `embed.h` builds from a level set.
//!
//! Both rules close exactly per cell: sum over the cell's faces of (fluid length x outward face
//! normal) minus the sum of its cut segments' (length x normal) is zero to round-off (the
//! divergence theorem on the piecewise-straight fluid region; [`Fractions::closure`]).
//!
//! On the surface: a cell centre on the surface is fluid (today's staircase rule), but a face
//! lying on the surface is solid (fraction 0: it is a wall face), and a grid node with
//! `d = 0` is solid; a polygon edge within 1e-9 of a cell of a grid line is taken to lie on it
//! (round-off of `origin + i dx`).
//!
//! Slivers: fractions are kept exact and clamped into [0, 1] against round-off; only values
//! within [`SNAP`] (1e-14) of 0 or 1 are snapped (round-off of the grid coordinates). A circle
//! cutting a cell to 1e-12 gives a finite fraction of that size.
//! Whoever divides by a fraction (pressure weights, cell volumes) applies its own floor.
//!
//! Layout (matches `grid.rs` without periodicity): cell (i, j) covers
//! `[ox + i dx, ox + (i+1) dx] x [oy + j dy, oy + (j+1) dy]`, `cell[j * nx + i]`; u-face (i, j),
//! i in 0..=nx, is the segment x = ox + i dx, y in `[oy + j dy, oy + (j+1) dy]`,
//! `u_face[j * (nx + 1) + i]`; v-face (i, j), j in 0..=ny, y = oy + j dy, `v_face[j * nx + i]`.
//! A periodic grid uses face 0 for face nx (the values agree when the solids do not touch the
//! periodic sides).
//!
//! Owns: sub-cell geometry on a uniform grid. Must not depend on the solver or the particles.

mod area;
mod length;
mod node_distance;
mod surface;
#[cfg(test)]
mod tests;

pub use area::shape_solid_area;
#[allow(unused_imports)]
use area::*;
pub use length::solid_intervals;
#[allow(unused_imports)]
use length::*;
#[allow(unused_imports)]
use node_distance::*;
#[allow(unused_imports)]
use surface::*;

use std::f64::consts::PI;

use super::shape::{Aabb, Circle, Point, Polygon, Shape, Union, cross};

/// Fractions within this of 0 or 1 are set to 0 or 1: the round-off of the cell-edge
/// coordinates `origin + i dx` (about 1e-16 relative) must not turn an aligned rectangle's
/// cells into slivers. Far below any geometric sliver a scene can ask for (a 1e-12 fraction is
/// kept).
pub const SNAP: f64 = 1e-14;

fn snap(f: f64) -> f64 {
    let f = f.clamp(0.0, 1.0);
    if f < SNAP {
        0.0
    } else if f > 1.0 - SNAP {
        1.0
    } else {
        f
    }
}

/// Recursion depth for cells cut by two or more solids (pieces of 1/2^depth of the cell side).
pub const UNION_DEPTH: u32 = 6;

/// A uniform grid of `nx x ny` cells of `dx x dy` (L) with its lower-left corner at `origin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformGrid {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cell width, L.
    pub dx: f64,
    /// Cell height, L.
    pub dy: f64,
    /// Lower-left corner of cell (0, 0), L.
    pub origin: Point,
}

impl UniformGrid {
    /// A grid of `nx x ny` cells of `dx x dy` (L) from `origin` (L).
    pub fn new(nx: usize, ny: usize, dx: f64, dy: f64, origin: Point) -> UniformGrid {
        UniformGrid {
            nx,
            ny,
            dx,
            dy,
            origin,
        }
    }

    /// Grid node (cell corner) (i, j), i in 0..=nx, j in 0..=ny, L.
    pub fn node(&self, i: usize, j: usize) -> Point {
        [
            self.origin[0] + i as f64 * self.dx,
            self.origin[1] + j as f64 * self.dy,
        ]
    }

    /// Centre of cell (i, j), L.
    pub fn cell_centre(&self, i: usize, j: usize) -> Point {
        [
            self.origin[0] + (i as f64 + 0.5) * self.dx,
            self.origin[1] + (j as f64 + 0.5) * self.dy,
        ]
    }

    /// The box of cell (i, j).
    pub fn cell(&self, i: usize, j: usize) -> Aabb {
        let [x0, y0] = self.node(i, j);
        let [x1, y1] = self.node(i + 1, j + 1);
        Aabb { x0, y0, x1, y1 }
    }

    /// End nodes (bottom, top) of u-face (i, j).
    pub fn u_face(&self, i: usize, j: usize) -> (Point, Point) {
        (self.node(i, j), self.node(i, j + 1))
    }

    /// End nodes (left, right) of v-face (i, j).
    pub fn v_face(&self, i: usize, j: usize) -> (Point, Point) {
        (self.node(i, j), self.node(i + 1, j))
    }

    /// A cell range `[i0, i1) x [j0, j1)` that covers every cell overlapping box `b` (clamped to
    /// the grid).
    fn cells_overlapping(&self, b: &Aabb) -> (usize, usize, usize, usize) {
        let ix = |x: f64| ((x - self.origin[0]) / self.dx).floor();
        let jy = |y: f64| ((y - self.origin[1]) / self.dy).floor();
        let clamp = |v: f64, n: usize| v.clamp(0.0, n as f64) as usize;
        // one cell of slack on each side: `x / dx` rounds (a box edge on a grid line)
        (
            clamp(ix(b.x0) - 1.0, self.nx),
            clamp(ix(b.x1) + 2.0, self.nx),
            clamp(jy(b.y0) - 1.0, self.ny),
            clamp(jy(b.y1) + 2.0, self.ny),
        )
    }
}

/// How fractions and cut segments are computed (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FractionRule {
    /// Exact areas and lengths (clipping; closed forms for circles).
    #[default]
    Exact,
    /// From the signed distance at the grid nodes, linear along the edges (Batty et al. 2007).
    NodeDistance,
}

/// A straight piece of solid surface inside one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CutSegment {
    /// The cell (i, j) that holds it.
    pub cell: (usize, usize),
    /// Index of the solid it bounds (in [`Union::shapes`]).
    pub solid: usize,
    /// First endpoint, L.
    pub a: Point,
    /// Second endpoint, L (the fluid lies to the left of a -> b).
    pub b: Point,
    /// Unit outward normal of the solid (pointing into the fluid).
    pub normal: Point,
    /// |b - a|, L.
    pub length: f64,
}

impl CutSegment {
    fn new(cell: (usize, usize), a: Point, b: Point, normal: Point) -> CutSegment {
        CutSegment {
            cell,
            solid: 0,
            a,
            b,
            normal,
            length: (b[0] - a[0]).hypot(b[1] - a[1]),
        }
    }
}

/// The fluid fractions of a grid and its cut surface.
#[derive(Debug, Clone, PartialEq)]
pub struct Fractions {
    /// The grid they belong to.
    pub grid: UniformGrid,
    /// Cell fluid area fractions, `[j * nx + i]`, in [0, 1].
    pub cell: Vec<f64>,
    /// u-face fluid length fractions, `[j * (nx + 1) + i]`, in [0, 1].
    pub u_face: Vec<f64>,
    /// v-face fluid length fractions, `[j * nx + i]`, in [0, 1].
    pub v_face: Vec<f64>,
    /// The surface pieces, cell by cell (row-major cell order).
    pub surface: Vec<CutSegment>,
}

impl Fractions {
    /// Fractions of every cell and face of `grid` and the cut surface, by `rule`.
    pub fn compute(solids: &Union, grid: &UniformGrid, rule: FractionRule) -> Fractions {
        match rule {
            FractionRule::Exact => exact(solids, grid),
            FractionRule::NodeDistance => node_distance(solids, grid),
        }
    }

    /// Fluid fraction of cell (i, j).
    pub fn cell_at(&self, i: usize, j: usize) -> f64 {
        self.cell[j * self.grid.nx + i]
    }

    /// Fluid fraction of u-face (i, j), i in 0..=nx.
    pub fn u_at(&self, i: usize, j: usize) -> f64 {
        self.u_face[j * (self.grid.nx + 1) + i]
    }

    /// Fluid fraction of v-face (i, j), j in 0..=ny.
    pub fn v_at(&self, i: usize, j: usize) -> f64 {
        self.v_face[j * self.grid.nx + i]
    }

    /// Total fluid area, L^2.
    pub fn fluid_area(&self) -> f64 {
        self.cell.iter().sum::<f64>() * self.grid.dx * self.grid.dy
    }

    /// Total length of the cut surface, L.
    pub fn surface_length(&self) -> f64 {
        self.surface.iter().map(|s| s.length).sum()
    }

    /// The closure defect of cell (i, j), L: the integral of the outward normal of the cell's
    /// fluid region, `sum_faces f L n_face - sum_segments L n` (the segment normals point into
    /// the fluid); zero to round-off for both rules.
    pub fn closure(&self, i: usize, j: usize) -> Point {
        let (dx, dy) = (self.grid.dx, self.grid.dy);
        let mut s = [
            (self.u_at(i + 1, j) - self.u_at(i, j)) * dy,
            (self.v_at(i, j + 1) - self.v_at(i, j)) * dx,
        ];
        // a segment's normal points into the fluid: out of the fluid region is -normal
        for c in self.surface.iter().filter(|c| c.cell == (i, j)) {
            s[0] -= c.length * c.normal[0];
            s[1] -= c.length * c.normal[1];
        }
        s
    }
}

fn exact(solids: &Union, grid: &UniformGrid) -> Fractions {
    let (nx, ny) = (grid.nx, grid.ny);
    let area = grid.dx * grid.dy;
    let mut cell = vec![1.0; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let solid = union_solid_area(&solids.shapes, grid.cell(i, j), UNION_DEPTH);
            cell[j * nx + i] = snap(1.0 - solid / area);
        }
    }
    let face = |a: Point, b: Point, len: f64| {
        let solid = union_solid_length(&solids.shapes, a, b);
        snap(1.0 - solid / len)
    };
    let mut u_face = vec![1.0; (nx + 1) * ny];
    for j in 0..ny {
        for i in 0..=nx {
            let (a, b) = grid.u_face(i, j);
            u_face[j * (nx + 1) + i] = face(a, b, grid.dy);
        }
    }
    let mut v_face = vec![1.0; nx * (ny + 1)];
    for j in 0..=ny {
        for i in 0..nx {
            let (a, b) = grid.v_face(i, j);
            v_face[j * nx + i] = face(a, b, grid.dx);
        }
    }
    let mut surface = Vec::new();
    let (mut dangling_starts, mut dangling_ends) = (Vec::new(), Vec::new());
    for (k, s) in solids.shapes.iter().enumerate() {
        for seg in shape_surface(s, grid) {
            // keep the parts that no other solid covers
            let others: Vec<&Shape> = solids
                .shapes
                .iter()
                .enumerate()
                .filter(|&(m, _)| m != k)
                .map(|(_, o)| o)
                .collect();
            let mut covered = Vec::new();
            for o in &others {
                covered.extend(solid_intervals(o, seg.a, seg.b));
            }
            for (t0, t1) in complement(merge(covered)) {
                let p = |t: f64| lerp(seg.a, seg.b, t);
                if t1 > t0 {
                    let piece = CutSegment {
                        solid: k,
                        ..CutSegment::new(seg.cell, p(t0), p(t1), seg.normal)
                    };
                    // an end cut off by another solid: the boundary continues on that solid
                    if t0 > 0.0 {
                        dangling_starts.push(surface.len());
                    }
                    if t1 < 1.0 {
                        dangling_ends.push(surface.len());
                    }
                    surface.push(piece);
                }
            }
        }
    }
    // Where two surfaces cross inside a cell, each chord is cut where it enters the other
    // (true) solid, so the two chords stop O(h^2 / r) apart: join each cut end to the nearest
    // cut start in the same cell, keeping the cell's boundary closed.
    let mut connectors = Vec::new();
    let mut free = dangling_starts.clone();
    for &e in &dangling_ends {
        let (cell, b) = (surface[e].cell, surface[e].b);
        let dist = |k: &usize| {
            let a = surface[*k].a;
            (a[0] - b[0]).hypot(a[1] - b[1])
        };
        let best = free
            .iter()
            .enumerate()
            .filter(|(_, k)| surface[**k].cell == cell)
            .min_by(|x, y| dist(x.1).total_cmp(&dist(y.1)))
            .map(|(m, _)| m);
        if let Some(m) = best {
            let a = surface[free.swap_remove(m)].a;
            let len = (a[0] - b[0]).hypot(a[1] - b[1]);
            if len > 0.0 {
                // fluid on the left of b -> a
                let n = [(b[1] - a[1]) / len, (a[0] - b[0]) / len];
                connectors.push(CutSegment {
                    solid: surface[e].solid,
                    ..CutSegment::new(cell, b, a, n)
                });
            }
        }
    }
    surface.extend(connectors);
    surface.sort_by_key(|s| (s.cell.1, s.cell.0));
    Fractions {
        grid: *grid,
        cell,
        u_face,
        v_face,
        surface,
    }
}

fn lerp(a: Point, b: Point, t: f64) -> Point {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}
