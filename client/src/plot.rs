//! `mlemp-client plot DIR [--field speed|vorticity|pressure|all] [--streamlines] [--out FILE.png]`:
//! a heat map of one cell-centred field from `fields.json` (or all three side by side) with its
//! colour bar, the scene's solids in grey and, where result.json has line probes, the probe
//! profiles (with Ghia et al. 1982 points for cavity runs). PNG via plotters on a pixel buffer,
//! text in the embedded DejaVu Sans (no system fonts needed).
//!
//! - speed |u| (L/T): sequential (viridis-like) map from 0 to max |u|, velocity arrows;
//! - vorticity omega = dv/dx - du/dy (1/T): diverging map symmetric about 0. The core's
//!   vorticity in fields.json (corner differences with the wall ghosts) is used; older run
//!   directories without it get [`centre_field::vorticity`] of the cell-centred u, v;
//! - pressure p - mean(p) over the fluid cells (M/T^2 in 2-D: rho in M/L^2): diverging map.
//!
//! Streamline colour: white on the sequential map, black on the diverging ones.
//!
//! The diverging maps span +-(95th percentile of |value|) so the lid-corner singularities do not
//! wash out the rest; the colour bar says so ("clipped") when values lie beyond it.
//! `--streamlines` draws streamlines ([`crate::streamlines`]) instead of arrows.

use crate::centre_field::{self, CentreGrid};
use crate::streamlines;
use clap::{Args, ValueEnum};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Colour of solid (and NaN) cells.
pub const SOLID_GREY: RGBColor = RGBColor(150, 150, 150);

/// Which field the heat map shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum FieldChoice {
    /// |u| with velocity arrows.
    Speed,
    /// omega = dv/dx - du/dy.
    Vorticity,
    /// p - mean(p).
    Pressure,
    /// Speed, vorticity and pressure side by side.
    All,
}

#[derive(Args)]
pub struct PlotArgs {
    /// Run directory (fields.json, result.json, scene.json).
    pub dir: PathBuf,
    /// PNG to write. Default: DIR/plot.png (DIR/plot-FIELD.png for other fields than speed).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Field to map.
    #[arg(long, value_enum, default_value = "speed")]
    pub field: FieldChoice,
    /// Draw streamlines (RK2 through the bilinear-sampled velocity) instead of arrows.
    #[arg(long)]
    pub streamlines: bool,
    /// Image width, pixels. Default: 1400 (1800 with --field all).
    #[arg(long)]
    pub width: Option<u32>,
    /// Image height, pixels. Default: 700 (1100 with --field all).
    #[arg(long)]
    pub height: Option<u32>,
}

/// What the image shows.
#[derive(Clone, Copy, Debug)]
pub struct PlotOptions {
    pub field: FieldChoice,
    pub streamlines: bool,
}

fn field(v: &Value, name: &str) -> Vec<f64> {
    v.pointer(&format!("/fields/{name}"))
        .and_then(Value::as_array)
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Cmap {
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
fn colour(cmap: Cmap, t: f64) -> RGBColor {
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

fn read(p: &Path) -> Result<Value, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{} is not JSON: {e}", p.display()))
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

/// One heat-map panel.
struct Map {
    title: String,
    /// Colour-bar label, with units.
    label: &'static str,
    values: Vec<f64>,
    lo: f64,
    hi: f64,
    cmap: Cmap,
    /// Some values lie beyond [lo, hi].
    clipped: bool,
    arrows: bool,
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
fn signed_map(title: String, label: &'static str, values: Vec<f64>) -> Map {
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

/// Everything read from a run directory that the panels need.
struct RunData {
    g: CentreGrid,
    u: Vec<f64>,
    v: Vec<f64>,
    speed: Vec<f64>,
    vorticity: Vec<f64>,
    p: Vec<f64>,
    solids: Vec<[f64; 4]>,
    name: String,
    t: f64,
    averaged: bool,
}

fn heat_map<DB: DrawingBackend>(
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
    // the scene's solid rectangles, exactly (cells whose centre is inside are NaN already)
    chart.draw_series(d.solids.iter().map(|s| {
        Rectangle::new(
            [(s[0].max(g.x0), s[1].max(g.y0)), (s[2], s[3])],
            SOLID_GREY.filled(),
        )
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

struct Profile {
    name: String,
    coord_label: &'static str,
    value_label: &'static str,
    /// coordinate along the line, value
    points: Vec<(f64, f64)>,
    reference: Vec<(f64, f64)>,
    /// Legend text of the reference points.
    ref_label: String,
}

/// The analytic or published reference of a probe for the scene's `output.reference`:
/// open channels' steady profiles u(y), the developed centreline 1.5 U_mean of a developing
/// channel, and the step's 2-D reattachment point on the bottom-wall velocity u(x).
fn open_reference(
    scene: &mlemp_core::Scene,
    comp: char,
    vertical: bool,
    coord: &[f64],
) -> Option<(Vec<(f64, f64)>, String)> {
    use mlemp_core::scene::{Boundary, Reference, Side};
    let reference = scene.output.reference?;
    let h = scene.domain.height;
    let mean = Side::ALL
        .iter()
        .find_map(|&s| match scene.boundaries.get(s) {
            Boundary::Inflow { velocity, .. } => Some(*velocity),
            _ => None,
        });
    let (c0, c1) = coord
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &c| {
            (a.min(c), b.max(c))
        });
    let line = |f: &dyn Fn(f64) -> f64| -> Vec<(f64, f64)> {
        (0..=20)
            .map(|k| c0 + (c1 - c0) * k as f64 / 20.0)
            .map(|c| (c, f(c)))
            .collect()
    };
    match (reference, comp, vertical) {
        (Reference::PoiseuilleOpen | Reference::Channel, 'u', true) => {
            let um = mean?;
            Some((
                line(&|y| 6.0 * um * y * (h - y) / (h * h)),
                "developed parabola".into(),
            ))
        }
        (Reference::Channel, 'u', false) => {
            let um = mean?;
            Some((line(&|_| 1.5 * um), "1.5 U_mean (developed)".into()))
        }
        (Reference::CouetteOpen, 'u', true) => {
            let uw = match &scene.boundaries.top {
                Boundary::Wall { velocity } => velocity[0],
                _ => return None,
            };
            Some((line(&|y| uw * y / h), "u = U y / H".into()))
        }
        (Reference::BackwardFacingStep { re }, 'u', false) => {
            let (xs, s) = mlemp_core::metrics::step_geometry(scene)?;
            let (x1, _, _) = mlemp_core::reference::bfs_reattachment(re?)?;
            Some((
                vec![(xs + x1 * s, 0.0)],
                format!("2-D reattachment x1/S = {x1}"),
            ))
        }
        _ => None,
    }
}

fn probe_profiles(result: &Value, scene: Option<&Value>) -> Vec<Profile> {
    let Some(probes) = result.get("probes").and_then(Value::as_object) else {
        return Vec::new();
    };
    let ghia_re = scene
        .and_then(|s| s.pointer("/output/reference"))
        .filter(|r| r.get("kind").and_then(Value::as_str) == Some("ghia1982"))
        .and_then(|r| r.get("re").and_then(Value::as_u64))
        .and_then(|r| u32::try_from(r).ok());
    let parsed = scene.and_then(|s| mlemp_core::Scene::from_value(s).ok());
    let arr = |p: &Value, k: &str| -> Vec<f64> {
        p.get(k)
            .and_then(Value::as_array)
            .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
            .unwrap_or_default()
    };
    let mut out = Vec::new();
    for (name, p) in probes {
        let (x, y, u, v) = (arr(p, "x"), arr(p, "y"), arr(p, "u"), arr(p, "v"));
        if x.is_empty() {
            continue;
        }
        let span = |a: &[f64]| {
            a.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - a.iter().copied().fold(f64::INFINITY, f64::min)
        };
        // a vertical line shows u(y), a horizontal one v(x), unless the name says `u_` / `v_`
        let vertical = span(&y) >= span(&x);
        let comp = if name.starts_with("u_") {
            'u'
        } else if name.starts_with("v_") {
            'v'
        } else if vertical {
            'u'
        } else {
            'v'
        };
        let coord = if vertical { &y } else { &x };
        let val = if comp == 'u' { &u } else { &v };
        let points: Vec<(f64, f64)> = coord
            .iter()
            .zip(val.iter())
            .filter(|(c, v)| c.is_finite() && v.is_finite())
            .map(|(c, v)| (*c, *v))
            .collect();
        let ghia = ghia_re
            .and_then(|re| mlemp_core::reference::ghia(re, comp))
            .map(|t| {
                (
                    t.coord
                        .iter()
                        .zip(&t.value)
                        .map(|(c, v)| (*c, *v))
                        .collect(),
                    "Ghia et al. 1982".to_string(),
                )
            });
        let (reference, ref_label) = ghia
            .or_else(|| {
                parsed
                    .as_ref()
                    .and_then(|sc| open_reference(sc, comp, vertical, coord))
            })
            .unwrap_or_default();
        out.push(Profile {
            name: name.clone(),
            coord_label: if vertical { "y" } else { "x" },
            value_label: if comp == 'u' { "u" } else { "v" },
            points,
            reference,
            ref_label,
        });
    }
    out
}

fn profile_chart<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, p: &Profile) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let all = p.points.iter().chain(&p.reference);
    let (mut c0, mut c1, mut v0, mut v1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (c, v) in all {
        c0 = c0.min(*c);
        c1 = c1.max(*c);
        v0 = v0.min(*v);
        v1 = v1.max(*v);
    }
    if c0.partial_cmp(&c1) != Some(std::cmp::Ordering::Less) {
        (c0, c1) = (0.0, 1.0);
    }
    let pad = ((v1 - v0) * 0.08).max(1e-6);
    if v0.is_nan() || v1.is_nan() || v0 > v1 {
        (v0, v1) = (-1.0, 1.0);
    }
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{} ({}({}))", p.name, p.value_label, p.coord_label),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(32)
        .y_label_area_size(50)
        .build_cartesian_2d(c0..c1, (v0 - pad)..(v1 + pad))?;
    chart
        .configure_mesh()
        .x_desc(p.coord_label)
        .y_desc(p.value_label)
        .label_style(("sans-serif", 12))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            p.points.iter().copied(),
            BLUE.stroke_width(2),
        ))?
        .label("this run")
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    if !p.reference.is_empty() {
        chart
            .draw_series(
                p.reference
                    .iter()
                    .map(|&(c, v)| Circle::new((c, v), 4, RED.filled())),
            )?
            .label(p.ref_label.clone())
            .legend(|(x, y)| Circle::new((x + 9, y), 4, RED.filled()));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(if p.value_label == "u" {
            SeriesLabelPosition::LowerRight
        } else {
            SeriesLabelPosition::LowerLeft
        })
        .draw()?;
    Ok(())
}

fn load(dir: &Path) -> Result<(RunData, Vec<Profile>), String> {
    let fields = read(&dir.join("fields.json"))?;
    let result = read(&dir.join("result.json")).ok();
    let scene = read(&dir.join("scene.json")).ok();
    let gu = |k: &str| {
        fields
            .pointer(&format!("/grid/{k}"))
            .and_then(Value::as_f64)
    };
    let g = CentreGrid {
        nx: gu("nx").unwrap_or(0.0) as usize,
        ny: gu("ny").unwrap_or(0.0) as usize,
        x0: gu("x0").unwrap_or(0.0),
        y0: gu("y0").unwrap_or(0.0),
        dx: gu("dx").unwrap_or(f64::NAN),
        dy: gu("dy").unwrap_or(f64::NAN),
    };
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if g.nx == 0 || g.ny == 0 || !positive(g.dx) || !positive(g.dy) {
        return Err("fields.json: /grid has no usable nx, ny, dx, dy".into());
    }
    let n = g.nx * g.ny;
    let (u, v) = (field(&fields, "u"), field(&fields, "v"));
    if u.len() != n || v.len() != n {
        return Err(format!(
            "fields.json: /fields/u and /fields/v must have nx * ny = {n} values (got {} and {})",
            u.len(),
            v.len()
        ));
    }
    let mut speed = field(&fields, "speed");
    if speed.len() != n {
        speed = u.iter().zip(&v).map(|(a, b)| a.hypot(*b)).collect();
    }
    let mut vorticity = field(&fields, "vorticity");
    if vorticity.len() != n {
        vorticity = centre_field::vorticity(&g, &u, &v);
    }
    let mut p = field(&fields, "p");
    if p.len() != n {
        p = vec![f64::NAN; n];
    }
    let solids = scene
        .as_ref()
        .and_then(|s| s.get("solids"))
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|s| {
                    let c = |k: &str| s.get(k).and_then(Value::as_f64);
                    Some([c("x0")?, c("y0")?, c("x1")?, c("y1")?])
                })
                .collect()
        })
        .unwrap_or_default();
    let profiles = result
        .as_ref()
        .map(|r| probe_profiles(r, scene.as_ref()))
        .unwrap_or_default();
    let name = scene
        .as_ref()
        .and_then(|s| s.get("name").and_then(Value::as_str))
        .unwrap_or("run")
        .to_string();
    Ok((
        RunData {
            g,
            u,
            v,
            speed,
            vorticity,
            p,
            solids,
            name,
            t: fields.get("t").and_then(Value::as_f64).unwrap_or(f64::NAN),
            averaged: fields
                .get("averaged")
                .and_then(Value::as_bool)
                .unwrap_or(false),
        },
        profiles,
    ))
}

fn maps(d: &RunData, choice: FieldChoice) -> Vec<Map> {
    let when = format!(
        "t = {:.3}{}",
        d.t,
        if d.averaged { " (window mean)" } else { "" }
    );
    let speed = || {
        let hi = d
            .speed
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0f64, f64::max)
            .max(1e-300);
        Map {
            title: format!("{}: speed, {when}", d.name),
            label: "|u| [L/T]",
            values: d.speed.clone(),
            lo: 0.0,
            hi,
            cmap: Cmap::Sequential,
            clipped: false,
            arrows: true,
        }
    };
    let vorticity = || {
        signed_map(
            format!("{}: vorticity, {when}", d.name),
            "ω [1/T]",
            d.vorticity.clone(),
        )
    };
    let pressure = || {
        let fluid: Vec<f64> = d.p.iter().copied().filter(|x| x.is_finite()).collect();
        let mean = fluid.iter().sum::<f64>() / fluid.len().max(1) as f64;
        signed_map(
            format!("{}: pressure, {when}", d.name),
            "p − mean(p) [M/T²]",
            d.p.iter().map(|x| x - mean).collect(),
        )
    };
    match choice {
        FieldChoice::Speed => vec![speed()],
        FieldChoice::Vorticity => vec![vorticity()],
        FieldChoice::Pressure => vec![pressure()],
        FieldChoice::All => vec![speed(), vorticity(), pressure()],
    }
}

/// Default image size for a choice of field.
pub fn default_size(field: FieldChoice) -> (u32, u32) {
    match field {
        FieldChoice::All => (1800, 1100),
        _ => (1400, 700),
    }
}

/// Render the plot of run directory `dir` to RGB pixels (`width * height * 3` bytes).
pub fn render(dir: &Path, width: u32, height: u32, opt: PlotOptions) -> Result<Vec<u8>, String> {
    let (d, profiles) = load(dir)?;
    let panels = maps(&d, opt.field);
    let lines = if opt.streamlines {
        streamlines::trace(&d.g, &d.u, &d.v, &streamlines::Params::default())
    } else {
        Vec::new()
    };

    register_font()?;
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let draw = || -> DrawResult<()> {
            root.fill(&WHITE)?;
            let profile_row = |area: &DrawingArea<_, Shift>, vertical: bool| -> DrawResult<()> {
                let n = profiles.len().min(3);
                let areas = if vertical {
                    area.split_evenly((n, 1))
                } else {
                    area.split_evenly((1, n))
                };
                for (a, p) in areas.iter().zip(&profiles) {
                    profile_chart(a, p)?;
                }
                Ok(())
            };
            if panels.len() == 1 {
                if profiles.is_empty() {
                    heat_map(&root, &d, &panels[0], &lines)?;
                } else {
                    let (left, right) = root.split_horizontally(width * 55 / 100);
                    heat_map(&left, &d, &panels[0], &lines)?;
                    profile_row(&right, true)?;
                }
            } else {
                let (top, bottom) = if profiles.is_empty() {
                    (root.clone(), None)
                } else {
                    let (t, b) = root.split_vertically(height * 58 / 100);
                    (t, Some(b))
                };
                for (a, m) in top.split_evenly((1, panels.len())).iter().zip(&panels) {
                    heat_map(a, &d, m, &lines)?;
                }
                if let Some(b) = bottom {
                    profile_row(&b, false)?;
                }
            }
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| format!("drawing: {e}"))?;
    }
    Ok(buf)
}

/// Write RGB pixels as an 8-bit PNG.
pub fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<(), String> {
    let f = std::fs::File::create(path).map_err(|e| format!("creating {}: {e}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(f), w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut wr = enc
        .write_header()
        .map_err(|e| format!("writing {}: {e}", path.display()))?;
    wr.write_image_data(rgb)
        .map_err(|e| format!("writing {}: {e}", path.display()))?;
    wr.finish()
        .map_err(|e| format!("writing {}: {e}", path.display()))
}

/// Register the embedded font for plotters' "sans-serif" (idempotent).
pub fn register_font() -> Result<(), String> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font does not load".to_string())
}

pub fn plot(a: &PlotArgs) -> ExitCode {
    let (dw, dh) = default_size(a.field);
    let (width, height) = (a.width.unwrap_or(dw), a.height.unwrap_or(dh));
    if !(64..=8192).contains(&width) || !(64..=8192).contains(&height) {
        eprintln!("error: --width and --height must be 64-8192 pixels");
        return ExitCode::from(6);
    }
    let out = a.out.clone().unwrap_or_else(|| {
        a.dir.join(match a.field {
            FieldChoice::Speed => "plot.png",
            FieldChoice::Vorticity => "plot-vorticity.png",
            FieldChoice::Pressure => "plot-pressure.png",
            FieldChoice::All => "plot-all.png",
        })
    });
    let opt = PlotOptions {
        field: a.field,
        streamlines: a.streamlines,
    };
    match render(&a.dir, width, height, opt).and_then(|px| write_png(&out, width, height, &px)) {
        Ok(()) => {
            println!("{}", out.display());
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(6)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str) -> mlemp_core::Scene {
        let path = format!("{}/../cases/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).expect("case");
        mlemp_core::Scene::from_json(&text).expect("valid case")
    }

    #[test]
    fn open_cases_get_their_reference_curves() {
        let coord: Vec<f64> = (0..=10).map(|k| k as f64 / 10.0).collect();
        // channel: the developed centreline 1.5 U_mean on u(x), the parabola on u(y)
        let ch = case("channel-re100");
        let (line, label) = open_reference(&ch, 'u', false, &coord).unwrap();
        assert!(
            line.iter().all(|&(_, u)| (u - 1.5).abs() < 1e-12),
            "{label}"
        );
        let (par, _) = open_reference(&ch, 'u', true, &coord).unwrap();
        let mid = par.iter().find(|(y, _)| (y - 0.5).abs() < 1e-9).unwrap();
        assert!((mid.1 - 1.5).abs() < 1e-12);
        // step: one point on the bottom-wall velocity at x_step + x1/S * S
        let st = case("step-re100");
        let (pt, label) = open_reference(&st, 'u', false, &coord).unwrap();
        let (x1, _, _) = mlemp_core::reference::bfs_reattachment(100.0).unwrap();
        assert_eq!(pt.len(), 1);
        assert!(
            (pt[0].0 - (2.0 + x1)).abs() < 1e-12 && pt[0].1 == 0.0,
            "{label}"
        );
        // open Couette: the linear profile; the cavity has none here (Ghia is handled apart)
        let (lin, _) = open_reference(&case("couette-open-re100"), 'u', true, &coord).unwrap();
        assert!(lin.iter().all(|&(y, u)| (u - y).abs() < 1e-12));
        assert!(open_reference(&case("cavity-re100"), 'u', true, &coord).is_none());
    }
}
