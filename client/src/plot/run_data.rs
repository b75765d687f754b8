//! Reading a run directory for a plot: fields.json (the cell-centred grid fields), result.json
//! (probes) and scene.json (solids, name, reference).

use super::centre_field::{self, CentreGrid};
use super::profiles::{Profile, probe_profiles};
use crate::wire;
use mlemp_api::{RunResult, Scene};
use mlemp_core::geometry::shape::Shape;
use serde_json::Value;
use std::path::Path;

/// Everything read from a run directory that the panels need.
pub struct RunData {
    pub g: CentreGrid,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub speed: Vec<f64>,
    pub vorticity: Vec<f64>,
    pub p: Vec<f64>,
    /// Outline of each solid (closed implicitly), L: a circle as a 180-gon.
    pub solids: Vec<Vec<(f64, f64)>>,
    pub name: String,
    pub t: f64,
    pub averaged: bool,
}

fn field(v: &Value, name: &str) -> Vec<f64> {
    v.pointer(&format!("/fields/{name}"))
        .and_then(Value::as_array)
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

fn read(p: &Path) -> Result<Value, String> {
    let t = std::fs::read_to_string(p).map_err(|e| format!("cannot read {}: {e}", p.display()))?;
    serde_json::from_str(&t).map_err(|e| format!("{} is not JSON: {e}", p.display()))
}

/// Segments of a circle's outline: the chord's sagitta is `r (1 - cos(pi / 180))`, under
/// 2e-4 r (below a pixel for any circle narrower than 5000 pixels).
const CIRCLE_SEGMENTS: usize = 180;

/// The outline of a solid as a closed polygon (the last vertex joins the first), L.
pub fn outline(shape: &Shape) -> Vec<(f64, f64)> {
    match shape {
        Shape::Rectangle(r) => vec![(r.x0, r.y0), (r.x1, r.y0), (r.x1, r.y1), (r.x0, r.y1)],
        Shape::Circle(c) => (0..CIRCLE_SEGMENTS)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / CIRCLE_SEGMENTS as f64;
                (
                    c.centre[0] + c.radius * a.cos(),
                    c.centre[1] + c.radius * a.sin(),
                )
            })
            .collect(),
        Shape::Polygon(p) => p.vertices.iter().map(|v| (v[0], v[1])).collect(),
    }
}

pub fn load(dir: &Path) -> Result<(RunData, Vec<Profile>), String> {
    let fields = read(&dir.join("fields.json"))?;
    // result.json and scene.json are optional; a scene of an older version still gives its
    // solids and name (parsed without the semantic checks)
    let result: Option<RunResult> = std::fs::read_to_string(dir.join("result.json"))
        .ok()
        .and_then(|t| wire::from_str(&t).ok());
    let scene: Option<Scene> = read(&dir.join("scene.json"))
        .ok()
        .and_then(|v| Scene::parse_value(&v).ok());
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
        .map(|s| s.solids.iter().map(|s| outline(&s.shape)).collect())
        .unwrap_or_default();
    let profiles = result
        .as_ref()
        .map(|r| probe_profiles(r, scene.as_ref()))
        .unwrap_or_default();
    let name = scene.map_or_else(|| "run".to_string(), |s| s.name);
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

#[cfg(test)]
mod tests {
    use super::*;
    use mlemp_core::geometry::shape::{Circle, Polygon};

    #[test]
    fn outlines_follow_the_shapes() {
        let c = outline(&Shape::Circle(Circle {
            centre: [0.2, 0.2],
            radius: 0.05,
        }));
        assert_eq!(c.len(), CIRCLE_SEGMENTS);
        assert!(
            c.iter()
                .all(|(x, y)| ((x - 0.2).hypot(y - 0.2) - 0.05).abs() < 1e-15)
        );
        // the polygon's area equals the circle's to the chord error, 1 - sin(2a)/(2a) ~ 2e-4
        let area = |pts: &[(f64, f64)]| {
            0.5 * (0..pts.len())
                .map(|k| {
                    let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
                    a.0 * b.1 - b.0 * a.1
                })
                .sum::<f64>()
        };
        let disc = std::f64::consts::PI * 0.05 * 0.05;
        assert!(
            (area(&c) / disc - 1.0).abs() < 2.1e-4,
            "{}",
            area(&c) / disc
        );
        let tri = vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let p = outline(&Shape::Polygon(Polygon {
            vertices: tri.clone(),
        }));
        assert_eq!(p, vec![(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]);
    }
}
