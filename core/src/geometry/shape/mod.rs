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

#[cfg(test)]
mod tests;
mod union;
mod validate;

pub use union::{Union, check_inside_domain, check_leaves_fluid};
pub use validate::prefixed;
#[allow(unused_imports)]
use validate::*;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::fraction::UniformGrid;
use crate::input_error::SceneError;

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
