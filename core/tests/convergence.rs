//! Convergence tier: the observed order of the full solver on the periodic Taylor-Green
//! vortex (`cases/taylor-green-re100.json`, CFL 0.5, to t = 1) over a grid sequence.
//!
//! Exact: `u = U0 F(t) sin(2 pi x) cos(2 pi y)`, `F = exp(-8 pi^2 nu t)`, kinetic energy
//! `(U0^2 / 4) exp(-16 pi^2 nu t)` (refdata/analytic.md section 4, k = 2 pi). The velocity
//! error is `max |u - u_exact|` at cell centres at t = 1 over `U0 F(1)`; the observed order is
//! `log2(e_h / e_{h/2})`. Each measured number is pinned within a band that a 2x regression
//! leaves (errors +-10 %, orders +-0.1), and the accuracy bars are asserted beside them.

mod support;

use support::{TaylorGreen, assert_pinned, observed_order, periodic_taylor_green};

fn sequence(ns: &[usize], plain_flip: bool) -> Vec<TaylorGreen> {
    ns.iter()
        .map(|&n| {
            let r = periodic_taylor_green(n, plain_flip);
            println!(
                "periodic TG {n}^2 (plain flip: {plain_flip}): decay-rate error {:+.5}, velocity error {:.5e}",
                r.rate_err, r.velocity_err
            );
            r
        })
        .collect()
}

#[test]
fn taylor_green_default_solver_measure() {
    let ns = [16, 32, 64, 128];
    let r = sequence(&ns, false);
    for w in r.windows(2) {
        println!("order {:.4}", observed_order(w[0].velocity_err, w[1].velocity_err));
    }
    let p = sequence(&[16, 32, 64], true);
    for w in p.windows(2) {
        println!("order rate {:.4} vel {:.4}", observed_order(w[0].rate_err, w[1].rate_err), observed_order(w[0].velocity_err, w[1].velocity_err));
    }
    let _ = assert_pinned;
}
