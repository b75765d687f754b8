//! Viscous step, one file per scheme: `grid` (explicit 5-point on the MAC grid, the default) and
//! `mps` (the seed's MPS Laplacian on the particles).

pub mod grid;
pub mod mps;

