//! mlemp-core: the numerics of the Mixed Lagrangian-Eulerian Moving Particle method.
//!
//! Particles carry velocity; the predicted velocity is transferred to a MAC grid where the
//! pressure Poisson equation is solved; the correction is interpolated back to the particles.
//! This crate is pure numerics: no async, no network, no files (serde types only).

pub mod boundary;
pub mod cholesky;
pub mod diagnostics;
pub mod fields;
pub mod format;
pub mod geometry;
pub mod grid;
pub mod interp;
pub mod metrics;
pub mod output;
pub mod particles;
pub mod pressure;
pub mod reference;
pub mod scene;
pub mod simulation;
pub mod stepper;
pub mod transfer;
pub mod viscous;

pub use diagnostics::{Diagnostics, Reason, RunSummary, Status, StopCause};
pub use fields::Fields;
pub use particles::Particles;
pub use scene::{Scene, SceneError};
pub use simulation::{
    CancelToken, Checkpoint, Monitor, NoMonitor, RunResult, SetupError, Simulation, StepError,
};
