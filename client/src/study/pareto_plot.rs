//! pareto.png: log error against log cost, one series (colour and marker) per scheme, each
//! point labelled with its resolution, the Pareto front as a line.

use super::plan::Study;
use super::report::{costs, pareto_front};
use super::row::{Outcome, Row};
use std::collections::BTreeSet;

/// Ticks of a log10 axis spanning [lo, hi] (log10 units): (position, is a power of ten,
/// labelled). Every 1..9 x 10^d is a tick; 1, 2 and 5 are labelled (every one when the axis spans
/// less than a decade, only the powers of ten beyond four decades).
fn log_ticks(lo: f64, hi: f64) -> Vec<(f64, bool, bool)> {
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Vec::new();
    }
    let span = hi - lo;
    let mut out = Vec::new();
    for d in (lo.floor() as i32)..=(hi.ceil() as i32) {
        for m in 1..=9 {
            let lv = (f64::from(m) * 10f64.powi(d)).log10();
            if lv < lo || lv > hi {
                continue;
            }
            let labelled = if span < 1.0 {
                true
            } else if span > 4.0 {
                m == 1
            } else {
                matches!(m, 1 | 2 | 5)
            };
            out.push((lv, m == 1, labelled));
        }
    }
    out
}

/// An axis tick label: three significant digits, trailing zeros dropped (`0.005`, `20`).
fn axis_num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor();
    if !(-4.0..5.0).contains(&mag) {
        return format!("{x:.1e}");
    }
    let decimals = (2.0 - mag).max(0.0) as usize;
    let t = format!("{x:.decimals$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// Draw the Pareto plot (log error against log cost) to RGB pixels.
pub fn pareto_plot(study: &Study, rows: &[Row], w: u32, h: u32) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    crate::plot::register_font()?;
    let (cost_label, cost) = costs(rows);
    let pts: Vec<(&Row, f64)> = rows
        .iter()
        .zip(cost)
        .filter(|(r, c)| {
            r.status == Outcome::Succeeded
                && c.is_finite()
                && *c > 0.0
                && r.error.is_finite()
                && r.error > 0.0
        })
        .collect();
    let front_ids = pareto_front(
        &pts.iter()
            .map(|(r, c)| (r.id.clone(), *c, r.error))
            .collect::<Vec<_>>(),
    );
    let bounds = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        if lo.is_finite() && hi.is_finite() {
            (lo / 1.4, hi * 1.4)
        } else {
            (0.1, 10.0)
        }
    };
    // axes in log10 units, with decade ticks drawn here (plotters' log axis labels nothing
    // below its first power of ten)
    let (x0, x1) = bounds(&mut pts.iter().map(|p| p.1));
    let (y0, y1) = bounds(&mut pts.iter().map(|p| p.0.error));
    let (lx0, lx1, ly0, ly1) = (x0.log10(), x1.log10(), y0.log10(), y1.log10());
    let schemes: Vec<String> = rows
        .iter()
        .map(|r| r.scheme.clone())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .collect();
    const COLOURS: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        let draw = || -> Result<(), Box<dyn std::error::Error>> {
            root.fill(&WHITE)?;
            let failed = rows.len() - pts.len();
            let caption = if failed > 0 {
                format!(
                    "{}: error against cost ({failed} variant(s) without a finite error not shown)",
                    study.name
                )
            } else {
                format!("{}: error against cost", study.name)
            };
            let mut chart = ChartBuilder::on(&root)
                .caption(caption, ("sans-serif", 20))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(lx0..lx1, ly0..ly1)?;
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(0)
                .y_labels(0)
                .x_desc(cost_label)
                .y_desc("error (max of the primary metrics)")
                .axis_desc_style(("sans-serif", 15))
                .draw()?;
            let label = ("sans-serif", 14).into_font();
            for (lv, major, labelled) in log_ticks(lx0, lx1) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(lv, ly0), (lv, ly1)],
                    BLACK.mix(if major { 0.3 } else { 0.08 }),
                )))?;
                if labelled {
                    let (px, py) = chart.backend_coord(&(lv, ly0));
                    let st = label
                        .clone()
                        .into_text_style(&root)
                        .pos(Pos::new(HPos::Center, VPos::Top));
                    root.draw(&Text::new(axis_num(10f64.powf(lv)), (px, py + 6), st))?;
                }
            }
            for (lv, major, labelled) in log_ticks(ly0, ly1) {
                chart.draw_series(std::iter::once(PathElement::new(
                    vec![(lx0, lv), (lx1, lv)],
                    BLACK.mix(if major { 0.3 } else { 0.08 }),
                )))?;
                if labelled {
                    let (px, py) = chart.backend_coord(&(lx0, lv));
                    let st = label
                        .clone()
                        .into_text_style(&root)
                        .pos(Pos::new(HPos::Right, VPos::Center));
                    root.draw(&Text::new(axis_num(10f64.powf(lv)), (px - 6, py), st))?;
                }
            }
            if front_ids.len() >= 2 {
                let line: Vec<(f64, f64)> = front_ids
                    .iter()
                    .filter_map(|id| pts.iter().find(|(r, _)| &r.id == id))
                    .map(|(r, c)| (c.log10(), r.error.log10()))
                    .collect();
                chart
                    .draw_series(LineSeries::new(line, BLACK.stroke_width(2)))?
                    .label("Pareto front")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                    });
            }
            for (si, sch) in schemes.iter().enumerate() {
                let col = COLOURS[si % COLOURS.len()];
                let mine: Vec<(f64, f64, String)> = pts
                    .iter()
                    .filter(|(r, _)| &r.scheme == sch)
                    .map(|(r, c)| (c.log10(), r.error.log10(), r.resolution.clone()))
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let style = col.filled();
                let shape = si % 4;
                let at = |(x, y, _): &(f64, f64, String)| (*x, *y);
                let anno = match shape {
                    0 => chart.draw_series(mine.iter().map(|p| Circle::new(at(p), 6, style)))?,
                    1 => chart
                        .draw_series(mine.iter().map(|p| TriangleMarker::new(at(p), 8, style)))?,
                    2 => chart.draw_series(mine.iter().map(|p| {
                        EmptyElement::at(at(p)) + Rectangle::new([(-5, -5), (5, 5)], style)
                    }))?,
                    _ => chart.draw_series(
                        mine.iter()
                            .map(|p| Cross::new(at(p), 6, col.stroke_width(3))),
                    )?,
                };
                anno.label(sch.clone()).legend(move |(x, y)| match shape {
                    0 => Circle::new((x + 10, y), 5, col.filled()).into_dyn(),
                    1 => TriangleMarker::new((x + 10, y), 7, col.filled()).into_dyn(),
                    2 => Rectangle::new([(x + 5, y - 5), (x + 15, y + 5)], col.filled()).into_dyn(),
                    _ => Cross::new((x + 10, y), 5, col.stroke_width(3)).into_dyn(),
                });
                // resolution beside each point
                chart.draw_series(mine.iter().map(|(x, y, res)| {
                    EmptyElement::at((*x, *y))
                        + Text::new(res.clone(), (8, -14), ("sans-serif", 12).into_font())
                }))?;
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()?;
            root.present()?;
            Ok(())
        };
        draw().map_err(|e| format!("drawing the Pareto plot: {e}"))?;
    }
    Ok(buf)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_ticks_cover_the_range() {
        // 0.003 .. 0.02: ticks at 3..9 e-3 and 1, 2 e-2; labels at 5e-3, 1e-2, 2e-2 (span < 1
        // decade: every tick labelled)
        let t = log_ticks(0.003f64.log10(), 0.02f64.log10());
        let vals: Vec<f64> = t.iter().map(|(v, _, _)| 10f64.powf(*v)).collect();
        assert_eq!(vals.len(), 9, "{vals:?}");
        assert!((vals[0] - 0.003).abs() < 1e-12 && (vals[8] - 0.02).abs() < 1e-12);
        assert!(t.iter().all(|(_, _, l)| *l));
        assert_eq!(t.iter().filter(|(_, major, _)| *major).count(), 1);
        // 1 .. 1000: 1, 2, 5 labelled per decade
        let t = log_ticks(0.0, 3.0);
        let labelled = t.iter().filter(|(_, _, l)| *l).count();
        assert_eq!(labelled, 10);
    }

    #[test]
    fn axis_labels_are_short() {
        assert_eq!(axis_num(0.005), "0.005");
        assert_eq!(axis_num(0.00517), "0.00517");
        assert_eq!(axis_num(20.0), "20");
        assert_eq!(axis_num(2.5), "2.5");
        assert_eq!(axis_num(1234.0), "1234");
        assert_eq!(axis_num(3e-6), "3.0e-6");
    }
}
