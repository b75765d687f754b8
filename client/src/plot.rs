//! `mlemp-client plot DIR [--out FILE.png] [--width W --height H]`: a speed heat map with
//! velocity arrows (solid cells grey) from fields.json and, where result.json has line probes,
//! the probe profiles (with Ghia et al. 1982 points for cavity runs). PNG via plotters on a
//! pixel buffer, text in the embedded DejaVu Sans (no system fonts needed).

use clap::Args;
use plotters::prelude::*;
use plotters::style::FontStyle;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

#[derive(Args)]
pub struct PlotArgs {
    /// Run directory (fields.json, result.json, scene.json).
    pub dir: PathBuf,
    /// PNG to write. Default: DIR/plot.png.
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Image width, pixels.
    #[arg(long, default_value_t = 1400)]
    pub width: u32,
    /// Image height, pixels.
    #[arg(long, default_value_t = 700)]
    pub height: u32,
}

struct Grid {
    nx: usize,
    ny: usize,
    x0: f64,
    y0: f64,
    dx: f64,
    dy: f64,
}

fn field(v: &Value, name: &str) -> Vec<f64> {
    v.pointer(&format!("/fields/{name}"))
        .and_then(Value::as_array)
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

/// Viridis-like colour for t in [0, 1].
fn colour(t: f64) -> RGBColor {
    const STOPS: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * 4.0;
    let i = (s.floor() as usize).min(3);
    let f = s - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let m = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(m(a.0, b.0), m(a.1, b.1), m(a.2, b.2))
}

fn read(p: &Path) -> Result<Value, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{} is not JSON: {e}", p.display()))
}

type DrawResult<T> = Result<T, Box<dyn std::error::Error>>;

fn heat_map<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    g: &Grid,
    u: &[f64],
    v: &[f64],
    speed: &[f64],
    title: &str,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let (w, h) = (g.nx as f64 * g.dx, g.ny as f64 * g.dy);
    let smax = speed
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0f64, f64::max)
        .max(1e-300);
    let (aw, ah) = area.dim_in_pixel();
    // keep the domain's aspect ratio inside the area, leaving room for labels and the colour bar
    let (pw, ph) = (aw.saturating_sub(150) as f64, ah.saturating_sub(90) as f64);
    let scale = (pw / w).min(ph / h).max(1e-9);
    let right = (aw as f64 - 150.0 - w * scale).max(0.0) as u32 + 70;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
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
    chart.draw_series((0..g.ny).flat_map(|j| {
        (0..g.nx).map(move |i| {
            let k = j * g.nx + i;
            let s = speed.get(k).copied().unwrap_or(f64::NAN);
            let c = if s.is_finite() {
                colour(s / smax)
            } else {
                RGBColor(150, 150, 150)
            };
            let x = g.x0 + i as f64 * g.dx;
            let y = g.y0 + j as f64 * g.dy;
            Rectangle::new([(x, y), (x + g.dx, y + g.dy)], c.filled())
        })
    }))?;
    // arrows on a coarse lattice, longest one cell of the lattice
    let step = (g.nx.max(g.ny) / 24).max(1);
    let len = step as f64 * g.dx.min(g.dy) * 0.9 / smax;
    let mut arrows = Vec::new();
    for j in (step / 2..g.ny).step_by(step) {
        for i in (step / 2..g.nx).step_by(step) {
            let k = j * g.nx + i;
            let (a, b) = (
                u.get(k).copied().unwrap_or(f64::NAN),
                v.get(k).copied().unwrap_or(f64::NAN),
            );
            if !(a.is_finite() && b.is_finite()) || (a == 0.0 && b == 0.0) {
                continue;
            }
            let x = g.x0 + (i as f64 + 0.5) * g.dx;
            let y = g.y0 + (j as f64 + 0.5) * g.dy;
            let (ex, ey) = (x + a * len, y + b * len);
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
            .map(|p| PathElement::new(p, WHITE.stroke_width(1))),
    )?;
    // colour bar
    let (px, py) = chart.plotting_area().get_pixel_range();
    let bx = px.end + 15;
    let n = (py.end - py.start).max(1);
    for r in 0..n {
        let t = 1.0 - f64::from(r) / f64::from(n);
        area.draw(&Rectangle::new(
            [(bx, py.start + r), (bx + 18, py.start + r + 1)],
            colour(t).filled(),
        ))?;
    }
    let font = ("sans-serif", 13).into_font();
    area.draw(&Text::new(
        format!("{smax:.3}"),
        (bx + 22, py.start),
        font.clone(),
    ))?;
    area.draw(&Text::new("0", (bx + 22, py.end - 12), font.clone()))?;
    area.draw(&Text::new("|u|", (bx, py.start - 18), font))?;
    Ok(())
}

struct Profile {
    name: String,
    /// coordinate along the line, value
    coord_label: &'static str,
    value_label: &'static str,
    points: Vec<(f64, f64)>,
    reference: Vec<(f64, f64)>,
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
        // a vertical line shows u(y), a horizontal one v(x)
        let vertical = span(&y) >= span(&x);
        let (coord, val, comp) = if vertical {
            (&y, &u, 'u')
        } else {
            (&x, &v, 'v')
        };
        let points: Vec<(f64, f64)> = coord
            .iter()
            .zip(val.iter())
            .filter(|(c, v)| c.is_finite() && v.is_finite())
            .map(|(c, v)| (*c, *v))
            .collect();
        let reference = ghia_re
            .and_then(|re| mlemp_core::reference::ghia(re, comp))
            .map(|t| {
                t.coord
                    .iter()
                    .zip(&t.value)
                    .map(|(c, v)| (*c, *v))
                    .collect()
            })
            .unwrap_or_default();
        out.push(Profile {
            name: name.clone(),
            coord_label: if vertical { "y" } else { "x" },
            value_label: if vertical { "u" } else { "v" },
            points,
            reference,
        });
    }
    out
}

fn profile_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Profile,
) -> DrawResult<()>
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
            .label("Ghia et al. 1982")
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

/// Render the plot of run directory `dir` to RGB pixels.
pub fn render(dir: &Path, width: u32, height: u32) -> Result<Vec<u8>, String> {
    let fields = read(&dir.join("fields.json"))?;
    let result = read(&dir.join("result.json")).ok();
    let scene = read(&dir.join("scene.json")).ok();
    let gu = |k: &str| {
        fields
            .pointer(&format!("/grid/{k}"))
            .and_then(Value::as_f64)
    };
    let g = Grid {
        nx: gu("nx").unwrap_or(0.0) as usize,
        ny: gu("ny").unwrap_or(0.0) as usize,
        x0: gu("x0").unwrap_or(0.0),
        y0: gu("y0").unwrap_or(0.0),
        dx: gu("dx").unwrap_or(f64::NAN),
        dy: gu("dy").unwrap_or(f64::NAN),
    };
    let positive = |x: f64| x.is_finite() && x > 0.0;
    if g.nx == 0 || g.ny == 0 || !positive(g.dx) || !positive(g.dy) {
        return Err("fields.json has no usable grid".into());
    }
    let (u, v) = (field(&fields, "u"), field(&fields, "v"));
    let mut speed = field(&fields, "speed");
    if speed.len() != g.nx * g.ny {
        speed = u.iter().zip(&v).map(|(a, b)| a.hypot(*b)).collect();
    }
    if u.len() != g.nx * g.ny || v.len() != g.nx * g.ny {
        return Err("fields.json: u and v must have nx * ny values".into());
    }
    let profiles = result
        .as_ref()
        .map(|r| probe_profiles(r, scene.as_ref()))
        .unwrap_or_default();
    let name = scene
        .as_ref()
        .and_then(|s| s.get("name").and_then(Value::as_str))
        .unwrap_or("run");
    let t = fields.get("t").and_then(Value::as_f64).unwrap_or(f64::NAN);
    let title = format!("{name}: speed, t = {t:.3}");

    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| "the embedded font does not load".to_string())?;
    let mut buf = vec![0u8; width as usize * height as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (width, height)).into_drawing_area();
        let draw = || -> DrawResult<()> {
            root.fill(&WHITE)?;
            if profiles.is_empty() {
                heat_map(&root, &g, &u, &v, &speed, &title)?;
            } else {
                let (left, right) = root.split_horizontally(width * 55 / 100);
                heat_map(&left, &g, &u, &v, &speed, &title)?;
                let rows = right.split_evenly((profiles.len().min(3), 1));
                for (area, p) in rows.iter().zip(&profiles) {
                    profile_chart(area, p)?;
                }
            }
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| format!("drawing: {e}"))?;
    }
    Ok(buf)
}

fn write_png(path: &Path, w: u32, h: u32, rgb: &[u8]) -> Result<(), String> {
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

pub fn plot(a: &PlotArgs) -> ExitCode {
    if !(64..=8192).contains(&a.width) || !(64..=8192).contains(&a.height) {
        eprintln!("error: --width and --height must be 64-8192 pixels");
        return ExitCode::from(6);
    }
    let out = a.out.clone().unwrap_or_else(|| a.dir.join("plot.png"));
    match render(&a.dir, a.width, a.height).and_then(|px| write_png(&out, a.width, a.height, &px)) {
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
