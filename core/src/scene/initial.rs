//! The initial condition: a uniform velocity plus an optional vortex.

use serde::{Deserialize, Serialize};

/// Initial condition: a uniform velocity plus an optional vortex, given to the particles (at
/// their seeded positions) and to the grid faces (at the face centres).
///
/// `{"velocity": [0.3, 0.0]}` (uniform), `{"vortex": {"kind": "taylor_green", "amplitude": 1.0}}`
/// (the closed-box Taylor–Green mode, fluid otherwise at rest).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Initial {
    /// Uniform initial velocity [u, v], L/T. Default: `[0, 0]`.
    pub velocity: [f64; 2],
    /// A vortex field added to `velocity`. Default: null (none).
    pub vortex: Option<Vortex>,
}

impl Default for Initial {
    fn default() -> Self {
        Initial {
            velocity: [0.0, 0.0],
            vortex: None,
        }
    }
}

/// A vortex initial field (divergence-free), selected by `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Vortex {
    /// Taylor–Green cellular mode from the stream function
    /// `psi = (A / ky) sin(kx x) sin(ky y)`, `kx = m pi / width`, `ky = n pi / height`:
    ///
    /// `u = A sin(kx x) cos(ky y)`, `v = -A (kx / ky) cos(kx x) sin(ky y)`.
    ///
    /// With `[m, n] = [1, 1]` on the unit square this is the closed-box mode
    /// `u = A sin(pi x) cos(pi y)`, `v = -A cos(pi x) sin(pi y)`: zero normal velocity on all four
    /// walls for any integer `m, n`. On a periodic axis the count must be even (one full
    /// wavelength per two half-waves); `[2, 2]` on a periodic unit square is the classical
    /// decaying Taylor–Green vortex `sin(2 pi x) cos(2 pi y)` (Taylor & Green 1937), whose
    /// amplitude decays as `exp(-nu (kx^2 + ky^2) t)` (core/src/reference/data/analytic.md section
    /// 4).
    TaylorGreen {
        /// Peak of `u`, L/T. Default: 1.
        #[serde(default = "one")]
        amplitude: f64,
        /// Half-wavelengths `[m, n]` across the width and the height, each >= 1 (even on a
        /// periodic axis). Default: `[1, 1]`.
        #[serde(default = "one_one")]
        half_waves: [u32; 2],
    },
}

fn one() -> f64 {
    1.0
}

fn one_one() -> [u32; 2] {
    [1, 1]
}

/// Wavenumbers `[kx, ky]` (1/L) of a Taylor-Green mode with `half_waves` across a `width` x
/// `height` domain, and `[sin kx x, cos kx x, sin ky y, cos ky y]`.
fn tg_phase(half_waves: [u32; 2], x: f64, y: f64, width: f64, height: f64) -> ([f64; 2], [f64; 4]) {
    let kx = half_waves[0] as f64 * std::f64::consts::PI / width;
    let ky = half_waves[1] as f64 * std::f64::consts::PI / height;
    let (sx, cx) = (kx * x).sin_cos();
    let (sy, cy) = (ky * y).sin_cos();
    ([kx, ky], [sx, cx, sy, cy])
}

impl Initial {
    /// The initial velocity at `(x, y)` (L) in a `width` x `height` domain, L/T.
    pub fn velocity_at(&self, x: f64, y: f64, width: f64, height: f64) -> [f64; 2] {
        match self.vortex {
            None => self.velocity,
            Some(Vortex::TaylorGreen {
                amplitude,
                half_waves,
            }) => {
                let ([kx, ky], [sx, cx, sy, cy]) = tg_phase(half_waves, x, y, width, height);
                [
                    self.velocity[0] + amplitude * sx * cy,
                    self.velocity[1] - amplitude * (kx / ky) * cx * sy,
                ]
            }
        }
    }

    /// The gradient `[du/dx, du/dy, dv/dx, dv/dy]` (1/T) of [`Initial::velocity_at`]: the
    /// particles' initial affine part under `transfer: apic`.
    pub fn velocity_gradient_at(&self, x: f64, y: f64, width: f64, height: f64) -> [f64; 4] {
        match self.vortex {
            None => [0.0; 4],
            Some(Vortex::TaylorGreen {
                amplitude,
                half_waves,
            }) => {
                let ([kx, ky], [sx, cx, sy, cy]) = tg_phase(half_waves, x, y, width, height);
                let a = amplitude;
                [
                    a * kx * cx * cy,
                    -a * ky * sx * sy,
                    a * (kx * kx / ky) * sx * sy,
                    -a * kx * cx * cy,
                ]
            }
        }
    }

    /// An upper bound of the initial speed (|velocity| plus the vortex's peak speed), L/T.
    pub fn max_speed(&self, width: f64, height: f64) -> f64 {
        let uniform = self.velocity[0].hypot(self.velocity[1]);
        match self.vortex {
            None => uniform,
            Some(Vortex::TaylorGreen {
                amplitude,
                half_waves,
            }) => {
                let ratio = (half_waves[0] as f64 / width) / (half_waves[1] as f64 / height);
                uniform + amplitude.abs() * ratio.max(1.0)
            }
        }
    }
}
