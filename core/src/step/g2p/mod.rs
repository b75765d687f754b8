//! G2P: the corrected grid velocity back to the particles, one file per interpolation scheme
//! of [`G2pScheme`], each a [`G2p`]; the scene's scheme is resolved once at setup through the
//! registry [`ALL`] (a new scheme is one file plus one line there).
//!
//! # Blend
//! Every scheme applies `u_p <- flip (u_p + I_copy(delta)) + (1 - flip) I_mirror(new)` with
//! the same operation order (so `rbf_mq` at eps = 0 equals `bilinear` to rounding), `new` the
//! corrected field, `delta` its change in this step. `I_mirror` sees no-slip mirror ghosts
//! beyond walls, `I_copy` zero-gradient ghosts (as a pressure gradient would; measured: the odd
//! extension of a no-slip increment doubled the cavity error at 32^2, 0.020 vs 0.0087);
//! periodic sides wrap. Under the `midpoint` pressure split the carried half impulse is added
//! after the blend, odd beyond walls. With transfer `apic` (validated with `bilinear` only) the
//! particles' affine parts are set to the bilinear gradient.
//!
//! **Same operator for `new` and `delta`.** Every scheme is linear in the data once its eps is
//! fixed. The data-dependent eps of `rbf_mq` / `divfree` (policy `optimum`) is predicted from
//! `new` and reused for `delta`, so `I(delta) = I(new) - I(old)` holds for the FLIP increment
//! (an eps predicted from the near-zero increment itself would be meaningless: the seed rule is
//! not invariant under `f -> f + C`). The test node (and so the `rbf_bubble` ring) depends on
//! geometry only and is shared too.
//!
//! # Stencils on the MAC grid ([`nodes`])
//! Component-wise schemes ([`scalar`]) interpolate each component on its own face grid:
//! u-nodes at `(i dx, (j + 1/2) dy)`, v-nodes at `((i + 1/2) dx, j dy)`. The particle's cell on
//! that grid has lower-left node `(floor(x/dx - sx), floor(y/dy - sy))` (`s = 0` along the
//! component's normal axis, 1/2 along the tangential one), local `xi = 2 t - 1`. Along the
//! component's normal axis a position is clamped onto `[0, n]` (the wall faces are nodes), as
//! the bilinear sampler does. Positions outside a wall side are clamped onto the wall
//! (periodic sides wrap).
//!
//! Ghost nodes beyond a wall (any depth, so 4x4 stencils and rings work at walls):
//! * tangential direction (u rows beyond the bottom/top walls, v columns beyond left/right):
//!   reflected about the wall, which sits half a cell beyond the last row: row `-1-k` is the
//!   image of row `k`. `Mirror` (velocity): `2 U_wall - f_k`; `Copy` (increment): `f_k`. The
//!   first ghost row is exactly the bilinear sampler's.
//! * normal direction (u beyond the left/right walls, v beyond bottom/top), both ghost modes:
//!   odd reflection about the wall node, `f_{-k} = 2 f_0 - f_k` (f_0 = 0 on a wall: the
//!   normal velocity and, by the Neumann pressure condition, its increment vanish there; and
//!   it keeps linear data linear). The bilinear sampler never needs these.
//! * corners beyond two walls compose both rules (they commute).
//!
//! Solid blocks get no ghost rule here: the faces inside a solid hold the ghost values that
//! [`MacGrid::fill_ghosts`] writes into the grid fields (the mirror `-u` of the adjacent fluid
//! face for the velocity, its copy for the increment, zero deeper inside), and stencils and
//! rings next to a solid read those; the ring rules do not detect a solid in their ring. The
//! particle-divergence diagnostic skips solid cells.
//!
//! # Diagnostics
//! [`G2pInfo`] counts stencils and fallbacks for the schemes that can fall back: `rbf_mq`
//! (one stencil per component per particle), `rbf_bubble` (same; fallback = no eligible ring)
//! and `divfree` (one per particle). The others report zero stencils;
//! [`G2pInfo::fallback_fraction`] is then `None`.
//!
//! # Cost
//! Deterministic (integer counters, no reductions over floats), rayon over particles, no
//! allocation; the per-particle loop is monomorphised per scheme ([`pointwise`]). The ring eps
//! is recomputed per particle (5 loads and a square root), which avoids a per-step buffer.

pub mod aniso_bubble;
pub mod bicubic;
pub mod bilinear;
pub mod divfree;
pub mod mac_linear;
mod nodes;
mod pointwise;
pub mod rbf_bubble;
pub mod rbf_mq;
mod scalar;
#[cfg(test)]
pub(crate) mod tests;

pub use bilinear::G2pPads;

use crate::grid::MacGrid;
use crate::particles::Particles;
use crate::scene::{EpsSpec, G2pScheme};

/// Grid field pair (u-faces, v-faces).
#[derive(Debug, Clone, Copy)]
pub struct FacePair<'a> {
    /// u on the x-faces, L/T.
    pub u: &'a [f64],
    /// v on the y-faces, L/T.
    pub v: &'a [f64],
}

/// Stencil and fallback counts of one G2P call (for the `eps_fallback_fraction` diagnostic).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct G2pInfo {
    /// Stencils whose eps (or ring) rule was applied; 0 for schemes without one.
    pub stencils: u64,
    /// Of those, how many fell back to bilinear (`rbf_mq`, `rbf_bubble`) or to eps = 0
    /// (`divfree`).
    pub fallbacks: u64,
}

impl G2pInfo {
    /// `fallbacks / stencils`, or `None` when the scheme has no fallback rule.
    pub fn fallback_fraction(&self) -> Option<f64> {
        (self.stencils > 0).then(|| self.fallbacks as f64 / self.stencils as f64)
    }
}

impl std::ops::Add for G2pInfo {
    type Output = G2pInfo;
    fn add(self, o: G2pInfo) -> G2pInfo {
        G2pInfo {
            stencils: self.stencils + o.stencils,
            fallbacks: self.fallbacks + o.fallbacks,
        }
    }
}

/// The fields and blend of one G2P call.
#[derive(Debug, Clone, Copy)]
pub struct G2pInput<'a> {
    /// The corrected grid field `u_g`.
    pub new: FacePair<'a>,
    /// Its change in this step, `u_g - u_g_before` (copy ghosts).
    pub delta: FacePair<'a>,
    /// FLIP fraction in [0, 1].
    pub flip: f64,
    /// Transfer `apic`: also set the particles' affine parts.
    pub affine: bool,
    /// Pressure split `midpoint`: the half impulse the particles carry (odd ghosts).
    pub carried: Option<FacePair<'a>>,
}

/// A grid-to-particle interpolation scheme.
pub trait G2p: std::fmt::Debug + Send + Sync {
    /// The scene name of the scheme.
    fn scheme(&self) -> G2pScheme;
    /// Update the particle velocities by the blend of the module docs; the stencil/fallback
    /// counts. `pads` are reused buffers (the `bilinear` fast path's ghost-padded copies).
    fn g2p(
        &self,
        grid: &MacGrid,
        parts: &mut Particles,
        input: G2pInput<'_>,
        pads: &mut G2pPads,
    ) -> G2pInfo;
    /// The interpolant of `new` (no-slip mirror ghosts) at one point, `[u, v]` in L/T.
    fn velocity_at(&self, grid: &MacGrid, new: FacePair<'_>, x: f64, y: f64) -> [f64; 2];
    /// max |div| of the interpolant of `new` at the 4 points (+-1/4, +-1/4) (offsets from the
    /// centre, in cells) of every fluid cell, 1/T; analytic derivatives (within a cell the eps
    /// and test node of the point are held fixed).
    fn max_divergence(&self, grid: &MacGrid, new: FacePair<'_>) -> f64;
    /// The analytic divergence of the interpolant of `new` at one point inside the domain, 1/T.
    fn divergence_at(&self, grid: &MacGrid, new: FacePair<'_>, x: f64, y: f64) -> f64;
}

/// Implement [`G2p`] for a [`pointwise::PointScheme`] through the shared driver.
macro_rules! point_g2p {
    ($t:ty, $scheme:expr) => {
        impl super::G2p for $t {
            fn scheme(&self) -> crate::scene::G2pScheme {
                $scheme
            }

            fn g2p(
                &self,
                grid: &crate::grid::MacGrid,
                parts: &mut crate::particles::Particles,
                input: super::G2pInput<'_>,
                _pads: &mut super::G2pPads,
            ) -> super::G2pInfo {
                super::pointwise::g2p(self, grid, parts, input)
            }

            fn velocity_at(
                &self,
                grid: &crate::grid::MacGrid,
                new: super::FacePair<'_>,
                x: f64,
                y: f64,
            ) -> [f64; 2] {
                super::pointwise::velocity_at(self, grid, new, x, y)
            }

            fn max_divergence(&self, grid: &crate::grid::MacGrid, new: super::FacePair<'_>) -> f64 {
                super::pointwise::max_divergence(self, grid, new)
            }

            fn divergence_at(
                &self,
                grid: &crate::grid::MacGrid,
                new: super::FacePair<'_>,
                x: f64,
                y: f64,
            ) -> f64 {
                super::pointwise::divergence_at(self, grid, new, x, y)
            }
        }
    };
}
pub(crate) use point_g2p;

/// A registry entry: the scheme and its constructor from the eps policy.
#[derive(Clone, Copy)]
pub struct Entry {
    /// The scheme's name in a scene (`schemes.g2p`).
    pub name: &'static str,
    /// The scheme.
    pub scheme: G2pScheme,
    /// Build it for eps policy `schemes.eps` (ignored by the schemes without eps).
    pub make: fn(EpsSpec) -> Box<dyn G2p>,
}

/// Every G2P scheme, in [`G2pScheme`] order.
pub const ALL: [Entry; 7] = [
    Entry {
        name: "bilinear",
        scheme: G2pScheme::Bilinear,
        make: |_| Box::new(bilinear::Bilinear),
    },
    Entry {
        name: "rbf_mq",
        scheme: G2pScheme::RbfMq,
        make: |e| Box::new(rbf_mq::RbfMq::new(e)),
    },
    Entry {
        name: "rbf_bubble",
        scheme: G2pScheme::RbfBubble,
        make: |_| Box::new(rbf_bubble::RbfBubble),
    },
    Entry {
        name: "aniso_bubble",
        scheme: G2pScheme::AnisoBubble,
        make: |_| Box::new(aniso_bubble::AnisoBubble),
    },
    Entry {
        name: "bicubic",
        scheme: G2pScheme::Bicubic,
        make: |_| Box::new(bicubic::Bicubic),
    },
    Entry {
        name: "divfree",
        scheme: G2pScheme::Divfree,
        make: |e| Box::new(divfree::Divfree::new(e)),
    },
    Entry {
        name: "mac_linear",
        scheme: G2pScheme::MacLinear,
        make: |_| Box::new(mac_linear::MacLinear),
    },
];

/// The scheme `scheme` under eps policy `eps`, from [`ALL`].
pub fn resolve(scheme: G2pScheme, eps: EpsSpec) -> Box<dyn G2p> {
    let entry = ALL
        .iter()
        .find(|e| e.scheme == scheme)
        .expect("every G2pScheme has an entry in ALL (test registry_covers_every_scheme)");
    (entry.make)(eps)
}
