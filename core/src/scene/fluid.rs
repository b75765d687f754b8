//! Fluid properties.

use serde::{Deserialize, Serialize};

/// Fluid properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Fluid {
    /// Density rho, M/L^2. Default: 1.
    pub density: f64,
    /// Dynamic viscosity mu, M/T (nu = mu / rho). Zero is allowed (inviscid). Default: 0.01.
    pub viscosity: f64,
}

impl Default for Fluid {
    fn default() -> Self {
        Fluid {
            density: 1.0,
            viscosity: 0.01,
        }
    }
}

impl Fluid {
    /// Kinematic viscosity nu = mu / rho, L^2/T.
    pub fn nu(&self) -> f64 {
        self.viscosity / self.density
    }
}
