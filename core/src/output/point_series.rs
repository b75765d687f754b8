//! Time series of the scene's point probes (`output.points`): p, u and v at each point every
//! reported step (the diagnostics rows), written to the run directory as points.csv
//! (`step,t,p_NAME,u_NAME,v_NAME,...`) and kept in result.json `points`.
//!
//! Sampling: the cell-centred fields ([`crate::output::fields::cell_field`]) by the rule of
//! [`crate::output::points`]: bilinear away from solids; near a solid, linear extrapolation
//! along the surface normal from two fluid samples; a point on or inside a solid is evaluated
//! at its nearest surface point (the no-slip velocity there is zero to the extrapolation
//! error).
//!
//! Owns: the series and its CSV. Must not depend on the step or the run controller.

use crate::geometry::shape::Union;
use crate::grid::MacGrid;
use crate::output::fields::{FieldKind, FieldSet, cell_field};
use crate::output::points::sample_near_solids;
use crate::scene::Scene;
use serde::{Deserialize, Serialize};

/// The samples of every point probe, one row per reported step.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct PointSeries {
    /// Point names, in scene order.
    pub names: Vec<String>,
    /// Step of each row.
    pub step: Vec<u64>,
    /// Time of each row, T.
    pub t: Vec<f64>,
    /// Per row, `[p, u, v]` of each point in name order (`3 * names.len()` values; null where
    /// a value is not finite): M/(L T^2), L/T, L/T.
    pub values: Vec<Vec<Option<f64>>>,
}

impl PointSeries {
    /// An empty series for the scene's points (None without points).
    pub fn for_scene(scene: &Scene) -> Option<PointSeries> {
        (!scene.output.points.is_empty()).then(|| PointSeries {
            names: scene.output.points.iter().map(|p| p.name.clone()).collect(),
            ..PointSeries::default()
        })
    }

    /// Append the row of `step` at time `t` sampled from the grid fields (`u`, `v` on the
    /// faces, `p` at the cell centres) of `scene` on `grid`.
    pub fn record(&mut self, scene: &Scene, grid: &MacGrid, step: u64, t: f64, uvp: [&[f64]; 3]) {
        let [u, v, p] = uvp;
        let fs = FieldSet {
            u: cell_field(grid, u, v, p, FieldKind::U),
            v: cell_field(grid, u, v, p, FieldKind::V),
            p: cell_field(grid, u, v, p, FieldKind::P),
            ..FieldSet::default()
        };
        let solids = Union::new(scene.solids.iter().map(|s| s.shape.clone()).collect());
        let row = scene
            .output
            .points
            .iter()
            .flat_map(|pt| {
                ["p", "u", "v"].map(|name| {
                    let x = sample_near_solids(grid, &fs, &solids, name, pt.at);
                    x.is_finite().then_some(x)
                })
            })
            .collect();
        self.step.push(step);
        self.t.push(t);
        self.values.push(row);
    }

    /// points.csv: the header `step,t,p_NAME,u_NAME,v_NAME,...` and one row per record (an
    /// empty cell for a missing value).
    pub fn csv(&self) -> String {
        let mut out = String::from("step,t");
        for n in &self.names {
            out.push_str(&format!(",p_{n},u_{n},v_{n}"));
        }
        out.push('\n');
        for ((step, t), row) in self.step.iter().zip(&self.t).zip(&self.values) {
            out.push_str(&format!("{step},{t}"));
            for x in row {
                out.push(',');
                if let Some(x) = x {
                    out.push_str(&x.to_string());
                }
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::PointProbe;

    #[test]
    fn a_linear_pressure_is_sampled_exactly_and_written_as_csv() {
        let mut s = Scene::default();
        s.grid.nx = 16;
        s.grid.ny = 16;
        s.output.points = vec![
            PointProbe {
                name: "mid".into(),
                at: [0.5, 0.5],
            },
            PointProbe {
                name: "off".into(),
                at: [0.3, 0.7],
            },
        ];
        let g = MacGrid::from_scene(&s).unwrap();
        let p: Vec<f64> = (0..g.n_cells())
            .map(|k| {
                let (x, y) = (
                    ((k % g.nx) as f64 + 0.5) * g.dx,
                    ((k / g.nx) as f64 + 0.5) * g.dy,
                );
                1.0 + 2.0 * x - y
            })
            .collect();
        let (u, v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
        let mut series = PointSeries::for_scene(&s).expect("points");
        series.record(&s, &g, 7, 0.25, [&u, &v, &p]);
        assert_eq!(series.values.len(), 1);
        let row = &series.values[0];
        assert!((row[0].unwrap() - 1.5).abs() < 1e-12, "{row:?}");
        assert!((row[3].unwrap() - 0.9).abs() < 1e-12, "{row:?}");
        assert_eq!(row[1], Some(0.0));
        let csv = series.csv();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some("step,t,p_mid,u_mid,v_mid,p_off,u_off,v_off")
        );
        let cells: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(cells.len(), 8);
        assert_eq!(&cells[..2], &["7", "0.25"]);
        assert!(PointSeries::for_scene(&Scene::default()).is_none());
    }
}
