//! Geometry of the solids: shapes as signed distance functions, the fluid fractions of the
//! cells and faces of the MAC grid they cut, the backward-facing step of a scene, and the
//! time-dependent inflow amplitude.
//!
//! Owns: pure geometry and boundary-data functions (plain data in: no dependency on the scene
//! types). Must not depend on the particles or the solver.

pub mod fraction;
pub mod inflow;
pub mod shape;
pub mod step;

pub use step::step_geometry;
