//! The numerical scheme registries (each choice a named entry).

use serde::{Deserialize, Serialize};

/// Viscous scheme registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum ViscousScheme {
    /// Explicit 5-point Laplacian on the MAC grid after P2G (dt <= 0.5 h^2 / (4 nu)).
    Grid,
    /// Backward-Euler 5-point Laplacian on the MAC grid (factorised per dt; no viscous dt limit).
    /// Default: measured on the cavity at 64^2 it is both cheaper (CFL-limited steps) and closer
    /// to Ghia than the explicit step.
    #[default]
    GridImplicit,
    /// Crank-Nicolson (theta = 1/2) with the same operator, factorisation and incremental
    /// projection as `grid_implicit`: second order in dt (Taylor-Green, core/tests/convergence.rs).
    CrankNicolson,
    /// The seed's MPS Laplacian on the particles, mirror-ghost wall particles.
    Mps,
}

/// Particle-to-grid transfer registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum P2gScheme {
    /// Normalised tent-weight average (default).
    #[default]
    Kernel,
    /// Flat-limit multiquadric RBF on the nearest particle per quadrant.
    RbfMq,
}

/// Grid-to-particle interpolation registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum G2pScheme {
    /// Bilinear on each velocity component's own grid (default).
    #[default]
    Bilinear,
    /// The seed's 4-node MQ interpolant with the eps policy.
    RbfMq,
    /// Root-free translation-invariant limit of the seed scheme.
    RbfBubble,
    /// Anisotropic third-order bubble.
    AnisoBubble,
    /// Bicubic (higher-order reference).
    Bicubic,
    /// Divergence-free matrix-valued MQ kernel.
    Divfree,
    /// Exactly divergence-free MAC-linear interpolant.
    MacLinear,
}

/// Velocity transfer between particles and grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum TransferScheme {
    /// Particles carry a velocity only: P2G of u_p, G2P with the FLIP/PIC blend.
    Flip,
    /// Affine particle-in-cell: particles also carry the velocity gradient C_p of the grid field
    /// at their position; P2G transfers the affine field u_p + C_p (x_f - x_p), so an affine
    /// velocity field survives P2G -> G2P exactly (needs `p2g: kernel` and `g2p: bilinear`:
    /// measured with C_p from the bilinear gradient under another G2P scheme's velocity, the
    /// cavity Re 100 error grew 3-5x, e.g. mac_linear 32² 0.041 against bilinear's 0.012).
    /// The FLIP/PIC blend still applies to u_p (flip = 0 is pure APIC). Default: with
    /// `flip: 0` and the `midpoint` split it met every cavity, channel and step bar measured
    /// (README), reproduces linear (Couette) profiles exactly, and reaches a steady state
    /// without the FLIP blend's particle noise.
    #[default]
    Apic,
    /// Particles as carriers of the grid's local field: each particle sends, to every face in
    /// its tent support, the Catmull-Rom interpolant of the previous grid field (with the
    /// carried half impulse under the `midpoint` split) at the face's departure point through
    /// the particle's linearised flow map, `X = x_p - dt w_p + (I + dt grad w)^-1 (x_f - x_p)`
    /// (`w_p` the velocity it moved with; [`crate::step::p2g::semi_lagrangian`]). Exact for
    /// quadratic fields in any particle arrangement, so the arrangement's change does not
    /// leave the O(h) error per unit time of the linear (`apic`) transfer: the Re 100
    /// Taylor-Green sequence converges at second order (docs/schemes.md). Doubly periodic
    /// boxes without solids only in this build; G2P `bilinear` gives the velocity the
    /// particles move with; `flip` 0.
    SemiLagrangian,
}

/// When in a step the particles receive the pressure impulse `dp = -dt grad p / rho`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum PressureSplit {
    /// All of it at G2P, before they move: the particles carry and move with the end-of-step
    /// velocity (the scheme as first built). First order in time, and dissipative:
    /// the next projection removes an O(dt) gradient part of the advected field, an energy
    /// loss of dt^2 |grad p|^2 per step, a numerical viscosity ~ dt |u|^2 (measured on a
    /// Taylor-Green vortex at 64^2, CFL 1: +11 % of nu at nu = 0.0025; the main error of the
    /// cavity at Re 400-1000). Its damping also hides particle noise: keep it with a nearly
    /// pure FLIP blend (flip 0.995 met the Couette start-up this way).
    End,
    /// The particles carry and move with the mid-step velocity `u + dp / 2` (`dp` here the
    /// impulse of pressure and body force, `dt (f - grad p / rho)`; odd beyond walls, so the
    /// mid-step velocity keeps the no-slip value). At the next step the carried half is taken
    /// off the transferred field and the whole old pressure impulse put on before the viscous
    /// step, so the projection only finds the pressure increment (incremental pressure
    /// correction: the viscous/pressure splitting no longer shifts the steady state with dt,
    /// and a box under gravity comes to rest). Second order in time; the projection no
    /// longer dissipates (Taylor-Green at 64^2, CFL 1: nu_eff = 0.99 nu with `transfer: apic`). The pressure written out is the
    /// physical one. Default (with `transfer: apic` and `flip: 0`).
    #[default]
    Midpoint,
}

/// How the `kernel` P2G treats the true surface of a solid in `solids_method: cut`
/// ([`crate::step::p2g::kernel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum SurfaceP2g {
    /// The particles alone: the face average is one-sided next to the surface (the `apic`
    /// affine part makes it exact for linear fields). Default: measured better
    /// (docs/cylinder.md, "P2G images across the true surface").
    #[default]
    OneSided,
    /// Each particle within one cell of the surface also sends its image mirrored across it
    /// (`x_p - 2 d n`, value `2 a - u_p` with `a` the carried half impulse under `midpoint`,
    /// affine part `-C_p (I - 2 n n^T)`), so the face average sees the no-slip wall.
    Mirrored,
}

/// Shape-parameter policy for the RBF schemes (eps in cell-local units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(tag = "policy", rename_all = "snake_case", deny_unknown_fields)]
pub enum EpsSpec {
    /// The seed's optimum predicted from the outer ring (default).
    #[default]
    Optimum,
    /// A fixed value (local units; |value| <= 0.125, the series' radius of convergence).
    Fixed {
        /// eps in local units.
        value: f64,
    },
    /// The value that makes the ring's test node exact (studies only).
    Exact,
}

/// Radius of convergence of the eps series in local units (branch point of sqrt(1 + 8 eps)).
pub const EPS_SERIES_RADIUS: f64 = 0.125;

/// Numerical schemes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Schemes {
    /// Default: `grid_implicit`.
    pub viscous: ViscousScheme,
    /// Default: `kernel`.
    pub p2g: P2gScheme,
    /// Default: `bilinear`.
    pub g2p: G2pScheme,
    /// FLIP fraction in [0, 1]: u_p = flip (u_p + I(du_g)) + (1 - flip) I(u_g). Default: 0 (pure
    /// APIC; the 0.95 was the best plain-FLIP blend, but with APIC it only adds particle
    /// noise: cavity Re 100 64² no longer reaches the 1e-3 steady test, 26 vs 5.5 CPU s).
    pub flip: f64,
    /// Default: `{"policy": "optimum"}`.
    pub eps: EpsSpec,
    /// Default: `apic`.
    pub transfer: TransferScheme,
    /// Default: `midpoint`.
    pub pressure_split: PressureSplit,
    /// Default: `one_sided` (`mirrored` needs cut-cell solids and `p2g: kernel`).
    pub surface_p2g: SurfaceP2g,
}

impl Default for Schemes {
    fn default() -> Self {
        Schemes {
            viscous: ViscousScheme::GridImplicit,
            p2g: P2gScheme::Kernel,
            g2p: G2pScheme::Bilinear,
            flip: 0.0,
            eps: EpsSpec::Optimum,
            transfer: TransferScheme::Apic,
            pressure_split: PressureSplit::Midpoint,
            surface_p2g: SurfaceP2g::OneSided,
        }
    }
}
