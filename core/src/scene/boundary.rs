//! One boundary condition per side of the domain.

pub use crate::geometry::inflow::Amplitude;
use serde::{Deserialize, Serialize};

/// The four sides. Default: no-slip walls at rest everywhere.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields, default)]
pub struct Boundaries {
    /// Condition on the top side (y = height).
    pub top: Boundary,
    /// Condition on the bottom side (y = 0).
    pub bottom: Boundary,
    /// Condition on the left side (x = 0).
    pub left: Boundary,
    /// Condition on the right side (x = width).
    pub right: Boundary,
}

/// Which side of the domain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// x = 0.
    Left,
    /// x = width.
    Right,
    /// y = 0.
    Bottom,
    /// y = height.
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
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Boundary {
    /// No-slip wall moving tangentially with `velocity` ([u, v], L/T; the normal component
    /// must be zero). Default velocity: at rest.
    Wall {
        /// Wall velocity [u, v], L/T.
        #[serde(default)]
        velocity: [f64; 2],
    },
    /// Prescribed inflow with mean speed `velocity` (L/T, into the domain; constant or a
    /// function of time, [`Amplitude`]) and a `uniform`, `parabolic` or `linear` profile,
    /// optionally only on the span `[from, to]` of the side (L).
    Inflow {
        /// Shape of the inflow profile (default: uniform).
        #[serde(default)]
        profile: InflowProfile,
        /// Mean inflow speed U(t), into the domain, L/T: a number, or `{"ramp": {"to": U,
        /// "over": T}}`, `{"sine": {"amplitude": A, "omega": w, "phase": phi, "offset": c}}`,
        /// `{"table": [[t, U], ...]}` ([`Amplitude`]). Must stay >= 0 over `[0, t_end]`.
        #[cfg_attr(feature = "utoipa", schema(value_type = crate::geometry::inflow::AmplitudeRepr))]
        velocity: Amplitude,
        /// Start of the inflow span along the side, L (default: the side's start).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        from: Option<f64>,
        /// End of the inflow span along the side, L (default: the side's end).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        to: Option<f64>,
    },
    /// Free-slip wall at rest: zero normal velocity and zero shear (the tangential velocity
    /// has zero normal gradient at the side), for channels that stand in for an unbounded
    /// domain.
    Slip,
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
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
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
