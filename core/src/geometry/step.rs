//! The backward-facing step of a scene: a property of its solids (or of a left inflow span
//! starting above the bottom). Plain data in, so geometry does not depend on the scene types
//! (the scene calls it from validation; [`crate::output::metrics::step_geometry`] is the
//! scene-level form).

/// Step face position and step height `(x_step, S)`, L: the first solid box
/// `[x0, y0, x1, y1]` touching the lower-left corner and lower than the domain `height` (its
/// right edge and top), or else a left inflow span starting at `left_inflow_from > 0` above the
/// bottom (face at x = 0, S = `from`). `None` when neither.
pub fn step_geometry(
    solids: impl IntoIterator<Item = [f64; 4]>,
    height: f64,
    left_inflow_from: Option<f64>,
) -> Option<(f64, f64)> {
    if let Some(s) = solids
        .into_iter()
        .find(|s| s[0] <= 0.0 && s[1] <= 0.0 && s[3] < height)
    {
        return Some((s[2], s[3]));
    }
    match left_inflow_from {
        Some(f) if f > 0.0 => Some((0.0, f)),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::step_geometry;

    #[test]
    fn a_corner_solid_or_a_raised_inflow_is_a_step() {
        let corner = [0.0, 0.0, 1.5, 0.5];
        let floating = [2.0, 0.2, 3.0, 0.4];
        assert_eq!(
            step_geometry([floating, corner], 1.0, None),
            Some((1.5, 0.5))
        );
        // a full-height block is a wall, not a step; then the inflow span decides
        assert_eq!(
            step_geometry([[0.0, 0.0, 1.0, 1.0]], 1.0, Some(0.25)),
            Some((0.0, 0.25))
        );
        assert_eq!(step_geometry([floating], 1.0, Some(0.0)), None);
    }
}
