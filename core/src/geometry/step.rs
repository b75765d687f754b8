//! The backward-facing step of a scene: a property of its solids (or of a left inflow span
//! starting above the bottom).

use crate::scene::{Boundary, Scene};

/// Step face position and step height: a solid touching the lower-left corner (its right edge
/// and top), or a left inflow span starting above the bottom (face at x = 0, S = `from`).
pub fn step_geometry(scene: &Scene) -> Option<(f64, f64)> {
    if let Some(s) = scene
        .solids
        .iter()
        .find(|s| s.x0 <= 0.0 && s.y0 <= 0.0 && s.y1 < scene.domain.height)
    {
        return Some((s.x1, s.y1));
    }
    match &scene.boundaries.left {
        Boundary::Inflow { from: Some(f), .. } if *f > 0.0 => Some((0.0, *f)),
        _ => None,
    }
}

