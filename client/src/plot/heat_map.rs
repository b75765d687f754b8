//! One heat-map panel: the field's cells coloured by a map, solids in grey, velocity arrows or
//! streamlines, and its colour bar.

use super::colour::{Cmap, SOLID_GREY, colour};
use super::run_data::RunData;
use plotters::coord::Shift;
use plotters::prelude::*;

pub type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// One heat-map panel.
pub struct Map {
    pub title: String,
    /// Colour-bar label, with units.
    pub label: &'static str,
    pub values: Vec<f64>,
    pub lo: f64,
    pub hi: f64,
    pub cmap: Cmap,
    /// Some values lie beyond [lo, hi].
    pub clipped: bool,
    pub arrows: bool,
}

/// q-quantile (0..=1) of the finite values of |x|.
fn abs_quantile(x: &[f64], q: f64) -> f64 {
    let mut a: Vec<f64> = x
        .iter()
        .filter(|v| v.is_finite())
        .map(|v| v.abs())
        .collect();
    if a.is_empty() {
        return 0.0;
    }
    a.sort_by(f64::total_cmp);
    let k = ((a.len() - 1) as f64 * q).round() as usize;
    a[k.min(a.len() - 1)]
}

/// Quantile of |value| the diverging maps span: the lid rows of a cavity (3 % of the cells at
/// 32^2) would otherwise take the whole colour range.
const CLIP_QUANTILE: f64 = 0.95;

/// A diverging map symmetric about zero spanning the [`CLIP_QUANTILE`] of |values|.
pub fn signed_map(title: String, label: &'static str, values: Vec<f64>) -> Map {
    let max = abs_quantile(&values, 1.0);
    let mut lim = abs_quantile(&values, CLIP_QUANTILE);
    if lim <= 0.0 {
        lim = max;
    }
    let lim = lim.max(1e-300);
    Map {
        title,
        label,
        clipped: max > lim * (1.0 + 1e-9),
        lo: -lim,
        hi: lim,
        values,
        cmap: Cmap::Diverging,
        arrows: false,
    }
}

pub fn heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    d: &RunData,
    m: &Map,
    lines: &[Vec<(f64, f64)>],
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let g = &d.g;
    let (w, h) = g.size();
    let (aw, ah) = area.dim_in_pixel();
    // keep the domain's aspect ratio inside the area, leaving room for labels and the colour bar
    let (pw, ph) = (aw.saturating_sub(160) as f64, ah.saturating_sub(90) as f64);
    let scale = (pw / w).min(ph / h).max(1e-9);
    let right = (aw as f64 - 160.0 - w * scale).max(0.0) as u32 + 80;
    let mut chart = ChartBuilder::on(area)
        .caption(&m.title, ("sans-serif", 18))
        .margin(10)
        .margin_right(right)
        .x_label_area_size(35)
        .y_label_area_size(45)
        .build_cartesian_2d(g.x0..g.x0 + w, g.y0..g.y0 + h)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x")
        .y_desc("y")
        .label_style(("sans-serif", 13))
        .draw()?;
    let span = (m.hi - m.lo).max(1e-300);
    chart.draw_series((0..g.ny).flat_map(|j| {
        (0..g.nx).map(move |i| {
            let k = j * g.nx + i;
            let s = m.values.get(k).copied().unwrap_or(f64::NAN);
            let c = if s.is_finite() {
                colour(m.cmap, (s - m.lo) / span)
            } else {
                SOLID_GREY
            };
            let x = g.x0 + i as f64 * g.dx;
            let y = g.y0 + j as f64 * g.dy;
            Rectangle::new([(x, y), (x + g.dx, y + g.dy)], c.filled())
        })
    }))?;
    // the scene's solids as they are (rectangles, circles, polygons; the staircase cells
    // whose centre is inside are NaN already), clipped to the domain
    let (x1, y1) = (g.x0 + g.nx as f64 * g.dx, g.y0 + g.ny as f64 * g.dy);
    chart.draw_series(d.solids.iter().map(|s| {
        let clipped: Vec<(f64, f64)> = s
            .iter()
            .map(|&(x, y)| (x.clamp(g.x0, x1), y.clamp(g.y0, y1)))
            .collect();
        Polygon::new(clipped, SOLID_GREY.filled())
    }))?;
    // lines stand out on the dark sequential map in white, on the light diverging one in black
    let ink = if m.cmap == Cmap::Sequential {
        WHITE.mix(0.85)
    } else {
        BLACK.mix(0.7)
    };
    if !lines.is_empty() {
        chart.draw_series(
            lines
                .iter()
                .map(|l| PathElement::new(l.clone(), ink.stroke_width(1))),
        )?;
    } else if m.arrows {
        draw_arrows(&mut chart, d, ink)?;
    }
    colour_bar(area, &chart.plotting_area().get_pixel_range(), m)?;
    Ok(())
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// Velocity arrows on a coarse lattice, the longest one lattice cell long.
fn draw_arrows<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    d: &RunData,
    ink: RGBAColor,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let g = &d.g;
    let smax = d
        .speed
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    // about 24 arrows along the longer axis and at least 8 rows/columns along the shorter one
    // (elongated domains such as the step); each component scaled to its own lattice spacing,
    // as the panel scales each axis to its extent
    let step = (g.nx.max(g.ny) / 24).max(1);
    let (sx, sy) = (step.min((g.nx / 8).max(1)), step.min((g.ny / 8).max(1)));
    let (lx, ly) = (sx as f64 * g.dx * 0.9 / smax, sy as f64 * g.dy * 0.9 / smax);
    let mut arrows = Vec::new();
    for j in (sy / 2..g.ny).step_by(sy) {
        for i in (sx / 2..g.nx).step_by(sx) {
            let k = j * g.nx + i;
            let (a, b) = (
                d.u.get(k).copied().unwrap_or(f64::NAN),
                d.v.get(k).copied().unwrap_or(f64::NAN),
            );
            if !(a.is_finite() && b.is_finite()) || (a == 0.0 && b == 0.0) {
                continue;
            }
            let (x, y) = g.centre(i, j);
            let (ex, ey) = (x + a * lx, y + b * ly);
            // head: two short strokes back from the tip
            let (hx, hy) = ((ex - x) * 0.3, (ey - y) * 0.3);
            let (l1, l2) = (
                (ex - hx + hy * 0.5, ey - hy - hx * 0.5),
                (ex - hx - hy * 0.5, ey - hy + hx * 0.5),
            );
            arrows.push(vec![(x, y), (ex, ey)]);
            arrows.push(vec![l1, (ex, ey), l2]);
        }
    }
    chart.draw_series(
        arrows
            .into_iter()
            .map(|p| PathElement::new(p, ink.stroke_width(1))),
    )?;
    Ok(())
}

/// Format a colour-bar number compactly.
fn num(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-2..1e4).contains(&a) {
        format!("{x:.2e}")
    } else {
        format!("{x:.3}")
    }
}

fn colour_bar<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    (px, py): &(std::ops::Range<i32>, std::ops::Range<i32>),
    m: &Map,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    // the chart's pixel range is in backend coordinates; `area.draw` takes area-relative ones
    let (ox, oy) = area.get_base_pixel();
    let (px, py) = (px.start - ox..px.end - ox, py.start - oy..py.end - oy);
    let bx = px.end + 15;
    let n = (py.end - py.start).max(1);
    for r in 0..n {
        let t = 1.0 - f64::from(r) / f64::from(n);
        area.draw(&Rectangle::new(
            [(bx, py.start + r), (bx + 18, py.start + r + 1)],
            colour(m.cmap, t).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(bx, py.start), (bx + 18, py.end)],
        BLACK.stroke_width(1),
    ))?;
    let font = ("sans-serif", 13).into_font();
    let (top, bottom) = if m.clipped {
        (format!("≥{}", num(m.hi)), format!("≤{}", num(m.lo)))
    } else {
        (num(m.hi), num(m.lo))
    };
    area.draw(&Text::new(top, (bx + 22, py.start), font.clone()))?;
    area.draw(&Text::new(bottom, (bx + 22, py.end - 12), font.clone()))?;
    if m.cmap == Cmap::Diverging {
        let mid = (py.start + py.end) / 2;
        area.draw(&Text::new(
            num(0.5 * (m.lo + m.hi)),
            (bx + 22, mid - 6),
            font.clone(),
        ))?;
    }
    // the label above the bar, kept inside the area
    let (aw, _) = area.dim_in_pixel();
    let lw = area
        .estimate_text_size(m.label, &font.clone().into_text_style(area))
        .map_or(0, |(w, _)| w as i32);
    let lx = (bx - 10).min(aw as i32 - lw - 4).max(0);
    area.draw(&Text::new(m.label, (lx, py.start - 20), font.clone()))?;
    if m.clipped {
        area.draw(&Text::new(
            "(clipped)",
            (bx - 4, py.end + 6),
            ("sans-serif", 11).into_font(),
        ))?;
    }
    Ok(())
}
