//! The typed scene: everything a run needs, and nothing else.
//!
//! A scene is parsed from JSON ([`Scene::from_json`]), every field has a documented default
//! (the table in `core/src/scene_defaults.json`, tested against [`Scene::default`]) and unit
//! (consistent units: lengths in L, times in T, velocities in L/T, `density` in M/L^2,
//! `viscosity` (dynamic, mu) in M/T; nu = mu / density). Unknown fields are rejected.
//! [`Scene::validate`] returns *all* problems, each with the JSON pointer of the offending
//! field and its value.
//!
//! Owns: the schema and its validation. Must not depend on the solver.

use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The documented defaults, as JSON: the scene `{}` parses to exactly this.
pub const DEFAULT_SCENE_JSON: &str = include_str!("scene_defaults.json");

/// Largest grid accepted by validation (cells), a guard against absurd input.
pub const MAX_CELLS: usize = 4096 * 4096;

/// A complete simulation scene. `Default` = the documented defaults (a 64x64 closed box at rest).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scene {
    /// Short identifier. Default: `"unnamed"`.
    pub name: String,
    /// Free text; cases state their Reynolds-number definition here. Default: `""`.
    pub description: String,
    /// The rectangular domain `[0, width] x [0, height]`.
    pub domain: Domain,
    /// Rectangles blocked out of the domain (cells whose centre lies inside are solid). Default: none.
    pub solids: Vec<Solid>,
    /// Fluid properties.
    pub fluid: Fluid,
    /// Body force per unit mass `[fx, fy]`, L/T^2. Default: `[0, 0]`.
    pub body_force: [f64; 2],
    /// One boundary condition per side.
    pub boundaries: Boundaries,
    /// Initial condition.
    pub initial: Initial,
    /// The Eulerian (MAC) grid.
    pub grid: GridSpec,
    /// Particle seeding.
    pub particles: ParticleSpec,
    /// Time-step control.
    pub time: TimeSpec,
    /// Numerical schemes (each a named registry entry).
    pub schemes: Schemes,
    /// Stop criteria.
    pub stop: Stop,
    /// What to record.
    pub output: Output,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            name: "unnamed".into(),
            description: String::new(),
            domain: Domain::default(),
            solids: Vec::new(),
            fluid: Fluid::default(),
            body_force: [0.0, 0.0],
            boundaries: Boundaries::default(),
            initial: Initial::default(),
            grid: GridSpec::default(),
            particles: ParticleSpec::default(),
            time: TimeSpec::default(),
            schemes: Schemes::default(),
            stop: Stop::default(),
            output: Output::default(),
        }
    }
}

/// The domain box `[0, width] x [0, height]` (L).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Domain {
    /// Width, L. Default: 1.
    pub width: f64,
    /// Height, L. Default: 1.
    pub height: f64,
}

impl Default for Domain {
    fn default() -> Self {
        Domain {
            width: 1.0,
            height: 1.0,
        }
    }
}

/// An axis-aligned solid rectangle `[x0, x1] x [y0, y1]` (L).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solid {
    pub x0: f64,
    pub y0: f64,
    pub x1: f64,
    pub y1: f64,
}

/// Fluid properties.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// The four sides. Default: no-slip walls at rest everywhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Boundaries {
    pub top: Boundary,
    pub bottom: Boundary,
    pub left: Boundary,
    pub right: Boundary,
}

/// Which side of the domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    Left,
    Right,
    Bottom,
    Top,
}

impl Side {
    /// All four sides, in the order of the scene's `boundaries` object.
    pub const ALL: [Side; 4] = [Side::Top, Side::Bottom, Side::Left, Side::Right];

    /// The JSON key of this side.
    pub fn key(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
            Side::Bottom => "bottom",
            Side::Top => "top",
        }
    }

    /// Index (0 = x, 1 = y) of the velocity component normal to this side.
    pub fn normal_axis(self) -> usize {
        match self {
            Side::Left | Side::Right => 0,
            Side::Bottom | Side::Top => 1,
        }
    }
}

impl Boundaries {
    /// The boundary on `side`.
    pub fn get(&self, side: Side) -> &Boundary {
        match side {
            Side::Left => &self.left,
            Side::Right => &self.right,
            Side::Bottom => &self.bottom,
            Side::Top => &self.top,
        }
    }

    /// True when left and right are periodic.
    pub fn periodic_x(&self) -> bool {
        matches!(self.left, Boundary::Periodic) && matches!(self.right, Boundary::Periodic)
    }

    /// True when bottom and top are periodic.
    pub fn periodic_y(&self) -> bool {
        matches!(self.bottom, Boundary::Periodic) && matches!(self.top, Boundary::Periodic)
    }
}

/// A boundary condition on one side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// No-slip wall moving tangentially with `velocity` ([u, v], L/T; the normal component
    /// must be zero). Default velocity: at rest.
    Wall {
        #[serde(default)]
        velocity: [f64; 2],
    },
    /// Prescribed inflow with mean speed `velocity` (L/T, into the domain) and a `uniform` or
    /// `parabolic` profile, optionally only on the span `[from, to]` of the side (L).
    Inflow {
        #[serde(default)]
        profile: InflowProfile,
        velocity: f64,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        from: Option<f64>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        to: Option<f64>,
    },
    /// Outflow: zero normal gradient of velocity, p = 0.
    Outflow,
    /// Periodic; the opposite side must be periodic too.
    Periodic,
}

impl Default for Boundary {
    fn default() -> Self {
        Boundary::Wall {
            velocity: [0.0, 0.0],
        }
    }
}

/// Inflow velocity profile across the inflow span.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InflowProfile {
    /// `U` across the span.
    #[default]
    Uniform,
    /// `6 U (s - from)(to - s) / (to - from)^2` (developed channel flow, maximum 1.5 U).
    Parabolic,
    /// `2 U (s - from) / (to - from)`: zero at `from`, `2 U` at `to` (Couette flow).
    Linear,
}

/// Initial condition: a uniform velocity plus an optional vortex, given to the particles (at
/// their seeded positions) and to the grid faces (at the face centres).
///
/// `{"velocity": [0.3, 0.0]}` (uniform), `{"vortex": {"kind": "taylor_green", "amplitude": 1.0}}`
/// (the closed-box Taylor–Green mode, fluid otherwise at rest).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// amplitude decays as `exp(-nu (kx^2 + ky^2) t)` (refdata/analytic.md section 4).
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

/// MAC grid resolution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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

/// Time-step control: a fixed `dt`, or adaptive from `cfl` and the viscous limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TimeSpec {
    /// Fixed step, T. When set, `cfl` is only used for diagnostics. Default: null (adaptive).
    pub dt: Option<f64>,
    /// Courant number target for the adaptive step: dt = cfl h / |u|max, and with the explicit
    /// viscous schemes also at most half their stability limit (0.5 h^2 / (4 nu) for `grid`).
    /// Default: 0.5.
    pub cfl: f64,
}

impl Default for TimeSpec {
    fn default() -> Self {
        TimeSpec { dt: None, cfl: 0.5 }
    }
}

/// Viscous scheme registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ViscousScheme {
    /// Explicit 5-point Laplacian on the MAC grid after P2G (dt <= 0.5 h^2 / (4 nu)).
    Grid,
    /// Backward-Euler 5-point Laplacian on the MAC grid (factorised per dt; no viscous dt limit).
    /// Default: measured on the cavity at 64^2 it is both cheaper (CFL-limited steps) and closer
    /// to Ghia than the explicit step.
    #[default]
    GridImplicit,
    /// The seed's MPS Laplacian on the particles, mirror-ghost wall particles.
    Mps,
}

/// Particle-to-grid transfer registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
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
}

/// When in a step the particles receive the pressure impulse `dp = -dt grad p / rho`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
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

/// Shape-parameter policy for the RBF schemes (eps in cell-local units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "policy", rename_all = "snake_case", deny_unknown_fields)]
pub enum EpsSpec {
    /// The seed's optimum predicted from the outer ring (default).
    #[default]
    Optimum,
    /// A fixed value (local units; |value| <= 0.125, the series' radius of convergence).
    Fixed { value: f64 },
    /// The value that makes the ring's test node exact (studies only).
    Exact,
}

/// Radius of convergence of the eps series in local units (branch point of sqrt(1 + 8 eps)).
pub const EPS_SERIES_RADIUS: f64 = 0.125;

/// Numerical schemes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Schemes {
    /// Default: `grid_implicit`.
    pub viscous: ViscousScheme,
    /// Default: `kernel`.
    pub p2g: P2gScheme,
    /// Default: `bilinear`.
    pub g2p: G2pScheme,
    /// FLIP fraction in [0, 1]: u_p = flip (u_p + I(du_g)) + (1 - flip) I(u_g). Default: 0 (pure
    /// APIC; the issue's 0.95 was the best plain-FLIP blend, but with APIC it only adds particle
    /// noise: cavity Re 100 64² no longer reaches the 1e-3 steady test, 26 vs 5.5 CPU s).
    pub flip: f64,
    /// Default: `{"policy": "optimum"}`.
    pub eps: EpsSpec,
    /// Default: `apic`.
    pub transfer: TransferScheme,
    /// Default: `midpoint`.
    pub pressure_split: PressureSplit,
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
        }
    }
}

/// Stop criteria; the first one met ends the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Stop {
    /// End time, T. Default: 30.
    pub t_end: f64,
    /// Steady-state tolerance on `steady_residual` (max |du_g| / dt, L/T^2; with
    /// `output.average_over` the change of consecutive window means per unit time). Default: null.
    pub steady_tol: Option<f64>,
    /// Step limit. Default: 200000.
    pub max_steps: u64,
    /// Wall-clock limit, s; reaching it fails the run as `deadline_exceeded`. Default: null.
    pub wall_time_s: Option<f64>,
}

impl Default for Stop {
    fn default() -> Self {
        Stop {
            t_end: 30.0,
            steady_tol: None,
            max_steps: 200_000,
            wall_time_s: None,
        }
    }
}

/// A line probe sampling `n` points from `from` to `to` (L).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    pub name: String,
    pub from: [f64; 2],
    pub to: [f64; 2],
    pub n: usize,
}

/// A published or analytic reference the run is compared against (metrics in result.json).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Reference {
    /// Ghia, Ghia & Shin (1982) cavity tables; `re` in {100, 400, 1000}.
    Ghia1982 { re: u32 },
    /// Plane Couette start-up series (lid = top wall speed, gap = domain height).
    Couette,
    /// Plane Poiseuille start-up series (body force in x, walls at y = 0 and y = height).
    Poiseuille,
    /// Open Couette channel (linear inflow profile, moving top wall, outflow): the steady
    /// profile `U y / H` over the middle third and the first and last tenth of the channel.
    CouetteOpen,
    /// Open Poiseuille channel (parabolic inflow, outflow): the steady parabola with
    /// `u_max = 1.5 U_mean`, compared like `couette_open`.
    PoiseuilleOpen,
    /// Developing channel flow from a uniform inflow: development length (centreline reaching
    /// 0.99 x 1.5 U_mean) against Durst et al. (2005), and the outlet profile.
    Channel,
    /// Backward-facing step (a solid block at the lower left corner, or an inflow span above a
    /// wall on the left side): reattachment length x1/S where the bottom-wall shear changes
    /// sign, against the 2-D references at `re` = U_mean 2h / nu when tabulated (100, 389).
    BackwardFacingStep {
        #[serde(default, skip_serializing_if = "Option::is_none")]
        re: Option<f64>,
    },
}

/// Output control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Report a diagnostics record every `every` steps. Default: 50.
    pub every: u64,
    /// Line probes. Default: none.
    pub probes: Vec<Probe>,
    /// When set, the fields written are the mean over consecutive windows of this length (T),
    /// the last complete one at the end; steady state is judged on the window means. Default: null.
    pub average_over: Option<f64>,
    /// Reference to compute error metrics against. Default: null.
    pub reference: Option<Reference>,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            every: 50,
            probes: Vec::new(),
            average_over: None,
            reference: None,
        }
    }
}

/// One problem with a scene: where (RFC 6901 JSON pointer), what, and the offending value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SceneError {
    /// JSON pointer of the offending field, e.g. `/boundaries/top/velocity`.
    pub pointer: String,
    /// Human-readable description.
    pub message: String,
    /// The offending value (null when the field is missing).
    pub value: Value,
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {} (got {})", self.pointer, self.message, self.value)
    }
}

impl std::error::Error for SceneError {}

fn err(
    pointer: impl Into<String>,
    message: impl Into<String>,
    value: impl Serialize,
) -> SceneError {
    SceneError {
        pointer: pointer.into(),
        message: message.into(),
        value: serde_json::to_value(value).unwrap_or(Value::Null),
    }
}

/// Convert a serde path ("boundaries.top.velocity[1]") into a JSON pointer.
fn path_to_pointer(prefix: &str, path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let mut s = prefix.to_string();
    for seg in path.iter() {
        match seg {
            Segment::Seq { index } => s.push_str(&format!("/{index}")),
            Segment::Map { key } | Segment::Enum { variant: key } => {
                s.push('/');
                s.push_str(&key.replace('~', "~0").replace('/', "~1"));
            }
            Segment::Unknown => {}
        }
    }
    if s.is_empty() { "/".into() } else { s }
}

/// Look up a JSON pointer in `v` (None when absent).
fn lookup<'a>(v: &'a Value, pointer: &str) -> Option<&'a Value> {
    if pointer == "/" {
        return Some(v);
    }
    v.pointer(pointer)
}

impl Scene {
    /// Parse and validate a scene from JSON text.
    ///
    /// # Errors
    /// Every problem found: JSON syntax (pointer `/`), type errors (one per top-level section,
    /// so independent mistakes are all reported), unknown fields, then [`Scene::validate`].
    pub fn from_json(text: &str) -> Result<Scene, Vec<SceneError>> {
        let value: Value = serde_json::from_str(text).map_err(|e| {
            vec![err(
                "/",
                format!(
                    "invalid JSON at line {} column {}: {e}",
                    e.line(),
                    e.column()
                ),
                Value::Null,
            )]
        })?;
        Scene::from_value(&value)
    }

    /// Parse and validate a scene from a JSON value; see [`Scene::from_json`].
    ///
    /// # Errors
    /// As [`Scene::from_json`].
    pub fn from_value(value: &Value) -> Result<Scene, Vec<SceneError>> {
        let scene = Scene::parse_value(value)?;
        let errors = scene.validate();
        if errors.is_empty() {
            Ok(scene)
        } else {
            Err(errors)
        }
    }

    /// Deserialize without the semantic checks of [`Scene::validate`].
    ///
    /// # Errors
    /// Syntax and type errors, one per top-level section.
    pub fn parse_value(value: &Value) -> Result<Scene, Vec<SceneError>> {
        let Some(obj) = value.as_object() else {
            return Err(vec![err("/", "a scene must be a JSON object", value)]);
        };
        let mut errors = Vec::new();
        // Deserialize each top-level section on its own so that independent type errors are
        // all reported (serde stops at the first error within one value).
        let known = Scene::default();
        let known_value = serde_json::to_value(&known).unwrap_or(Value::Null);
        let known_keys: Vec<&str> = known_value
            .as_object()
            .map(|o| o.keys().map(String::as_str).collect())
            .unwrap_or_default();
        for (k, v) in obj {
            if !known_keys.contains(&k.as_str()) {
                errors.push(err(
                    format!("/{k}"),
                    format!(
                        "unknown field `{k}`, expected one of {}",
                        known_keys.join(", ")
                    ),
                    v,
                ));
                continue;
            }
            let mut single = serde_json::Map::new();
            single.insert(k.clone(), v.clone());
            let r: Result<Scene, _> = serde_path_to_error::deserialize(Value::Object(single));
            if let Err(e) = r {
                let pointer = path_to_pointer("", e.path());
                let offending = lookup(value, &pointer).cloned().unwrap_or(Value::Null);
                errors.push(SceneError {
                    pointer,
                    message: e.inner().to_string(),
                    value: offending,
                });
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        serde_json::from_value(value.clone())
            .map_err(|e| vec![err("/", e.to_string(), Value::Null)])
    }

    /// Kinematic viscosity nu, L^2/T.
    pub fn nu(&self) -> f64 {
        self.fluid.nu()
    }

    /// Cell sizes (dx, dy), L.
    pub fn cell_size(&self) -> (f64, f64) {
        (
            self.domain.width / self.grid.nx.max(1) as f64,
            self.domain.height / self.grid.ny.max(1) as f64,
        )
    }

    /// True when the centre of cell (i, j) lies inside a solid rectangle.
    pub fn cell_is_solid(&self, i: usize, j: usize) -> bool {
        let (dx, dy) = self.cell_size();
        let x = (i as f64 + 0.5) * dx;
        let y = (j as f64 + 0.5) * dy;
        self.solids
            .iter()
            .any(|s| x > s.x0 && x < s.x1 && y > s.y0 && y < s.y1)
    }

    /// All semantic problems of the scene (empty when it can be run).
    pub fn validate(&self) -> Vec<SceneError> {
        let mut e = Vec::new();
        let pos = |x: f64| x.is_finite() && x > 0.0;
        let fin2 = |v: [f64; 2]| v[0].is_finite() && v[1].is_finite();

        if self.name.trim().is_empty() {
            e.push(err("/name", "must not be empty", &self.name));
        }
        if !pos(self.domain.width) {
            e.push(err(
                "/domain/width",
                "must be a positive finite length",
                self.domain.width,
            ));
        }
        if !pos(self.domain.height) {
            e.push(err(
                "/domain/height",
                "must be a positive finite length",
                self.domain.height,
            ));
        }
        if !pos(self.fluid.density) {
            e.push(err(
                "/fluid/density",
                "must be positive",
                self.fluid.density,
            ));
        }
        if !(self.fluid.viscosity.is_finite() && self.fluid.viscosity >= 0.0) {
            e.push(err(
                "/fluid/viscosity",
                "dynamic viscosity must be >= 0",
                self.fluid.viscosity,
            ));
        }
        if !fin2(self.body_force) {
            e.push(err("/body_force", "must be finite", self.body_force));
        }
        if !fin2(self.initial.velocity) {
            e.push(err(
                "/initial/velocity",
                "must be finite",
                self.initial.velocity,
            ));
        }
        if let Some(Vortex::TaylorGreen {
            amplitude,
            half_waves,
        }) = self.initial.vortex
        {
            if !amplitude.is_finite() {
                e.push(err(
                    "/initial/vortex/amplitude",
                    "must be finite",
                    amplitude,
                ));
            }
            let periodic = [self.boundaries.periodic_x(), self.boundaries.periodic_y()];
            for (axis, (&m, &per)) in half_waves.iter().zip(&periodic).enumerate() {
                if m == 0 || m > 4096 {
                    e.push(err(
                        format!("/initial/vortex/half_waves/{axis}"),
                        "must be in 1..=4096",
                        m,
                    ));
                } else if per && m % 2 != 0 {
                    e.push(err(
                        format!("/initial/vortex/half_waves/{axis}"),
                        "must be even on a periodic axis (a whole number of wavelengths)",
                        m,
                    ));
                }
            }
        }

        // Grid.
        let grid_ok = self.grid.nx >= 2 && self.grid.ny >= 2;
        if self.grid.nx < 2 {
            e.push(err("/grid/nx", "needs at least 2 cells", self.grid.nx));
        }
        if self.grid.ny < 2 {
            e.push(err("/grid/ny", "needs at least 2 cells", self.grid.ny));
        }
        if grid_ok && self.grid.nx.saturating_mul(self.grid.ny) > MAX_CELLS {
            e.push(err(
                "/grid",
                format!("at most {MAX_CELLS} cells"),
                serde_json::json!({"nx": self.grid.nx, "ny": self.grid.ny}),
            ));
        }

        // Particles.
        let k = (self.particles.per_cell as f64).sqrt().round() as usize;
        if self.particles.per_cell == 0
            || self.particles.per_cell > 64
            || k * k != self.particles.per_cell
        {
            e.push(err(
                "/particles/per_cell",
                "must be a perfect square k^2 with 1 <= k^2 <= 64",
                self.particles.per_cell,
            ));
        }
        if !(self.particles.jitter.is_finite() && (0.0..1.0).contains(&self.particles.jitter)) {
            e.push(err(
                "/particles/jitter",
                "must be in [0, 1)",
                self.particles.jitter,
            ));
        }
        if let Some(r) = self.particles.region {
            let inside = r.iter().all(|v| v.is_finite())
                && r[0] < r[2]
                && r[1] < r[3]
                && r[0] >= 0.0
                && r[1] >= 0.0
                && r[2] <= self.domain.width
                && r[3] <= self.domain.height;
            if !inside {
                e.push(err(
                    "/particles/region",
                    "must be [x0, y0, x1, y1] with x0 < x1, y0 < y1 inside the domain",
                    r,
                ));
            }
        }

        // Time.
        if let Some(dt) = self.time.dt
            && !pos(dt)
        {
            e.push(err(
                "/time/dt",
                "must be positive (or null for adaptive)",
                dt,
            ));
        }
        if !(self.time.cfl.is_finite() && self.time.cfl > 0.0 && self.time.cfl <= 10.0) {
            e.push(err("/time/cfl", "must be in (0, 10]", self.time.cfl));
        }

        // Schemes.
        if !(self.schemes.flip.is_finite() && (0.0..=1.0).contains(&self.schemes.flip)) {
            e.push(err("/schemes/flip", "must be in [0, 1]", self.schemes.flip));
        }
        if self.schemes.viscous == ViscousScheme::Mps
            && (self.schemes.transfer != TransferScheme::Flip
                || self.schemes.pressure_split != PressureSplit::End)
        {
            e.push(err(
                "/schemes/viscous",
                "mps is validated with transfer: flip and pressure_split: end only (cavity Re \
                 100 64²: 0.019 / 0.022 against Ghia; with apic + midpoint 0.027 / 0.113)",
                "mps",
            ));
        }
        if self.schemes.transfer == TransferScheme::Apic
            && (self.schemes.p2g != P2gScheme::Kernel || self.schemes.g2p != G2pScheme::Bilinear)
        {
            e.push(err(
                "/schemes/transfer",
                "apic needs p2g: kernel and g2p: bilinear (its affine part is the bilinear \
                 gradient); use transfer: flip with the other transfer schemes",
                "apic",
            ));
        }
        if let EpsSpec::Fixed { value } = self.schemes.eps
            && !(value.is_finite() && value.abs() <= EPS_SERIES_RADIUS)
        {
            e.push(err(
                    "/schemes/eps/value",
                    format!(
                        "|eps| must be <= {EPS_SERIES_RADIUS} (local units): the eps series diverges beyond it"
                    ),
                    value,
                ));
        }

        // Stop.
        if !pos(self.stop.t_end) {
            e.push(err("/stop/t_end", "must be positive", self.stop.t_end));
        }
        if let Some(tol) = self.stop.steady_tol
            && !pos(tol)
        {
            e.push(err("/stop/steady_tol", "must be positive (or null)", tol));
        }
        if self.stop.max_steps == 0 {
            e.push(err(
                "/stop/max_steps",
                "must be at least 1",
                self.stop.max_steps,
            ));
        }
        if let Some(w) = self.stop.wall_time_s
            && !pos(w)
        {
            e.push(err("/stop/wall_time_s", "must be positive (or null)", w));
        }

        // Output.
        if self.output.every == 0 {
            e.push(err(
                "/output/every",
                "must be at least 1",
                self.output.every,
            ));
        }
        if let Some(avg) = self.output.average_over
            && (!pos(avg) || (self.stop.t_end.is_finite() && avg >= self.stop.t_end))
        {
            e.push(err(
                "/output/average_over",
                "must be positive and shorter than stop.t_end",
                avg,
            ));
        }
        let mut names: Vec<&str> = Vec::new();
        for (i, p) in self.output.probes.iter().enumerate() {
            let base = format!("/output/probes/{i}");
            if p.name.trim().is_empty() {
                e.push(err(format!("{base}/name"), "must not be empty", &p.name));
            } else if names.contains(&p.name.as_str()) {
                e.push(err(
                    format!("{base}/name"),
                    "probe names must be unique",
                    &p.name,
                ));
            }
            names.push(&p.name);
            if p.n < 2 || p.n > 100_000 {
                e.push(err(format!("{base}/n"), "must be in 2..=100000", p.n));
            }
            for (key, pt) in [("from", p.from), ("to", p.to)] {
                let inside = fin2(pt)
                    && pt[0] >= 0.0
                    && pt[0] <= self.domain.width
                    && pt[1] >= 0.0
                    && pt[1] <= self.domain.height;
                if !inside {
                    e.push(err(
                        format!("{base}/{key}"),
                        "point must lie inside the domain",
                        pt,
                    ));
                }
            }
        }
        let inflow = Side::ALL
            .iter()
            .any(|&s| matches!(self.boundaries.get(s), Boundary::Inflow { .. }));
        match self.output.reference {
            Some(Reference::Channel | Reference::PoiseuilleOpen) if !inflow => e.push(err(
                "/output/reference/kind",
                "this reference needs an inflow boundary (its mean speed sets the scale)",
                self.output.reference,
            )),
            Some(Reference::BackwardFacingStep { .. })
                if crate::geometry::step::step_geometry(
                    self.solids.iter().map(|s| [s.x0, s.y0, s.x1, s.y1]),
                    self.domain.height,
                    match &self.boundaries.left {
                        Boundary::Inflow { from, .. } => *from,
                        _ => None,
                    },
                )
                .is_none() =>
            {
                e.push(err(
                    "/output/reference/kind",
                    "a backward-facing step needs a solid at the lower-left corner or a left \
                     inflow span starting above the bottom",
                    self.output.reference,
                ))
            }
            _ => {}
        }
        if let Some(Reference::Ghia1982 { re }) = self.output.reference
            && ![100, 400, 1000].contains(&re)
        {
            e.push(err(
                "/output/reference/re",
                "Ghia et al. (1982) tables used here exist for Re 100, 400, 1000",
                re,
            ));
        }

        self.validate_boundaries(&mut e);
        self.validate_solids(&mut e, grid_ok);
        e
    }

    fn validate_boundaries(&self, e: &mut Vec<SceneError>) {
        let b = &self.boundaries;
        let has_outflow = Side::ALL
            .iter()
            .any(|&s| matches!(b.get(s), Boundary::Outflow));
        for side in Side::ALL {
            if matches!(b.get(side), Boundary::Inflow { .. }) && !has_outflow {
                e.push(err(
                    format!("/boundaries/{}/type", side.key()),
                    "an inflow needs an outflow somewhere: the volume entering must be able to leave",
                    "inflow",
                ));
            }
            let base = format!("/boundaries/{}", side.key());
            let opposite = match side {
                Side::Left => &b.right,
                Side::Right => &b.left,
                Side::Bottom => &b.top,
                Side::Top => &b.bottom,
            };
            match b.get(side) {
                Boundary::Wall { velocity } => {
                    if !(velocity[0].is_finite() && velocity[1].is_finite()) {
                        e.push(err(format!("{base}/velocity"), "must be finite", velocity));
                    } else if velocity[side.normal_axis()] != 0.0 {
                        e.push(err(
                            format!("{base}/velocity"),
                            "a wall can only move tangentially: its normal component must be 0",
                            velocity,
                        ));
                    }
                }
                Boundary::Periodic => {
                    if !matches!(opposite, Boundary::Periodic) {
                        e.push(err(
                            format!("{base}/type"),
                            "periodic on one side only: the opposite side must be periodic too",
                            "periodic",
                        ));
                    }
                }
                Boundary::Inflow {
                    velocity, from, to, ..
                } => {
                    if !pos_f(*velocity) {
                        e.push(err(
                            format!("{base}/velocity"),
                            "inflow mean speed must be positive (into the domain)",
                            velocity,
                        ));
                    }
                    let len = match side {
                        Side::Left | Side::Right => self.domain.height,
                        Side::Bottom | Side::Top => self.domain.width,
                    };
                    let f = from.unwrap_or(0.0);
                    let t = to.unwrap_or(len);
                    if !(f.is_finite() && t.is_finite() && f >= 0.0 && t <= len && f < t) {
                        e.push(err(
                            format!("{base}/from"),
                            format!("inflow span must satisfy 0 <= from < to <= {len}"),
                            serde_json::json!({"from": from, "to": to}),
                        ));
                    }
                }
                Boundary::Outflow => {}
            }
        }
    }

    fn validate_solids(&self, e: &mut Vec<SceneError>, grid_ok: bool) {
        for (i, s) in self.solids.iter().enumerate() {
            let ok = [s.x0, s.y0, s.x1, s.y1].iter().all(|v| v.is_finite())
                && s.x0 < s.x1
                && s.y0 < s.y1
                && s.x0 >= 0.0
                && s.y0 >= 0.0
                && s.x1 <= self.domain.width
                && s.y1 <= self.domain.height;
            if !ok {
                e.push(err(
                    format!("/solids/{i}"),
                    "a solid must satisfy x0 < x1, y0 < y1 and lie inside the domain",
                    s,
                ));
            }
        }
        if grid_ok
            && !self.solids.is_empty()
            && self.grid.nx.saturating_mul(self.grid.ny) <= MAX_CELLS
        {
            let fluid = (0..self.grid.ny)
                .flat_map(|j| (0..self.grid.nx).map(move |i| (i, j)))
                .filter(|&(i, j)| !self.cell_is_solid(i, j))
                .count();
            if fluid == 0 {
                e.push(err(
                    "/solids",
                    "the solids cover every cell: no fluid left",
                    &self.solids,
                ));
            }
        }
    }
}

fn pos_f(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// Apply `--set path=value` overrides (dotted path, e.g. `grid.nx=32`, `boundaries.top.velocity=[1,0]`)
/// to a scene's JSON value before parsing. `value` is parsed as JSON, else taken as a string.
///
/// # Errors
/// A message naming the override when the path cannot be followed (a non-object on the way).
pub fn apply_override(scene: &mut Value, assignment: &str) -> Result<(), String> {
    let (path, raw) = assignment
        .split_once('=')
        .ok_or_else(|| format!("override `{assignment}` must look like path=value"))?;
    let new: Value = serde_json::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_string()));
    let keys: Vec<&str> = path.split('.').filter(|k| !k.is_empty()).collect();
    if keys.is_empty() {
        return Err(format!("override `{assignment}` has an empty path"));
    }
    let mut cur = scene;
    for (n, key) in keys.iter().enumerate() {
        let obj = cur.as_object_mut().ok_or_else(|| {
            format!(
                "override `{assignment}`: `{}` is not an object",
                keys[..n].join(".")
            )
        })?;
        if n + 1 == keys.len() {
            obj.insert((*key).to_string(), new);
            return Ok(());
        }
        cur = obj
            .entry((*key).to_string())
            .or_insert_with(|| Value::Object(serde_json::Map::new()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_matches_documented_defaults() {
        let documented: Scene = serde_json::from_str(DEFAULT_SCENE_JSON).unwrap();
        assert_eq!(documented, Scene::default());
        let empty: Scene = Scene::from_json("{}").unwrap();
        assert_eq!(empty, Scene::default());
        // and the documented file lists every field (serialising the default reproduces it)
        let a: Value = serde_json::from_str(DEFAULT_SCENE_JSON).unwrap();
        let b = serde_json::to_value(Scene::default()).unwrap();
        assert_eq!(a, b);
    }

    #[test]
    fn apic_needs_the_kernel_p2g() {
        let ok = Scene::from_json(r#"{"schemes": {"transfer": "apic", "flip": 0.0}}"#).unwrap();
        assert!(ok.validate().is_empty());
        let e =
            Scene::from_json(r#"{"schemes": {"transfer": "apic", "p2g": "rbf_mq"}}"#).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/schemes/transfer");
        let e =
            Scene::from_json(r#"{"schemes": {"transfer": "apic", "g2p": "divfree"}}"#).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/schemes/transfer");
        let ok = r#"{"schemes": {"transfer": "flip", "flip": 0.95, "g2p": "divfree"}}"#;
        assert!(Scene::from_json(ok).unwrap().validate().is_empty());
        let e = Scene::from_json(r#"{"schemes": {"viscous": "mps"}}"#).unwrap_err();
        assert_eq!(e.len(), 1, "{e:?}");
        assert_eq!(e[0].pointer, "/schemes/viscous");
        let ok = r#"{"schemes": {"viscous": "mps", "transfer": "flip", "pressure_split": "end"}}"#;
        assert!(Scene::from_json(ok).unwrap().validate().is_empty());
        assert!(Scene::from_json(r#"{"schemes": {"pressure_split": "halfway"}}"#).is_err());
    }

    #[test]
    fn twelve_mistakes_twelve_errors() {
        let text = r#"{
            "domain": {"width": -1.0, "height": 1.0},
            "fluid": {"density": 1.0, "viscosity": -0.01},
            "grid": {"nx": 0, "ny": 32},
            "particles": {"per_cell": 3, "jitter": 1.5},
            "time": {"dt": -0.1, "cfl": 0.5},
            "schemes": {"flip": 1.2, "eps": {"policy": "fixed", "value": 0.5}},
            "boundaries": {
                "top": {"type": "wall", "velocity": [1.0, 0.3]},
                "left": {"type": "periodic"}
            },
            "stop": {"t_end": 0.0},
            "output": {"every": 0}
        }"#;
        let errs = Scene::from_json(text).unwrap_err();
        let mut pointers: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        pointers.sort();
        let mut expected = vec![
            "/domain/width",
            "/fluid/viscosity",
            "/grid/nx",
            "/particles/per_cell",
            "/particles/jitter",
            "/time/dt",
            "/schemes/flip",
            "/schemes/eps/value",
            "/boundaries/top/velocity",
            "/boundaries/left/type",
            "/stop/t_end",
            "/output/every",
        ];
        expected.sort();
        assert_eq!(pointers, expected, "{errs:#?}");
        let top = errs
            .iter()
            .find(|e| e.pointer == "/boundaries/top/velocity")
            .unwrap();
        assert_eq!(top.value, serde_json::json!([1.0, 0.3]));
    }

    #[test]
    fn type_errors_are_reported_per_section_with_pointers() {
        let text = r#"{"grid": {"nx": "many"}, "fluid": {"viscosity": true}, "bogus": 1,
                       "boundaries": {"top": {"type": "wal"}}}"#;
        let errs = Scene::from_json(text).unwrap_err();
        let pointers: Vec<&str> = errs.iter().map(|e| e.pointer.as_str()).collect();
        assert!(pointers.contains(&"/grid/nx"), "{errs:#?}");
        assert!(pointers.contains(&"/fluid/viscosity"), "{errs:#?}");
        assert!(pointers.contains(&"/bogus"), "{errs:#?}");
        assert!(
            pointers.iter().any(|p| p.starts_with("/boundaries/top")),
            "{errs:#?}"
        );
        let nx = errs.iter().find(|e| e.pointer == "/grid/nx").unwrap();
        assert_eq!(nx.value, serde_json::json!("many"));
    }

    #[test]
    fn unknown_nested_fields_are_rejected() {
        let errs = Scene::from_json(r#"{"grid": {"nx": 8, "ny": 8, "nz": 4}}"#).unwrap_err();
        assert_eq!(errs.len(), 1);
        assert!(errs[0].message.contains("nz"), "{errs:?}");
    }

    #[test]
    fn solids_covering_the_domain_are_rejected() {
        let text =
            r#"{"grid": {"nx": 4, "ny": 4}, "solids": [{"x0": 0, "y0": 0, "x1": 1, "y1": 1}]}"#;
        let errs = Scene::from_json(text).unwrap_err();
        assert!(errs.iter().any(|e| e.pointer == "/solids"), "{errs:?}");
    }

    #[test]
    fn invalid_json_names_line_and_column() {
        let errs = Scene::from_json("{\"grid\": ").unwrap_err();
        assert_eq!(errs[0].pointer, "/");
        assert!(errs[0].message.contains("line 1"));
    }

    #[test]
    fn overrides_follow_dotted_paths() {
        let mut v = serde_json::json!({"grid": {"nx": 64}});
        apply_override(&mut v, "grid.nx=32").unwrap();
        apply_override(&mut v, "schemes.g2p=bicubic").unwrap();
        apply_override(&mut v, "schemes.transfer=flip").unwrap();
        apply_override(
            &mut v,
            "boundaries.top={\"type\":\"wall\",\"velocity\":[2,0]}",
        )
        .unwrap();
        let s = Scene::from_value(&v).unwrap();
        assert_eq!(s.grid.nx, 32);
        assert_eq!(s.schemes.g2p, G2pScheme::Bicubic);
        assert_eq!(
            s.boundaries.top,
            Boundary::Wall {
                velocity: [2.0, 0.0]
            }
        );
        assert!(apply_override(&mut v, "grid.nx.deep=1").is_err());
        assert!(apply_override(&mut v, "novalue").is_err());
    }
}
