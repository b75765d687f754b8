//! Colour maps of the heat maps: a viridis-like sequential map for non-negative quantities and
//! ColorBrewer RdBu for signed ones, as piecewise-linear stops.

use plotters::style::RGBColor;

/// Colour of solid (and NaN) cells.
pub const SOLID_GREY: RGBColor = RGBColor(150, 150, 150);

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cmap {
    /// Viridis-like, for non-negative quantities.
    Sequential,
    /// Blue - white - red (ColorBrewer RdBu), for signed quantities centred on zero.
    Diverging,
}

fn lerp_stops(stops: &[(f64, f64, f64)], t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let segs = stops.len() - 1;
    let s = t * segs as f64;
    let i = (s.floor() as usize).min(segs - 1);
    let f = s - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let m = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

/// Colour for t in [0, 1].
pub fn colour(cmap: Cmap, t: f64) -> RGBColor {
    const VIRIDIS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    const RDBU: [(f64, f64, f64); 7] = [
        (33.0, 102.0, 172.0),
        (103.0, 169.0, 207.0),
        (209.0, 229.0, 240.0),
        (247.0, 247.0, 247.0),
        (253.0, 219.0, 199.0),
        (239.0, 138.0, 98.0),
        (178.0, 24.0, 43.0),
    ];
    match cmap {
        Cmap::Sequential => lerp_stops(&VIRIDIS, t),
        Cmap::Diverging => lerp_stops(&RDBU, t),
    }
}
