//! mlemp-core: the numerics of the Mixed Lagrangian-Eulerian Moving Particle method.
//!
//! Particles carry velocity; the predicted velocity is transferred to a MAC grid where the
//! pressure Poisson equation is solved; the correction is interpolated back to the particles.
//! This crate is pure numerics: no async, no network, no files (serde types only).

pub mod scene;
