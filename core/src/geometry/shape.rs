//! Solids as signed distance functions: rectangle, circle, simple polygon, and their union.
//!
//! Convention: the signed distance `d(p)` (L) is negative inside the solid, zero on its surface
//! and positive in the fluid; its gradient is the unit outward normal (pointing from the solid
//! into the fluid). The distances are exact (the Euclidean distance to the surface, with sign).
//!
//! JSON forms (the names the rest of the project relies on, issue 14):
//! - `{"x0": 0.2, "y0": 0.0, "x1": 0.4, "y1": 0.1}` (today's rectangle), also with
//!   `"shape": "rectangle"`;
//! - `{"shape": "circle", "centre": [x, y], "radius": r}`;
//! - `{"shape": "polygon", "vertices": [[x, y], ...]}` (closed implicitly, simple).
//!
//! Validation returns every problem, each with a JSON pointer relative to the solid
//! (`/radius`, `/vertices/3`); the scene prefixes it with `/solids/{k}`
//! ([`prefixed`]). Domain-level checks take the domain box and the grid.
//!
//! Owns: shapes, their distances, normals and validation. Must not depend on the grid, the
//! particles or the solver (the grid layout it checks against is [`UniformGrid`]).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::fraction::UniformGrid;
use crate::scene::SceneError;

/// A point or vector `[x, y]` (L).
pub type Point = [f64; 2];

/// An axis-aligned rectangle `[x0, x1] x [y0, y1]` (L).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Rectangle {
    /// Left edge, L.
    pub x0: f64,
    /// Bottom edge, L.
    pub y0: f64,
    /// Right edge, L (> x0).
    pub x1: f64,
    /// Top edge, L (> y0).
    pub y1: f64,
}

/// A disc of `radius` (L, > 0) around `centre` (L).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Circle {
    /// Centre `[x, y]`, L.
    pub centre: Point,
    /// Radius, L (> 0).
    pub radius: f64,
}

/// A simple polygon (closed implicitly: the last vertex joins the first), either orientation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Polygon {
    /// Vertices `[[x, y], ...]`, L (at least 3, no self-intersection, non-zero area).
    pub vertices: Vec<Point>,
}

/// One solid body.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ShapeRepr", into = "ShapeRepr")]
pub enum Shape {
    /// Axis-aligned rectangle (today's `x0, y0, x1, y1` solid).
    Rectangle(Rectangle),
    /// Disc.
    Circle(Circle),
    /// Simple polygon.
    Polygon(Polygon),
}

/// The `shape` key of a solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// `x0, y0, x1, y1` (the default when `shape` is absent).
    Rectangle,
    /// `centre, radius`.
    Circle,
    /// `vertices`.
    Polygon,
}

/// The wire form of a [`Shape`]: every key of every kind, checked against `shape` on
/// conversion so that a key of another kind is refused by name.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct ShapeRepr {
    /// Kind of solid. Default: `rectangle`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shape: Option<ShapeKind>,
    /// Rectangle left edge, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x0: Option<f64>,
    /// Rectangle bottom edge, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y0: Option<f64>,
    /// Rectangle right edge, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x1: Option<f64>,
    /// Rectangle top edge, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub y1: Option<f64>,
    /// Circle centre `[x, y]`, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "utoipa", schema(value_type = Option<[f64; 2]>))]
    pub centre: Option<Point>,
    /// Circle radius, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    /// Polygon vertices, L.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[cfg_attr(feature = "utoipa", schema(value_type = Option<Vec<Vec<f64>>>))]
    pub vertices: Option<Vec<Point>>,
}

impl TryFrom<ShapeRepr> for Shape {
    type Error = String;

    fn try_from(r: ShapeRepr) -> Result<Shape, String> {
        let kind = r.shape.unwrap_or(ShapeKind::Rectangle);
        let name = match kind {
            ShapeKind::Rectangle => "rectangle",
            ShapeKind::Circle => "circle",
            ShapeKind::Polygon => "polygon",
        };
        let present = [
            ("x0", r.x0.is_some()),
            ("y0", r.y0.is_some()),
            ("x1", r.x1.is_some()),
            ("y1", r.y1.is_some()),
            ("centre", r.centre.is_some()),
            ("radius", r.radius.is_some()),
            ("vertices", r.vertices.is_some()),
        ];
        let wanted: &[&str] = match kind {
            ShapeKind::Rectangle => &["x0", "y0", "x1", "y1"],
            ShapeKind::Circle => &["centre", "radius"],
            ShapeKind::Polygon => &["vertices"],
        };
        let foreign: Vec<&str> = present
            .iter()
            .filter(|(k, p)| *p && !wanted.contains(k))
            .map(|(k, _)| *k)
            .collect();
        if !foreign.is_empty() {
            return Err(format!(
                "`{}` is not a field of a {name} (its fields: `{}`)",
                foreign.join("`, `"),
                wanted.join("`, `")
            ));
        }
        let missing: Vec<&str> = present
            .iter()
            .filter(|(k, p)| !*p && wanted.contains(k))
            .map(|(k, _)| *k)
            .collect();
        if !missing.is_empty() {
            return Err(format!(
                "a {name} needs `{}` (missing `{}`)",
                wanted.join("`, `"),
                missing.join("`, `")
            ));
        }
        Ok(match kind {
            ShapeKind::Rectangle => Shape::Rectangle(Rectangle {
                x0: r.x0.unwrap_or_default(),
                y0: r.y0.unwrap_or_default(),
                x1: r.x1.unwrap_or_default(),
                y1: r.y1.unwrap_or_default(),
            }),
            ShapeKind::Circle => Shape::Circle(Circle {
                centre: r.centre.unwrap_or_default(),
                radius: r.radius.unwrap_or_default(),
            }),
            ShapeKind::Polygon => Shape::Polygon(Polygon {
                vertices: r.vertices.unwrap_or_default(),
            }),
        })
    }
}

impl From<Shape> for ShapeRepr {
    /// Rectangles serialise without a `shape` key (as scenes wrote them before issue 14).
    fn from(s: Shape) -> ShapeRepr {
        match s {
            Shape::Rectangle(r) => ShapeRepr {
                x0: Some(r.x0),
                y0: Some(r.y0),
                x1: Some(r.x1),
                y1: Some(r.y1),
                ..ShapeRepr::default()
            },
            Shape::Circle(c) => ShapeRepr {
                shape: Some(ShapeKind::Circle),
                centre: Some(c.centre),
                radius: Some(c.radius),
                ..ShapeRepr::default()
            },
            Shape::Polygon(p) => ShapeRepr {
                shape: Some(ShapeKind::Polygon),
                vertices: Some(p.vertices),
                ..ShapeRepr::default()
            },
        }
    }
}

/// An axis-aligned box `[x0, x1] x [y0, y1]` (L): the domain, a cell, a bounding box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Left, L.
    pub x0: f64,
    /// Bottom, L.
    pub y0: f64,
    /// Right, L.
    pub x1: f64,
    /// Top, L.
    pub y1: f64,
}

impl Aabb {
    /// True when the two closed boxes share more than a boundary (positive-area overlap).
    pub fn overlaps(&self, o: &Aabb) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }

    /// Area, L^2.
    pub fn area(&self) -> f64 {
        (self.x1 - self.x0) * (self.y1 - self.y0)
    }
}

fn sub(a: Point, b: Point) -> Point {
    [a[0] - b[0], a[1] - b[1]]
}

fn dot(a: Point, b: Point) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// z-component of the cross product `a x b`.
pub(crate) fn cross(a: Point, b: Point) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn norm(a: Point) -> f64 {
    a[0].hypot(a[1])
}

/// The closest point to `p` on segment `[a, b]` and the squared distance to it.
fn closest_on_segment(p: Point, a: Point, b: Point) -> (Point, f64) {
    let ab = sub(b, a);
    let len2 = dot(ab, ab);
    let t = if len2 > 0.0 {
        (dot(sub(p, a), ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let q = [a[0] + t * ab[0], a[1] + t * ab[1]];
    let d = sub(p, q);
    (q, dot(d, d))
}

impl Polygon {
    /// Twice the signed area (positive when counter-clockwise), L^2 (shoelace formula).
    pub fn signed_area2(&self) -> f64 {
        let n = self.vertices.len();
        (0..n)
            .map(|k| cross(self.vertices[k], self.vertices[(k + 1) % n]))
            .sum()
    }

    /// The edges `(a, b)` in vertex order (the last joins the first).
    pub fn edges(&self) -> impl Iterator<Item = (Point, Point)> + '_ {
        let n = self.vertices.len();
        (0..n).map(move |k| (self.vertices[k], self.vertices[(k + 1) % n]))
    }

    /// Unit outward normal of edge `(a, b)` (the right of a -> b for a counter-clockwise polygon).
    pub fn edge_normal(&self, a: Point, b: Point) -> Point {
        let e = sub(b, a);
        let l = norm(e).max(f64::MIN_POSITIVE);
        let s = if self.signed_area2() >= 0.0 {
            1.0
        } else {
            -1.0
        };
        [s * e[1] / l, -s * e[0] / l]
    }

    /// True when `p` lies strictly inside (crossing-number rule; points on an edge count as
    /// outside, so the solid is open and its surface is fluid, as in the staircase rule).
    pub fn contains(&self, p: Point) -> bool {
        self.crossing_inside(p) && self.boundary_distance(p).0 > 0.0
    }

    /// Crossing-number test (odd number of edge crossings of the ray to +x); undecided on
    /// the boundary.
    fn crossing_inside(&self, p: Point) -> bool {
        let mut inside = false;
        for (a, b) in self.edges() {
            if (a[1] > p[1]) != (b[1] > p[1]) {
                let x = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
                if p[0] < x {
                    inside = !inside;
                }
            }
        }
        inside
    }

    /// Distance from `p` to the polygon's boundary and the closest boundary point.
    fn boundary_distance(&self, p: Point) -> (f64, Point) {
        let mut best = (f64::INFINITY, p);
        for (a, b) in self.edges() {
            let (q, d2) = closest_on_segment(p, a, b);
            if d2 < best.0 {
                best = (d2, q);
            }
        }
        (best.0.sqrt(), best.1)
    }
}

impl Rectangle {
    /// The rectangle as a counter-clockwise polygon.
    pub fn to_polygon(&self) -> Polygon {
        Polygon {
            vertices: vec![
                [self.x0, self.y0],
                [self.x1, self.y0],
                [self.x1, self.y1],
                [self.x0, self.y1],
            ],
        }
    }
}

impl Shape {
    /// Signed distance `d(p)` (L): negative inside, positive in the fluid, exact.
    pub fn distance(&self, p: Point) -> f64 {
        match self {
            Shape::Rectangle(r) => {
                let c = [(r.x0 + r.x1) * 0.5, (r.y0 + r.y1) * 0.5];
                let q = [
                    (p[0] - c[0]).abs() - (r.x1 - r.x0) * 0.5,
                    (p[1] - c[1]).abs() - (r.y1 - r.y0) * 0.5,
                ];
                let outside = norm([q[0].max(0.0), q[1].max(0.0)]);
                outside + q[0].max(q[1]).min(0.0)
            }
            Shape::Circle(c) => norm(sub(p, c.centre)) - c.radius,
            Shape::Polygon(poly) => {
                let (d, _) = poly.boundary_distance(p);
                if d > 0.0 && poly.crossing_inside(p) {
                    -d
                } else {
                    d
                }
            }
        }
    }

    /// Unit outward normal `grad d(p)` (dimensionless). Where the gradient is undefined (the
    /// centre of a circle, the medial axis), one of the one-sided gradients is returned.
    pub fn normal(&self, p: Point) -> Point {
        match self {
            Shape::Rectangle(r) => {
                let c = [(r.x0 + r.x1) * 0.5, (r.y0 + r.y1) * 0.5];
                let s = [
                    if p[0] >= c[0] { 1.0 } else { -1.0 },
                    if p[1] >= c[1] { 1.0 } else { -1.0 },
                ];
                let q = [
                    (p[0] - c[0]).abs() - (r.x1 - r.x0) * 0.5,
                    (p[1] - c[1]).abs() - (r.y1 - r.y0) * 0.5,
                ];
                if q[0] > 0.0 || q[1] > 0.0 {
                    let m = [q[0].max(0.0), q[1].max(0.0)];
                    let l = norm(m);
                    [s[0] * m[0] / l, s[1] * m[1] / l]
                } else if q[0] >= q[1] {
                    [s[0], 0.0]
                } else {
                    [0.0, s[1]]
                }
            }
            Shape::Circle(c) => {
                let v = sub(p, c.centre);
                let l = norm(v);
                if l > 0.0 {
                    [v[0] / l, v[1] / l]
                } else {
                    [1.0, 0.0]
                }
            }
            Shape::Polygon(poly) => {
                let (d, q) = poly.boundary_distance(p);
                if d > 0.0 {
                    let s = if poly.crossing_inside(p) { -1.0 } else { 1.0 };
                    [s * (p[0] - q[0]) / d, s * (p[1] - q[1]) / d]
                } else {
                    // on the surface: the normal of the nearest edge
                    let mut best = (f64::INFINITY, [1.0, 0.0]);
                    for (a, b) in poly.edges() {
                        let (_, d2) = closest_on_segment(p, a, b);
                        if d2 < best.0 {
                            best = (d2, poly.edge_normal(a, b));
                        }
                    }
                    best.1
                }
            }
        }
    }

    /// The bounding box of the solid.
    pub fn bounds(&self) -> Aabb {
        match self {
            Shape::Rectangle(r) => Aabb {
                x0: r.x0,
                y0: r.y0,
                x1: r.x1,
                y1: r.y1,
            },
            Shape::Circle(c) => Aabb {
                x0: c.centre[0] - c.radius,
                y0: c.centre[1] - c.radius,
                x1: c.centre[0] + c.radius,
                y1: c.centre[1] + c.radius,
            },
            Shape::Polygon(p) => p.vertices.iter().fold(
                Aabb {
                    x0: f64::INFINITY,
                    y0: f64::INFINITY,
                    x1: f64::NEG_INFINITY,
                    y1: f64::NEG_INFINITY,
                },
                |b, v| Aabb {
                    x0: b.x0.min(v[0]),
                    y0: b.y0.min(v[1]),
                    x1: b.x1.max(v[0]),
                    y1: b.y1.max(v[1]),
                },
            ),
        }
    }

    /// Area of the solid, L^2.
    pub fn area(&self) -> f64 {
        match self {
            Shape::Rectangle(r) => (r.x1 - r.x0) * (r.y1 - r.y0),
            Shape::Circle(c) => std::f64::consts::PI * c.radius * c.radius,
            Shape::Polygon(p) => 0.5 * p.signed_area2().abs(),
        }
    }

    /// Every problem of the shape on its own, with pointers relative to the solid (`/radius`,
    /// `/vertices/3`, `/x1`). Empty when the shape is valid.
    pub fn validate(&self) -> Vec<SceneError> {
        let mut e = Vec::new();
        match self {
            Shape::Rectangle(r) => {
                for (k, v) in [("x0", r.x0), ("y0", r.y0), ("x1", r.x1), ("y1", r.y1)] {
                    if !v.is_finite() {
                        e.push(error(format!("/{k}"), "must be a finite number", v));
                    }
                }
                if r.x0.is_finite() && r.x1.is_finite() && r.x0 >= r.x1 {
                    e.push(error("/x1", "must be greater than x0", r.x1));
                }
                if r.y0.is_finite() && r.y1.is_finite() && r.y0 >= r.y1 {
                    e.push(error("/y1", "must be greater than y0", r.y1));
                }
            }
            Shape::Circle(c) => {
                for (k, v) in c.centre.iter().enumerate() {
                    if !v.is_finite() {
                        e.push(error(format!("/centre/{k}"), "must be a finite number", v));
                    }
                }
                if !(c.radius.is_finite() && c.radius > 0.0) {
                    e.push(error(
                        "/radius",
                        "must be a finite number greater than 0",
                        c.radius,
                    ));
                }
            }
            Shape::Polygon(p) => validate_polygon(p, &mut e),
        }
        e
    }
}

fn validate_polygon(p: &Polygon, e: &mut Vec<SceneError>) {
    let v = &p.vertices;
    let n = v.len();
    if n < 3 {
        e.push(error(
            "/vertices",
            format!("a polygon needs at least 3 vertices (got {n})"),
            v,
        ));
        return;
    }
    let mut finite = true;
    for (k, q) in v.iter().enumerate() {
        if !(q[0].is_finite() && q[1].is_finite()) {
            finite = false;
            e.push(error(
                format!("/vertices/{k}"),
                "coordinates must be finite numbers",
                q,
            ));
        }
    }
    if !finite {
        return;
    }
    let mut degenerate = false;
    for k in 0..n {
        let next = (k + 1) % n;
        if v[k] == v[next] {
            degenerate = true;
            e.push(error(
                format!("/vertices/{next}"),
                format!("vertex {next} repeats vertex {k}: a zero-length edge"),
                v[next],
            ));
        }
    }
    if degenerate {
        return;
    }
    // zero area: every vertex on one line (the fan of triangles from vertex 0 has no area)
    let b = Shape::Polygon(p.clone()).bounds();
    let scale = (b.x1 - b.x0).max(b.y1 - b.y0);
    let fan: f64 = (1..n - 1)
        .map(|k| cross(sub(v[k], v[0]), sub(v[k + 1], v[0])).abs())
        .sum();
    if fan <= 1e-12 * scale * scale {
        e.push(error(
            "/vertices",
            "the polygon has zero area (its vertices are collinear)",
            v,
        ));
        return;
    }
    // O(n^2) test of every pair of edges: non-adjacent edges must not touch, adjacent edges
    // must not fold back onto each other.
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let (c, d) = (v[j], v[(j + 1) % n]);
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let bad = if adjacent {
                // shared vertex s; the others must not lie on a common ray from s
                let (s, x, y) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (ex, ey) = (sub(x, s), sub(y, s));
                cross(ex, ey) == 0.0 && dot(ex, ey) > 0.0
            } else {
                segments_touch(a, b, c, d)
            };
            if bad {
                e.push(error(
                    format!("/vertices/{i}"),
                    format!(
                        "the polygon intersects itself: edge {i} (vertices {i}-{}) meets edge \
                         {j} (vertices {j}-{})",
                        (i + 1) % n,
                        (j + 1) % n
                    ),
                    serde_json::json!([[i, (i + 1) % n], [j, (j + 1) % n]]),
                ));
            }
        }
    }
}

/// True when the closed segments `[a, b]` and `[c, d]` share a point.
fn segments_touch(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o = |p: Point, q: Point, r: Point| cross(sub(q, p), sub(r, p));
    let on = |p: Point, q: Point, r: Point| {
        r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

fn error(
    pointer: impl Into<String>,
    message: impl Into<String>,
    value: impl Serialize,
) -> SceneError {
    SceneError {
        pointer: pointer.into(),
        message: message.into(),
        value: serde_json::to_value(value).unwrap_or(Value::Null),
    }
}

/// The errors with `prefix` (e.g. `/solids/2`) put in front of their pointers.
pub fn prefixed(prefix: &str, errors: Vec<SceneError>) -> Vec<SceneError> {
    errors
        .into_iter()
        .map(|mut e| {
            e.pointer = format!("{prefix}{}", e.pointer);
            e
        })
        .collect()
}

/// Several solids: the fluid is what lies outside all of them.
///
/// `d(p) = min_k d_k(p)`: exact outside the solids and on their surfaces; inside a region
/// where two solids overlap it is the distance to the nearer surface of either, a lower bound
/// of the true depth (only the sign is used there).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Union {
    /// The solids, in scene order.
    pub shapes: Vec<Shape>,
}

impl Union {
    /// The union of `shapes`.
    pub fn new(shapes: Vec<Shape>) -> Union {
        Union { shapes }
    }

    /// Signed distance (L) and the index of the solid that attains the minimum; `None` without
    /// solids (all fluid: `+inf`).
    pub fn nearest(&self, p: Point) -> (f64, Option<usize>) {
        self.shapes
            .iter()
            .enumerate()
            .fold((f64::INFINITY, None), |best, (k, s)| {
                let d = s.distance(p);
                if d < best.0 { (d, Some(k)) } else { best }
            })
    }

    /// Signed distance `min_k d_k(p)`, L (`+inf` without solids).
    pub fn distance(&self, p: Point) -> f64 {
        self.nearest(p).0
    }

    /// Unit outward normal of the nearest solid at `p` (`[0, 0]` without solids).
    pub fn normal(&self, p: Point) -> Point {
        match self.nearest(p).1 {
            Some(k) => self.shapes[k].normal(p),
            None => [0.0, 0.0],
        }
    }

    /// The closest surface point `p - d(p) n(p)` (exact outside the solids), L.
    pub fn project(&self, p: Point) -> Point {
        let (d, k) = self.nearest(p);
        match k {
            Some(k) => {
                let n = self.shapes[k].normal(p);
                [p[0] - d * n[0], p[1] - d * n[1]]
            }
            None => p,
        }
    }

    /// Every problem of every solid, pointers `/solids/{k}/...`.
    pub fn validate(&self) -> Vec<SceneError> {
        self.shapes
            .iter()
            .enumerate()
            .flat_map(|(k, s)| prefixed(&format!("/solids/{k}"), s.validate()))
            .collect()
    }
}

/// Solids that do not lie within the closed domain box (the rule rectangles have always had),
/// pointer `/solids/{k}`. Call on shapes that passed [`Shape::validate`].
pub fn check_inside_domain(solids: &Union, domain: &Aabb) -> Vec<SceneError> {
    solids
        .shapes
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            let b = s.bounds();
            !(b.x0 >= domain.x0 && b.y0 >= domain.y0 && b.x1 <= domain.x1 && b.y1 <= domain.y1)
        })
        .map(|(k, s)| {
            error(
                format!("/solids/{k}"),
                format!(
                    "the solid must lie inside the domain [{}, {}] x [{}, {}]",
                    domain.x0, domain.x1, domain.y0, domain.y1
                ),
                s,
            )
        })
        .collect()
}

/// An error at `/solids` when no cell centre of `grid` lies in the fluid (`d >= 0`: today's
/// staircase rule, where a centre on a surface is fluid). A cell whose centre is in fluid has
/// a positive fluid fraction, so this also leaves fluid for the cut-cell method.
pub fn check_leaves_fluid(solids: &Union, grid: &UniformGrid) -> Option<SceneError> {
    if solids.shapes.is_empty() {
        return None;
    }
    let any_fluid = (0..grid.ny)
        .flat_map(|j| (0..grid.nx).map(move |i| (i, j)))
        .any(|(i, j)| solids.distance(grid.cell_centre(i, j)) >= 0.0);
    (!any_fluid).then(|| {
        error(
            "/solids",
            "the solids cover every cell: no fluid left",
            &solids.shapes,
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn parse(v: Value) -> Result<Shape, String> {
        serde_path_to_error::deserialize::<_, Shape>(v).map_err(|e| e.inner().to_string())
    }

    #[test]
    fn all_three_json_forms_deserialize_and_round_trip() {
        let plain = parse(json!({"x0": 0.1, "y0": 0.0, "x1": 0.4, "y1": 0.2})).unwrap();
        let tagged =
            parse(json!({"shape": "rectangle", "x0": 0.1, "y0": 0.0, "x1": 0.4, "y1": 0.2}))
                .unwrap();
        assert_eq!(plain, tagged);
        assert_eq!(
            serde_json::to_value(&plain).unwrap(),
            json!({"x0": 0.1, "y0": 0.0, "x1": 0.4, "y1": 0.2}),
            "rectangles serialise as before issue 14"
        );
        let c = parse(json!({"shape": "circle", "centre": [0.2, 0.2], "radius": 0.05})).unwrap();
        assert_eq!(
            c,
            Shape::Circle(Circle {
                centre: [0.2, 0.2],
                radius: 0.05
            })
        );
        let p = parse(json!({"shape": "polygon", "vertices": [[0, 0], [1, 0], [0, 1]]})).unwrap();
        assert_eq!(parse(serde_json::to_value(&p).unwrap()).unwrap(), p);
        assert_eq!(parse(serde_json::to_value(&c).unwrap()).unwrap(), c);
    }

    #[test]
    fn bad_json_names_the_field() {
        let e =
            parse(json!({"shape": "circle", "centre": [0, 0], "radius": 1, "x0": 0})).unwrap_err();
        assert!(e.contains("`x0` is not a field of a circle"), "{e}");
        let e = parse(json!({"shape": "circle", "centre": [0, 0]})).unwrap_err();
        assert!(e.contains("missing `radius`"), "{e}");
        let e = parse(json!({"shape": "circle", "centre": [0, 0], "radus": 1})).unwrap_err();
        assert!(e.contains("unknown field `radus`"), "{e}");
        let e = parse(json!({"shape": "ellipse"})).unwrap_err();
        assert!(e.contains("unknown variant `ellipse`"), "{e}");
        let e = parse(json!({"x0": 0, "y0": 0, "x1": 1})).unwrap_err();
        assert!(e.contains("missing `y1`"), "{e}");
    }

    fn pointers(e: &[SceneError]) -> Vec<&str> {
        e.iter().map(|e| e.pointer.as_str()).collect()
    }

    #[test]
    fn validation_reports_every_error_with_its_pointer() {
        let c = Shape::Circle(Circle {
            centre: [f64::NAN, 0.0],
            radius: 0.0,
        });
        assert_eq!(pointers(&c.validate()), ["/centre/0", "/radius"]);
        let few = Shape::Polygon(Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 0.0]],
        });
        assert_eq!(pointers(&few.validate()), ["/vertices"]);
        let inf = Shape::Polygon(Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [f64::INFINITY, 1.0]],
        });
        assert_eq!(pointers(&inf.validate()), ["/vertices/3"]);
        let flat = Shape::Polygon(Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]],
        });
        assert_eq!(pointers(&flat.validate()), ["/vertices"]);
        assert!(flat.validate()[0].message.contains("zero area"));
        // a bow tie: edges 0 (0-1) and 2 (2-3) cross
        let bow = Shape::Polygon(Polygon {
            vertices: vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
        });
        let e = bow.validate();
        assert_eq!(pointers(&e), ["/vertices/0"]);
        assert_eq!(e[0].value, json!([[0, 1], [2, 3]]));
        let rect = Shape::Rectangle(Rectangle {
            x0: 1.0,
            y0: 0.0,
            x1: 0.5,
            y1: f64::NAN,
        });
        assert_eq!(pointers(&rect.validate()), ["/y1", "/x1"]);
        let u = Union::new(vec![c, bow]);
        assert_eq!(
            pointers(&u.validate()),
            [
                "/solids/0/centre/0",
                "/solids/0/radius",
                "/solids/1/vertices/0"
            ]
        );
        let ok = Shape::Polygon(Polygon {
            vertices: vec![[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.5], [0.0, 2.0]],
        });
        assert!(ok.validate().is_empty(), "{:?}", ok.validate());
    }

    #[test]
    fn domain_checks() {
        let domain = Aabb {
            x0: 0.0,
            y0: 0.0,
            x1: 2.2,
            y1: 0.41,
        };
        let cyl = Shape::Circle(Circle {
            centre: [0.2, 0.2],
            radius: 0.05,
        });
        let out = Shape::Circle(Circle {
            centre: [0.2, 0.39],
            radius: 0.05,
        });
        let u = Union::new(vec![cyl.clone(), out]);
        assert_eq!(pointers(&check_inside_domain(&u, &domain)), ["/solids/1"]);
        let grid = UniformGrid::new(22, 4, 0.1, 0.1025, [0.0, 0.0]);
        assert!(check_leaves_fluid(&Union::new(vec![cyl]), &grid).is_none());
        let all = Shape::Rectangle(Rectangle {
            x0: 0.0,
            y0: 0.0,
            x1: 2.2,
            y1: 0.41,
        });
        let e = check_leaves_fluid(&Union::new(vec![all]), &grid).unwrap();
        assert_eq!(e.pointer, "/solids");
    }

    #[test]
    fn distances_and_normals_are_exact() {
        let c = Shape::Circle(Circle {
            centre: [1.0, 2.0],
            radius: 0.5,
        });
        assert_eq!(c.distance([1.0, 3.0]), 0.5);
        assert_eq!(c.distance([1.0, 2.0]), -0.5);
        assert_eq!(c.normal([1.0, 1.0]), [0.0, -1.0]);
        let r = Shape::Rectangle(Rectangle {
            x0: 0.0,
            y0: 0.0,
            x1: 2.0,
            y1: 1.0,
        });
        assert_eq!(r.distance([3.0, 2.0]), 2f64.sqrt());
        assert_eq!(r.distance([1.0, 0.25]), -0.25);
        assert_eq!(r.normal([1.0, 0.25]), [0.0, -1.0]);
        assert_eq!(r.normal([2.5, 0.5]), [1.0, 0.0]);
        let p = Shape::Polygon(r_poly());
        for q in [
            [3.0, 2.0],
            [1.0, 0.25],
            [0.3, 0.9],
            [-1.0, 0.5],
            [1.9, -0.4],
        ] {
            assert!((p.distance(q) - r.distance(q)).abs() < 1e-15, "{q:?}");
            let (a, b) = (p.normal(q), r.normal(q));
            assert!((a[0] - b[0]).abs() + (a[1] - b[1]).abs() < 1e-15, "{q:?}");
        }
        // clockwise orientation gives the same solid
        let mut cw = r_poly();
        cw.vertices.reverse();
        let cw = Shape::Polygon(cw);
        assert_eq!(cw.distance([1.0, 0.25]), -0.25);
        assert_eq!(cw.normal([1.0, 0.0]), [0.0, -1.0]);
        // union: min of the distances, normal of the nearer solid
        let u = Union::new(vec![c, r]);
        assert_eq!(u.distance([1.0, 1.25]), 0.25);
        assert_eq!(u.nearest([1.0, 1.7]).1, Some(0));
        let q = u.project([1.0, 2.9]);
        assert!((q[0] - 1.0).abs() < 1e-15 && (q[1] - 2.5).abs() < 1e-15);
    }

    fn r_poly() -> Polygon {
        Rectangle {
            x0: 0.0,
            y0: 0.0,
            x1: 2.0,
            y1: 1.0,
        }
        .to_polygon()
    }
}
