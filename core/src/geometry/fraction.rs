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

/// Solid area of the union inside `rect`, L^2 (see [`FractionRule::Exact`]).
fn union_solid_area(shapes: &[Shape], rect: Aabb, depth: u32) -> f64 {
    let c = [(rect.x0 + rect.x1) * 0.5, (rect.y0 + rect.y1) * 0.5];
    let half_diag = 0.5 * (rect.x1 - rect.x0).hypot(rect.y1 - rect.y0);
    let mut cutting: Vec<&Shape> = Vec::new();
    for s in shapes {
        let d = s.distance(c);
        if d < -half_diag {
            return rect.area();
        }
        if d <= half_diag {
            cutting.push(s);
        }
    }
    match cutting.len() {
        0 => 0.0,
        1 => shape_solid_area(cutting[0], &rect),
        _ if depth == 0 => {
            if cutting.iter().any(|s| s.distance(c) < 0.0) {
                rect.area()
            } else {
                0.0
            }
        }
        _ => {
            let owned: Vec<Shape> = cutting.into_iter().cloned().collect();
            let quads = [
                Aabb {
                    x1: c[0],
                    y1: c[1],
                    ..rect
                },
                Aabb {
                    x0: c[0],
                    y1: c[1],
                    ..rect
                },
                Aabb {
                    x1: c[0],
                    y0: c[1],
                    ..rect
                },
                Aabb {
                    x0: c[0],
                    y0: c[1],
                    ..rect
                },
            ];
            quads
                .iter()
                .map(|q| union_solid_area(&owned, *q, depth - 1))
                .sum()
        }
    }
}

/// Exact solid area of one shape inside `rect`, L^2.
pub fn shape_solid_area(s: &Shape, rect: &Aabb) -> f64 {
    match s {
        Shape::Rectangle(r) => {
            let w = (r.x1.min(rect.x1) - r.x0.max(rect.x0)).max(0.0);
            let h = (r.y1.min(rect.y1) - r.y0.max(rect.y0)).max(0.0);
            w * h
        }
        Shape::Circle(c) => disc_rect_area(c, rect),
        Shape::Polygon(p) => polygon_area(&clip_to_box(&p.vertices, rect)),
    }
}

/// Half the chord of a circle of radius `r` at distance `d` from its centre, L:
/// `sqrt((r - |d|)(r + |d|))` (0 beyond r), the product form that keeps a tangent line exact
/// (`r^2 - d^2` loses its digits there). Every circle computation here uses it, so that cell
/// areas, face lengths and cut segments agree at tangencies.
fn half_chord(r: f64, d: f64) -> f64 {
    let d = d.abs();
    if d >= r {
        0.0
    } else {
        ((r - d) * (r + d)).sqrt()
    }
}

/// Area of the disc inside `rect`, L^2: `int (min(y1, s) - max(y0, -s))+ dx` with
/// `s = sqrt(r^2 - x^2)` (centre at the origin), split at the breakpoints where the integrand
/// changes form and integrated in closed form with `int s dx = (x s + r^2 asin(x / r)) / 2`.
fn disc_rect_area(c: &Circle, rect: &Aabb) -> f64 {
    let r = c.radius;
    let (xa, xb) = (
        (rect.x0 - c.centre[0]).max(-r),
        (rect.x1 - c.centre[0]).min(r),
    );
    let (y0, y1) = (rect.y0 - c.centre[1], rect.y1 - c.centre[1]);
    if xa >= xb || y0 >= r || y1 <= -r {
        return 0.0;
    }
    let s = |x: f64| half_chord(r, x);
    // asin(x / r) as atan2(x, s): well conditioned near x = +-r, where asin is not
    let g = |x: f64| {
        let sx = s(x);
        0.5 * (x * sx + r * r * x.atan2(sx))
    };
    let mut cuts = vec![xa, xb];
    for y in [y0, y1] {
        if y.abs() < r {
            let x = s(y);
            for x in [-x, x] {
                if x > xa && x < xb {
                    cuts.push(x);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in cuts.windows(2) {
        let (p, q) = (w[0], w[1]);
        if q <= p {
            continue;
        }
        let m = 0.5 * (p + q);
        let sm = s(m);
        if sm.min(y1) <= (-sm).max(y0) {
            continue;
        }
        let top = if sm < y1 { g(q) - g(p) } else { y1 * (q - p) };
        let bottom = if -sm > y0 {
            -(g(q) - g(p))
        } else {
            y0 * (q - p)
        };
        area += (top - bottom).max(0.0);
    }
    area.min(rect.area())
}

/// Sutherland-Hodgman clip of a polygon (either orientation, possibly concave) to a box; the
/// result may contain zero-width bridges but its shoelace area is the area of the overlap.
fn clip_to_box(poly: &[Point], b: &Aabb) -> Vec<Point> {
    // (axis, bound, keep_below)
    let planes = [
        (0, b.x0, false),
        (0, b.x1, true),
        (1, b.y0, false),
        (1, b.y1, true),
    ];
    let mut out: Vec<Point> = poly.to_vec();
    for (axis, bound, below) in planes {
        let inside = |p: &Point| {
            if below {
                p[axis] <= bound
            } else {
                p[axis] >= bound
            }
        };
        let input = std::mem::take(&mut out);
        let n = input.len();
        for k in 0..n {
            let (p, q) = (input[k], input[(k + 1) % n]);
            let (ip, iq) = (inside(&p), inside(&q));
            if ip {
                out.push(p);
            }
            if ip != iq {
                let t = (bound - p[axis]) / (q[axis] - p[axis]);
                let mut x = lerp(p, q, t);
                x[axis] = bound;
                out.push(x);
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

fn polygon_area(v: &[Point]) -> f64 {
    let n = v.len();
    if n < 3 {
        return 0.0;
    }
    (0.5 * (0..n).map(|k| cross(v[k], v[(k + 1) % n])).sum::<f64>()).abs()
}

/// Parameter intervals `(t0, t1)` of `a + t (b - a)`, t in [0, 1], that lie inside the solid,
/// sorted (a circle's tangent touches nothing; a piece on a polygon's edge is solid).
pub fn solid_intervals(s: &Shape, a: Point, b: Point) -> Vec<(f64, f64)> {
    match s {
        Shape::Circle(c) if a[0] == b[0] || a[1] == b[1] => {
            // a grid face: the chord in the form shared with the cell areas
            let axis = if a[0] == b[0] { 0 } else { 1 };
            let other = 1 - axis;
            let h = half_chord(c.radius, a[axis] - c.centre[axis]);
            let span = b[other] - a[other];
            if h == 0.0 || span == 0.0 {
                return Vec::new();
            }
            let lo = (c.centre[other] - h - a[other]) / span;
            let hi = (c.centre[other] + h - a[other]) / span;
            let (t0, t1) = (lo.min(hi).max(0.0), lo.max(hi).min(1.0));
            if t1 > t0 { vec![(t0, t1)] } else { Vec::new() }
        }
        Shape::Circle(c) => {
            let d = [b[0] - a[0], b[1] - a[1]];
            let f = [a[0] - c.centre[0], a[1] - c.centre[1]];
            let qa = d[0] * d[0] + d[1] * d[1];
            let qb = 2.0 * (f[0] * d[0] + f[1] * d[1]);
            let qc = f[0] * f[0] + f[1] * f[1] - c.radius * c.radius;
            let disc = qb * qb - 4.0 * qa * qc;
            if qa == 0.0 || disc <= 0.0 {
                return Vec::new();
            }
            // stable roots
            let sq = disc.sqrt();
            let q = -0.5 * (qb + qb.signum() * sq);
            let (mut t0, mut t1) = if q != 0.0 {
                (q / qa, qc / q)
            } else {
                (-0.5 * sq / qa, 0.5 * sq / qa)
            };
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
            }
            let (t0, t1) = (t0.max(0.0), t1.min(1.0));
            if t1 > t0 { vec![(t0, t1)] } else { Vec::new() }
        }
        Shape::Rectangle(r) => polygon_intervals(&r.to_polygon(), a, b),
        Shape::Polygon(p) => polygon_intervals(p, a, b),
    }
}

/// Polygon intervals: crossings with the edges, each piece classified by its midpoint; a piece
/// within 1e-9 of its length of the surface counts as solid (a face on the surface is a wall).
fn polygon_intervals(p: &Polygon, a: Point, b: Point) -> Vec<(f64, f64)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let tol = 1e-9 * d[0].hypot(d[1]);
    let solid = Shape::Polygon(p.clone());
    let mut ts = vec![0.0, 1.0];
    for (e0, e1) in p.edges() {
        let e = [e1[0] - e0[0], e1[1] - e0[1]];
        let den = cross(d, e);
        if den == 0.0 {
            continue; // parallel: the midpoint test below decides collinear overlaps
        }
        let w = [e0[0] - a[0], e0[1] - a[1]];
        let t = cross(w, e) / den;
        let u = cross(w, d) / den;
        if (0.0..=1.0).contains(&u) && t > 0.0 && t < 1.0 {
            ts.push(t);
        }
    }
    ts.sort_by(f64::total_cmp);
    let mut out: Vec<(f64, f64)> = Vec::new();
    for w in ts.windows(2) {
        if w[1] > w[0] && solid.distance(lerp(a, b, 0.5 * (w[0] + w[1]))) <= tol {
            match out.last_mut() {
                Some(last) if last.1 == w[0] => last.1 = w[1],
                _ => out.push((w[0], w[1])),
            }
        }
    }
    out
}

/// Sorted, disjoint union of intervals.
fn merge(mut iv: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    iv.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, b) in iv {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// [0, 1] minus sorted disjoint intervals.
fn complement(iv: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut t = 0.0;
    for (a, b) in iv {
        if a > t {
            out.push((t, a));
        }
        t = t.max(b);
    }
    if t < 1.0 {
        out.push((t, 1.0));
    }
    out
}

/// Solid length of the segment `[a, b]` covered by the union, L.
fn union_solid_length(shapes: &[Shape], a: Point, b: Point) -> f64 {
    let m = lerp(a, b, 0.5);
    let half = 0.5 * (b[0] - a[0]).hypot(b[1] - a[1]);
    let mut iv = Vec::new();
    for s in shapes {
        let d = s.distance(m);
        if d < -half {
            return 2.0 * half;
        }
        if d <= half {
            iv.extend(solid_intervals(s, a, b));
        }
    }
    merge(iv).iter().map(|(t0, t1)| t1 - t0).sum::<f64>() * 2.0 * half
}

/// The surface of one shape cut into per-cell straight pieces (see [`FractionRule::Exact`]).
fn shape_surface(s: &Shape, grid: &UniformGrid) -> Vec<CutSegment> {
    let (i0, i1, j0, j1) = grid.cells_overlapping(&s.bounds());
    let mut out = Vec::new();
    match s {
        Shape::Circle(c) => {
            for j in j0..j1 {
                for i in i0..i1 {
                    circle_in_cell(c, grid.cell(i, j), (i, j), &mut out);
                }
            }
        }
        Shape::Rectangle(r) => polygon_surface(&r.to_polygon(), grid, &mut out),
        Shape::Polygon(p) => polygon_surface(p, grid, &mut out),
    }
    out
}

/// Chords of the circle's arcs inside `cell` (closed box), each arc split into pieces of at
/// most pi/4; the outward normal of a chord is the radial direction at its mid-angle.
fn circle_in_cell(c: &Circle, cell: Aabb, ij: (usize, usize), out: &mut Vec<CutSegment>) {
    let (cx, cy, r) = (c.centre[0], c.centre[1], c.radius);
    let mut angles: Vec<f64> = Vec::new();
    for x in [cell.x0, cell.x1] {
        if (x - cx).abs() <= r {
            let h = half_chord(r, x - cx);
            for y in [cy - h, cy + h] {
                if y >= cell.y0 && y <= cell.y1 {
                    angles.push((y - cy).atan2(x - cx));
                }
            }
        }
    }
    for y in [cell.y0, cell.y1] {
        if (y - cy).abs() <= r {
            let h = half_chord(r, y - cy);
            for x in [cx - h, cx + h] {
                if x >= cell.x0 && x <= cell.x1 {
                    angles.push((y - cy).atan2(x - cx));
                }
            }
        }
    }
    let point = |t: f64| [cx + r * t.cos(), cy + r * t.sin()];
    // Is the arc through angle t inside the cell? An arc between two consecutive crossings
    // does not cross the cell boundary; one whose midpoint rounds onto an edge (a near-tangent
    // edge: the arc bulges past it by less than the round-off) lies on the side its radial
    // direction points to, so exactly one of the two cells takes it.
    let inside = |t: f64| {
        let (p, n) = (point(t), [t.cos(), t.sin()]);
        let above = |v: f64, lo: f64, dir: f64| v > lo || (v == lo && dir > 0.0);
        let below = |v: f64, hi: f64, dir: f64| v < hi || (v == hi && dir < 0.0);
        above(p[0], cell.x0, n[0])
            && below(p[0], cell.x1, n[0])
            && above(p[1], cell.y0, n[1])
            && below(p[1], cell.y1, n[1])
    };
    let mut arcs: Vec<(f64, f64)> = Vec::new();
    if angles.is_empty() {
        if inside(0.0) {
            arcs.push((0.0, 2.0 * PI)); // the whole circle lies in this cell
        }
    } else {
        angles.sort_by(f64::total_cmp);
        angles.dedup();
        let n = angles.len();
        for k in 0..n {
            let t0 = angles[k];
            let t1 = if k + 1 < n {
                angles[k + 1]
            } else {
                angles[0] + 2.0 * PI
            };
            if t1 > t0 && inside(0.5 * (t0 + t1)) {
                arcs.push((t0, t1));
            }
        }
    }
    for (t0, t1) in arcs {
        let pieces = ((t1 - t0) / (0.25 * PI)).ceil().max(1.0) as usize;
        for p in 0..pieces {
            let ta = t0 + (t1 - t0) * p as f64 / pieces as f64;
            let tb = t0 + (t1 - t0) * (p + 1) as f64 / pieces as f64;
            let tm = 0.5 * (ta + tb);
            // clockwise along the circle: the fluid (outside) lies to the left
            out.push(CutSegment::new(
                ij,
                point(tb),
                point(ta),
                [tm.cos(), tm.sin()],
            ));
        }
    }
}

/// Polygon edges clipped to each cell they cross (Liang-Barsky). An edge lying on a grid line
/// belongs to the cells on its fluid side only.
fn polygon_surface(p: &Polygon, grid: &UniformGrid, out: &mut Vec<CutSegment>) {
    let ccw = p.signed_area2() >= 0.0;
    for (a, b) in p.edges() {
        let n = p.edge_normal(a, b);
        // fluid on the left of a -> b
        let (a, b) = if ccw { (b, a) } else { (a, b) };
        let bb = Aabb {
            x0: a[0].min(b[0]),
            y0: a[1].min(b[1]),
            x1: a[0].max(b[0]),
            y1: a[1].max(b[1]),
        };
        if let Some(axis) = on_grid_line(a, b, grid) {
            aligned_edge(a, b, n, axis, grid, out);
            continue;
        }
        let (i0, i1, j0, j1) = grid.cells_overlapping(&bb);
        for j in j0..j1 {
            for i in i0..i1 {
                if let Some((t0, t1)) = clip_segment(a, b, &grid.cell(i, j)) {
                    out.push(CutSegment::new((i, j), lerp(a, b, t0), lerp(a, b, t1), n));
                }
            }
        }
    }
}

/// The axis (0: a line x = const, 1: y = const) when the edge lies on a grid line (to 1e-9 of
/// a cell).
fn on_grid_line(a: Point, b: Point, grid: &UniformGrid) -> Option<usize> {
    let near = |v: f64, o: f64, h: f64| {
        let s = (v - o) / h;
        (s - s.round()).abs() < 1e-9
    };
    if a[0] == b[0] && near(a[0], grid.origin[0], grid.dx) {
        Some(0)
    } else if a[1] == b[1] && near(a[1], grid.origin[1], grid.dy) {
        Some(1)
    } else {
        None
    }
}

/// An edge on a grid line belongs to the cells on its fluid side (the side `n` points to).
fn aligned_edge(
    a: Point,
    b: Point,
    n: Point,
    axis: usize,
    grid: &UniformGrid,
    out: &mut Vec<CutSegment>,
) {
    let (o, h, count) = if axis == 0 {
        (grid.origin[0], grid.dx, grid.nx)
    } else {
        (grid.origin[1], grid.dy, grid.ny)
    };
    let line = ((a[axis] - o) / h).round() as i64;
    let k = if n[axis] > 0.0 { line } else { line - 1 };
    if k < 0 || k >= count as i64 {
        return; // on the domain boundary, facing out of it
    }
    let k = k as usize;
    let other = 1 - axis;
    let (lo, hi) = (a[other].min(b[other]), a[other].max(b[other]));
    let (o2, h2, n2) = if other == 0 {
        (grid.origin[0], grid.dx, grid.nx)
    } else {
        (grid.origin[1], grid.dy, grid.ny)
    };
    let first = (((lo - o2) / h2).floor().max(0.0) as usize).min(n2);
    let last = ((((hi - o2) / h2).ceil()).max(0.0) as usize).min(n2);
    let span = b[other] - a[other];
    for m in first..last {
        let (c0, c1) = (o2 + m as f64 * h2, o2 + (m + 1) as f64 * h2);
        let (s0, s1) = (lo.max(c0), hi.min(c1));
        if s1 <= s0 {
            continue;
        }
        // keep the direction of a -> b
        let (t0, t1) = if span > 0.0 {
            ((s0 - a[other]) / span, (s1 - a[other]) / span)
        } else {
            ((s1 - a[other]) / span, (s0 - a[other]) / span)
        };
        let cell = if axis == 0 { (k, m) } else { (m, k) };
        out.push(CutSegment::new(cell, lerp(a, b, t0), lerp(a, b, t1), n));
    }
}

/// Liang-Barsky: the parameter range of `a + t (b - a)` inside the closed box, if of positive
/// length.
fn clip_segment(a: Point, b: Point, bx: &Aabb) -> Option<(f64, f64)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (pk, qk) in [
        (-d[0], a[0] - bx.x0),
        (d[0], bx.x1 - a[0]),
        (-d[1], a[1] - bx.y0),
        (d[1], bx.y1 - a[1]),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let t = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t1 > t0).then_some((t0, t1))
}

fn node_distance(solids: &Union, grid: &UniformGrid) -> Fractions {
    let (nx, ny) = (grid.nx, grid.ny);
    let phi: Vec<f64> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| solids.distance(grid.node(i, j)))
        .collect();
    let at = |i: usize, j: usize| phi[j * (nx + 1) + i];
    // Batty et al. (2007): fluid part of an edge from its end-node distances
    let edge = |pa: f64, pb: f64| {
        if pa > 0.0 && pb > 0.0 {
            1.0
        } else if pa <= 0.0 && pb <= 0.0 {
            0.0
        } else {
            snap(pa.max(pb) / (pa - pb).abs())
        }
    };
    let u_face: Vec<f64> = (0..ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| edge(at(i, j), at(i, j + 1)))
        .collect();
    let v_face: Vec<f64> = (0..=ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| edge(at(i, j), at(i + 1, j)))
        .collect();
    let area = grid.dx * grid.dy;
    let mut cell = vec![1.0; nx * ny];
    let mut surface = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let p: Vec<Point> = corners.iter().map(|&(a, b)| grid.node(a, b)).collect();
            let f: Vec<f64> = corners.iter().map(|&(a, b)| at(a, b)).collect();
            if f.iter().all(|&v| v > 0.0) {
                continue;
            }
            // walk the boundary counter-clockwise: fluid corners and sign changes
            let mut poly: Vec<Point> = Vec::new();
            let mut crossings: Vec<usize> = Vec::new(); // indices in poly of crossing points
            for k in 0..4 {
                let (fa, fb) = (f[k], f[(k + 1) % 4]);
                if fa > 0.0 {
                    poly.push(p[k]);
                }
                if (fa > 0.0) != (fb > 0.0) {
                    let t = (fa / (fa - fb)).clamp(0.0, 1.0);
                    crossings.push(poly.len());
                    poly.push(lerp(p[k], p[(k + 1) % 4], t));
                }
            }
            cell[j * nx + i] = snap(polygon_area(&poly) / area);
            // the cut segments: polygon edges between two consecutive crossings (not on the
            // cell boundary); the fluid lies to their left (the walk is counter-clockwise), so
            // the outward normal of the solid is the left normal
            let m = poly.len();
            for k in 0..m {
                let (a, b) = (poly[k], poly[(k + 1) % m]);
                if crossings.contains(&k) && crossings.contains(&((k + 1) % m)) {
                    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                    if len > 0.0 {
                        let n = [(a[1] - b[1]) / len, (b[0] - a[0]) / len];
                        let solid = solids.nearest(lerp(a, b, 0.5)).1.unwrap_or(0);
                        surface.push(CutSegment {
                            solid,
                            ..CutSegment::new((i, j), a, b, n)
                        });
                    }
                }
            }
        }
    }
    Fractions {
        grid: *grid,
        cell,
        u_face,
        v_face,
        surface,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shape::Rectangle;
    use proptest::prelude::*;

    const W: f64 = 0.4;
    const H: f64 = 0.41;

    /// The DFG cylinder (r = 0.05 at (0.2, 0.2), off the grid lines) in a [0, 0.4] x [0, 0.41]
    /// box, at `per_d` cells per diameter.
    fn cylinder(per_d: usize) -> (Union, UniformGrid, Circle) {
        let c = Circle {
            centre: [0.2, 0.2],
            radius: 0.05,
        };
        let h = 0.1 / per_d as f64;
        let nx = (W / h).round() as usize;
        let ny = (H / h).ceil() as usize;
        let grid = UniformGrid::new(nx, ny, W / nx as f64, H / ny as f64, [0.0, 0.0]);
        (Union::new(vec![Shape::Circle(c)]), grid, c)
    }

    fn order(e: &[f64]) -> Vec<f64> {
        e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
    }

    fn assert_closed(f: &Fractions, tol: f64) {
        for j in 0..f.grid.ny {
            for i in 0..f.grid.nx {
                let c = f.closure(i, j);
                assert!(
                    c[0].abs() < tol && c[1].abs() < tol,
                    "cell ({i}, {j}): {c:?}"
                );
            }
        }
    }

    #[test]
    fn circle_cell_fractions_sum_to_the_fluid_area() {
        let mut node_err = Vec::new();
        for per_d in [10, 20, 40] {
            let (u, g, c) = cylinder(per_d);
            let fluid = W * H - PI * c.radius * c.radius;
            let exact = Fractions::compute(&u, &g, FractionRule::Exact);
            let rel = (exact.fluid_area() - fluid).abs() / fluid;
            assert!(rel < 1e-13, "exact rule at {per_d}/D: {rel:e}");
            assert!(exact.cell.iter().all(|f| (0.0..=1.0).contains(f)));
            let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
            node_err.push((node.fluid_area() - fluid).abs() / fluid);
        }
        eprintln!("node-rule fluid area error {node_err:?}");
        // measured 4.65e-4, 1.10e-4, 2.64e-5 of the fluid area (2.3e-3 of pi r^2 at 20/D),
        // observed order 2.08, 2.06
        assert!(node_err[1] < 1e-3, "node rule at 20/D: {:e}", node_err[1]);
        for (e, measured) in node_err.iter().zip([4.65e-4, 1.10e-4, 2.64e-5]) {
            assert!(*e < 2.0 * measured, "{node_err:?}");
        }
        let p = order(&node_err);
        assert!(
            p.iter().all(|&p| p > 1.8),
            "observed order {p:?} ({node_err:?})"
        );
    }

    #[test]
    fn circle_face_fractions_give_the_chord_lengths() {
        let (mut node_err, mut node_max) = (Vec::new(), Vec::new());
        for per_d in [10, 20, 40] {
            let (u, g, c) = cylinder(per_d);
            // analytic wetted length of the u-faces: every line x = i dx minus its chord
            let chord = |x: f64, axis: usize| 2.0 * half_chord(c.radius, x - c.centre[axis]);
            let wetted: f64 = (0..=g.nx).map(|i| H - chord(i as f64 * g.dx, 0)).sum();
            let wetted_v: f64 = (0..=g.ny).map(|j| W - chord(j as f64 * g.dy, 1)).sum();
            let sum_u = |f: &Fractions| f.u_face.iter().sum::<f64>() * g.dy;
            let sum_v = |f: &Fractions| f.v_face.iter().sum::<f64>() * g.dx;
            let exact = Fractions::compute(&u, &g, FractionRule::Exact);
            assert!(
                (sum_u(&exact) - wetted).abs() < 1e-12,
                "{} {wetted}",
                sum_u(&exact)
            );
            assert!((sum_v(&exact) - wetted_v).abs() < 1e-12);
            let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
            let solid: f64 = (0..=g.nx).map(|i| chord(i as f64 * g.dx, 0)).sum();
            node_err.push((sum_u(&node) - wetted).abs() / solid);
            let worst = (0..node.u_face.len())
                .map(|k| (node.u_face[k] - exact.u_face[k]).abs())
                .fold(0.0, f64::max);
            node_max.push(worst);
        }
        eprintln!("node-rule u-face wetted length error {node_err:?}, worst face {node_max:?}");
        // Batty's linear rule: the total is not monotone (faces nearly tangent to the circle
        // put the linear root far off: first order there); measured 2.57e-4, 3.93e-4, 1.50e-4
        // of the total chord length
        for (e, measured) in node_err.iter().zip([2.57e-4, 3.93e-4, 1.50e-4]) {
            assert!(*e < 2.0 * measured, "{node_err:?}");
        }
        // the worst single face does not converge (measured 0.0044, 0.021, 0.013 of a face)
        assert!(node_max.iter().all(|&w| w < 0.042), "{node_max:?}");
    }

    #[test]
    fn cut_surface_length_converges_to_the_circumference_at_second_order() {
        let (mut exact_err, mut node_err) = (Vec::new(), Vec::new());
        for per_d in [10, 20, 40] {
            let (u, g, c) = cylinder(per_d);
            let l = 2.0 * PI * c.radius;
            let exact = Fractions::compute(&u, &g, FractionRule::Exact);
            exact_err.push((exact.surface_length() - l).abs() / l);
            assert_closed(&exact, 1e-15);
            // every segment's normal is the circle's normal at its midpoint
            for s in &exact.surface {
                let m = lerp(s.a, s.b, 0.5);
                let n = Shape::Circle(c).normal(m);
                assert!((n[0] - s.normal[0]).abs() + (n[1] - s.normal[1]).abs() < 1e-12);
            }
            let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
            node_err.push((node.surface_length() - l).abs() / l);
            assert_closed(&node, 1e-15);
        }
        eprintln!("surface length error: exact {exact_err:?}, node {node_err:?}");
        // measured: chords between exact crossings 2.19e-3, 4.68e-4, 1.04e-4; node rule
        // 2.44e-3, 6.11e-4, 1.53e-4
        assert!(exact_err[1] < 1e-3, "{exact_err:?}");
        for (e, measured) in exact_err.iter().zip([2.19e-3, 4.68e-4, 1.04e-4]) {
            assert!(*e < 2.0 * measured, "{exact_err:?}");
        }
        for (e, measured) in node_err.iter().zip([2.44e-3, 6.11e-4, 1.53e-4]) {
            assert!(*e < 2.0 * measured, "{node_err:?}");
        }
        for e in [&exact_err, &node_err] {
            let p = order(e);
            assert!(p.iter().all(|&p| p > 1.8), "observed order {p:?} ({e:?})");
        }
    }

    #[test]
    fn aligned_rectangle_matches_the_staircase_rule() {
        let scene = crate::Scene::parse_value(&serde_json::json!({
            "domain": {"width": 1.0, "height": 0.5},
            "solids": [{"x0": 0.3, "y0": 0.0, "x1": 0.5, "y1": 0.2}],
            "grid": {"nx": 20, "ny": 10}
        }))
        .unwrap();
        let r = Shape::Rectangle(Rectangle {
            x0: 0.3,
            y0: 0.0,
            x1: 0.5,
            y1: 0.2,
        });
        let g = UniformGrid::new(20, 10, 0.05, 0.05, [0.0, 0.0]);
        for rule in [FractionRule::Exact, FractionRule::NodeDistance] {
            let f = Fractions::compute(&Union::new(vec![r.clone()]), &g, rule);
            for j in 0..10 {
                for i in 0..20 {
                    let want = if scene.cell_is_solid(i, j) { 0.0 } else { 1.0 };
                    assert_eq!(f.cell_at(i, j), want, "{rule:?} cell ({i}, {j})");
                }
            }
            // wall faces: the rectangle's sides are solid, faces just outside are fluid
            assert_eq!(
                [f.u_at(6, 1), f.u_at(10, 1), f.u_at(5, 1), f.u_at(8, 1)],
                [0.0, 0.0, 1.0, 0.0]
            );
            assert_eq!([f.v_at(7, 4), f.v_at(7, 5)], [0.0, 1.0]);
            // the surface: left, top and right sides (the bottom lies on the domain boundary)
            assert!((f.surface_length() - 0.6).abs() < 1e-15, "{rule:?}");
            assert_closed(&f, 1e-15);
        }
    }

    #[test]
    fn polygon_fractions_are_exact() {
        // the triangle below the diagonal x + y = 1 of the unit square on a 4 x 4 grid
        let t = Shape::Polygon(Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
        });
        let g = UniformGrid::new(4, 4, 0.25, 0.25, [0.0, 0.0]);
        let f = Fractions::compute(&Union::new(vec![t]), &g, FractionRule::Exact);
        for j in 0..4 {
            for i in 0..4 {
                let want = match i + j {
                    0..=2 => 0.0,
                    3 => 0.5,
                    _ => 1.0,
                };
                assert!(
                    (f.cell_at(i, j) - want).abs() < 1e-15,
                    "({i}, {j}): {}",
                    f.cell_at(i, j)
                );
            }
        }
        assert!((f.surface_length() - 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(f.surface.len(), 4);
        assert_closed(&f, 1e-15);
        // a rotated square (a diamond) off the grid: total area exact
        let d = Shape::Polygon(Polygon {
            vertices: vec![[0.5, 0.13], [0.83, 0.46], [0.5, 0.79], [0.17, 0.46]],
        });
        let g = UniformGrid::new(7, 9, 1.0 / 7.0, 1.0 / 9.0, [0.0, 0.0]);
        let f = Fractions::compute(&Union::new(vec![d.clone()]), &g, FractionRule::Exact);
        assert!((f.fluid_area() - (1.0 - d.area())).abs() < 1e-15);
        assert!((f.surface_length() - 4.0 * 0.33 * 2f64.sqrt()).abs() < 1e-14);
        assert_closed(&f, 1e-15);
    }

    #[test]
    fn overlapping_solids_count_once() {
        // two discs of radius 0.1 with centres 0.1 apart: union area 2 pi r^2 - lens
        let r: f64 = 0.1;
        let d: f64 = 0.1;
        let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - 0.5 * d * (4.0 * r * r - d * d).sqrt();
        let u = Union::new(vec![
            Shape::Circle(Circle {
                centre: [0.45, 0.5],
                radius: r,
            }),
            Shape::Circle(Circle {
                centre: [0.55, 0.5],
                radius: r,
            }),
        ]);
        let g = UniformGrid::new(100, 100, 0.01, 0.01, [0.0, 0.0]);
        let f = Fractions::compute(&u, &g, FractionRule::Exact);
        let solid = 2.0 * PI * r * r - lens;
        // only pieces of 1/64 cell side where both circles cross are classified by their centre
        // (5-7 cells per diameter here would be coarse; this grid has 20)
        let rel = (1.0 - f.fluid_area() - solid).abs() / solid;
        // measured 8.8e-7
        assert!(rel < 1.8e-6, "{rel:e}");
        // the surface inside the other disc is dropped: 2 (2 pi - 2 acos(d / 2r)) r, to chord error
        let outer = 2.0 * r * (2.0 * PI - 2.0 * (d / (2.0 * r)).acos());
        let rel_l = (f.surface_length() - outer).abs() / outer;
        // each segment names its solid: the two outer arcs are mirror images
        let of = |k: usize| -> f64 {
            f.surface
                .iter()
                .filter(|s| s.solid == k)
                .map(|s| s.length)
                .sum()
        };
        assert!(
            (of(0) - of(1)).abs() < 1e-12 && of(0) > 0.0,
            "{} {}",
            of(0),
            of(1)
        );
        // measured 4.47e-4 (the chord error at 20 cells per D)
        assert!(rel_l < 9e-4, "{rel_l:e}");
        assert_closed(&f, 1e-14);
    }

    #[test]
    fn slivers_stay_finite() {
        // a disc around the corner (0, 0) that leaves only a sliver of the unit cell at (1, 1):
        // fluid area delta^2 (1 + O(delta)) for radius sqrt(2) - delta; 1e-12 at delta 1e-6,
        // 1e-16 at 1e-8 (below SNAP: 0)
        let g = UniformGrid::new(2, 2, 1.0, 1.0, [0.0, 0.0]);
        for delta in [1e-5, 1e-6, 1e-8] {
            let u = Union::new(vec![Shape::Circle(Circle {
                centre: [0.0, 0.0],
                radius: 2f64.sqrt() - delta,
            })]);
            for rule in [FractionRule::Exact, FractionRule::NodeDistance] {
                let f = Fractions::compute(&u, &g, rule);
                let all = f.cell.iter().chain(&f.u_face).chain(&f.v_face);
                assert!(
                    all.clone()
                        .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
                    "{rule:?}"
                );
                assert!(
                    f.surface
                        .iter()
                        .all(|s| s.length.is_finite() && s.normal[0].is_finite())
                );
                let c = f.cell_at(0, 0);
                if delta < 1e-7 {
                    assert_eq!(c, 0.0, "{rule:?} {delta}");
                } else if rule == FractionRule::Exact {
                    let rel = (c - delta * delta).abs() / (delta * delta);
                    assert!(rel < 1e-2, "{delta}: {c:e}");
                } else {
                    // linear crossings towards the nodes (1, 0), (0, 1) at d = 1 - sqrt(2)
                    assert!(
                        c > delta * delta && c < 3.0 * delta * delta,
                        "{delta}: {c:e}"
                    );
                }
            }
        }
        // a disc that reaches 1e-6 into a cell: solid sliver of ~ (4/3) sqrt(2 r) e^1.5 = 1.9e-9
        let u = Union::new(vec![Shape::Circle(Circle {
            centre: [-0.5, 0.5],
            radius: 0.5 + 1e-6,
        })]);
        let f = Fractions::compute(&u, &g, FractionRule::Exact);
        let s = 1.0 - f.cell_at(0, 0);
        let want = 4.0 / 3.0 * (2.0 * 0.5f64).sqrt() * 1e-9;
        assert!((s - want).abs() < 1e-3 * want, "{s:e} vs {want:e}");
    }

    fn star(cx: f64, cy: f64, radii: &[f64]) -> Polygon {
        let n = radii.len();
        Polygon {
            vertices: (0..n)
                .map(|k| {
                    let t = 2.0 * PI * k as f64 / n as f64;
                    [cx + radii[k] * t.cos(), cy + radii[k] * t.sin()]
                })
                .collect(),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]

        #[test]
        fn random_circles_fractions_are_in_range_and_consistent(
            cx in 0.3f64..0.7, cy in 0.3f64..0.7, r in 0.01f64..0.25, n in 5usize..30
        ) {
            let u = Union::new(vec![Shape::Circle(Circle { centre: [cx, cy], radius: r })]);
            let g = UniformGrid::new(n, n + 3, 1.0 / n as f64, 1.0 / (n + 3) as f64, [0.0, 0.0]);
            let f = Fractions::compute(&u, &g, FractionRule::Exact);
            prop_assert!(f.cell.iter().chain(&f.u_face).chain(&f.v_face).all(|v| (0.0..=1.0).contains(v)));
            prop_assert!((f.fluid_area() - (1.0 - PI * r * r)).abs() < 1e-13);
            assert_closed(&f, 1e-14);
            let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
            prop_assert!(node.cell.iter().chain(&node.u_face).all(|v| (0.0..=1.0).contains(v)));
            assert_closed(&node, 1e-14);
        }

        #[test]
        fn random_unions_are_in_range_and_closed(
            discs in proptest::collection::vec((0.2f64..0.8, 0.2f64..0.8, 0.02f64..0.2), 2..5),
            n in 5usize..25
        ) {
            let u = Union::new(discs.iter().map(|&(x, y, r)| {
                Shape::Circle(Circle { centre: [x, y], radius: r })
            }).collect());
            let g = UniformGrid::new(n, n, 1.0 / n as f64, 1.0 / n as f64, [0.0, 0.0]);
            let f = Fractions::compute(&u, &g, FractionRule::Exact);
            prop_assert!(f.cell.iter().chain(&f.u_face).chain(&f.v_face).all(|v| (0.0..=1.0).contains(v)));
            // the union is no larger than the sum of the discs and no smaller than the largest
            let solid = 1.0 - f.fluid_area();
            let sum: f64 = discs.iter().map(|d| PI * d.2 * d.2).sum();
            let big = discs.iter().map(|d| PI * d.2 * d.2).fold(0.0, f64::max);
            prop_assert!(solid <= sum + 1e-12 && solid >= big - 1e-12, "{solid} {sum} {big}");
            assert_closed(&f, 1e-13);
        }

        #[test]
        fn random_polygons_fractions_are_in_range_and_consistent(
            radii in proptest::collection::vec(0.05f64..0.3, 3..12), n in 4usize..25
        ) {
            let p = star(0.5, 0.5, &radii);
            prop_assume!(Shape::Polygon(p.clone()).validate().is_empty());
            let s = Shape::Polygon(p);
            let u = Union::new(vec![s.clone()]);
            let g = UniformGrid::new(n, n, 1.0 / n as f64, 1.0 / n as f64, [0.0, 0.0]);
            let f = Fractions::compute(&u, &g, FractionRule::Exact);
            prop_assert!(f.cell.iter().chain(&f.u_face).chain(&f.v_face).all(|v| (0.0..=1.0).contains(v)));
            prop_assert!((f.fluid_area() - (1.0 - s.area())).abs() < 1e-13);
            let perimeter: f64 = match &s {
                Shape::Polygon(p) => p.edges().map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1])).sum(),
                _ => 0.0,
            };
            prop_assert!((f.surface_length() - perimeter).abs() < 1e-12);
            assert_closed(&f, 1e-14);
        }
    }
}
