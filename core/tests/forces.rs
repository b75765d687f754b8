//! Forces on solids against an analytic balance: a body-force-driven channel whose walls are
//! two solid blocks. At steady state the wall forces balance the body force on the fluid,
//! `F_x = rho f A` in total (A the fluid area), half on each block by symmetry, and the
//! diagnostics' `drag` is that sum (`core/src/output/forces/mod.rs` says why the staircase face
//! integral meets the balance to the steady residual; in `cut` mode the volume form does).

use mlemp_core::output::forces::{forces, volume};
use mlemp_core::scene::{PressureSplit, SolidsMethod};
use mlemp_core::{Scene, Simulation};

mod support;

/// The channel with `n` fluid rows (two solid rows per block), to steady state.
fn channel(n: usize) -> Scene {
    support::body_force_channel(n)
}

/// Relative error of the summed drag against `rho f A`, and the run's metrics.
fn drag_error(n: usize) -> f64 {
    drag_error_of(&channel(n))
}

fn drag_error_of(scene: &Scene) -> f64 {
    let (result, records) = support::run_recorded(scene);
    let total = 8.0;
    let last = records.last().expect("a record");
    let m = &result.metrics;
    let parts = m["drag_solid_0"] + m["drag_solid_1"];
    // result.json's per-solid forces are those of the last fields; in `cut` mode the record
    // also has the volume form's rate term (the steady residual's size)
    let tol = if scene.solids_method == SolidsMethod::Cut {
        1e-4
    } else {
        1e-9
    };
    let d = last.drag.expect("drag");
    assert!((parts - d).abs() < tol * total, "{parts} against {d}");
    (last.drag.expect("drag") - total) / total
}

/// Measured (this build): -2.43 % at 16 fluid rows, -1.26 % at 32: first order in h (the
/// record of a regular step before the last pair: -2.40 %, -1.18 %). Until session 10 the run
/// ended with a step cut to land on t = 1 (dt 1e-4 of the regular one), and that record read
/// -3.84 % and -6.05 %, which looked like an error that does not fall with h; the last step is
/// now at least half the regular one (`step::dt::land_on`). The face integral itself is exact
/// for the discrete profile (unit tests in `output/forces.rs`); the deficit is the grid velocity
/// next to the solid rows, which sits below the exact parabola's. Diagnosed in
/// [`the_deficit_is_the_midpoint_split_at_the_solid_images`]. Pinned so that a change either
/// way is seen.
#[test]
fn wall_drag_error_against_the_body_force_is_pinned() {
    let (e16, e32) = (drag_error(16), drag_error(32));
    println!("drag error 16 rows {e16:.4e}, 32 rows {e32:.4e}");
    support::assert_pinned("drag error, 16 rows", e16, -2.4293e-2, 0.15);
    support::assert_pinned("drag error, 32 rows", e32, -1.2566e-2, 0.15);
    // first order: a 2x regression of either grid's error fails the pins above
    let order = support::observed_order(e16.abs(), e32.abs());
    assert!((order - 0.95).abs() < 0.2, "order {order}");
}

/// The deficit is the `midpoint` pressure split (the default): the particles carry half the
/// step's impulse `dt (f - grad p / rho) / 2`, which the next step takes off every face after
/// P2G; but a particle within half a cell of a solid row sends the image `-u_p` (its carried
/// half with the wrong sign), so the faces next to the wall receive less than the half
/// impulse that is then taken off, and the fluid loses momentum there every step. With
/// `pressure_split: end` (nothing carried) the same channels measure -1.53e-4 (16 rows) and
/// -8.43e-5 (32 rows): the balance to the steady residual. Pinned.
#[test]
fn the_deficit_is_the_midpoint_split_at_the_solid_images() {
    let end = |n: usize| {
        let mut s = channel(n);
        s.schemes.pressure_split = PressureSplit::End;
        drag_error_of(&s)
    };
    let (e16, e32) = (end(16), end(32));
    println!("split end: drag error 16 rows {e16:.4e}, 32 rows {e32:.4e}");
    support::assert_pinned("drag error, split end, 16 rows", e16, -1.5302e-4, 0.15);
    support::assert_pinned("drag error, split end, 32 rows", e32, -8.4300e-5, 0.15);
}

#[test]
fn wall_forces_balance_the_body_force_in_a_blocked_channel() {
    let s = channel(16);
    let (result, records) = support::run_recorded(&s);
    let last = records.last().expect("a record");
    let total = 8.0 * 1.0 * 1.0; // rho f A
    let drag = last.drag.expect("drag");
    let lift = last.lift.expect("lift");
    println!("drag {drag} lift {lift} cd {:?}", last.cd);
    // within the first-order error measured above; the symmetric channel has no lift
    assert!(
        (drag - total).abs() < 0.05 * total,
        "drag {drag} vs {total}"
    );
    assert!(lift.abs() < 1e-9 * total, "lift {lift}");
    assert_eq!(
        last.cd,
        Some(2.0 * drag),
        "cd = 2 F / (rho U^2 L) with U = L = 1"
    );
    let m = &result.metrics;
    for k in ["drag_solid_0", "drag_solid_1"] {
        assert!((m[k] - 0.5 * total).abs() < 0.05 * total, "{k} = {}", m[k]);
    }
    // setup built no forces without solids
    let mut open = s.clone();
    open.solids.clear();
    open.stop.t_end = 0.05;
    let mut sim = Simulation::new(&open).expect("setup");
    let mut rec = support::Records::default();
    sim.run(&mut rec);
    assert!(
        rec.records
            .iter()
            .all(|d| d.drag.is_none() && d.cd.is_none())
    );
}

/// The channel in `cut` mode with walls off the grid lines: fluid between y = 1.63 h and
/// 1.63 h + 1 (the blocks cut the rows next to them at 0.63 and 0.37), split `end`.
fn cut_channel(n: usize) -> Scene {
    let mut s = support::cut_body_force_channel(n);
    s.schemes.pressure_split = PressureSplit::End;
    s
}

/// The cut-cell force (the volume form, [`mlemp_core::output::forces::volume`]) on the whole
/// step: the summed drag against `rho f A` with walls between grid lines. Measured: +1.40e-4
/// at 16 fluid rows, -6.44e-5 at 32, the size of the steady residual (as the staircase's face
/// integral under `end`, above). The surface integral over the cut segments gave -1.72e-2 and
/// -1.85e-3 on the same runs (session 10). Pinned within 25 % (the errors are at the level of
/// the run's steady residual).
#[test]
fn cut_walls_off_the_grid_balance_the_body_force() {
    let (e16, e32) = (
        drag_error_of(&cut_channel(16)),
        drag_error_of(&cut_channel(32)),
    );
    println!("cut channel: drag error 16 rows {e16:.4e}, 32 rows {e32:.4e}");
    support::assert_pinned("cut drag error, 16 rows", e16, 1.4027e-4, 0.25);
    support::assert_pinned("cut drag error, 32 rows", e32, -6.4404e-5, 0.25);
}

/// The volume form ([`mlemp_core::output::forces::volume`]) of the exact Poiseuille profile
/// `u = f/(2 nu) (y - y0)(y1 - y)` sampled at the cut channel's cell centres gives each wall
/// `rho f A / 2`: measured relative errors 1.94e-4 / 3.90e-4 (lower / upper wall, 16 rows) and
/// 1.69e-5 / 2.26e-5 (32 rows), the midpoint rule on the ring. Pinned at 1.25x. (With a
/// quintic weight on a ring 5 cells wide it was -1.9 % / -4.9 % at 16 rows.)
#[test]
fn the_volume_form_of_the_exact_profile_balances_the_body_force() {
    let mut errs = Vec::new();
    for n in [16, 32] {
        let s = cut_channel(n);
        let g = mlemp_core::grid::MacGrid::from_scene(&s).expect("grid");
        let y0 = 1.63 / n as f64;
        let cut = g.cut.as_ref().expect("cut mode");
        let w = volume::ForceWeights::new(&g, cut);
        assert!(w.has_ring(0) && w.has_ring(1));
        let centre = |c: usize| {
            let y = ((c / g.nx) as f64 + 0.5) * g.dy;
            [4.0 * (y - y0) * (y0 + 1.0 - y), 0.0, 0.0]
        };
        let f = forces(&g, Some(&w), 1.0, 1.0, [8.0, 0.0], &centre, None);
        for wall in &f {
            errs.push((wall[0] - 4.0) / 4.0);
            assert!(wall[1].abs() < 1e-12, "{f:?}");
        }
    }
    println!("exact profile, volume form: wall force errors {errs:?}");
    for (e, bar) in errs.iter().zip([1.94e-4, 3.90e-4, 1.69e-5, 2.26e-5]) {
        assert!(e.abs() < 1.25 * bar, "{errs:?}");
    }
}
