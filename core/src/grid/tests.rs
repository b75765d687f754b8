//! Unit tests of the MAC grid.

use super::*;

#[test]
fn padded_stencils_reproduce_the_boundary_aware_ones_bit_for_bit() {
    use crate::particles::SplitMix64;
    let mut scenes = Vec::new();
    let mut s = Scene::default();
    s.grid.nx = 9;
    s.grid.ny = 7;
    s.boundaries.top = Boundary::Wall {
        velocity: [0.7, 0.0],
    };
    s.boundaries.left = Boundary::Wall {
        velocity: [0.0, -0.3],
    };
    scenes.push(s.clone());
    s.boundaries.left = Boundary::Periodic;
    s.boundaries.right = Boundary::Periodic;
    scenes.push(s.clone());
    s.boundaries.top = Boundary::Periodic;
    s.boundaries.bottom = Boundary::Periodic;
    scenes.push(s.clone());
    let mut s = Scene::default();
    s.grid.nx = 10;
    s.grid.ny = 6;
    s.boundaries.right = Boundary::Outflow;
    s.boundaries.top = Boundary::Outflow;
    scenes.push(s.clone());
    s.boundaries.bottom = Boundary::Slip;
    s.boundaries.left = Boundary::Slip;
    scenes.push(s);
    let mut r = SplitMix64(3);
    for sc in &scenes {
        let g = MacGrid::from_scene(sc).unwrap();
        let u: Vec<f64> = (0..g.n_u()).map(|_| r.next_f64() - 0.5).collect();
        let v: Vec<f64> = (0..g.n_v()).map(|_| r.next_f64() - 0.5).collect();
        for ghost in [Ghost::Mirror, Ghost::Copy, Ghost::Odd] {
            let mut pad = Padded::default();
            g.pad(&u, &v, ghost, &mut pad);
            let mut pts = vec![(0.0, 0.0), (g.width, g.height), (g.width, 0.0)];
            pts.extend((0..500).map(|_| (g.width * r.next_f64(), g.height * r.next_f64())));
            for (x, y) in pts {
                let (su, sv) = (g.u_stencil(x, y), g.v_stencil(x, y));
                let (pu, pv) = (g.u_pad_stencil(x, y), g.v_pad_stencil(x, y));
                let gu = g.eval_u_grad(&su, &u, ghost);
                let gv = g.eval_v_grad(&sv, &v, ghost);
                let (dx, dy) = (g.dx, g.dy);
                assert_eq!(
                    gu,
                    pu.eval_grad(&pad.u, g.u_pad_stride(), dx, dy),
                    "{x} {y}"
                );
                assert_eq!(
                    gv,
                    pv.eval_grad(&pad.v, g.v_pad_stride(), dx, dy),
                    "{x} {y}"
                );
                assert_eq!(g.eval_u(&su, &u, ghost), pu.eval(&pad.u, g.u_pad_stride()));
                assert_eq!(g.eval_v(&sv, &v, ghost), pv.eval(&pad.v, g.v_pad_stride()));
            }
        }
    }
}

#[test]
fn fast_floor_equals_std_floor() {
    let mut vals = vec![
        0.0,
        -0.0,
        0.5,
        -0.5,
        1.0,
        -1.0,
        2.999999999,
        -2.000000001,
        1e15 + 0.5,
        -1e15 - 0.5,
        4.5e18,
        -4.5e18,
        1e-300,
        -1e-300,
    ];
    let mut x = 0.123_f64;
    for _ in 0..10_000 {
        x = (x * 9301.0 + 0.49297) % 1.0;
        vals.push((x - 0.5) * 1e4);
    }
    for v in vals {
        assert_eq!(floor(v), v.floor(), "{v}");
    }
    assert_eq!(floor(f64::NAN), 0.0);
}

fn box_grid(nx: usize, ny: usize, lid: f64) -> MacGrid {
    let mut s = Scene::default();
    s.grid.nx = nx;
    s.grid.ny = ny;
    s.boundaries.top = Boundary::Wall {
        velocity: [lid, 0.0],
    };
    MacGrid::from_scene(&s).unwrap()
}

#[test]
fn sampling_reproduces_linear_fields() {
    let g = box_grid(8, 6, 0.0);
    let mut u = vec![0.0; g.n_u()];
    for j in 0..g.ny {
        for i in 0..g.nux {
            let (x, y) = (i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
            u[j * g.nux + i] = 1.0 + 2.0 * x - 3.0 * y;
        }
    }
    for &(x, y) in &[(0.3, 0.4), (0.01, 0.5), (0.99, 0.2), (0.5, 0.5)] {
        let s = g.sample_u(&u, x, y, Ghost::Copy);
        assert!((s - (1.0 + 2.0 * x - 3.0 * y)).abs() < 1e-12, "{x} {y} {s}");
    }
}

#[test]
fn mirror_ghost_gives_wall_velocity_at_the_wall() {
    let g = box_grid(4, 4, 1.0);
    let u = vec![0.3; g.n_u()];
    let at_lid = g.sample_u(&u, 0.5, 1.0, Ghost::Mirror);
    assert!((at_lid - 1.0).abs() < 1e-14);
    let at_bottom = g.sample_u(&u, 0.5, 0.0, Ghost::Mirror);
    assert!(at_bottom.abs() < 1e-14);
}

#[test]
fn slip_sides_fix_the_normal_face_and_copy_the_tangential_ghost() {
    let mut s = Scene::default();
    s.grid.nx = 6;
    s.grid.ny = 5;
    s.boundaries.bottom = Boundary::Slip;
    s.boundaries.right = Boundary::Slip;
    let g = MacGrid::from_scene(&s).unwrap();
    assert_eq!(g.bottom, SideKind::Slip);
    assert_eq!(g.tangential(Side::Bottom), Tangential::Free);
    assert_eq!(g.tangential(Side::Top), Tangential::NoSlip(0.0));
    // normal faces on the slip sides: fixed at zero
    for i in 0..g.nx {
        assert_eq!(g.v_kind[i], FaceKind::Fixed);
        assert_eq!(g.v_fixed[i], 0.0);
    }
    for j in 0..g.ny {
        assert_eq!(g.u_kind[j * g.nux + g.nx], FaceKind::Fixed);
    }
    // tangential neighbours beyond the slip sides: zero gradient (no shear); no-slip mirror
    // beyond the walls
    let zero_gradient = Nb::Ghost { sign: 1.0, c: 0.0 };
    let mirror = Nb::Ghost { sign: -1.0, c: 0.0 };
    let u_bottom = g.u_neighbours(2);
    assert_eq!(u_bottom[2], zero_gradient);
    let u_top = g.u_neighbours((g.ny - 1) * g.nux + 2);
    assert_eq!(u_top[3], mirror);
    let v_right = g.v_neighbours(2 * g.nx + g.nx - 1);
    assert_eq!(v_right[1], zero_gradient);
    let v_left = g.v_neighbours(2 * g.nx);
    assert_eq!(v_left[0], mirror);
    // sampling the tangential velocity beyond the slip side gives the inner value, for
    // velocities (Mirror) and increments (Odd) alike
    let u: Vec<f64> = (0..g.n_u()).map(|k| 1.0 + k as f64).collect();
    let v = vec![0.0; g.n_v()];
    let mut pad = Padded::default();
    for ghost in [Ghost::Mirror, Ghost::Odd] {
        g.pad(&u, &v, ghost, &mut pad);
        let st = g.u_pad_stencil(2.0 * g.dx, 0.0);
        assert!((st.eval(&pad.u, g.u_pad_stride()) - u[2]).abs() < 1e-14);
    }
}
