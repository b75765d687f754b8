//! Unit tests.

use super::*;
use crate::geometry::shape::Rectangle;
use proptest::prelude::*;

const W: f64 = 0.4;
const H: f64 = 0.41;

/// The DFG cylinder (r = 0.05 at (0.2, 0.2), off the grid lines) in a [0, 0.4] x [0, 0.41]
/// box, at `per_d` cells per diameter.
fn cylinder(per_d: usize) -> (Union, UniformGrid, Circle) {
    let c = Circle {
        centre: [0.2, 0.2],
        radius: 0.05,
    };
    let h = 0.1 / per_d as f64;
    let nx = (W / h).round() as usize;
    let ny = (H / h).ceil() as usize;
    let grid = UniformGrid::new(nx, ny, W / nx as f64, H / ny as f64, [0.0, 0.0]);
    (Union::new(vec![Shape::Circle(c)]), grid, c)
}

fn order(e: &[f64]) -> Vec<f64> {
    e.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

fn assert_closed(f: &Fractions, tol: f64) {
    for j in 0..f.grid.ny {
        for i in 0..f.grid.nx {
            let c = f.closure(i, j);
            assert!(
                c[0].abs() < tol && c[1].abs() < tol,
                "cell ({i}, {j}): {c:?}"
            );
        }
    }
}

#[test]
fn circle_cell_fractions_sum_to_the_fluid_area() {
    let mut node_err = Vec::new();
    for per_d in [10, 20, 40] {
        let (u, g, c) = cylinder(per_d);
        let fluid = W * H - PI * c.radius * c.radius;
        let exact = Fractions::compute(&u, &g, FractionRule::Exact);
        let rel = (exact.fluid_area() - fluid).abs() / fluid;
        assert!(rel < 1e-13, "exact rule at {per_d}/D: {rel:e}");
        assert!(exact.cell.iter().all(|f| (0.0..=1.0).contains(f)));
        let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
        node_err.push((node.fluid_area() - fluid).abs() / fluid);
    }
    eprintln!("node-rule fluid area error {node_err:?}");
    // measured 4.65e-4, 1.10e-4, 2.64e-5 of the fluid area (2.3e-3 of pi r^2 at 20/D),
    // observed order 2.08, 2.06
    assert!(node_err[1] < 1e-3, "node rule at 20/D: {:e}", node_err[1]);
    for (e, measured) in node_err.iter().zip([4.65e-4, 1.10e-4, 2.64e-5]) {
        assert!(*e < 2.0 * measured, "{node_err:?}");
    }
    let p = order(&node_err);
    assert!(
        p.iter().all(|&p| p > 1.8),
        "observed order {p:?} ({node_err:?})"
    );
}

#[test]
fn circle_face_fractions_give_the_chord_lengths() {
    let (mut node_err, mut node_max) = (Vec::new(), Vec::new());
    for per_d in [10, 20, 40] {
        let (u, g, c) = cylinder(per_d);
        // analytic wetted length of the u-faces: every line x = i dx minus its chord
        let chord = |x: f64, axis: usize| 2.0 * half_chord(c.radius, x - c.centre[axis]);
        let wetted: f64 = (0..=g.nx).map(|i| H - chord(i as f64 * g.dx, 0)).sum();
        let wetted_v: f64 = (0..=g.ny).map(|j| W - chord(j as f64 * g.dy, 1)).sum();
        let sum_u = |f: &Fractions| f.u_face.iter().sum::<f64>() * g.dy;
        let sum_v = |f: &Fractions| f.v_face.iter().sum::<f64>() * g.dx;
        let exact = Fractions::compute(&u, &g, FractionRule::Exact);
        assert!(
            (sum_u(&exact) - wetted).abs() < 1e-12,
            "{} {wetted}",
            sum_u(&exact)
        );
        assert!((sum_v(&exact) - wetted_v).abs() < 1e-12);
        let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
        let solid: f64 = (0..=g.nx).map(|i| chord(i as f64 * g.dx, 0)).sum();
        node_err.push((sum_u(&node) - wetted).abs() / solid);
        let worst = (0..node.u_face.len())
            .map(|k| (node.u_face[k] - exact.u_face[k]).abs())
            .fold(0.0, f64::max);
        node_max.push(worst);
    }
    eprintln!("node-rule u-face wetted length error {node_err:?}, worst face {node_max:?}");
    // Batty's linear rule: the total is not monotone (faces nearly tangent to the circle
    // put the linear root far off: first order there); measured 2.57e-4, 3.93e-4, 1.50e-4
    // of the total chord length
    for (e, measured) in node_err.iter().zip([2.57e-4, 3.93e-4, 1.50e-4]) {
        assert!(*e < 2.0 * measured, "{node_err:?}");
    }
    // the worst single face does not converge (measured 0.0044, 0.021, 0.013 of a face)
    assert!(node_max.iter().all(|&w| w < 0.042), "{node_max:?}");
}

#[test]
fn cut_surface_length_converges_to_the_circumference_at_second_order() {
    let (mut exact_err, mut node_err) = (Vec::new(), Vec::new());
    for per_d in [10, 20, 40] {
        let (u, g, c) = cylinder(per_d);
        let l = 2.0 * PI * c.radius;
        let exact = Fractions::compute(&u, &g, FractionRule::Exact);
        exact_err.push((exact.surface_length() - l).abs() / l);
        assert_closed(&exact, 1e-15);
        // every segment's normal is the circle's normal at its midpoint
        for s in &exact.surface {
            let m = lerp(s.a, s.b, 0.5);
            let n = Shape::Circle(c).normal(m);
            assert!((n[0] - s.normal[0]).abs() + (n[1] - s.normal[1]).abs() < 1e-12);
        }
        let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
        node_err.push((node.surface_length() - l).abs() / l);
        assert_closed(&node, 1e-15);
    }
    eprintln!("surface length error: exact {exact_err:?}, node {node_err:?}");
    // measured: chords between exact crossings 2.19e-3, 4.68e-4, 1.04e-4; node rule
    // 2.44e-3, 6.11e-4, 1.53e-4
    assert!(exact_err[1] < 1e-3, "{exact_err:?}");
    for (e, measured) in exact_err.iter().zip([2.19e-3, 4.68e-4, 1.04e-4]) {
        assert!(*e < 2.0 * measured, "{exact_err:?}");
    }
    for (e, measured) in node_err.iter().zip([2.44e-3, 6.11e-4, 1.53e-4]) {
        assert!(*e < 2.0 * measured, "{node_err:?}");
    }
    for e in [&exact_err, &node_err] {
        let p = order(e);
        assert!(p.iter().all(|&p| p > 1.8), "observed order {p:?} ({e:?})");
    }
}

#[test]
fn aligned_rectangle_matches_the_staircase_rule() {
    let scene = crate::Scene::parse_value(&serde_json::json!({
        "domain": {"width": 1.0, "height": 0.5},
        "solids": [{"x0": 0.3, "y0": 0.0, "x1": 0.5, "y1": 0.2}],
        "grid": {"nx": 20, "ny": 10}
    }))
    .unwrap();
    let r = Shape::Rectangle(Rectangle {
        x0: 0.3,
        y0: 0.0,
        x1: 0.5,
        y1: 0.2,
    });
    let g = UniformGrid::new(20, 10, 0.05, 0.05, [0.0, 0.0]);
    for rule in [FractionRule::Exact, FractionRule::NodeDistance] {
        let f = Fractions::compute(&Union::new(vec![r.clone()]), &g, rule);
        for j in 0..10 {
            for i in 0..20 {
                let want = if scene.cell_is_solid(i, j) { 0.0 } else { 1.0 };
                assert_eq!(f.cell_at(i, j), want, "{rule:?} cell ({i}, {j})");
            }
        }
        // wall faces: the rectangle's sides are solid, faces just outside are fluid
        assert_eq!(
            [f.u_at(6, 1), f.u_at(10, 1), f.u_at(5, 1), f.u_at(8, 1)],
            [0.0, 0.0, 1.0, 0.0]
        );
        assert_eq!([f.v_at(7, 4), f.v_at(7, 5)], [0.0, 1.0]);
        // the surface: left, top and right sides (the bottom lies on the domain boundary)
        assert!((f.surface_length() - 0.6).abs() < 1e-15, "{rule:?}");
        assert_closed(&f, 1e-15);
    }
}

#[test]
fn polygon_fractions_are_exact() {
    // the triangle below the diagonal x + y = 1 of the unit square on a 4 x 4 grid
    let t = Shape::Polygon(Polygon {
        vertices: vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    });
    let g = UniformGrid::new(4, 4, 0.25, 0.25, [0.0, 0.0]);
    let f = Fractions::compute(&Union::new(vec![t]), &g, FractionRule::Exact);
    for j in 0..4 {
        for i in 0..4 {
            let want = match i + j {
                0..=2 => 0.0,
                3 => 0.5,
                _ => 1.0,
            };
            assert!(
                (f.cell_at(i, j) - want).abs() < 1e-15,
                "({i}, {j}): {}",
                f.cell_at(i, j)
            );
        }
    }
    assert!((f.surface_length() - 2f64.sqrt()).abs() < 1e-15);
    assert_eq!(f.surface.len(), 4);
    assert_closed(&f, 1e-15);
    // a rotated square (a diamond) off the grid: total area exact
    let d = Shape::Polygon(Polygon {
        vertices: vec![[0.5, 0.13], [0.83, 0.46], [0.5, 0.79], [0.17, 0.46]],
    });
    let g = UniformGrid::new(7, 9, 1.0 / 7.0, 1.0 / 9.0, [0.0, 0.0]);
    let f = Fractions::compute(&Union::new(vec![d.clone()]), &g, FractionRule::Exact);
    assert!((f.fluid_area() - (1.0 - d.area())).abs() < 1e-15);
    assert!((f.surface_length() - 4.0 * 0.33 * 2f64.sqrt()).abs() < 1e-14);
    assert_closed(&f, 1e-15);
}

#[test]
fn overlapping_solids_count_once() {
    // two discs of radius 0.1 with centres 0.1 apart: union area 2 pi r^2 - lens
    let r: f64 = 0.1;
    let d: f64 = 0.1;
    let lens = 2.0 * r * r * (d / (2.0 * r)).acos() - 0.5 * d * (4.0 * r * r - d * d).sqrt();
    let u = Union::new(vec![
        Shape::Circle(Circle {
            centre: [0.45, 0.5],
            radius: r,
        }),
        Shape::Circle(Circle {
            centre: [0.55, 0.5],
            radius: r,
        }),
    ]);
    let g = UniformGrid::new(100, 100, 0.01, 0.01, [0.0, 0.0]);
    let f = Fractions::compute(&u, &g, FractionRule::Exact);
    let solid = 2.0 * PI * r * r - lens;
    // only pieces of 1/64 cell side where both circles cross are classified by their centre
    // (5-7 cells per diameter here would be coarse; this grid has 20)
    let rel = (1.0 - f.fluid_area() - solid).abs() / solid;
    // measured 8.8e-7
    assert!(rel < 1.8e-6, "{rel:e}");
    // the surface inside the other disc is dropped: 2 (2 pi - 2 acos(d / 2r)) r, to chord error
    let outer = 2.0 * r * (2.0 * PI - 2.0 * (d / (2.0 * r)).acos());
    let rel_l = (f.surface_length() - outer).abs() / outer;
    // each segment names its solid: the two outer arcs are mirror images
    let of = |k: usize| -> f64 {
        f.surface
            .iter()
            .filter(|s| s.solid == k)
            .map(|s| s.length)
            .sum()
    };
    assert!(
        (of(0) - of(1)).abs() < 1e-12 && of(0) > 0.0,
        "{} {}",
        of(0),
        of(1)
    );
    // measured 4.47e-4 (the chord error at 20 cells per D)
    assert!(rel_l < 9e-4, "{rel_l:e}");
    assert_closed(&f, 1e-14);
}

#[test]
fn slivers_stay_finite() {
    // a disc around the corner (0, 0) that leaves only a sliver of the unit cell at (1, 1):
    // fluid area delta^2 (1 + O(delta)) for radius sqrt(2) - delta; 1e-12 at delta 1e-6,
    // 1e-16 at 1e-8 (below SNAP: 0)
    let g = UniformGrid::new(2, 2, 1.0, 1.0, [0.0, 0.0]);
    for delta in [1e-5, 1e-6, 1e-8] {
        let u = Union::new(vec![Shape::Circle(Circle {
            centre: [0.0, 0.0],
            radius: 2f64.sqrt() - delta,
        })]);
        for rule in [FractionRule::Exact, FractionRule::NodeDistance] {
            let f = Fractions::compute(&u, &g, rule);
            let all = f.cell.iter().chain(&f.u_face).chain(&f.v_face);
            assert!(
                all.clone()
                    .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
                "{rule:?}"
            );
            assert!(
                f.surface
                    .iter()
                    .all(|s| s.length.is_finite() && s.normal[0].is_finite())
            );
            let c = f.cell_at(0, 0);
            if delta < 1e-7 {
                assert_eq!(c, 0.0, "{rule:?} {delta}");
            } else if rule == FractionRule::Exact {
                let rel = (c - delta * delta).abs() / (delta * delta);
                assert!(rel < 1e-2, "{delta}: {c:e}");
            } else {
                // linear crossings towards the nodes (1, 0), (0, 1) at d = 1 - sqrt(2)
                assert!(
                    c > delta * delta && c < 3.0 * delta * delta,
                    "{delta}: {c:e}"
                );
            }
        }
    }
    // a disc that reaches 1e-6 into a cell: solid sliver of ~ (4/3) sqrt(2 r) e^1.5 = 1.9e-9
    let u = Union::new(vec![Shape::Circle(Circle {
        centre: [-0.5, 0.5],
        radius: 0.5 + 1e-6,
    })]);
    let f = Fractions::compute(&u, &g, FractionRule::Exact);
    let s = 1.0 - f.cell_at(0, 0);
    let want = 4.0 / 3.0 * (2.0 * 0.5f64).sqrt() * 1e-9;
    assert!((s - want).abs() < 1e-3 * want, "{s:e} vs {want:e}");
}

fn star(cx: f64, cy: f64, radii: &[f64]) -> Polygon {
    let n = radii.len();
    Polygon {
        vertices: (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64;
                [cx + radii[k] * t.cos(), cy + radii[k] * t.sin()]
            })
            .collect(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn random_circles_fractions_are_in_range_and_consistent(
        cx in 0.3f64..0.7, cy in 0.3f64..0.7, r in 0.01f64..0.25, n in 5usize..30
    ) {
        let u = Union::new(vec![Shape::Circle(Circle { centre: [cx, cy], radius: r })]);
        let g = UniformGrid::new(n, n + 3, 1.0 / n as f64, 1.0 / (n + 3) as f64, [0.0, 0.0]);
        let f = Fractions::compute(&u, &g, FractionRule::Exact);
        prop_assert!(f.cell.iter().chain(&f.u_face).chain(&f.v_face).all(|v| (0.0..=1.0).contains(v)));
        prop_assert!((f.fluid_area() - (1.0 - PI * r * r)).abs() < 1e-13);
        assert_closed(&f, 1e-14);
        let node = Fractions::compute(&u, &g, FractionRule::NodeDistance);
        prop_assert!(node.cell.iter().chain(&node.u_face).all(|v| (0.0..=1.0).contains(v)));
        assert_closed(&node, 1e-14);
    }

    #[test]
    fn random_unions_are_in_range_and_closed(
        discs in proptest::collection::vec((0.2f64..0.8, 0.2f64..0.8, 0.02f64..0.2), 2..5),
        n in 5usize..25
    ) {
        let u = Union::new(discs.iter().map(|&(x, y, r)| {
            Shape::Circle(Circle { centre: [x, y], radius: r })
        }).collect());
        let g = UniformGrid::new(n, n, 1.0 / n as f64, 1.0 / n as f64, [0.0, 0.0]);
        let f = Fractions::compute(&u, &g, FractionRule::Exact);
        prop_assert!(f.cell.iter().chain(&f.u_face).chain(&f.v_face).all(|v| (0.0..=1.0).contains(v)));
        // the union is no larger than the sum of the discs and no smaller than the largest
        let solid = 1.0 - f.fluid_area();
        let sum: f64 = discs.iter().map(|d| PI * d.2 * d.2).sum();
        let big = discs.iter().map(|d| PI * d.2 * d.2).fold(0.0, f64::max);
        prop_assert!(solid <= sum + 1e-12 && solid >= big - 1e-12, "{solid} {sum} {big}");
        assert_closed(&f, 1e-13);
    }

    #[test]
    fn random_polygons_fractions_are_in_range_and_consistent(
        radii in proptest::collection::vec(0.05f64..0.3, 3..12), n in 4usize..25
    ) {
        let p = star(0.5, 0.5, &radii);
        prop_assume!(Shape::Polygon(p.clone()).validate().is_empty());
        let s = Shape::Polygon(p);
        let u = Union::new(vec![s.clone()]);
        let g = UniformGrid::new(n, n, 1.0 / n as f64, 1.0 / n as f64, [0.0, 0.0]);
        let f = Fractions::compute(&u, &g, FractionRule::Exact);
        prop_assert!(f.cell.iter().chain(&f.u_face).chain(&f.v_face).all(|v| (0.0..=1.0).contains(v)));
        prop_assert!((f.fluid_area() - (1.0 - s.area())).abs() < 1e-13);
        let perimeter: f64 = match &s {
            Shape::Polygon(p) => p.edges().map(|(a, b)| (b[0] - a[0]).hypot(b[1] - a[1])).sum(),
            _ => 0.0,
        };
        prop_assert!((f.surface_length() - perimeter).abs() < 1e-12);
        assert_closed(&f, 1e-14);
    }
}
