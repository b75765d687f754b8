//! The physical range table: magnitudes a scene may have, so that every product the solver
//! forms stays finite and every run ends in a bounded number of steps.
//!
//! The units are the user's (consistent, see the scene docs); the bounds below are chosen
//! so that squares, reciprocals and products of lengths, speeds and viscosities stay many
//! orders of magnitude inside the double range (about 1e±308) for any grid up to
//! [`super::MAX_CELLS`] cells, while any laboratory or geophysical scene in SI units fits:
//!
//! | quantity | range |
//! |---|---|
//! | domain width, height | `[1e-6, 1e6]` L |
//! | cell aspect ratio dx / dy | `[1e-3, 1e3]` |
//! | density | `[1e-6, 1e6]` M/L^2 |
//! | every speed (largest component of a wall or initial velocity, inflow mean speed (its largest over `[0, t_end]`), vortex amplitude) | `<= 1e6` L/T |
//! | body-force speed `sqrt(|f| L)` (L the longer side) | `<= 1e6` L/T |
//! | cell Reynolds number `U h / nu` (U the scene's velocity scale, h the smaller cell side) | `>= 1e-6` when nu > 0 |
//! | estimated steps `t_end / dt` | `<= 1e6 x stop.max_steps` |
//!
//! The step estimate uses the first step's size: the fixed `time.dt`, or
//! `cfl h / U` and, for the explicit viscous schemes, half their stability limit
//! (`grid`: `1 / (4 nu (1/dx^2 + 1/dy^2))`; `mps`: `0.25 l0^2 / nu`, `l0 = h / k`). A run
//! whose estimate exceeds the step limit a million times over could never reach `t_end`: the
//! dt would underflow relative to it.
//!
//! Each rule reads fields that their own field rules have already found positive and finite;
//! when one is not, the rule does not fire (that field's error is reported instead).

use super::compat::Rule;
use super::{Boundary, Scene, Side, ViscousScheme, Vortex};

/// Smallest and largest domain side, L.
pub const LENGTH_RANGE: [f64; 2] = [1e-6, 1e6];
/// Largest cell aspect ratio max(dx/dy, dy/dx).
pub const MAX_CELL_ASPECT: f64 = 1e3;
/// Smallest and largest density, M/L^2.
pub const DENSITY_RANGE: [f64; 2] = [1e-6, 1e6];
/// Largest speed, L/T.
pub const MAX_SPEED: f64 = 1e6;
/// Smallest cell Reynolds number U h / nu.
pub const MIN_CELL_REYNOLDS: f64 = 1e-6;
/// Largest ratio of the estimated steps t_end / dt to `stop.max_steps`.
pub const MAX_STEPS_RATIO: f64 = 1e6;

fn pos(x: f64) -> bool {
    x.is_finite() && x > 0.0
}

/// `x > max`, or `x` is NaN (a derived quantity that is not a number is out of range).
fn exceeds(x: f64, max: f64) -> bool {
    x.is_nan() || x > max
}

/// `x < min`, or `x` is NaN.
fn below(x: f64, min: f64) -> bool {
    x.is_nan() || x < min
}

fn outside(x: f64, [lo, hi]: [f64; 2]) -> bool {
    pos(x) && !(lo..=hi).contains(&x)
}

/// The fields the derived quantities read are each in their own range.
fn sane(s: &Scene) -> bool {
    let len_ok = |x: f64| pos(x) && !outside(x, LENGTH_RANGE);
    len_ok(s.domain.width)
        && len_ok(s.domain.height)
        && s.grid.nx >= 2
        && s.grid.ny >= 2
        && pos(s.fluid.density)
        && s.fluid.viscosity.is_finite()
        && s.fluid.viscosity >= 0.0
        && s.body_force.iter().all(|f| f.is_finite())
        && body_force_speed(s) <= MAX_SPEED
        && s.initial.velocity.iter().all(|v| v.is_finite())
        && vortex_sane(s)
        && Side::ALL
            .iter()
            .all(|&side| side_speed(s, side) <= MAX_SPEED)
}

/// The vortex (if any) has a finite amplitude in range and at least one half-wave per axis.
fn vortex_sane(s: &Scene) -> bool {
    match s.initial.vortex {
        None => true,
        Some(Vortex::TaylorGreen {
            amplitude,
            half_waves,
        }) => {
            amplitude.is_finite()
                && amplitude.abs() <= MAX_SPEED
                && half_waves.iter().all(|&k| k >= 1)
        }
    }
}

/// Largest velocity component `max(|u|, |v|)`, L/T (NaN when one is NaN).
fn speed(v: [f64; 2]) -> f64 {
    if v.iter().any(|x| x.is_nan()) {
        f64::NAN
    } else {
        v[0].abs().max(v[1].abs())
    }
}

/// Speed of the wall or inflow on `side`, L/T (0 for the other kinds; NaN stays NaN).
fn side_speed(s: &Scene, side: Side) -> f64 {
    match s.boundaries.get(side) {
        Boundary::Wall { velocity } => speed(*velocity),
        Boundary::Inflow { velocity, .. } => velocity.peak(s.stop.t_end),
        Boundary::Outflow | Boundary::Periodic | Boundary::Slip => 0.0,
    }
}

fn side_too_fast(s: &Scene, side: Side) -> bool {
    let v = side_speed(s, side);
    v.is_finite() && v > MAX_SPEED
}

/// `sqrt(|f| L)`, L/T (L the longer domain side).
fn body_force_speed(s: &Scene) -> f64 {
    let l = s.domain.width.max(s.domain.height);
    (s.body_force[0].hypot(s.body_force[1]) * l).sqrt()
}

/// The estimated size of the first step, T (see the module docs).
pub fn first_dt(s: &Scene) -> f64 {
    if let Some(dt) = s.time.dt {
        return dt;
    }
    let (dx, dy) = s.cell_size();
    let h = dx.min(dy);
    let nu = s.nu();
    let dt = s.time.cfl * h / s.velocity_scale();
    let explicit = match s.schemes.viscous {
        ViscousScheme::GridImplicit | ViscousScheme::CrankNicolson => f64::INFINITY,
        _ if nu <= 0.0 => f64::INFINITY,
        ViscousScheme::Grid => 0.5 / (2.0 * nu * (1.0 / (dx * dx) + 1.0 / (dy * dy))),
        ViscousScheme::Mps => {
            let k = (s.particles.per_cell as f64).sqrt().round().max(1.0);
            let l0 = h / k;
            0.25 * l0 * l0 / nu
        }
    };
    dt.min(explicit)
}

/// Estimated number of steps to `t_end`.
pub fn estimated_steps(s: &Scene) -> f64 {
    s.stop.t_end / first_dt(s)
}

fn too_many_steps(s: &Scene) -> bool {
    sane(s)
        && pos(s.stop.t_end)
        && pos(s.time.cfl)
        && s.stop.max_steps > 0
        && exceeds(
            estimated_steps(s),
            MAX_STEPS_RATIO * s.stop.max_steps as f64,
        )
}

/// The physical range rules, in the order they are checked.
pub const RULES: &[Rule] = &[
    Rule {
        id: "width_range",
        pointer: "/domain/width",
        message: "must be in [1e-6, 1e6] L (the physical range, see scene::magnitude)",
        broken: |s| outside(s.domain.width, LENGTH_RANGE),
        example: r#"{"domain": {"width": 1e308}}"#,
    },
    Rule {
        id: "height_range",
        pointer: "/domain/height",
        message: "must be in [1e-6, 1e6] L (the physical range, see scene::magnitude)",
        broken: |s| outside(s.domain.height, LENGTH_RANGE),
        example: r#"{"domain": {"height": 18446744073709551616}}"#,
    },
    Rule {
        id: "cell_aspect",
        pointer: "/grid",
        message: "cells must have an aspect ratio dx / dy in [1e-3, 1e3]",
        broken: |s| {
            let (dx, dy) = s.cell_size();
            sane(s) && !((1.0 / MAX_CELL_ASPECT)..=MAX_CELL_ASPECT).contains(&(dx / dy))
        },
        example: r#"{"domain": {"width": 1000, "height": 0.01}, "grid": {"nx": 10, "ny": 10}}"#,
    },
    Rule {
        id: "density_range",
        pointer: "/fluid/density",
        message: "must be in [1e-6, 1e6] M/L^2 (the physical range, see scene::magnitude)",
        broken: |s| outside(s.fluid.density, DENSITY_RANGE),
        example: r#"{"fluid": {"density": 1e-9}}"#,
    },
    Rule {
        id: "initial_speed",
        pointer: "/initial/velocity",
        message: "speed must be at most 1e6 L/T (the physical range, see scene::magnitude)",
        broken: |s| {
            let v = speed(s.initial.velocity);
            v.is_finite() && v > MAX_SPEED
        },
        example: r#"{"initial": {"velocity": [1e300, 0]}}"#,
    },
    Rule {
        id: "vortex_speed",
        pointer: "/initial/vortex/amplitude",
        message: "must be at most 1e6 L/T in magnitude (the physical range, see scene::magnitude)",
        broken: |s| match s.initial.vortex {
            Some(Vortex::TaylorGreen { amplitude, .. }) => {
                amplitude.is_finite() && amplitude.abs() > MAX_SPEED
            }
            None => false,
        },
        example: r#"{"initial": {"vortex": {"kind": "taylor_green", "amplitude": 1e9}}}"#,
    },
    Rule {
        id: "left_speed",
        pointer: "/boundaries/left/velocity",
        message: "speed must be at most 1e6 L/T (the physical range, see scene::magnitude)",
        broken: |s| side_too_fast(s, Side::Left),
        example: r#"{"boundaries": {"left": {"type": "wall", "velocity": [0, 1e7]}}}"#,
    },
    Rule {
        id: "right_speed",
        pointer: "/boundaries/right/velocity",
        message: "speed must be at most 1e6 L/T (the physical range, see scene::magnitude)",
        broken: |s| side_too_fast(s, Side::Right),
        example: r#"{"boundaries": {"right": {"type": "wall", "velocity": [0, 1e7]}}}"#,
    },
    Rule {
        id: "bottom_speed",
        pointer: "/boundaries/bottom/velocity",
        message: "speed must be at most 1e6 L/T (the physical range, see scene::magnitude)",
        broken: |s| side_too_fast(s, Side::Bottom),
        example: r#"{"boundaries": {"bottom": {"type": "wall", "velocity": [1e7, 0]}}}"#,
    },
    Rule {
        id: "top_speed",
        pointer: "/boundaries/top/velocity",
        message: "speed must be at most 1e6 L/T (the physical range, see scene::magnitude)",
        broken: |s| side_too_fast(s, Side::Top),
        example: r#"{"boundaries": {"top": {"type": "wall", "velocity": [1e7, 0]}}}"#,
    },
    Rule {
        id: "body_force_speed",
        pointer: "/body_force",
        message: "the body-force speed sqrt(|f| L) must be at most 1e6 L/T (the physical \
                  range, see scene::magnitude)",
        broken: |s| {
            s.body_force.iter().all(|f| f.is_finite())
                && pos(s.domain.width)
                && pos(s.domain.height)
                && exceeds(body_force_speed(s), MAX_SPEED)
        },
        example: r#"{"body_force": [1e308, -1e308]}"#,
    },
    Rule {
        id: "cell_reynolds",
        pointer: "/fluid/viscosity",
        message: "too viscous: the cell Reynolds number U h / nu must be at least 1e-6 (U the \
                  velocity scale, h the smaller cell side; see scene::magnitude)",
        broken: |s| {
            let (dx, dy) = s.cell_size();
            let nu = s.nu();
            sane(s) && nu > 0.0 && below(s.velocity_scale() * dx.min(dy) / nu, MIN_CELL_REYNOLDS)
        },
        example: r#"{"fluid": {"viscosity": 1e308}}"#,
    },
    Rule {
        id: "fixed_dt_steps",
        pointer: "/time/dt",
        message: "too small for stop.t_end: t_end / dt exceeds 1e6 x stop.max_steps",
        broken: |s| s.time.dt.is_some_and(pos) && too_many_steps(s),
        example: r#"{"time": {"dt": 1e-300}}"#,
    },
    Rule {
        id: "adaptive_steps",
        pointer: "/stop/t_end",
        message: "unreachable: the estimated steps t_end / dt exceed 1e6 x stop.max_steps (dt \
                  from cfl h / U and the explicit viscous limit; see scene::magnitude)",
        broken: |s| s.time.dt.is_none() && too_many_steps(s),
        example: r#"{"stop": {"t_end": 1e300}}"#,
    },
];

/// The errors of every range rule `scene` breaks.
pub fn check(scene: &Scene) -> Vec<super::SceneError> {
    RULES.iter().filter_map(|r| r.check(scene)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_dt_of_the_default_scene_is_the_cfl_step() {
        // U = 1 (a box at rest), h = 1/64, cfl 0.5, implicit viscosity
        let s = Scene::default();
        assert_eq!(first_dt(&s), 0.5 / 64.0);
        assert_eq!(estimated_steps(&s), 30.0 * 128.0);
    }
}
