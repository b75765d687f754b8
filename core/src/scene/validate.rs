//! The gate: every rule a scene must meet to run, each error with its JSON pointer.
//!
//! [`Scene::validate`] checks the field rules below (each field in its own range: positive
//! lengths, a perfect-square particle count, ...), then the compatibility table
//! ([`compat::RULES`]) and the physical range table ([`magnitude::RULES`]). Setup refuses
//! nothing that passes: `Simulation::new` treats a refusal after validation as a bug.

use super::compat;
use super::error::{SceneError, err};
use super::magnitude;
use super::{
    Amplitude, Boundary, EPS_SERIES_RADIUS, EpsSpec, MAX_CELLS, Reference, Scene, Side, Vortex,
};

/// Most point probes a scene may name (each adds three columns to points.csv).
pub const MAX_POINTS: usize = 256;

impl Scene {
    /// All problems of the scene (empty when it can be run): the field rules, then
    /// [`compat::RULES`] and [`magnitude::RULES`].
    pub fn validate(&self) -> Vec<SceneError> {
        let mut e = Vec::new();
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let fin2 = |v: [f64; 2]| v[0].is_finite() && v[1].is_finite();

        if self.name.trim().is_empty() {
            e.push(err("/name", "must not be empty", &self.name));
        }
        if !pos(self.domain.width) {
            e.push(err(
                "/domain/width",
                "must be a positive finite length",
                self.domain.width,
            ));
        }
        if !pos(self.domain.height) {
            e.push(err(
                "/domain/height",
                "must be a positive finite length",
                self.domain.height,
            ));
        }
        if !pos(self.fluid.density) {
            e.push(err(
                "/fluid/density",
                "must be positive",
                self.fluid.density,
            ));
        }
        if !(self.fluid.viscosity.is_finite() && self.fluid.viscosity >= 0.0) {
            e.push(err(
                "/fluid/viscosity",
                "dynamic viscosity must be >= 0",
                self.fluid.viscosity,
            ));
        }
        if !fin2(self.body_force) {
            e.push(err("/body_force", "must be finite", self.body_force));
        }
        if !fin2(self.initial.velocity) {
            e.push(err(
                "/initial/velocity",
                "must be finite",
                self.initial.velocity,
            ));
        }
        if let Some(Vortex::TaylorGreen {
            amplitude,
            half_waves,
        }) = self.initial.vortex
        {
            if !amplitude.is_finite() {
                e.push(err(
                    "/initial/vortex/amplitude",
                    "must be finite",
                    amplitude,
                ));
            }
            for (axis, &m) in half_waves.iter().enumerate() {
                if m == 0 || m > 4096 {
                    e.push(err(
                        format!("/initial/vortex/half_waves/{axis}"),
                        "must be in 1..=4096",
                        m,
                    ));
                }
            }
        }

        // Grid.
        let grid_ok = self.grid.nx >= 2 && self.grid.ny >= 2;
        if self.grid.nx < 2 {
            e.push(err("/grid/nx", "needs at least 2 cells", self.grid.nx));
        }
        if self.grid.ny < 2 {
            e.push(err("/grid/ny", "needs at least 2 cells", self.grid.ny));
        }
        if grid_ok && self.grid.nx.saturating_mul(self.grid.ny) > MAX_CELLS {
            e.push(err(
                "/grid",
                format!("at most {MAX_CELLS} cells"),
                serde_json::json!({"nx": self.grid.nx, "ny": self.grid.ny}),
            ));
        }

        // Particles.
        let k = (self.particles.per_cell as f64).sqrt().round() as usize;
        if self.particles.per_cell == 0
            || self.particles.per_cell > 64
            || k * k != self.particles.per_cell
        {
            e.push(err(
                "/particles/per_cell",
                "must be a perfect square k^2 with 1 <= k^2 <= 64",
                self.particles.per_cell,
            ));
        }
        if !(self.particles.jitter.is_finite() && (0.0..1.0).contains(&self.particles.jitter)) {
            e.push(err(
                "/particles/jitter",
                "must be in [0, 1)",
                self.particles.jitter,
            ));
        }
        if let Some(r) = self.particles.region {
            let inside = r.iter().all(|v| v.is_finite())
                && r[0] < r[2]
                && r[1] < r[3]
                && r[0] >= 0.0
                && r[1] >= 0.0
                && r[2] <= self.domain.width
                && r[3] <= self.domain.height;
            if !inside {
                e.push(err(
                    "/particles/region",
                    "must be [x0, y0, x1, y1] with x0 < x1, y0 < y1 inside the domain",
                    r,
                ));
            }
        }

        // Time.
        if let Some(dt) = self.time.dt
            && !pos(dt)
        {
            e.push(err(
                "/time/dt",
                "must be positive (or null for adaptive)",
                dt,
            ));
        }
        if !(self.time.cfl.is_finite() && self.time.cfl > 0.0 && self.time.cfl <= 10.0) {
            e.push(err("/time/cfl", "must be in (0, 10]", self.time.cfl));
        }

        // Schemes.
        if !(self.schemes.flip.is_finite() && (0.0..=1.0).contains(&self.schemes.flip)) {
            e.push(err("/schemes/flip", "must be in [0, 1]", self.schemes.flip));
        }
        if let EpsSpec::Fixed { value } = self.schemes.eps
            && !(value.is_finite() && value.abs() <= EPS_SERIES_RADIUS)
        {
            e.push(err(
                    "/schemes/eps/value",
                    format!(
                        "|eps| must be <= {EPS_SERIES_RADIUS} (local units): the eps series diverges beyond it"
                    ),
                    value,
                ));
        }

        // Stop.
        if !pos(self.stop.t_end) {
            e.push(err("/stop/t_end", "must be positive", self.stop.t_end));
        }
        if let Some(tol) = self.stop.steady_tol
            && !pos(tol)
        {
            e.push(err("/stop/steady_tol", "must be positive (or null)", tol));
        }
        if self.stop.max_steps == 0 {
            e.push(err(
                "/stop/max_steps",
                "must be at least 1",
                self.stop.max_steps,
            ));
        }
        if let Some(w) = self.stop.wall_time_s
            && !pos(w)
        {
            e.push(err("/stop/wall_time_s", "must be positive (or null)", w));
        }

        // Output.
        if self.output.every == 0 {
            e.push(err(
                "/output/every",
                "must be at least 1",
                self.output.every,
            ));
        }
        if let Some(avg) = self.output.average_over
            && (!pos(avg) || (self.stop.t_end.is_finite() && avg >= self.stop.t_end))
        {
            e.push(err(
                "/output/average_over",
                "must be positive and shorter than stop.t_end",
                avg,
            ));
        }
        let mut names: Vec<&str> = Vec::new();
        for (i, p) in self.output.probes.iter().enumerate() {
            let base = format!("/output/probes/{i}");
            if p.name.trim().is_empty() {
                e.push(err(format!("{base}/name"), "must not be empty", &p.name));
            } else if names.contains(&p.name.as_str()) {
                e.push(err(
                    format!("{base}/name"),
                    "probe names must be unique",
                    &p.name,
                ));
            }
            names.push(&p.name);
            if p.n < 2 || p.n > 100_000 {
                e.push(err(format!("{base}/n"), "must be in 2..=100000", p.n));
            }
            for (key, pt) in [("from", p.from), ("to", p.to)] {
                let inside = fin2(pt)
                    && pt[0] >= 0.0
                    && pt[0] <= self.domain.width
                    && pt[1] >= 0.0
                    && pt[1] <= self.domain.height;
                if !inside {
                    e.push(err(
                        format!("{base}/{key}"),
                        "point must lie inside the domain",
                        pt,
                    ));
                }
            }
        }
        let mut point_names: Vec<&str> = Vec::new();
        if self.output.points.len() > MAX_POINTS {
            e.push(err(
                "/output/points",
                format!("at most {MAX_POINTS} point probes"),
                self.output.points.len(),
            ));
        }
        for (i, p) in self.output.points.iter().enumerate() {
            let base = format!("/output/points/{i}");
            let word = !p.name.is_empty()
                && p.name.len() <= 64
                && p.name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_');
            if !word {
                e.push(err(
                    format!("{base}/name"),
                    "must be 1-64 letters, digits or `_` (it names the columns p_NAME, u_NAME, v_NAME)",
                    &p.name,
                ));
            } else if point_names.contains(&p.name.as_str()) {
                e.push(err(
                    format!("{base}/name"),
                    "point names must be unique",
                    &p.name,
                ));
            }
            point_names.push(&p.name);
            let inside = fin2(p.at)
                && p.at[0] >= 0.0
                && p.at[0] <= self.domain.width
                && p.at[1] >= 0.0
                && p.at[1] <= self.domain.height;
            if !inside {
                e.push(err(
                    format!("{base}/at"),
                    "point must lie inside the domain",
                    p.at,
                ));
            }
        }
        if let Some(Reference::Ghia1982 { re }) = self.output.reference
            && ![100, 400, 1000].contains(&re)
        {
            e.push(err(
                "/output/reference/re",
                "Ghia et al. (1982) tables used here exist for Re 100, 400, 1000",
                re,
            ));
        }

        if let Some(f) = self.output.forces {
            for (key, x) in [("length", f.length), ("velocity", f.velocity)] {
                if !pos(x) {
                    e.push(err(
                        format!("/output/forces/{key}"),
                        "must be a positive finite number",
                        x,
                    ));
                }
            }
        }

        self.validate_boundaries(&mut e);
        self.validate_solids(&mut e);
        e.extend(compat::check(self));
        e.extend(magnitude::check(self));
        e
    }

    fn validate_boundaries(&self, e: &mut Vec<SceneError>) {
        let b = &self.boundaries;
        for side in Side::ALL {
            let base = format!("/boundaries/{}", side.key());
            match b.get(side) {
                Boundary::Wall { velocity } => {
                    if !(velocity[0].is_finite() && velocity[1].is_finite()) {
                        e.push(err(format!("{base}/velocity"), "must be finite", velocity));
                    } else if velocity[side.normal_axis()] != 0.0 {
                        e.push(err(
                            format!("{base}/velocity"),
                            "a wall can only move tangentially: its normal component must be 0",
                            velocity,
                        ));
                    }
                }
                Boundary::Inflow {
                    velocity, from, to, ..
                } => {
                    e.extend(self.inflow_amplitude_errors(&format!("{base}/velocity"), velocity));
                    let len = match side {
                        Side::Left | Side::Right => self.domain.height,
                        Side::Bottom | Side::Top => self.domain.width,
                    };
                    let f = from.unwrap_or(0.0);
                    let t = to.unwrap_or(len);
                    if !(f.is_finite() && t.is_finite() && f >= 0.0 && t <= len && f < t) {
                        e.push(err(
                            format!("{base}/from"),
                            format!("inflow span must satisfy 0 <= from < to <= {len}"),
                            serde_json::json!({"from": from, "to": to}),
                        ));
                    }
                }
                Boundary::Outflow | Boundary::Periodic | Boundary::Slip => {}
            }
        }
    }

    /// The problems of an inflow amplitude at `pointer`: a constant must be positive; a
    /// time-dependent one must be well formed ([`Amplitude::validate`]: finite numbers,
    /// `over > 0`, a non-empty table with increasing times), stay >= 0 over `[0, t_end]`
    /// (an inflow must not turn into an outflow; a table's error names the row) and carry
    /// flow at some time of the run.
    fn inflow_amplitude_errors(&self, pointer: &str, a: &Amplitude) -> Vec<SceneError> {
        let at = |mut x: SceneError| {
            x.pointer = format!("{pointer}{}", x.pointer);
            x
        };
        if let Amplitude::Constant(u) = a {
            if pos_f(*u) {
                return Vec::new();
            }
            return vec![err(
                pointer,
                "inflow mean speed must be positive (into the domain)",
                u,
            )];
        }
        let own = a.validate();
        if !own.is_empty() {
            return own.into_iter().map(at).collect();
        }
        let t_end = self.stop.t_end;
        if !pos_f(t_end) {
            return Vec::new(); // reported at /stop/t_end
        }
        if let Some(x) = a.check_non_negative(t_end) {
            return vec![at(x)];
        }
        if a.maximum(t_end).0 <= 0.0 {
            return vec![err(
                pointer,
                format!("the inflow amplitude stays 0 over [0, {t_end}]: no flow ever enters"),
                a,
            )];
        }
        Vec::new()
    }

    /// Each solid's shape rules (pointers `/solids/{k}/...`: a rectangle's edges, a circle's
    /// radius, a polygon's vertex count, finiteness, zero area and self-intersection), then,
    /// for a valid shape, that it lies inside the domain box (`/solids/{k}`). A grid with no
    /// fluid cell left is the compatibility rule `fluid_left`.
    fn validate_solids(&self, e: &mut Vec<SceneError>) {
        use crate::geometry::shape::{Aabb, Union, check_inside_domain, prefixed};
        let domain = Aabb {
            x0: 0.0,
            y0: 0.0,
            x1: self.domain.width,
            y1: self.domain.height,
        };
        for (k, s) in self.solids.iter().enumerate() {
            let own = s.shape.validate();
            if !own.is_empty() {
                e.extend(prefixed(&format!("/solids/{k}"), own));
                continue;
            }
            let one = Union::new(vec![s.shape.clone()]);
            e.extend(prefixed(
                &format!("/solids/{k}"),
                check_inside_domain(&one, &domain)
                    .into_iter()
                    .map(|mut x| {
                        x.pointer = String::new();
                        x
                    })
                    .collect(),
            ));
        }
    }
}

fn pos_f(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

#[cfg(test)]
mod tests {
    use crate::scene::Scene;

    #[test]
    fn apic_needs_the_kernel_p2g() {
        let ok = Scene::from_json(r#"{"schemes": {"transfer": "apic", "flip": 0.0}}"#).unwrap();
        assert!(ok.validate().is_empty());
        let e =
            Scene::from_json(r#"{"schemes": {"transfer": "apic", "p2g": "rbf_mq"}}"#).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/schemes/transfer");
        let e =
            Scene::from_json(r#"{"schemes": {"transfer": "apic", "g2p": "divfree"}}"#).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/schemes/transfer");
        let ok = r#"{"schemes": {"transfer": "flip", "flip": 0.95, "g2p": "divfree"}}"#;
        assert!(Scene::from_json(ok).unwrap().validate().is_empty());
        let e = Scene::from_json(r#"{"schemes": {"viscous": "mps"}}"#).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/schemes/viscous");
        let ok = r#"{"schemes": {"viscous": "mps", "transfer": "flip", "pressure_split": "end"}}"#;
        assert!(Scene::from_json(ok).unwrap().validate().is_empty());
        assert!(Scene::from_json(r#"{"schemes": {"pressure_split": "halfway"}}"#).is_err());
    }

    #[test]
    fn twelve_mistakes_twelve_errors() {
        let text = r#"{
            "domain": {"width": -1.0, "height": 1.0},
            "fluid": {"density": 1.0, "viscosity": -0.01},
            "grid": {"nx": 0, "ny": 32},
            "particles": {"per_cell": 3, "jitter": 1.5},
            "time": {"dt": -0.1, "cfl": 0.5},
            "schemes": {"flip": 1.2, "eps": {"policy": "fixed", "value": 0.5}},
            "boundaries": {
                "top": {"type": "wall", "velocity": [1.0, 0.3]},
                "left": {"type": "periodic"}
            },
            "stop": {"t_end": 0.0},
            "output": {"every": 0}
        }"#;
        let errs = Scene::from_json(text).unwrap_err();
        let mut pointers: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        pointers.sort();
        let mut expected = vec![
            "/domain/width",
            "/fluid/viscosity",
            "/grid/nx",
            "/particles/per_cell",
            "/particles/jitter",
            "/time/dt",
            "/schemes/flip",
            "/schemes/eps/value",
            "/boundaries/top/velocity",
            "/boundaries/left/type",
            "/stop/t_end",
            "/output/every",
        ];
        expected.sort();
        assert_eq!(pointers, expected, "{errs:#?}");
        let top = errs
            .iter()
            .find(|e| e.pointer == "/boundaries/top/velocity")
            .unwrap();
        assert_eq!(top.value, serde_json::json!([1.0, 0.3]));
    }

    #[test]
    fn type_errors_are_reported_per_section_with_pointers() {
        let text = r#"{"grid": {"nx": "many"}, "fluid": {"viscosity": true}, "bogus": 1,
                       "boundaries": {"top": {"type": "wal"}}}"#;
        let errs = Scene::from_json(text).unwrap_err();
        let pointers: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        assert!(pointers.contains(&"/grid/nx"), "{errs:#?}");
        assert!(pointers.contains(&"/fluid/viscosity"), "{errs:#?}");
        assert!(pointers.contains(&"/bogus"), "{errs:#?}");
        assert!(
            pointers.iter().any(|p| p.starts_with("/boundaries/top")),
            "{errs:#?}"
        );
        let nx = errs.iter().find(|e| e.pointer == "/grid/nx").unwrap();
        assert_eq!(nx.value, serde_json::json!("many"));
    }

    #[test]
    fn unknown_nested_fields_are_rejected() {
        let errs = Scene::from_json(r#"{"grid": {"nx": 8, "ny": 8, "nz": 4}}"#).unwrap_err();
        assert_eq!(errs.len(), 1);
        assert!(errs[0].message.contains("nz"), "{errs:?}");
    }

    #[test]
    fn solids_covering_the_domain_are_rejected() {
        let text =
            r#"{"grid": {"nx": 4, "ny": 4}, "solids": [{"x0": 0, "y0": 0, "x1": 1, "y1": 1}]}"#;
        let errs = Scene::from_json(text).unwrap_err();
        assert!(errs.iter().any(|e| e.pointer == "/solids"), "{errs:?}");
    }

    #[test]
    fn invalid_json_names_line_and_column() {
        let errs = Scene::from_json("{\"grid\": ").unwrap_err();
        assert_eq!(errs[0].pointer, "/");
        assert!(errs[0].message.contains("line 1"));
    }
}
