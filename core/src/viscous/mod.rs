//! Viscous step, one file per scheme: `grid` (explicit 5-point on the MAC grid, the default),
//! `grid_implicit` (backward Euler on the MAC grid, CFL-limited only) and `mps` (the seed's MPS
//! Laplacian on the particles).

pub mod grid;
pub mod implicit;
pub mod mps;
