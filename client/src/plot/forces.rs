//! The force history of a run with solids: the drag and lift coefficients `cd`, `cl` (or, for
//! a scene without `output.forces`, the forces `drag`, `lift`, M L/T^2 per unit depth) against
//! time, read from the run directory's `diagnostics.csv` (one row per reported step).

use super::heat_map::DrawResult;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Two force series against time.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceSeries {
    /// Names of the two series (`cd`, `cl` or `drag`, `lift`).
    pub names: [&'static str; 2],
    /// `(t, value)` of the first series (drag).
    pub drag: Vec<(f64, f64)>,
    /// `(t, value)` of the second series (lift).
    pub lift: Vec<(f64, f64)>,
}

/// The force series of `diagnostics.csv` text: the coefficients when they are recorded, else
/// the forces; `None` without a column or with fewer than two finite rows (a run without
/// solids leaves the columns empty).
pub fn parse(csv: &str) -> Option<ForceSeries> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name);
    let t = col("t")?;
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let series = |c: usize| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| {
                let t: f64 = r.get(t)?.parse().ok()?;
                let v: f64 = r.get(c)?.parse().ok()?;
                (t.is_finite() && v.is_finite()).then_some((t, v))
            })
            .collect()
    };
    for names in [["cd", "cl"], ["drag", "lift"]] {
        let (Some(a), Some(b)) = (col(names[0]), col(names[1])) else {
            continue;
        };
        let (drag, lift) = (series(a), series(b));
        if drag.len() >= 2 && lift.len() >= 2 {
            return Some(ForceSeries { names, drag, lift });
        }
    }
    None
}

/// The force series of run directory `dir` (None without `diagnostics.csv` or forces).
pub fn load(dir: &Path) -> Option<ForceSeries> {
    parse(&std::fs::read_to_string(dir.join("diagnostics.csv")).ok()?)
}

/// Draw the two series on `area`, each against its own axis (drag left, lift right).
pub fn force_chart<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    f: &ForceSeries,
) -> DrawResult<()>
where
    DB::ErrorType: 'static,
{
    let range = |s: &[(f64, f64)]| {
        let (lo, hi) = s
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &(_, v)| {
                (a.min(v), b.max(v))
            });
        let pad = ((hi - lo) * 0.08).max(1e-9 * hi.abs().max(1.0));
        (lo - pad)..(hi + pad)
    };
    let t0 = f.drag[0].0.min(f.lift[0].0);
    let t1 = f.drag[f.drag.len() - 1].0.max(f.lift[f.lift.len() - 1].0);
    let t1 = if t1 > t0 { t1 } else { t0 + 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("{} and {} against time", f.names[0], f.names[1]),
            ("sans-serif", 16),
        )
        .margin(10)
        .x_label_area_size(32)
        .y_label_area_size(60)
        .right_y_label_area_size(60)
        .build_cartesian_2d(t0..t1, range(&f.drag))?
        .set_secondary_coord(t0..t1, range(&f.lift));
    chart
        .configure_mesh()
        .x_desc("t")
        .y_desc(f.names[0])
        .label_style(("sans-serif", 12))
        .draw()?;
    chart
        .configure_secondary_axes()
        .y_desc(f.names[1])
        .label_style(("sans-serif", 12))
        .draw()?;
    chart
        .draw_series(LineSeries::new(
            f.drag.iter().copied(),
            BLUE.stroke_width(2),
        ))?
        .label(f.names[0])
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], BLUE.stroke_width(2)));
    chart
        .draw_secondary_series(LineSeries::new(f.lift.iter().copied(), RED.stroke_width(2)))?
        .label(format!("{} (right axis)", f.names[1]))
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], RED.stroke_width(2)));
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coefficients_are_preferred_and_empty_columns_skipped() {
        let csv = "step,t,drag,lift,cd,cl\n1,0.1,0.5,0.01,5.0,0.1\n2,0.2,0.6,-0.01,6.0,-0.1\n";
        let f = parse(csv).expect("series");
        assert_eq!(f.names, ["cd", "cl"]);
        assert_eq!(f.drag, vec![(0.1, 5.0), (0.2, 6.0)]);
        assert_eq!(f.lift, vec![(0.1, 0.1), (0.2, -0.1)]);
        // forces without coefficients (no output.forces)
        let csv = "step,t,drag,lift,cd,cl\n1,0.1,0.5,0.01,,\n2,0.2,0.6,-0.01,,\n";
        assert_eq!(parse(csv).expect("forces").names, ["drag", "lift"]);
        // no solids: every force column empty
        let csv = "step,t,drag,lift,cd,cl\n1,0.1,,,,\n2,0.2,,,,\n";
        assert_eq!(parse(csv), None);
        assert_eq!(parse("step,t\n1,0.1\n"), None);
    }
}
