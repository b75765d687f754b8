//! The model state one step advances: grid, particles, the corrected grid velocity and the
//! pressure, the clock, the inflow particle source and the running window means. Owns data
//! only; the step ([`crate::step`]) changes it, the run controller ([`crate::simulation`])
//! decides when.

use crate::boundary::Injector;
use crate::grid::MacGrid;
use crate::particles::Particles;
use serde::{Deserialize, Serialize};

/// The model clock (time, iteration, last dt).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    /// Model time, T.
    pub time: f64,
    /// Steps taken.
    pub iteration: u64,
    /// The last step's size, T.
    pub last_dt: f64,
}

/// A complete window mean: (u faces, v faces, cell pressure, window end time).
pub type WindowMean = (Vec<f64>, Vec<f64>, Vec<f64>, f64);

/// Running time-window means of the face fields (for `output.average_over`).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Averager {
    /// Window length, T.
    pub window: f64,
    /// Index of the window being accumulated.
    pub index: u64,
    /// Time accumulated in the current window, T.
    pub acc_t: f64,
    /// dt-weighted sums of u, v, p in the current window.
    pub acc_u: Vec<f64>,
    /// See `acc_u`.
    pub acc_v: Vec<f64>,
    /// See `acc_u`.
    pub acc_p: Vec<f64>,
    /// Last complete window mean: (u faces, v faces, p, window end time).
    pub last: Option<WindowMean>,
    /// max |mean_k - mean_{k-1}| / window over u and v, once two windows are complete.
    pub residual: Option<f64>,
}

/// The state of a run.
#[derive(Debug)]
pub struct Model {
    /// The MAC grid (cell flags, boundary conditions).
    pub grid: MacGrid,
    /// The particles, filed by cell.
    pub parts: Particles,
    /// Corrected grid velocity on the x-faces, L/T.
    pub u: Vec<f64>,
    /// Corrected grid velocity on the y-faces, L/T.
    pub v: Vec<f64>,
    /// Cell pressure (the physical one), M/(L T^2).
    pub p: Vec<f64>,
    /// The clock.
    pub clock: Clock,
    /// Lattice size k of the seeding (per_cell = k^2).
    pub k: usize,
    /// Particle source at inflows.
    pub injector: Injector,
    /// Window means (with `output.average_over`).
    pub averager: Option<Averager>,
}

impl Model {
    /// Area one particle of the initial lattice stands for, L^2.
    pub fn particle_area(&self) -> f64 {
        let k = self.k as f64;
        self.grid.dx * self.grid.dy / (k * k)
    }

    /// The particles' share of the fluid area (1 when each stands for its lattice area).
    pub fn particle_volume(&self) -> f64 {
        self.parts.len() as f64 * self.particle_area() / self.grid.fluid_area()
    }

    /// The face fields the outputs are computed from (window mean when averaging).
    pub fn out_faces(&self) -> (&[f64], &[f64]) {
        match self.averager.as_ref().and_then(|a| a.last.as_ref()) {
            Some((u, v, _, _)) => (u, v),
            None => (&self.u, &self.v),
        }
    }
}
