//! Geometry of the scene's solids.

pub mod step;

pub use step::step_geometry;
