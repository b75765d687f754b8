//! The domain box and the solids blocked out of it.

use crate::geometry::shape::{Rectangle, Shape, ShapeRepr};
use serde::{Deserialize, Serialize};

/// The domain box `[0, width] x [0, height]` (L).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Width, L. Default: 1.
    pub width: f64,
    /// Height, L. Default: 1.
    pub height: f64,
}

impl Default for Domain {
    fn default() -> Self {
        Domain {
            width: 1.0,
            height: 1.0,
        }
    }
}

/// One solid body of the scene: a [`Shape`] (rectangle, circle or polygon; JSON forms in
/// [`crate::geometry::shape`]), with its bounding box kept beside it.
///
/// The rectangle's JSON form is unchanged (`{"x0", "y0", "x1", "y1"}`, with or without
/// `"shape": "rectangle"`); `x0, y0, x1, y1` are the rectangle itself for a rectangle and
/// the bounding box of any other shape (readers that draw rectangles see the box: use
/// [`Solid::shape`] for the true outline).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "ShapeRepr", into = "ShapeRepr")]
pub struct Solid {
    /// The shape (signed distance, normal, validation).
    pub shape: Shape,
    /// Left edge of the bounding box, L.
    pub x0: f64,
    /// Bottom edge of the bounding box, L.
    pub y0: f64,
    /// Right edge of the bounding box, L.
    pub x1: f64,
    /// Top edge of the bounding box, L.
    pub y1: f64,
}

impl Solid {
    /// A solid of `shape` (its bounding box filled in).
    pub fn new(shape: Shape) -> Solid {
        let b = shape.bounds();
        Solid {
            shape,
            x0: b.x0,
            y0: b.y0,
            x1: b.x1,
            y1: b.y1,
        }
    }

    /// The axis-aligned rectangle `[x0, x1] x [y0, y1]` (L).
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Solid {
        Solid::new(Shape::Rectangle(Rectangle { x0, y0, x1, y1 }))
    }

    /// `[x0, y0, x1, y1]` when the solid is a rectangle (None for other shapes).
    pub fn as_rectangle(&self) -> Option<[f64; 4]> {
        match &self.shape {
            Shape::Rectangle(r) => Some([r.x0, r.y0, r.x1, r.y1]),
            _ => None,
        }
    }

    /// The staircase rule: true when `p` lies strictly inside the solid (signed distance
    /// `d(p) < 0`; a point on the surface is fluid). For rectangles this is the comparison
    /// `x0 < x < x1 && y0 < y < y1` itself (bit for bit the rule before issue 14).
    pub fn contains(&self, p: [f64; 2]) -> bool {
        match &self.shape {
            Shape::Rectangle(r) => p[0] > r.x0 && p[0] < r.x1 && p[1] > r.y0 && p[1] < r.y1,
            Shape::Circle(_) => self.shape.distance(p) < 0.0,
            Shape::Polygon(poly) => poly.contains(p),
        }
    }
}

impl TryFrom<ShapeRepr> for Solid {
    type Error = String;

    fn try_from(r: ShapeRepr) -> Result<Solid, String> {
        Shape::try_from(r).map(Solid::new)
    }
}

impl From<Solid> for ShapeRepr {
    fn from(s: Solid) -> ShapeRepr {
        ShapeRepr::from(s.shape)
    }
}

/// How solids enter the numerics (`solids_method`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum SolidsMethod {
    /// Whole cells: a cell is solid when its centre lies inside a solid ([`Solid::contains`]).
    #[default]
    Staircase,
    /// Cut cells (`docs/design/cut-cells.md`): exact face fluid fractions in the projection,
    /// the quadratic no-slip wall in the implicit viscous step (gate rule
    /// `cut_cells_schemes`).
    Cut,
}
