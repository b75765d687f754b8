//! Convergence tier: the observed order of the full solver on the periodic Taylor-Green
//! vortex (`cases/taylor-green-re100.json`, CFL 0.5, to t = 1) over a grid sequence.
//!
//! Exact: `u = U0 F(t) sin(2 pi x) cos(2 pi y)`, `F = exp(-8 pi^2 nu t)`, kinetic energy
//! `(U0^2 / 4) exp(-16 pi^2 nu t)` (core/src/reference/data/analytic.md section 4, k = 2 pi). The
//! velocity error is `max |u - u_exact|` at cell centres at t = 1 over `U0 F(1)`; the decay-rate
//! error is that of the least-squares slope of `ln E` over every step; the observed order is
//! `log2(e_h / e_{h/2})`. Each measured number is pinned (errors within 10 %, orders within
//! 0.1), so a 2x regression of any one fails; the accuracy bars are asserted beside them.

mod support;

use support::{TaylorGreen, assert_pinned, observed_order, periodic_taylor_green};

/// The 256^2 velocity error of transfer `semi_lagrangian` (ignored test below).
const SL_256: f64 = 6.669e-5;
/// Relative band of a pinned error.
const PIN: f64 = 0.10;
/// Absolute band of a pinned observed order.
const ORDER_BAND: f64 = 0.1;

/// Runs the sequence `ns` and pins the velocity and decay-rate errors at `velocity` / `rate`
/// and the observed velocity-error orders between neighbours at `orders`.
fn pin_sequence(
    label: &str,
    ns: &[usize],
    plain_flip: bool,
    overrides: &[&str],
    velocity: &[f64],
    rate: &[f64],
    orders: &[f64],
) -> Vec<TaylorGreen> {
    let r: Vec<TaylorGreen> = ns
        .iter()
        .map(|&n| periodic_taylor_green(n, plain_flip, overrides))
        .collect();
    for (n, t) in ns.iter().zip(&r) {
        println!(
            "{label} {n}^2: velocity error {:.4e}, decay-rate error {:.4e}",
            t.velocity_err, t.rate_err
        );
    }
    for (k, (n, t)) in ns.iter().zip(&r).enumerate() {
        assert_pinned(
            &format!("{label} {n}^2 velocity error"),
            t.velocity_err,
            velocity[k],
            PIN,
        );
        assert_pinned(
            &format!("{label} {n}^2 decay-rate error"),
            t.rate_err,
            rate[k],
            PIN,
        );
    }
    for (k, w) in r.windows(2).enumerate() {
        let p = observed_order(w[0].velocity_err, w[1].velocity_err);
        println!(
            "{label} {}^2 -> {}^2: observed order {p:.3}",
            ns[k],
            ns[k + 1]
        );
        assert!(
            (p - orders[k]).abs() <= ORDER_BAND,
            "{label} {}^2 -> {}^2: observed order {p}, pinned {} +- {ORDER_BAND}",
            ns[k],
            ns[k + 1],
            orders[k]
        );
    }
    r
}

#[test]
fn taylor_green_default_solver_converges_at_first_order() {
    // Measured (dev profile, deterministic): velocity error 8.43e-3 / 8.26e-3 / 4.29e-3 /
    // 2.07e-3 at 16^2..128^2, observed order 0.03 / 0.95 / 1.05.
    // The defaults (apic, flip 0, midpoint split; the particles start with the exact velocity
    // gradient as their affine part): no projection dissipation and no PIC smoothing. What is
    // left is the time discretisation at fixed CFL (dt ~ h): the backward-Euler viscous step
    // under-damps by about dt nu k^2 / 2, first order in h once h is small (16^2 and 32^2 sit
    // on the pre-asymptotic plateau).
    let r = pin_sequence(
        "defaults",
        &[16, 32, 64, 128],
        false,
        &[],
        &[8.43e-3, 8.26e-3, 4.29e-3, 2.07e-3],
        &[4.21e-3, -9.95e-3, -5.71e-3, -2.73e-3],
        &[0.03, 0.95, 1.05],
    );
    assert!(r.iter().all(|t| t.velocity_err < 0.01), "{r:?}");
    assert!(r.iter().all(|t| t.rate_err.abs() < 0.015), "{r:?}");
}

#[test]
fn taylor_green_plain_flip_decays_too_fast_at_first_order() {
    // Measured: velocity error 0.182 / 0.100 / 0.0533, decay-rate error +21.7 % / +12.4 % /
    // +6.9 % at 16^2 / 32^2 / 64^2, observed order 0.86 / 0.91.
    // The plain FLIP 0.95 transfer with the `end` split decays too fast: the excess is an
    // effective viscosity first order in h (the PIC share of the blend, (1 - flip) h^2 / dt ~ h
    // at fixed CFL).
    let r = pin_sequence(
        "plain flip",
        &[16, 32, 64],
        true,
        &[],
        &[0.182, 0.100, 0.0533],
        &[0.217, 0.124, 0.0686],
        &[0.86, 0.91],
    );
    // dissipative, never energy-producing
    assert!(r.iter().all(|t| t.rate_err > 0.0), "{r:?}");
    assert!(r[2].rate_err < 0.08 && r[2].velocity_err < 0.06, "{r:?}");
}

/// `schemes.viscous: crank_nicolson` on the same sequence (Re 100). Measured (dev profile):
/// velocity error 1.81e-2 / 2.85e-3 / 1.85e-3 / 9.82e-4 at 16^2..128^2 (backward Euler above:
/// 8.43e-3 / 8.26e-3 / 4.29e-3 / 2.07e-3), observed order 2.67 / 0.63 / 0.91. Crank-Nicolson
/// removes the viscous step's share, 2.3x and 2.1x less error at 64^2 and 128^2, but at Re 100
/// a first-order error of another part of the step is left: at fixed dt = 1/256 the decay-rate
/// error is the same at 64^2 and 128^2 (-0.136 % and -0.134 %, measured with an earlier
/// variant of the split), and it falls with dt. At Re 10 (next test), where the viscous step
/// dominates, the order tends to 2.
#[test]
fn taylor_green_crank_nicolson_re100_is_pinned() {
    let r = pin_sequence(
        "crank_nicolson Re 100",
        &[16, 32, 64, 128],
        false,
        &[r#"schemes.viscous="crank_nicolson""#],
        &[1.810e-2, 2.850e-3, 1.846e-3, 9.825e-4],
        &[2.000e-2, -2.968e-3, -2.703e-3, -1.359e-3],
        &[2.67, 0.63, 0.91],
    );
    // against the backward-Euler numbers of the test above
    assert!(r[2].velocity_err < 0.5 * 4.29e-3 && r[3].velocity_err < 0.5 * 2.07e-3);
}

/// Deliverable 6 of issue 14: observed order 2 on the Re 100 sequence. `crank_nicolson` with
/// transfer `semi_lagrangian` (each particle sends the last step's Catmull-Rom field at the
/// faces' departure points through its linearised flow map: exact for quadratics in any
/// particle arrangement). Measured (release build of this test, deterministic): velocity error
/// 2.785e-2 / 5.586e-3 / 1.213e-3 / 2.789e-4 at 16^2..128^2, observed order 2.32 / 2.20 /
/// 2.12; decay-rate error +3.86e-3 / -1.68e-3 / -7.35e-4 / -2.21e-4 (orders 1.20, 1.61). The
/// `apic` transfer on the same sequence (test above): 9.825e-4 at 128^2, order 0.91.
#[test]
fn taylor_green_re100_semi_lagrangian_is_second_order() {
    let r = pin_sequence(
        "semi_lagrangian Re 100",
        &[16, 32, 64, 128],
        false,
        &[
            r#"schemes.viscous="crank_nicolson""#,
            r#"schemes.transfer="semi_lagrangian""#,
        ],
        &[2.785e-2, 5.586e-3, 1.213e-3, 2.789e-4],
        &[3.857e-3, -1.683e-3, -7.354e-4, -2.215e-4],
        &[2.32, 2.20, 2.12],
    );
    for w in r.windows(2) {
        let p = observed_order(w[0].velocity_err, w[1].velocity_err);
        assert!(p > 1.9, "observed order {p}: {r:?}");
    }
    // against the apic sequence of taylor_green_crank_nicolson_re100_is_pinned
    assert!(r[3].velocity_err < 0.3 * 9.825e-4, "{r:?}");
}

/// The same at 256^2 (long: about 2 CPU minutes in release). Measured: 6.669e-5, observed
/// order 2.06 from 128^2.
#[test]
#[ignore]
fn taylor_green_re100_semi_lagrangian_256() {
    let ov = [
        r#"schemes.viscous="crank_nicolson""#,
        r#"schemes.transfer="semi_lagrangian""#,
    ];
    let t = support::periodic_taylor_green(256, false, &ov);
    println!(
        "256^2: velocity error {:.4e}, decay-rate error {:.4e}",
        t.velocity_err, t.rate_err
    );
    assert_pinned(
        "semi_lagrangian 256^2 velocity error",
        t.velocity_err,
        SL_256,
        PIN,
    );
    let p = observed_order(2.789e-4, t.velocity_err);
    assert!(p > 1.8, "128^2 -> 256^2: observed order {p}");
}

/// Second order in time where the viscous step dominates: the same vortex at Re 10
/// (`nu = 0.1`, to t = 0.25, where the amplitude has decayed to e^-2 = 0.14), CFL 0.5, so dt
/// ~ h. Measured (dev profile): Crank-Nicolson velocity error 1.03e-2 / 3.46e-3 / 1.02e-3 /
/// 2.87e-4 at 16^2..128^2, observed order 1.58 / 1.76 / 1.83 (tending to 2); backward Euler
/// 0.246 / 0.125 / 6.20e-2 / 3.08e-2, order 0.98 / 1.01 / 1.01 (its decay-rate error about
/// -dt nu k^2 / 2 with k^2 = 8 pi^2: -11.3 % at 16^2). 24x to 107x less error.
#[test]
fn taylor_green_re10_crank_nicolson_is_second_order() {
    let re10 = ["fluid.viscosity=0.1", "stop.t_end=0.25"];
    let cn = pin_sequence(
        "crank_nicolson Re 10",
        &[16, 32, 64, 128],
        false,
        &[re10[0], re10[1], r#"schemes.viscous="crank_nicolson""#],
        &[1.0330e-2, 3.4633e-3, 1.0195e-3, 2.8719e-4],
        &[-2.7120e-3, -1.5373e-3, -5.2059e-4, -1.5401e-4],
        &[1.58, 1.76, 1.83],
    );
    let be = pin_sequence(
        "grid_implicit Re 10",
        &[16, 32, 64, 128],
        false,
        &re10,
        &[0.24559, 0.12496, 6.2042e-2, 3.0784e-2],
        &[-0.11309, -6.0120e-2, -3.0581e-2, -1.5379e-2],
        &[0.98, 1.01, 1.01],
    );
    let p = observed_order(cn[2].velocity_err, cn[3].velocity_err);
    assert!(p > 1.7, "Crank-Nicolson order {p} at 64^2 -> 128^2");
    assert!(
        cn.iter()
            .zip(&be)
            .all(|(c, b)| c.velocity_err < 0.05 * b.velocity_err)
    );
}

/// Where the first-order error of the Re 100 sequence lives (Crank-Nicolson, so the viscous
/// step's own time error is out of the way). At a fixed grid the decay-rate error, taken at two
/// small steps (CFL 0.125 and 0.0625), splits into a per-step transfer dissipation `B(h) / dt`
/// (each P2G/G2P round trip smooths by O(h^2); halving dt doubles it) and a remainder `R(h)`
/// that does not change with dt: `B = r(dt/2) - r(dt)` in units of the step at CFL 0.0625 and
/// `R = 2 r(dt) - r(dt/2)`. Measured (dev profile, deterministic):
///
/// | grid, particles/cell | r at CFL 0.125 | r at CFL 0.0625 | B term | R |
/// |---|---|---|---|---|
/// | 32^2, 4 | 1.408e-2 | 3.579e-2 | 2.171e-2 | -7.63e-3 |
/// | 64^2, 4 | 1.712e-3 | 7.668e-3 | 5.956e-3 | -4.24e-3 |
/// | 32^2, 16 | 1.118e-2 | 2.591e-2 | 1.472e-2 | -3.54e-3 |
///
/// The transfer term falls as h^1.87 at a fixed CFL: it is not what keeps the sequence at
/// first order. The remainder is an under-damping of -0.76 % of the decay rate at 32^2 and -0.42 % at
/// 64^2 (order 0.85 in h) that more particles per cell halve (-0.35 % with 16): a
/// particle-sampling error, first order in h and independent of dt. Against it the time part at
/// the sequence's CFL 0.5 is small, so no time scheme alone can show order 2 on this sequence
/// (the issue's bar): the particle sampling would have to improve first (docs/schemes.md).
#[test]
fn taylor_green_re100_first_order_error_is_spatial_not_temporal() {
    let cn = r#"schemes.viscous="crank_nicolson""#;
    let rate = |n: usize, cfl: &str, extra: &[&str]| {
        let mut ov = vec![cn, cfl];
        ov.extend_from_slice(extra);
        periodic_taylor_green(n, false, &ov).rate_err
    };
    let (c1, c2) = ("time.cfl=0.125", "time.cfl=0.0625");
    let k16 = ["particles.per_cell=16"];
    let runs = [
        (
            "32^2",
            rate(32, c1, &[]),
            rate(32, c2, &[]),
            [1.408e-2, 3.579e-2],
        ),
        (
            "64^2",
            rate(64, c1, &[]),
            rate(64, c2, &[]),
            [1.712e-3, 7.668e-3],
        ),
        (
            "32^2 16/cell",
            rate(32, c1, &k16),
            rate(32, c2, &k16),
            [1.118e-2, 2.591e-2],
        ),
    ];
    let mut split = Vec::new();
    for (label, r1, r2, pins) in runs {
        assert_pinned(&format!("{label} rate error CFL 0.125"), r1, pins[0], PIN);
        assert_pinned(&format!("{label} rate error CFL 0.0625"), r2, pins[1], PIN);
        let (b, r) = (r2 - r1, 2.0 * r1 - r2);
        println!("{label}: transfer term {b:.3e}, remainder {r:.3e}");
        split.push((b, r));
    }
    let [(b32, r32), (b64, r64), (b16, r16)] = split[..] else {
        unreachable!()
    };
    // the transfer term is about second order in h at a fixed CFL
    let pb = observed_order(b32, b64);
    assert!((pb - 1.87).abs() <= ORDER_BAND, "transfer-term order {pb}");
    // the remainder: an under-damping, first order in h, halved by 4x the particles
    assert!(r32 < 0.0 && r64 < 0.0 && r16 < 0.0, "{r32} {r64} {r16}");
    let pr = observed_order(r32, r64);
    assert!((pr - 0.85).abs() <= ORDER_BAND, "remainder order {pr}");
    assert!(r16 > 0.6 * r32 && b16 < 0.8 * b32, "16/cell: {b16} {r16}");
}
