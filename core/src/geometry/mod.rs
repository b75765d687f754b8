//! Geometry of the scene's solids (plain data: no dependency on the scene types).

pub mod step;

pub use step::step_geometry;
