//! `solids_method: cut` (docs/design/cut-cells.md): the weighted projection with a circle
//! (discrete divergence and flux balance at round-off), a 1e-12 sliver, and the whole step on
//! the DFG channel.

mod support;

use mlemp_core::geometry::shape::{Circle, Shape, Union};
use mlemp_core::grid::{Ghost, MacGrid};
use mlemp_core::output::fields::FieldKind;
use mlemp_core::output::points::sample_near_solids;
use mlemp_core::particles::SplitMix64;
use mlemp_core::pressure::PressureSolver;
use mlemp_core::scene::{PressureSplit, Solid, SolidsMethod, SurfaceP2g};
use mlemp_core::{Simulation, Status};

/// The DFG 2D-1 channel at `per_d` cells per D, cut cells.
fn dfg(per_d: usize, overrides: &[&str]) -> mlemp_core::Scene {
    let nx = format!("grid.nx={}", 22 * per_d);
    let ny = format!("grid.ny={}", 41 * per_d / 10);
    let mut o = vec![nx.as_str(), ny.as_str(), "solids_method=\"cut\""];
    o.extend_from_slice(overrides);
    support::case("cylinder-dfg-2d1", &o)
}

/// Project a random field; returns (max |div| h / |u|max after, flux imbalance / inflow).
fn project_random(grid: &MacGrid, seed: u64) -> (f64, f64, Vec<f64>) {
    let mut ps = PressureSolver::new(grid).expect("factorises");
    let mut rng = SplitMix64(seed);
    let mut u: Vec<f64> = (0..grid.n_u()).map(|_| rng.next_f64() - 0.5).collect();
    let mut v: Vec<f64> = (0..grid.n_v()).map(|_| rng.next_f64() - 0.5).collect();
    grid.apply_fixed(&mut u, &mut v);
    grid.fill_ghosts(&mut u, &mut v, Ghost::Mirror);
    let mut p = vec![0.0; grid.n_cells()];
    let info = ps.project(grid, &mut u, &mut v, &mut p, 0.01, 1.0);
    let umax = u.iter().chain(&v).fold(0.0f64, |m, x| m.max(x.abs()));
    let rel = info.div_after * grid.h() / umax;
    let q_in = grid.inflow_flux();
    let balance = (q_in - grid.outflow_flux(&u, &v)).abs() / q_in.abs();
    (rel, balance, p)
}

/// Measured (relative divergence max |D_c| h / |u|max; flux imbalance / inflow): 2.3e-13 and
/// 1.3e-12 at 10 cells per D, 5.6e-13 and 7.1e-12 at 20, the staircase's own round-off on the
/// same field (1.6e-13 / 2.1e-12, 5.7e-13 / 8.1e-12).
#[test]
fn projection_with_a_circle_is_divergence_free_to_round_off() {
    for per_d in [10, 20] {
        let s = dfg(per_d, &[]);
        let g = MacGrid::from_scene(&s).expect("grid");
        let c = g.cut.as_ref().expect("cut geometry");
        // the circle cuts faces into fractions strictly between 0 and 1
        let cut_faces = c.u_weight.iter().filter(|w| **w > 0.0 && **w < 1.0).count();
        assert!(cut_faces >= per_d, "{cut_faces} cut u-faces");
        let (rel, balance, p) = project_random(&g, 11);
        // the staircase on the same grid and field, for the size of round-off
        let stair = MacGrid::from_scene(&support::case(
            "cylinder-dfg-2d1",
            &[
                &format!("grid.nx={}", 22 * per_d),
                &format!("grid.ny={}", 41 * per_d / 10),
                "solids_method=\"staircase\"",
            ],
        ))
        .expect("grid");
        let (srel, sbal, _) = project_random(&stair, 11);
        println!(
            "per_d {per_d}: relative divergence {rel:.2e} (staircase {srel:.2e}), flux \
             balance {balance:.2e} (staircase {sbal:.2e})"
        );
        assert!(rel < 1e-12, "divergence {rel}");
        assert!(balance < 1e-11, "flux balance {balance}");
        assert!(p.iter().zip(&g.solid).all(|(p, s)| *s || p.is_finite()));
    }
}

/// The centre and radius of the circle of [`manufactured_projection`], in the unit box.
const MC: [f64; 2] = [0.5, 0.5];
const MR: f64 = 0.2;

/// A manufactured projection at a circle: `u* = u_e + grad_h q` with `u_e = curl psi`, `psi =
/// sin(pi x) sin(pi y) (|x - c|^2 - R^2)` (divergence-free, no flux through the box or the
/// circle), `q = sin(2 x) cos(1.5 y + 0.3) + x y`. The exact projection returns `p = q` (dt =
/// rho = 1) and `u_e`. Returns (max |p - q| over the fluid cells within 2 h of the surface,
/// the same farther than 0.1 out, max |u - u_e| over the active faces whose centre lies in the
/// fluid), the mean of `p - q` taken out.
fn manufactured_projection(n: usize, method: SolidsMethod) -> (f64, f64, f64, [f64; 2]) {
    use std::f64::consts::PI;
    // grad psi
    let gpsi = |x: f64, y: f64| {
        let q = (x - MC[0]).powi(2) + (y - MC[1]).powi(2) - MR * MR;
        let (sx, cx, sy, cy) = (
            (PI * x).sin(),
            (PI * x).cos(),
            (PI * y).sin(),
            (PI * y).cos(),
        );
        [
            PI * cx * sy * q + sx * sy * 2.0 * (x - MC[0]),
            PI * sx * cy * q + sx * sy * 2.0 * (y - MC[1]),
        ]
    };
    let q = |x: f64, y: f64| (2.0 * x).sin() * (1.5 * y + 0.3).cos() + x * y;
    let mut s = mlemp_core::Scene::default();
    s.grid.nx = n;
    s.grid.ny = n;
    s.solids_method = method;
    s.solids = vec![Solid::new(Shape::Circle(Circle {
        centre: MC,
        radius: MR,
    }))];
    let g = MacGrid::from_scene(&s).expect("grid");
    let h = g.dx;
    let dist = |x: f64, y: f64| (x - MC[0]).hypot(y - MC[1]) - MR;
    let mut u = vec![0.0; g.n_u()];
    let mut v = vec![0.0; g.n_v()];
    let mut ue = vec![0.0; g.n_u()];
    let mut ve = vec![0.0; g.n_v()];
    for j in 0..g.ny {
        for i in 0..g.nux {
            let (x, y, k) = (i as f64 * h, (j as f64 + 0.5) * h, j * g.nux + i);
            ue[k] = gpsi(x, y)[1];
            let gq = (q(x + 0.5 * h, y) - q(x - 0.5 * h, y)) / h;
            u[k] = ue[k] + gq;
        }
    }
    for j in 0..g.nvy {
        for i in 0..g.nx {
            let (x, y, k) = ((i as f64 + 0.5) * h, j as f64 * h, j * g.nx + i);
            ve[k] = -gpsi(x, y)[0];
            let gq = (q(x, y + 0.5 * h) - q(x, y - 0.5 * h)) / h;
            v[k] = ve[k] + gq;
        }
    }
    g.apply_fixed(&mut u, &mut v);
    g.fill_ghosts(&mut u, &mut v, Ghost::Mirror);
    let mut ps = PressureSolver::new(&g).expect("factorises");
    let mut p = vec![0.0; g.n_cells()];
    ps.project(&g, &mut u, &mut v, &mut p, 1.0, 1.0);
    let cells: Vec<(f64, f64)> = (0..g.n_cells())
        .filter(|&c| !g.solid[c])
        .filter_map(|c| {
            let (x, y) = (((c % g.nx) as f64 + 0.5) * h, ((c / g.nx) as f64 + 0.5) * h);
            (dist(x, y) > 0.0).then(|| (p[c] - q(x, y), dist(x, y)))
        })
        .collect();
    let mean = cells.iter().map(|c| c.0).sum::<f64>() / cells.len() as f64;
    // the pressure on the surface at 97 points by the shipped rule (output::points) and by the
    // linear extrapolation from 1.5 h and 3 h out (the rule before session 12)
    let fs = mlemp_core::output::fields::cell_centred(&g, &u, &v, &p);
    let sampler = mlemp_core::output::fields::CentreSampler::new(&g, &fs);
    let circle = Union::new(vec![Shape::Circle(Circle {
        centre: MC,
        radius: MR,
    })]);
    let mut surface = [0.0f64; 2];
    for k in 0..97 {
        let th = 2.0 * PI * (k as f64 + 0.1) / 97.0;
        let (c, sn) = (th.cos(), th.sin());
        let xs = [MC[0] + MR * c, MC[1] + MR * sn];
        let at = |d: f64| sampler.sample("p", xs[0] + d * c, xs[1] + d * sn) - mean;
        let linear = 2.0 * at(1.5 * h) - at(3.0 * h);
        let rule = sample_near_solids(&g, &fs, &circle, "p", xs) - mean;
        let exact = q(xs[0], xs[1]);
        for (e, x) in surface.iter_mut().zip([linear, rule]) {
            *e = if x.is_finite() {
                e.max((x - exact).abs())
            } else {
                f64::INFINITY
            };
        }
    }
    let near = cells
        .iter()
        .filter(|c| c.1 < 2.0 * h)
        .fold(0.0f64, |m, c| m.max((c.0 - mean).abs()));
    let far = cells
        .iter()
        .filter(|c| c.1 > 0.1)
        .fold(0.0f64, |m, c| m.max((c.0 - mean).abs()));
    let mut verr = 0.0f64;
    for (k, (a, b)) in u.iter().zip(&ue).enumerate() {
        let (x, y) = ((k % g.nux) as f64 * h, ((k / g.nux) as f64 + 0.5) * h);
        if g.u_active(k) && dist(x, y) > 0.0 {
            verr = verr.max((a - b).abs());
        }
    }
    for (k, (a, b)) in v.iter().zip(&ve).enumerate() {
        let (x, y) = (((k % g.nx) as f64 + 0.5) * h, (k / g.nx) as f64 * h);
        if g.v_active(k) && dist(x, y) > 0.0 {
            verr = verr.max((a - b).abs());
        }
    }
    (near, far, verr, surface)
}

/// What [`manufactured_projection`] measures.
type Projected = (f64, f64, f64, [f64; 2]);

/// The pressure on the surface of the cut circle (`output::points`: the least-squares
/// quadratic through the pressure unknowns within 2.5 h, cut cells inside the solid included)
/// against the linear extrapolation from 1.5 h and 3 h out (the rule until session 12), max
/// error over 97 surface points. Measured (n = 32, 64, 128, 256): the rule 1.310e-4, 2.029e-5,
/// 6.110e-6, 2.240e-6; the extrapolation 6.374e-3, 1.491e-3, 3.627e-4, 9.005e-5 (order 2.05,
/// 40x larger at n = 256). Pinned 15 %.
#[test]
fn the_surface_pressure_of_the_cut_projection() {
    for (n, rule, linear) in [
        (32, 1.310e-4, 6.374e-3),
        (64, 2.029e-5, 1.491e-3),
        (128, 6.110e-6, 3.627e-4),
        (256, 2.240e-6, 9.005e-5),
    ] {
        let (_, _, _, [lin, got]) = manufactured_projection(n, SolidsMethod::Cut);
        println!("n {n}: surface pressure error, rule {got:.3e}, linear extrapolation {lin:.3e}");
        support::assert_pinned("surface pressure, the rule", got, rule, 0.15);
        support::assert_pinned("surface pressure, linear extrapolation", lin, linear, 0.15);
    }
}

/// The weighted projection is second order at a curved wall: the pressure next to it and the
/// projected velocity (so the cut cells' first-order drag error on DFG 2D-1, docs/cylinder.md,
/// is not the projection's). Measured (cut; n = 32, 64, 128, 256): pressure within 2 h of the
/// circle 3.988e-5, 1.422e-5, 2.730e-6, 8.435e-7 (orders 1.49, 2.38, 1.69: 1.85 over the
/// range), farther out 6.396e-6 ... 9.057e-8 (order 2.05); the staircase on the same field
/// 3.621e-3, 1.603e-3, 1.749e-3, 5.234e-4 next to its blocks (order 0.58 over the range).
/// The projected velocity converges more slowly: max |u - u_e| 2.360e-3, 3.095e-3, 5.500e-4,
/// 6.736e-4 (about order 0.6; the maximum sits on a u-face within 0.1 h of the circle, fluid
/// fraction 0.5-0.8), against 0.10-0.15 for the staircase (its blocks' faces cut the exact
/// streamlines). Pinned 15 %.
#[test]
fn the_cut_projection_is_second_order_at_a_circle() {
    let ns = [32, 64, 128, 256];
    let cut: Vec<Projected> = ns
        .iter()
        .map(|&n| manufactured_projection(n, SolidsMethod::Cut))
        .collect();
    let stair: Vec<Projected> = ns
        .iter()
        .map(|&n| manufactured_projection(n, SolidsMethod::Staircase))
        .collect();
    for ((n, c), s) in ns.iter().zip(&cut).zip(&stair) {
        println!(
            "n {n}: cut p near {:.3e} far {:.3e} u {:.3e}; staircase p near {:.3e} far {:.3e} \
             u {:.3e}",
            c.0, c.1, c.2, s.0, s.1, s.2
        );
    }
    for (c, (m, mu)) in cut.iter().zip([
        (3.988e-5, 2.360e-3),
        (1.422e-5, 3.095e-3),
        (2.730e-6, 5.500e-4),
        (8.435e-7, 6.736e-4),
    ]) {
        support::assert_pinned("cut pressure near the circle", c.0, m, 0.15);
        support::assert_pinned("cut projected velocity", c.2, mu, 0.15);
    }
    let order = |e: &[Projected], f: fn(&Projected) -> f64| (f(&e[0]) / f(&e[3])).log2() / 3.0;
    let (near, far) = (order(&cut, |c| c.0), order(&cut, |c| c.1));
    println!(
        "cut orders: near {near:.2}, far {far:.2}; staircase near {:.2}",
        order(&stair, |c| c.0)
    );
    assert!(near > 1.7 && far > 1.9, "orders {near} {far}");
    assert!(order(&stair, |c| c.0) < 1.0);
}

/// A circle whose surface passes 1e-12 h outside a grid node: the faces at that node keep
/// fluid fractions of about 1e-12, which the projection takes as weights without a
/// threshold. The matrix factorises, the pressure is finite, the divergence stays at
/// round-off.
#[test]
fn a_sliver_factorises_without_nan() {
    let mut s = dfg(10, &[]);
    let h = 0.01;
    let r = 0.05;
    // the node (0.25, 0.25) at distance r (1 + 1e-12 h / r) from the centre, along 45 degrees
    let d = (r + 1e-12 * h) / 2f64.sqrt();
    s.solids = vec![Solid::new(Shape::Circle(Circle {
        centre: [0.25 - d, 0.25 - d],
        radius: r,
    }))];
    assert_eq!(s.solids_method, SolidsMethod::Cut);
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    let g = MacGrid::from_scene(&s).expect("grid");
    let c = g.cut.as_ref().expect("cut");
    let smallest = c
        .u_weight
        .iter()
        .chain(&c.v_weight)
        .filter(|w| **w > 0.0)
        .fold(1.0f64, |m, w| m.min(*w));
    println!("smallest positive face fraction {smallest:.3e}");
    assert!(smallest > 0.0 && smallest < 1e-10, "{smallest}");
    let (rel, balance, p) = project_random(&g, 5);
    // measured 1.8e-13 and 1.1e-12: the 1e-12 weights cost a digit of the flux balance
    println!("relative divergence {rel:.2e}, flux balance {balance:.2e}");
    assert!(rel < 1e-12 && balance < 1e-11, "{rel} {balance}");
    assert!(p.iter().zip(&g.solid).all(|(p, s)| *s || p.is_finite()));
    // and the whole step runs
    s.stop.t_end = 0.05;
    s.output.average_over = None;
    let (r, rec) = support::run_recorded(&s);
    assert!(
        rec.iter()
            .all(|d| d.kinetic_energy.is_finite() && d.div_grid_max < 1e-9)
    );
    assert!(r.metrics.values().all(|m| m.is_finite()), "{:?}", r.metrics);
}

/// Median wall milliseconds per step of `scene` over `repeats` blocks of `steps` steps, after
/// `warm` steps (the viscous factors of the dt ladder are built in the first steps).
fn ms_per_step(scene: &mlemp_core::Scene, warm: usize, steps: usize, repeats: usize) -> Vec<f64> {
    let mut sim = mlemp_core::Simulation::new(scene).expect("setup");
    for _ in 0..warm {
        sim.advance().expect("step");
    }
    (0..repeats)
        .map(|_| {
            let t0 = std::time::Instant::now();
            for _ in 0..steps {
                sim.advance().expect("step");
            }
            t0.elapsed().as_secs_f64() * 1e3 / steps as f64
        })
        .collect()
}

/// The cost of a cut-cell step against a staircase step on the same grid (DFG 2D-1, 20 cells
/// per D, from t = 0), median of 5 blocks of 20 steps after 40; prints both and the ratio
/// (docs/cylinder.md).
#[test]
#[ignore = "timing: run alone, --release or the test profile"]
fn step_cost_against_the_staircase() {
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    for per_d in [20, 40] {
        let cut = dfg(per_d, &[]);
        let stair = support::case(
            "cylinder-dfg-2d1",
            &[
                &format!("grid.nx={}", 22 * per_d),
                &format!("grid.ny={}", 41 * per_d / 10),
                "solids_method=\"staircase\"",
            ],
        );
        let (c, s) = (
            median(ms_per_step(&cut, 40, 20, 5)),
            median(ms_per_step(&stair, 40, 20, 5)),
        );
        println!(
            "per_d {per_d}: cut {c:.2} ms/step, staircase {s:.2} ms/step, ratio {:.3}",
            c / s
        );
    }
}

/// Particle volume (`N l0^2` over the fluid area) over 10 flow-throughs: a body-force
/// channel, periodic in x, around a circle (r = 0.15 at the centre of the unit box, 32 x 32,
/// nu 0.01, f 0.02: mean speed 0.027, Re about 0.8 on the diameter), split `end`. Returns
/// (min, max, last) of the particle volume over the run.
fn volume_run(method: SolidsMethod) -> (f64, f64, f64) {
    let mut s = mlemp_core::Scene::default();
    s.grid.nx = 32;
    s.grid.ny = 32;
    s.boundaries.left = mlemp_core::scene::Boundary::Periodic;
    s.boundaries.right = mlemp_core::scene::Boundary::Periodic;
    s.solids = vec![Solid::new(Shape::Circle(Circle {
        centre: [0.5, 0.5],
        radius: 0.15,
    }))];
    s.solids_method = method;
    s.schemes.pressure_split = mlemp_core::scene::PressureSplit::End;
    s.fluid.viscosity = 0.01;
    s.body_force = [0.02, 0.0];
    s.output.every = 5;
    // the mean speed U through the first column (no solid there) after t = 20 sets the
    // flow-through time 1 / U
    s.stop.t_end = 20.0;
    let mut sim = mlemp_core::Simulation::new(&s).expect("setup");
    let mut rec = support::Records::default();
    sim.run(&mut rec);
    let f = sim.fields();
    let u_mean = (0..s.grid.ny)
        .map(|j| f.fields.u[j * s.grid.nx])
        .sum::<f64>()
        / s.grid.ny as f64;
    s.stop.t_end = 10.0 / u_mean;
    println!("mean speed {u_mean:.4}, t_end {:.1}", s.stop.t_end);
    let (_, rec) = support::run_recorded(&s);
    let vols: Vec<f64> = rec.iter().map(|d| d.particle_volume).collect();
    let (lo, hi) = vols
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    let ke = rec.last().expect("record").kinetic_energy;
    println!(
        "particle volume first {:.4} min {lo:.4} max {hi:.4} last {:.4}; kinetic energy {ke:.4e}",
        vols[0],
        vols[vols.len() - 1]
    );
    (lo, hi, vols[vols.len() - 1])
}

/// The bar is 3 %: met by both methods. Measured (min, max, last): staircase 0.9947,
/// 1.0166, 1.0032; cut 0.9886, 1.0067, 0.9944. Before the count-aware reseeding (an empty cell
/// got one particle at its centre, and in `cut` mode none within h/4 of the surface) the loss
/// to the 2 k^2 cap and the hit rule was not given back: staircase 0.9438 / 1.0166 / 0.9892,
/// cut 0.8365 / 1.0067 / 0.8732. A full k x k lattice in every empty cell overshot instead
/// (staircase max 1.137, cut 1.207): an empty cell now gets k x k while the count is short of
/// the fluid area's, fewer (at least one) near it. Pinned (0.5 %) beside the bar.
#[test]
fn particle_volume_over_10_flow_throughs_is_pinned() {
    let st = volume_run(SolidsMethod::Staircase);
    let cut = volume_run(SolidsMethod::Cut);
    println!("staircase {st:?} cut {cut:?}");
    for (what, (lo, hi, _)) in [("staircase", st), ("cut", cut)] {
        assert!(
            lo > 0.97 && hi < 1.03,
            "{what}: particle volume in [{lo}, {hi}]"
        );
    }
    support::assert_pinned("staircase min volume", st.0, 0.9947, 0.005);
    support::assert_pinned("staircase last volume", st.2, 1.0032, 0.005);
    support::assert_pinned("cut min volume", cut.0, 0.9886, 0.005);
    support::assert_pinned("cut last volume", cut.2, 0.9944, 0.005);
}

/// The body-force channel with cut walls off the grid lines (fluid between y0 = 1.63 h and
/// y0 + 1, as in `core/tests/forces.rs`), to t = 1 (steady): the largest error of the cell-centre
/// u against the exact profile `4 (y - y0)(y0 + 1 - y)` (u_max 1) over the cells within 1.5 h
/// of a wall.
fn near_wall_profile_error(n: usize, split: PressureSplit, surface: SurfaceP2g) -> f64 {
    let mut s = support::cut_body_force_channel(n);
    let h = 1.0 / n as f64;
    let y0 = support::CUT_CHANNEL_Y0 * h;
    s.schemes.pressure_split = split;
    s.schemes.surface_p2g = surface;
    assert!(s.validate().is_empty(), "{:?}", s.validate());
    let mut sim = Simulation::new(&s).expect("setup");
    let r = sim.run(&mut support::Records::default());
    assert_eq!(r.status, Status::Succeeded, "{}", r.message);
    let u = sim.field(FieldKind::U);
    let g = sim.grid();
    let mut err = 0.0f64;
    for j in 0..g.ny {
        let y = (j as f64 + 0.5) * g.dy;
        let d = (y - y0).min(y0 + 1.0 - y);
        if d > 0.0 && d < 1.5 * h {
            let exact = 4.0 * (y - y0) * (y0 + 1.0 - y);
            for i in 0..g.nx {
                err = err.max((u[j * g.nx + i] - exact).abs());
            }
        }
    }
    err
}

/// `surface_p2g`: images mirrored across the true surface against the particles alone, on the
/// cut channel. Measured (max error of u / u_max within 1.5 h of the walls, 16 / 32 rows):
/// `one_sided` 3.713e-5 / 1.105e-5 (`midpoint`), 4.263e-5 / 1.187e-5 (`end`); `mirrored`
/// 6.775e-5 / 2.193e-5 (`midpoint`), 5.922e-5 / 1.596e-5 (`end`). With the carried half
/// impulse reflected odd like the velocity (the first build) `mirrored` under `midpoint` gave
/// 7.95e-4 / 2.15e-4: that impulse does not vanish on the wall. The images cost accuracy
/// because a quadratic profile's image at depth d is off by the curvature times d^2 more than
/// the particle's own affine deposit (docs/cylinder.md, "P2G images across the true
/// surface"): `one_sided` stays the default. Pinned within 25 %.
#[test]
fn mirrored_surface_images_against_the_exact_channel_profile() {
    use PressureSplit::{End, Midpoint};
    use SurfaceP2g::{Mirrored, OneSided};
    let mut seen = Vec::new();
    for (split, surface, e16, e32) in [
        (Midpoint, OneSided, 3.7129e-5, 1.1048e-5),
        (End, OneSided, 4.2625e-5, 1.1868e-5),
        (Midpoint, Mirrored, 6.7749e-5, 2.1929e-5),
        (End, Mirrored, 5.9216e-5, 1.5957e-5),
    ] {
        let (m16, m32) = (
            near_wall_profile_error(16, split, surface),
            near_wall_profile_error(32, split, surface),
        );
        println!("{split:?} {surface:?}: near-wall error {m16:.4e} (16 rows), {m32:.4e} (32)");
        support::assert_pinned(&format!("{split:?} {surface:?}, 16 rows"), m16, e16, 0.25);
        support::assert_pinned(&format!("{split:?} {surface:?}, 32 rows"), m32, e32, 0.25);
        seen.push((m16, m32));
    }
    // the default is the more accurate one, under both splits
    assert!(seen[0].0 < seen[2].0 && seen[0].1 < seen[2].1, "{seen:?}");
    assert!(seen[1].0 < seen[3].0 && seen[1].1 < seen[3].1, "{seen:?}");
}
