//! The outputs of a run: instantaneous and window-mean fields, line probes, error metrics
//! (defined in [`crate::output::metrics`]) and result.json.

use super::{Simulation, VERSION};
use crate::output::diagnostics::{RunSummary, Status};
use crate::output::fields::{self, CentreSampler, Fields, GridInfo, ProbeResult};
use crate::output::metrics::{periodic_dfg_metrics, reference_metrics};
use crate::output::result::RunResult;
use std::collections::BTreeMap;

impl Simulation {
    /// The instantaneous cell-centred field `kind` alone (NaN in solids), row-major
    /// `nx * ny`: the same values as that member of [`Simulation::fields`], at a fifth of
    /// the cost or less (what a live frame needs).
    pub fn field(&self, kind: fields::FieldKind) -> Vec<f64> {
        let m = &self.model;
        fields::cell_field(&m.grid, &m.u, &m.v, &m.p, kind)
    }

    /// Geometry of the fields.
    pub fn grid_info(&self) -> GridInfo {
        GridInfo::of(&self.model.grid)
    }

    /// Instantaneous cell-centred fields.
    pub fn fields(&self) -> Fields {
        Fields {
            grid: self.grid_info(),
            t: self.model.clock.time,
            step: self.model.clock.iteration,
            averaged: false,
            fields: fields::cell_centred(
                &self.model.grid,
                &self.model.u,
                &self.model.v,
                &self.model.p,
            ),
        }
    }

    /// The fields a run directory records: the last complete window mean when
    /// `output.average_over` is set (and one exists), else the instantaneous fields.
    pub fn output_fields(&self) -> Fields {
        if let Some(Some((u, v, p, t))) = self.model.averager.as_ref().map(|a| a.last.as_ref()) {
            return Fields {
                grid: GridInfo::of(&self.model.grid),
                t: *t,
                step: self.model.clock.iteration,
                averaged: true,
                fields: fields::cell_centred(&self.model.grid, u, v, p),
            };
        }
        self.fields()
    }

    /// The scene's line probes, sampled on the output fields.
    pub fn probes(&self) -> BTreeMap<String, ProbeResult> {
        let f = self.output_fields();
        let sampler = CentreSampler::new(&self.model.grid, &f.fields);
        self.scene
            .output
            .probes
            .iter()
            .map(|p| (p.name.clone(), fields::probe(&sampler, p.from, p.to, p.n)))
            .collect()
    }

    /// Error metrics against the scene's `output.reference` (empty without one), and the
    /// flux balance and particle volume of open domains.
    pub fn metrics(&self) -> BTreeMap<String, f64> {
        let mut m = BTreeMap::new();
        if self.scene.output.reference.is_none() {
            return m;
        }
        let grid = &self.model.grid;
        m = reference_metrics(&self.scene, grid, &self.output_fields(), &self.fields());
        if let Some(h) = &self.history {
            m.extend(periodic_dfg_metrics(&self.scene, h));
        }
        if self.model.grid.is_open() {
            let q_in = self.model.grid.inflow_flux();
            m.insert("flux_in".into(), q_in);
            let (u, v) = self.model.out_faces();
            let q_out = self.model.grid.outflow_flux(u, v);
            m.insert("flux_out".into(), q_out);
            if q_in > 0.0 {
                m.insert("flux_imbalance".into(), (q_in - q_out).abs() / q_in);
            }
            m.insert("particle_volume".into(), self.model.particle_volume());
        }
        m
    }

    /// Assemble result.json for a finished run (`cpu_s` from the caller).
    pub fn result(&self, summary: &RunSummary, cpu_s: Option<f64>) -> RunResult {
        let ok = summary.status == Status::Succeeded;
        RunResult {
            status: summary.status,
            reason: summary.reason,
            stopped_by: summary.stopped_by,
            message: summary.message.clone(),
            steps: summary.steps,
            t: summary.t,
            wall_s: summary.wall_s,
            cpu_s,
            version: VERSION.into(),
            last: self.last,
            probes: if ok { self.probes() } else { BTreeMap::new() },
            metrics: if ok { self.metrics() } else { BTreeMap::new() },
            points: self.points.clone(),
        }
    }
}
