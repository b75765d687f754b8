//! The pressure phase: `lap p = (rho / dt) div u*` on the fluid cells (Neumann at walls,
//! Dirichlet at outlets), factorised once ([`solver`]), and the correction
//! `u = u* - (dt / rho) grad p` (discretely divergence-free).

pub mod solver;

use crate::grid::MacGrid;
use solver::{PressureSolver, ProjectionInfo};

/// Project `u`, `v` (L/T) with step `dt` (T) and density `rho`, writing the pressure (or its
/// increment) into `p`.
pub fn project(
    solver: &mut PressureSolver,
    grid: &MacGrid,
    u: &mut [f64],
    v: &mut [f64],
    p: &mut [f64],
    dt: f64,
    rho: f64,
) -> ProjectionInfo {
    solver.project(grid, u, v, p, dt, rho)
}
