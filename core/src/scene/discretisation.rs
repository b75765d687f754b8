//! The discretisation: MAC grid resolution and particle seeding.

use serde::{Deserialize, Serialize};

/// MAC grid resolution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct GridSpec {
    /// Cells in x. Default: 64.
    pub nx: usize,
    /// Cells in y. Default: 64.
    pub ny: usize,
}

impl Default for GridSpec {
    fn default() -> Self {
        GridSpec { nx: 64, ny: 64 }
    }
}

/// Particle seeding: a k x k lattice per fluid cell (per_cell = k^2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct ParticleSpec {
    /// Particles per cell at start, a perfect square 1..=64. Default: 4.
    pub per_cell: usize,
    /// Random displacement of each lattice position, as a fraction of the lattice spacing l0,
    /// in [0, 1). Default: 0.
    pub jitter: f64,
    /// Seed of the jitter and reseeding RNG. Default: 1.
    pub seed: u64,
    /// Seed particles only inside this rectangle `[x0, y0, x1, y1]` (L) at start (a stress
    /// test; empty cells are then reseeded by particle management). Default: none (everywhere).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub region: Option<[f64; 4]>,
}

impl Default for ParticleSpec {
    fn default() -> Self {
        ParticleSpec {
            per_cell: 4,
            jitter: 0.0,
            seed: 1,
            region: None,
        }
    }
}
