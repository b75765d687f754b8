//! mlemp-core: the numerics of the Mixed Lagrangian-Eulerian Moving Particle method.
//!
//! Particles carry velocity; the predicted velocity is transferred to a MAC grid where the
//! pressure Poisson equation is solved; the correction is interpolated back to the particles.
//! This crate is pure numerics: no async, no network, no files (serde types only).
//!
//! Layout: [`scene`] (the typed scene) -> [`simulation`] (run loop, stop criteria, checkpoint)
//! drives [`step`] (one step as a pipeline of phases, scheme families resolved once) on the
//! [`model`] state; [`output`] holds every record, field, metric and encoding.

#![warn(missing_docs)]

pub mod boundary;
pub mod cholesky;
pub mod geometry;
pub mod grid;
pub mod input_error;
pub mod interp;
pub mod model;
pub mod output;
pub mod particles;
pub mod reference;
pub mod scene;
pub mod simulation;
pub mod step;

pub use output::{diagnostics, fields, format, metrics};
pub use step::pressure::solver as pressure;

pub use diagnostics::{Diagnostics, Reason, RunSummary, Status, StopCause};
pub use fields::Fields;
pub use particles::Particles;
pub use scene::{Scene, SceneError};
pub use simulation::{
    CancelToken, Checkpoint, Monitor, NoMonitor, RunResult, SetupError, Simulation, StepError,
};
