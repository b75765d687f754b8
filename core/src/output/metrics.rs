//! Every error metric of a run, computed from cell-centred fields: against Ghia et al. (1982)
//! (`ghia_{u,v}_{max_abs,rms}`), the Couette and Poiseuille start-up solutions, and the
//! open-boundary cases (issue 4):
//!
//! - `couette_open` / `poiseuille_open`: max over the columns of a region of
//!   `max_rows |u - u_exact(y)| / u_scale`, for the middle third (`profile_err_mid_third`) and
//!   the first and last tenth of the channel (`profile_err_first_tenth`, `_last_tenth`).
//! - `channel`: development length `L/H` where the centreline velocity first reaches
//!   `0.99 x 1.5 U_mean` (linear interpolation between cell centres), Durst et al.'s value and the
//!   relative error; the outlet centreline velocity over `U_mean` (1.5 when developed) and the
//!   outlet profile's max error against the parabola over `1.5 U_mean`.
//! - `backward_facing_step`: `reattachment_x_over_s`, the first downstream zero of the
//!   bottom-row velocity (the sign of the wall shear) behind the step, measured from the step
//!   face in step heights, linear interpolation between cell centres (sub-cell).
//!
//! - `dfg_cylinder` 2D-1: `cd`, `cl`, `delta_p`, `recirculation_length` against Schäfer &
//!   Turek's benchmark ([`dfg_metrics`]); 2D-2: [`periodic_dfg_metrics`] on the force history; with `output.forces`, every reference also gets `drag_solid_{k}`,
//!   `lift_solid_{k}` (the force on each solid, M L/T^2 per unit depth).
//!
//! Owns: these metric definitions (all of them: the run controller only gathers them). Must not
//! depend on the step or the run controller.

use crate::geometry::shape::Union;
use crate::grid::{MacGrid, SideKind, inflow_speed};
use crate::output::fields::{CentreSampler, FieldSet, Fields};
use crate::output::forces::{coefficient, forces, volume::ForceWeights};
use crate::output::periodic::{ForceHistory, periodic_metrics};
use crate::output::points::sample_near_solids;
use crate::reference;
use crate::scene::{Boundary, DfgCase, InflowProfile, Reference, Scene, Side};
use std::collections::BTreeMap;

/// Metrics for the open-boundary references (empty for the others), names suffixed by `suffix`.
pub fn open_metrics(
    scene: &Scene,
    grid: &MacGrid,
    fs: &FieldSet,
    suffix: &str,
) -> Vec<(String, f64)> {
    let Some(reference) = scene.output.reference else {
        return Vec::new();
    };
    let mut m = Vec::new();
    let mut put = |name: &str, x: f64| {
        if x.is_finite() {
            m.push((format!("{name}{suffix}"), x));
        }
    };
    match reference {
        Reference::CouetteOpen | Reference::PoiseuilleOpen => {
            let h = grid.height;
            let (scale, exact): (f64, Box<dyn Fn(f64) -> f64>) = match reference {
                Reference::CouetteOpen => {
                    let uw = grid.wall_speed(Side::Top);
                    (uw.abs(), Box::new(move |y| uw * y / h))
                }
                _ => {
                    let um = inflow_mean(scene);
                    (
                        1.5 * um.abs(),
                        Box::new(move |y| 6.0 * um * y * (h - y) / (h * h)),
                    )
                }
            };
            let col_err = |i: usize| -> f64 {
                (0..grid.ny)
                    .map(|j| {
                        let y = (j as f64 + 0.5) * grid.dy;
                        (fs.u[j * grid.nx + i] - exact(y)).abs()
                    })
                    .fold(0.0, f64::max)
                    / scale.max(f64::MIN_POSITIVE)
            };
            let region = |a: f64, b: f64| -> f64 {
                (0..grid.nx)
                    .filter(|&i| {
                        let x = (i as f64 + 0.5) * grid.dx;
                        x >= a * grid.width && x <= b * grid.width
                    })
                    .map(col_err)
                    .fold(0.0, f64::max)
            };
            put("profile_err_mid_third", region(1.0 / 3.0, 2.0 / 3.0));
            put("profile_err_first_tenth", region(0.0, 0.1));
            put("profile_err_last_tenth", region(0.9, 1.0));
        }
        Reference::Channel => {
            let um = inflow_mean(scene);
            let h = grid.height;
            let re = um * h / scene.nu();
            let centre = centreline(grid, fs);
            let target = 0.99 * 1.5 * um;
            if let Some(x) = first_crossing(&centre, target) {
                let l = x / h;
                let durst = reference::durst_development_length(re);
                put("development_length_over_h", l);
                put("development_length_durst_over_h", durst);
                put("development_length_rel_err", (l - durst) / durst);
            }
            if let Some(&(_, uc)) = centre.last() {
                put("outlet_centre_over_umean", uc / um);
                // diagnostic: the same 99% rule against the grid's own developed centre
                // velocity (on a coarse grid the outlet sits below 1.5 U_mean, which moves the
                // 1.5-based crossing far downstream)
                if let Some(x) = first_crossing(&centre, 0.99 * uc) {
                    put("development_length_own_outlet_over_h", x / h);
                }
            }
            let i = grid.nx - 1;
            let err = (0..grid.ny)
                .map(|j| {
                    let y = (j as f64 + 0.5) * grid.dy;
                    (fs.u[j * grid.nx + i] - inflow_speed(InflowProfile::Parabolic, um, 0.0, h, y))
                        .abs()
                })
                .fold(0.0, f64::max);
            put("outlet_profile_max_err_over_umax", err / (1.5 * um));
        }
        Reference::BackwardFacingStep { re } => {
            if let Some((x_step, s)) = step_geometry(scene)
                && let Some(x1) = reattachment(grid, fs, x_step)
            {
                put("reattachment_x_over_s", (x1 - x_step) / s);
                if let Some((r, lo, hi)) = re.and_then(reference::bfs_reattachment) {
                    put("reattachment_ref_x_over_s", r);
                    put("reattachment_ref_lo", lo);
                    put("reattachment_ref_hi", hi);
                    put("reattachment_rel_err", ((x1 - x_step) / s - r) / r);
                }
            }
        }
        _ => {}
    }
    m
}

/// Mean speed of the first inflow side (0 without one), L/T: for a time-dependent amplitude
/// its value at `t_end`, the state the developed-flow references are compared with (a ramp's
/// plateau; the largest over the run would overstate a flow that has slowed down).
fn inflow_mean(scene: &Scene) -> f64 {
    Side::ALL
        .iter()
        .find_map(|&s| match scene.boundaries.get(s) {
            Boundary::Inflow { velocity, .. } => Some(velocity.at(scene.stop.t_end)),
            _ => None,
        })
        .unwrap_or(0.0)
}

/// (x, u) of the cell-centred u on y = H/2 (average of the two middle rows for even ny).
fn centreline(grid: &MacGrid, fs: &FieldSet) -> Vec<(f64, f64)> {
    let ny = grid.ny;
    let rows: Vec<usize> = if ny.is_multiple_of(2) {
        vec![ny / 2 - 1, ny / 2]
    } else {
        vec![ny / 2]
    };
    (0..grid.nx)
        .map(|i| {
            let u = rows.iter().map(|&j| fs.u[j * grid.nx + i]).sum::<f64>() / rows.len() as f64;
            ((i as f64 + 0.5) * grid.dx, u)
        })
        .collect()
}

/// First x where the series rises through `target` (linear interpolation).
fn first_crossing(series: &[(f64, f64)], target: f64) -> Option<f64> {
    series.windows(2).find_map(|w| {
        let ((x0, a), (x1, b)) = (w[0], w[1]);
        (a < target && b >= target).then(|| x0 + (target - a) / (b - a) * (x1 - x0))
    })
}

/// Step face position and step height of `scene`, L ([`crate::geometry::step::step_geometry`]
/// on its solids and left inflow span).
pub fn step_geometry(scene: &Scene) -> Option<(f64, f64)> {
    let left_from = match &scene.boundaries.left {
        Boundary::Inflow { from, .. } => *from,
        _ => None,
    };
    crate::geometry::step::step_geometry(
        scene.solids.iter().filter_map(|s| s.as_rectangle()),
        scene.domain.height,
        left_from,
    )
}

/// x of the first sign change from reversed to forward flow of the bottom-row velocity behind
/// the step face `x_step`.
fn reattachment(grid: &MacGrid, fs: &FieldSet, x_step: f64) -> Option<f64> {
    let row: Vec<(f64, f64)> = (0..grid.nx)
        .map(|i| ((i as f64 + 0.5) * grid.dx, fs.u[i]))
        .filter(|(x, u)| *x > x_step && u.is_finite())
        .collect();
    // skip to the recirculation, then find where it ends
    let start = row.iter().position(|&(_, u)| u < 0.0)?;
    row[start..].windows(2).find_map(|w| {
        let ((x0, a), (x1, b)) = (w[0], w[1]);
        (a < 0.0 && b >= 0.0).then(|| x0 - a / (b - a) * (x1 - x0))
    })
}

/// Error metrics against the scene's `output.reference` (empty without one), on the output
/// fields `out` (suffix ``) and, when `out` is a window mean, also on the instantaneous fields
/// `inst` (suffix `_instantaneous`).
pub fn reference_metrics(
    scene: &Scene,
    grid: &MacGrid,
    out: &Fields,
    inst: &Fields,
) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    let Some(reference) = scene.output.reference else {
        return m;
    };
    let sets: Vec<(&str, &FieldSet)> = if out.averaged {
        vec![("", &out.fields), ("_instantaneous", &inst.fields)]
    } else {
        vec![("", &inst.fields)]
    };
    for (suffix, fs) in sets {
        let s = CentreSampler::new(grid, fs);
        match reference {
            Reference::Ghia1982 { re } => {
                for comp in ['u', 'v'] {
                    let Some(table) = reference::ghia(re, comp) else {
                        continue;
                    };
                    let (mut max, mut sq, mut n) = (0.0f64, 0.0, 0usize);
                    for k in 0..table.coord.len() {
                        if !table.used[k] {
                            continue;
                        }
                        let c = table.coord[k];
                        let val = if comp == 'u' {
                            s.sample("u", 0.5 * grid.width, c * grid.height)
                        } else {
                            s.sample("v", c * grid.width, 0.5 * grid.height)
                        };
                        let e = (val - table.value[k]).abs();
                        max = max.max(e);
                        sq += e * e;
                        n += 1;
                    }
                    m.insert(format!("ghia_{comp}_max_abs{suffix}"), max);
                    m.insert(
                        format!("ghia_{comp}_rms{suffix}"),
                        (sq / n.max(1) as f64).sqrt(),
                    );
                }
            }
            Reference::Couette | Reference::Poiseuille => {
                let (h, nu, t) = (grid.height, scene.nu(), out.t);
                let (name, scale, exact): (&str, f64, Box<dyn Fn(f64) -> f64>) = match reference {
                    Reference::Couette => {
                        let uw = grid.wall_speed(Side::Top);
                        (
                            "couette_max_err_over_u",
                            uw.abs(),
                            Box::new(move |y| reference::couette(y, t, h, uw, nu)),
                        )
                    }
                    _ => {
                        // a free-slip top makes the domain the lower half of a channel of
                        // height 2 h (the slip wall is its centreline)
                        let h = if grid.top == SideKind::Slip {
                            2.0 * h
                        } else {
                            h
                        };
                        let f = scene.body_force[0];
                        let umax = f * h * h / (8.0 * nu);
                        (
                            "poiseuille_max_err_over_umax",
                            umax.abs(),
                            Box::new(move |y| reference::poiseuille(y, t, h, f, nu)),
                        )
                    }
                };
                // column mean of the cell-centred u at each row
                let (nx, ny) = (grid.nx, grid.ny);
                let mut max = 0.0f64;
                for j in 0..ny {
                    let y = (j as f64 + 0.5) * grid.dy;
                    let mean = (0..nx).map(|i| fs.u[j * nx + i]).sum::<f64>() / nx as f64;
                    max = max.max((mean - exact(y)).abs());
                }
                m.insert(
                    format!("{name}{suffix}"),
                    max / scale.max(f64::MIN_POSITIVE),
                );
            }
            Reference::DfgCylinder {
                case: DfgCase::Steady,
            } => m.extend(dfg_metrics(scene, grid, fs, suffix)),
            // 2D-2's metrics come from the force history (output::periodic), not the fields
            Reference::DfgCylinder {
                case: DfgCase::Periodic,
            } => {}
            _ => m.extend(open_metrics(scene, grid, fs, suffix)),
        }
    }
    if scene.output.forces.is_some() {
        let fs = if out.averaged {
            &out.fields
        } else {
            &inst.fields
        };
        for (k, f) in fs_forces(scene, grid, fs).iter().enumerate() {
            m.insert(format!("drag_solid_{k}"), f[0]);
            m.insert(format!("lift_solid_{k}"), f[1]);
        }
    }
    m
}

/// Per-solid forces of the cell-centred fields `fs` ([`crate::output::forces`]; without the
/// volume form's rate term: these are window means or the last fields).
fn fs_forces(scene: &Scene, grid: &MacGrid, fs: &FieldSet) -> Vec<[f64; 2]> {
    let weights = grid.cut.as_ref().map(|cut| ForceWeights::new(grid, cut));
    let centre = |c: usize| [fs.u[c], fs.v[c], fs.p[c]];
    forces(
        grid,
        weights.as_ref(),
        scene.fluid.density,
        scene.fluid.viscosity,
        scene.body_force,
        &centre,
        None,
    )
}

/// The DFG cylinder metrics (case 2D-1): `cd`, `cl` of the summed forces with
/// `output.forces`, `delta_p` = p(0.15, 0.2) - p(0.25, 0.2) (points on the cylinder,
/// evaluated by [`crate::output::points`]) and `recirculation_length`
/// ([`recirculation_length`]), each with `_ref` (the high-accuracy value of
/// `reference/data/cylinder_dfg.csv`, or the midpoint of Schäfer & Turek's interval where only
/// that is given) and `_rel_err` = (value - ref) / ref.
pub fn dfg_metrics(
    scene: &Scene,
    grid: &MacGrid,
    fs: &FieldSet,
    suffix: &str,
) -> Vec<(String, f64)> {
    let r = reference::dfg::dfg_2d1();
    let mut m = Vec::new();
    let mut put =
        |name: &str, x: f64, q: reference::dfg::Quantity| m.extend(against(name, suffix, x, q));
    if let Some(fr) = scene.output.forces {
        let (fx, fy) = fs_forces(scene, grid, fs)
            .iter()
            .fold((0.0, 0.0), |(a, b), f| (a + f[0], b + f[1]));
        let rho = scene.fluid.density;
        put("cd", coefficient(fx, rho, fr.velocity, fr.length), r.cd);
        put("cl", coefficient(fy, rho, fr.velocity, fr.length), r.cl);
    }
    put("delta_p", dfg_delta_p(scene, grid, fs), r.delta_p);
    if let Some(la) = recirculation_length(grid, fs) {
        put("recirculation_length", la, r.recirculation_length);
    }
    m
}

/// `name{suffix}` = `x` with `name_ref{suffix}` (the reference value of `q`) and
/// `name_rel_err{suffix}` = (x - ref) / ref; nothing for a non-finite `x`.
fn against(name: &str, suffix: &str, x: f64, q: reference::dfg::Quantity) -> Vec<(String, f64)> {
    if !x.is_finite() {
        return Vec::new();
    }
    let mut m = vec![(format!("{name}{suffix}"), x)];
    if let Some(v) = q.reference() {
        m.push((format!("{name}_ref{suffix}"), v));
        m.push((format!("{name}_rel_err{suffix}"), (x - v) / v));
    }
    m
}

/// The DFG pressure difference `p(0.15, 0.2) - p(0.25, 0.2)` of the cell-centred pressure of
/// `fs` (the points lie on the cylinder: [`crate::output::points`]), M/(L T^2).
pub fn dfg_delta_p(scene: &Scene, grid: &MacGrid, fs: &FieldSet) -> f64 {
    let solids = Union::new(scene.solids.iter().map(|s| s.shape.clone()).collect());
    let p = |x: [f64; 2]| sample_near_solids(grid, fs, &solids, "p", x);
    p([0.15, 0.2]) - p([0.25, 0.2])
}

/// Start of the DFG wake line: the rear point of the cylinder, L.
const DFG_REAR: [f64; 2] = [0.25, 0.2];

/// The DFG recirculation length `La = x_r - 0.25` (L): `x_r` the first point behind the
/// cylinder on y = 0.2 where the bilinearly sampled u turns from backward to forward, located
/// by linear interpolation between samples a quarter cell apart; the scan starts at the first
/// fluid sample behind the rear point (inside the staircase the fields are NaN). `None`
/// without a backward-flow region.
pub fn recirculation_length(grid: &MacGrid, fs: &FieldSet) -> Option<f64> {
    let sampler = CentreSampler::new(grid, fs);
    let step = 0.25 * grid.dx;
    let n = ((grid.width - DFG_REAR[0]) / step).floor() as usize;
    let line: Vec<(f64, f64)> = (0..=n)
        .map(|k| {
            let x = DFG_REAR[0] + k as f64 * step;
            (x, sampler.sample("u", x, DFG_REAR[1]))
        })
        .skip_while(|(_, u)| !u.is_finite())
        .take_while(|(_, u)| u.is_finite())
        .collect();
    let start = line.iter().position(|&(_, u)| u < 0.0)?;
    line[start..].windows(2).find_map(|w| {
        let ((x0, a), (x1, b)) = (w[0], w[1]);
        (a < 0.0 && b >= 0.0).then(|| x0 - a / (b - a) * (x1 - x0) - DFG_REAR[0])
    })
}

/// The DFG 2D-2 metrics of a force history ([`crate::output::periodic`]): `strouhal`,
/// `cd_max`, `cd_min`, `cl_max`, `cl_min`, `delta_p`, each with `_ref` and `_rel_err` against
/// `reference/data/cylinder_dfg.csv`, and `periods` (whole periods measured), `frequency`
/// (1/T), `cd_max_sampled` ... `cl_min_sampled` (the extremes by samples, not by the series
/// fit), `cd_max_std`, `cl_max_std` (period-to-period scatter of the extremes) and
/// `cl_max_drift` (relative change of cl_max over the last period). Empty without a
/// whole period in the second half of the history or without `output.forces`.
pub fn periodic_dfg_metrics(scene: &Scene, h: &ForceHistory) -> BTreeMap<String, f64> {
    let mut m = BTreeMap::new();
    let Some(fr) = scene.output.forces else {
        return m;
    };
    let Some(pm) = periodic_metrics(h, fr.length, fr.velocity) else {
        return m;
    };
    let r = reference::dfg::dfg_2d2();
    let mut put =
        |name: &str, x: f64, q: reference::dfg::Quantity| m.extend(against(name, "", x, q));
    put("strouhal", pm.strouhal, r.strouhal);
    put("cd_max", pm.cd_max, r.cd_max);
    put("cd_min", pm.cd_min, r.cd_min);
    put("cl_max", pm.cl_max, r.cl_max);
    put("cl_min", pm.cl_min, r.cl_min);
    put("delta_p", pm.delta_p, r.delta_p);
    m.insert("periods".into(), pm.periods as f64);
    m.insert("frequency".into(), pm.frequency);
    for (name, x) in ["cd_max", "cd_min", "cl_max", "cl_min"]
        .iter()
        .zip(pm.sampled)
    {
        m.insert(format!("{name}_sampled"), x);
    }
    m.insert("cd_max_std".into(), pm.cd_max_std);
    m.insert("cl_max_std".into(), pm.cl_max_std);
    if pm.cl_max_drift.is_finite() {
        m.insert("cl_max_drift".into(), pm.cl_max_drift);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings_are_interpolated_between_centres() {
        let s = [(0.5, 0.0), (1.5, 1.0), (2.5, 2.0)];
        assert!((first_crossing(&s, 1.5).unwrap() - 2.0).abs() < 1e-12);
        assert!(first_crossing(&s, 3.0).is_none());
    }

    #[test]
    fn reattachment_of_a_synthetic_bottom_row() {
        // u = x - 3.3 behind a step at x = 1 (S = 0.5): reattaches at 3.3 -> x1/S = 4.6
        let mut sc = Scene::default();
        sc.domain.width = 8.0;
        sc.grid.nx = 16;
        sc.grid.ny = 4;
        let g = MacGrid::from_scene(&sc).unwrap();
        let mut fs = crate::output::fields::cell_centred(
            &g,
            &vec![0.0; g.n_u()],
            &vec![0.0; g.n_v()],
            &vec![0.0; g.n_cells()],
        );
        for i in 0..g.nx {
            fs.u[i] = (i as f64 + 0.5) * g.dx - 3.3;
        }
        let x1 = reattachment(&g, &fs, 1.0).unwrap();
        assert!((x1 - 3.3).abs() < 1e-12, "{x1}");
    }

    #[test]
    fn recirculation_length_of_a_synthetic_wake() {
        // the DFG cylinder at 20 cells per D; u = x - 0.3347 on every fluid cell: the wake
        // line turns forward at x = 0.3347, La = 0.0847 (linear data: exact)
        let mut sc = Scene::default();
        sc.domain.width = 2.2;
        sc.domain.height = 0.41;
        sc.grid.nx = 440;
        sc.grid.ny = 82;
        sc.solids = vec![crate::scene::Solid::new(
            crate::geometry::shape::Shape::Circle(crate::geometry::shape::Circle {
                centre: [0.2, 0.2],
                radius: 0.05,
            }),
        )];
        let g = MacGrid::from_scene(&sc).unwrap();
        let mut fs = crate::output::fields::cell_centred(
            &g,
            &vec![0.0; g.n_u()],
            &vec![0.0; g.n_v()],
            &vec![0.0; g.n_cells()],
        );
        for (k, u) in fs.u.iter_mut().enumerate() {
            if u.is_finite() {
                *u = ((k % g.nx) as f64 + 0.5) * g.dx - 0.3347;
            }
        }
        let la = recirculation_length(&g, &fs).expect("a backward-flow region");
        assert!((la - 0.0847).abs() < 1e-12, "{la}");
        // forward flow everywhere: no recirculation
        for u in fs.u.iter_mut().filter(|u| u.is_finite()) {
            *u = 1.0;
        }
        assert_eq!(recirculation_length(&g, &fs), None);
    }
}
