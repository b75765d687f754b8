//! Line-probe profiles of result.json beside their reference: Ghia et al. 1982 for the
//! cavity, the analytic profiles of the open channels, the step's reattachment point.

use super::heat_map::DrawResult;
use mlemp_api::{RunResult, Scene};
use mlemp_core::scene::Reference;
use plotters::coord::Shift;
use plotters::prelude::*;

pub struct Profile {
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
    scene: &Scene,
    comp: char,
    vertical: bool,
    coord: &[f64],
) -> Option<(Vec<(f64, f64)>, String)> {
    use mlemp_core::scene::{Boundary, Side};
    let reference = scene.output.reference?;
    let h = scene.domain.height;
    let mean = Side::ALL
        .iter()
        .find_map(|&s| match scene.boundaries.get(s) {
            // the amplitude at the end of the run (its plateau for a ramp)
            Boundary::Inflow { velocity, .. } => Some(velocity.at(scene.stop.t_end)),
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

pub fn probe_profiles(result: &RunResult, scene: Option<&Scene>) -> Vec<Profile> {
    let ghia_re = scene.and_then(|s| match s.output.reference {
        Some(Reference::Ghia1982 { re }) => Some(re),
        _ => None,
    });
    let mut out = Vec::new();
    for (name, p) in &result.probes {
        let (x, y, u, v) = (&p.x, &p.y, &p.u, &p.v);
        if x.is_empty() {
            continue;
        }
        let span = |a: &[f64]| {
            a.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - a.iter().copied().fold(f64::INFINITY, f64::min)
        };
        // a vertical line shows u(y), a horizontal one v(x), unless the name says `u_` / `v_`
        let vertical = span(y) >= span(x);
        let comp = if name.starts_with("u_") {
            'u'
        } else if name.starts_with("v_") {
            'v'
        } else if vertical {
            'u'
        } else {
            'v'
        };
        let coord = if vertical { y } else { x };
        let val = if comp == 'u' { u } else { v };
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
            .or_else(|| scene.and_then(|sc| open_reference(sc, comp, vertical, coord)))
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

pub fn profile_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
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
#[cfg(test)]
mod tests {
    use super::*;

    fn case(name: &str) -> Scene {
        let path = format!("{}/../cases/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).expect("case");
        Scene::from_json(&text).expect("valid case")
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
