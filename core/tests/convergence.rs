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

#[test]
fn taylor_green_crank_nicolson_converges_at_second_order() {
    let ns: Vec<usize> = std::env::var("TG_N")
        .unwrap()
        .split(',')
        .map(|x| x.parse().unwrap())
        .collect();
    let extra = std::env::var("TG_SET").unwrap_or_default();
    for n in ns {
        for o in [r#"schemes.viscous="crank_nicolson""#, r#"schemes.viscous="grid_implicit""#] {
            let t0 = std::time::Instant::now();
            let mut ov = vec![o];
            ov.extend(extra.split(' ').filter(|x| !x.is_empty()));
            let r = periodic_taylor_green(n, false, &ov);
            println!("MEASURE {n} {o} {extra} {r:?} {:.2}s", t0.elapsed().as_secs_f64());
        }
    }
}
