//! The domain box and the solid rectangles blocked out of it.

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

/// An axis-aligned solid rectangle `[x0, x1] x [y0, y1]` (L).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Solid {
    /// Left edge, L.
    pub x0: f64,
    /// Bottom edge, L.
    pub y0: f64,
    /// Right edge, L.
    pub x1: f64,
    /// Top edge, L.
    pub y1: f64,
}
