//! Tests of the G2P family, iterating the registry [`super::ALL`].

use super::bilinear as g2p_bilinear;
use super::{FacePair, G2pInfo, G2pInput, resolve};
use crate::grid::MacGrid;
use crate::particles::{Particles, SplitMix64};
use crate::scene::{Boundary, EpsSpec, G2pScheme, Scene};
use crate::step::pressure::solver::PressureSolver;

/// Every registered scheme, in registry order.
pub(crate) const ALL: [G2pScheme; 7] = {
    let mut s = [G2pScheme::Bilinear; 7];
    let mut k = 0;
    while k < 7 {
        s[k] = super::ALL[k].scheme;
        k += 1;
    }
    s
};

/// One G2P call of scheme `s` (resolved through the registry).
#[allow(clippy::too_many_arguments)]
pub(crate) fn g2p(
    grid: &MacGrid,
    parts: &mut Particles,
    new: FacePair<'_>,
    delta: FacePair<'_>,
    flip: f64,
    s: G2pScheme,
    eps: EpsSpec,
    affine: bool,
    carried: Option<FacePair<'_>>,
    pads: &mut super::G2pPads,
) -> G2pInfo {
    let input = G2pInput {
        new,
        delta,
        flip,
        affine,
        carried,
    };
    resolve(s, eps).g2p(grid, parts, input, pads)
}

fn velocity_at(
    grid: &MacGrid,
    new: FacePair<'_>,
    x: f64,
    y: f64,
    s: G2pScheme,
    eps: EpsSpec,
) -> [f64; 2] {
    resolve(s, eps).velocity_at(grid, new, x, y)
}

fn max_divergence(grid: &MacGrid, new: FacePair<'_>, s: G2pScheme, eps: EpsSpec) -> f64 {
    resolve(s, eps).max_divergence(grid, new)
}

#[test]
fn registry_covers_every_scheme_under_its_scene_name() {
    let names = [
        "bilinear",
        "rbf_mq",
        "rbf_bubble",
        "aniso_bubble",
        "bicubic",
        "divfree",
        "mac_linear",
    ];
    assert_eq!(super::ALL.len(), names.len());
    for (e, n) in super::ALL.iter().zip(names) {
        let parsed: G2pScheme = serde_json::from_value(serde_json::json!(n)).expect("name");
        assert_eq!((e.name, e.scheme), (n, parsed));
        assert_eq!(resolve(parsed, EpsSpec::Optimum).scheme(), parsed);
    }
}

/// `box`: walls, lid speed `lid`; `channel`: periodic x, both walls moving at `lid`;
/// `periodic`: both directions.
pub(crate) fn grid(kind: &str, nx: usize, ny: usize, width: f64, lid: f64) -> MacGrid {
    let mut s = Scene::default();
    s.grid.nx = nx;
    s.grid.ny = ny;
    s.domain.width = width;
    match kind {
        "box" => {
            s.boundaries.top = Boundary::Wall {
                velocity: [lid, 0.0],
            }
        }
        "channel" => {
            s.boundaries.left = Boundary::Periodic;
            s.boundaries.right = Boundary::Periodic;
            s.boundaries.top = Boundary::Wall {
                velocity: [lid, 0.0],
            };
            s.boundaries.bottom = Boundary::Wall {
                velocity: [lid, 0.0],
            };
        }
        _ => {
            s.boundaries.left = Boundary::Periodic;
            s.boundaries.right = Boundary::Periodic;
            s.boundaries.top = Boundary::Periodic;
            s.boundaries.bottom = Boundary::Periodic;
        }
    }
    MacGrid::from_scene(&s).expect("grid")
}

pub(crate) fn faces(
    g: &MacGrid,
    fu: impl Fn(f64, f64) -> f64,
    fv: impl Fn(f64, f64) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let mut u = vec![0.0; g.n_u()];
    for j in 0..g.ny {
        for i in 0..g.nux {
            u[j * g.nux + i] = fu(i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
        }
    }
    let mut v = vec![0.0; g.n_v()];
    for j in 0..g.nvy {
        for i in 0..g.nx {
            v[j * g.nx + i] = fv((i as f64 + 0.5) * g.dx, j as f64 * g.dy);
        }
    }
    (u, v)
}

/// `n` particles uniformly in `[x0, x1] x [y0, y1]` (plus the 4 corners of that box).
pub(crate) fn cloud(n: usize, b: [f64; 4], seed: u64) -> Particles {
    let mut r = SplitMix64(seed);
    let mut p = Particles::default();
    for (x, y) in [(b[0], b[1]), (b[2], b[1]), (b[2], b[3]), (b[0], b[3])] {
        p.push(x, y, 0.0, 0.0);
    }
    for _ in 0..n {
        let x = b[0] + (b[2] - b[0]) * r.next_f64();
        let y = b[1] + (b[3] - b[1]) * r.next_f64();
        p.push(x, y, 2.0 * r.next_f64() - 1.0, 2.0 * r.next_f64() - 1.0);
    }
    p
}

fn specs(s: G2pScheme) -> Vec<EpsSpec> {
    match s {
        G2pScheme::RbfMq => vec![EpsSpec::Optimum, EpsSpec::Fixed { value: 0.0 }],
        G2pScheme::Divfree => vec![EpsSpec::Optimum, EpsSpec::Fixed { value: 0.0 }],
        _ => vec![EpsSpec::Optimum],
    }
}

/// Run g2p with PIC (flip 0) and pure FLIP (flip 1) and check against `exact` / `exact + delta`.
fn check_reproduction(
    g: &MacGrid,
    parts: &Particles,
    schemes: &[G2pScheme],
    fu: &dyn Fn(f64, f64) -> [f64; 2],
    tol: f64,
    what: &str,
) {
    let (u, v) = faces(g, |x, y| fu(x, y)[0], |x, y| fu(x, y)[1]);
    // increment: another linear field of the same kind (only sampled with copy ghosts)
    let (du, dv) = faces(
        g,
        |x, y| 0.5 * fu(x, y)[0] - 0.1,
        |x, y| 0.5 * fu(x, y)[1] + 0.2,
    );
    let new = FacePair { u: &u, v: &v };
    let delta = FacePair { u: &du, v: &dv };
    for &s in schemes {
        for eps in specs(s) {
            let mut p = parts.clone();
            g2p(
                g,
                &mut p,
                new,
                delta,
                0.0,
                s,
                eps,
                false,
                None,
                &mut Default::default(),
            );
            let mut q = parts.clone();
            g2p(
                g,
                &mut q,
                new,
                delta,
                1.0,
                s,
                eps,
                false,
                None,
                &mut Default::default(),
            );
            for k in 0..p.len() {
                let e = fu(p.x[k], p.y[k]);
                let (x, y) = (p.x[k], p.y[k]);
                assert!(
                    (p.u[k] - e[0]).abs() < tol && (p.v[k] - e[1]).abs() < tol,
                    "{what} {s:?} {eps:?} PIC at ({x}, {y}): {} {} vs {e:?}",
                    p.u[k],
                    p.v[k]
                );
                let (eu, ev) = (parts.u[k] + 0.5 * e[0] - 0.1, parts.v[k] + 0.5 * e[1] + 0.2);
                assert!(
                    (q.u[k] - eu).abs() < tol && (q.v[k] - ev).abs() < tol,
                    "{what} {s:?} {eps:?} FLIP at ({x}, {y}): {} {} vs {eu} {ev}",
                    q.u[k],
                    q.v[k]
                );
            }
        }
    }
}

#[test]
fn every_scheme_reproduces_a_uniform_field() {
    // periodic: any uniform field; channel: the walls move with the stream, so the mirror
    // ghosts are uniform too (and the wall-normal v = 0 is odd-reflected).
    let pg = grid("periodic", 12, 10, 1.3, 0.0);
    let parts = cloud(400, [0.0, 0.0, pg.width, pg.height], 1);
    check_reproduction(&pg, &parts, &ALL, &|_, _| [1.3, -0.7], 1e-12, "periodic");
    let cg = grid("channel", 12, 10, 1.0, 1.5);
    let parts = cloud(400, [0.0, 0.0, cg.width, cg.height], 2);
    check_reproduction(&cg, &parts, &ALL, &|_, _| [1.5, 0.0], 1e-12, "channel");
}

#[test]
fn every_scheme_reproduces_a_linear_divergence_free_field() {
    // u = a + b x + c y, v = d + e x - b y; points at least 3 cells away from the walls,
    // so no ghost (which would impose the wall velocity) enters any stencil.
    // `mac_linear` is constant along each component's tangential direction within a cell
    // (first order there): it reproduces only the strain part u = a + b x, v = d - b y.
    let f = |x: f64, y: f64| [0.7 + 0.3 * x - 0.4 * y, -0.2 + 0.5 * x - 0.3 * y];
    let strain = |x: f64, y: f64| [0.7 + 0.3 * x, -0.2 - 0.3 * y];
    for (nx, ny, w) in [(16, 16, 1.0), (20, 12, 1.6)] {
        let g = grid("box", nx, ny, w, 0.0);
        let (mx, my) = (3.0 * g.dx, 3.0 * g.dy);
        let parts = cloud(400, [mx, my, g.width - mx, g.height - my], 3);
        check_reproduction(&g, &parts, &ALL[..6], &f, 1e-12, "box");
        check_reproduction(&g, &parts, &ALL, &strain, 1e-12, "box strain");
    }
}

fn random_faces(g: &MacGrid, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut r = SplitMix64(seed);
    let mut u: Vec<f64> = (0..g.n_u()).map(|_| 2.0 * r.next_f64() - 1.0).collect();
    let mut v: Vec<f64> = (0..g.n_v()).map(|_| 2.0 * r.next_f64() - 1.0).collect();
    for j in 0..g.ny {
        for i in 0..g.nux {
            if g.u_face_on_wall(i) {
                u[j * g.nux + i] = 0.0;
            }
        }
    }
    for j in 0..g.nvy {
        if g.v_face_on_wall(j) {
            v[j * g.nx..(j + 1) * g.nx]
                .iter_mut()
                .for_each(|x| *x = 0.0);
        }
    }
    (u, v)
}

#[test]
fn rbf_mq_at_eps_zero_is_bilinear_with_the_same_blend() {
    for (kind, lid) in [("box", 1.0), ("channel", 0.4), ("periodic", 0.0)] {
        let g = grid(kind, 10, 8, 1.2, lid);
        let (u, v) = random_faces(&g, 11);
        let (du, dv) = random_faces(&g, 12);
        let new = FacePair { u: &u, v: &v };
        let delta = FacePair { u: &du, v: &dv };
        let parts = cloud(2000, [0.0, 0.0, g.width, g.height], 13);
        for flip in [0.0, 0.95, 1.0] {
            let mut a = parts.clone();
            g2p_bilinear::g2p(
                &g,
                &mut a,
                new,
                delta,
                flip,
                false,
                None,
                &mut Default::default(),
            );
            let mut b = parts.clone();
            let info = g2p(
                &g,
                &mut b,
                new,
                delta,
                flip,
                G2pScheme::RbfMq,
                EpsSpec::Fixed { value: 0.0 },
                false,
                None,
                &mut Default::default(),
            );
            assert_eq!(
                info,
                G2pInfo {
                    stencils: 2 * parts.len() as u64,
                    fallbacks: 0
                }
            );
            let mut c = parts.clone();
            let none = g2p(
                &g,
                &mut c,
                new,
                delta,
                flip,
                G2pScheme::Bilinear,
                EpsSpec::Optimum,
                false,
                None,
                &mut Default::default(),
            );
            assert_eq!(none.fallback_fraction(), None);
            let mut m: f64 = 0.0;
            for k in 0..parts.len() {
                m = m.max((a.u[k] - b.u[k]).abs()).max((a.v[k] - b.v[k]).abs());
                assert!(a.u[k] == c.u[k] && a.v[k] == c.v[k]);
            }
            assert!(m < 1e-14, "{kind} flip {flip}: {m}");
        }
        // `exact` has no value to be exact to in G2P: eps = 0 everywhere, all counted
        let mut e = parts.clone();
        let info = g2p(
            &g,
            &mut e,
            new,
            delta,
            0.5,
            G2pScheme::RbfMq,
            EpsSpec::Exact,
            false,
            None,
            &mut Default::default(),
        );
        assert_eq!(info.fallback_fraction(), Some(1.0));
    }
}

#[test]
fn ring_outside_the_domain_falls_back() {
    // 2 x 2 box: no u-row or v-column can centre a ring of real nodes in y resp. x
    let g = grid("box", 2, 2, 1.0, 0.0);
    let (u, v) = faces(&g, |x, y| 1.0 + x * y, |x, y| 1.0 + x - y * y);
    let new = FacePair { u: &u, v: &v };
    let mut p = cloud(100, [0.0, 0.0, 1.0, 1.0], 5);
    let n = p.len() as u64;
    let info = g2p(
        &g,
        &mut p,
        new,
        new,
        0.0,
        G2pScheme::RbfMq,
        EpsSpec::Optimum,
        false,
        None,
        &mut Default::default(),
    );
    assert_eq!(
        info,
        G2pInfo {
            stencils: 2 * n,
            fallbacks: 2 * n
        }
    );
    let info = g2p(
        &g,
        &mut p,
        new,
        new,
        0.0,
        G2pScheme::RbfBubble,
        EpsSpec::Optimum,
        false,
        None,
        &mut Default::default(),
    );
    assert_eq!(
        info,
        G2pInfo {
            stencils: 2 * n,
            fallbacks: 2 * n
        }
    );
    // divfree: the corner ring of the centre corner (1, 1) is all real
    let info = g2p(
        &g,
        &mut p,
        new,
        new,
        0.0,
        G2pScheme::Divfree,
        EpsSpec::Optimum,
        false,
        None,
        &mut Default::default(),
    );
    assert_eq!(info.stencils, n);
    assert!(p.u.iter().chain(&p.v).all(|x| x.is_finite()));
}

/// A discretely divergence-free MAC field: a random field projected by the solver.
pub(crate) fn projected(g: &MacGrid, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let (mut u, mut v) = random_faces(g, seed);
    let mut p = vec![0.0; g.n_cells()];
    let mut solver = PressureSolver::new(g).expect("solver");
    solver.project(g, &mut u, &mut v, &mut p, 1.0, 1.0);
    (u, v)
}

#[test]
fn divergence_free_schemes_on_a_projected_field() {
    for (kind, nx, ny, w) in [
        ("box", 24, 20, 1.0),
        ("periodic", 16, 16, 1.0),
        ("box", 20, 12, 1.5),
    ] {
        let g = grid(kind, nx, ny, w, 1.0);
        let (u, v) = projected(&g, 7);
        let new = FacePair { u: &u, v: &v };
        let scale = u.iter().chain(&v).fold(0.0f64, |m, x| m.max(x.abs())) / g.h();
        let disc = g.max_divergence(&u, &v) / scale;
        assert!(disc < 1e-12, "discrete {disc}");
        let rel = |s, e| max_divergence(&g, new, s, e) / scale;
        let bil = rel(G2pScheme::Bilinear, EpsSpec::Optimum);
        let mac = rel(G2pScheme::MacLinear, EpsSpec::Optimum);
        let dfo = rel(G2pScheme::Divfree, EpsSpec::Optimum);
        let df0 = rel(G2pScheme::Divfree, EpsSpec::Fixed { value: 0.0 });
        let dff = rel(G2pScheme::Divfree, EpsSpec::Fixed { value: 0.01 });
        eprintln!(
            "{kind} {nx}x{ny}: relative max div: bilinear {bil:.3e}, mac_linear {mac:.3e}, divfree optimum {dfo:.3e}, \
             flat {df0:.3e}, eps 0.01 {dff:.3e}; bilinear/divfree = {:.2e}",
            bil / dfo.max(f64::MIN_POSITIVE)
        );
        for d in [mac, dfo, df0, dff] {
            assert!(d <= 1e-12, "{d}");
        }
        assert!(bil > 1e-2, "{bil}");
        for s in [
            G2pScheme::RbfMq,
            G2pScheme::RbfBubble,
            G2pScheme::AnisoBubble,
            G2pScheme::Bicubic,
        ] {
            let d = rel(s, EpsSpec::Optimum);
            assert!(d.is_finite() && d > 1e-3, "{s:?} {d}");
        }
    }
}

/// Analytic gradients used by `max_divergence` agree with finite differences of the
/// sampled field (also checks the component grids' local coordinates).
#[test]
fn divergence_matches_finite_differences() {
    let g = grid("box", 12, 10, 1.2, 1.0);
    let (u, v) = faces(
        &g,
        |x, y| (3.0 * x).sin() * (2.0 * y).cos() + 1.2,
        |x, y| (x * y).cos() - 0.5,
    );
    let new = FacePair { u: &u, v: &v };
    let mut r = SplitMix64(9);
    for s in ALL {
        let scheme = resolve(s, EpsSpec::Optimum);
        for _ in 0..200 {
            let (x, y) = (0.05 + 1.1 * r.next_f64(), 0.05 + 0.9 * r.next_f64());
            let h = 1e-6;
            let at = |x, y| scheme.velocity_at(&g, new, x, y);
            let fd = (at(x + h, y)[0] - at(x - h, y)[0]) / (2.0 * h)
                + (at(x, y + h)[1] - at(x, y - h)[1]) / (2.0 * h);
            let an = scheme.divergence_at(&g, new, x, y);
            // skip points within h of a cell edge of either component grid or a ring switch
            if (an - fd).abs() > 1e-5 * (1.0 + an.abs()) {
                let near_edge = |p: f64, h0: f64| {
                    let f = p / h0;
                    (f - f.round()).abs() < 1e-4 || (f - 0.5 - (f - 0.5).round()).abs() < 1e-4
                };
                assert!(
                    near_edge(x, g.dx) || near_edge(y, g.dy),
                    "{s:?} ({x},{y}): {an} vs {fd}"
                );
            }
        }
    }
}

/// Accuracy on a smooth field, RMS over random points (printed; orderings asserted where
/// the theory is unambiguous).
#[test]
fn smooth_field_accuracy() {
    let tau = std::f64::consts::TAU;
    let fu = move |x: f64, y: f64| 1.0 + (tau * x).sin() * (tau * y).cos();
    let fv = move |x: f64, y: f64| 0.5 - (tau * x).cos() * (tau * y).sin();
    let g = grid("periodic", 32, 32, 1.0, 0.0);
    let (u, v) = faces(&g, fu, fv);
    let new = FacePair { u: &u, v: &v };
    let parts = cloud(4000, [0.0, 0.0, 1.0, 1.0], 21);
    let mut err = Vec::new();
    for s in ALL {
        let mut se = 0.0;
        for k in 0..parts.len() {
            let (x, y) = (parts.x[k], parts.y[k]);
            let w = velocity_at(&g, new, x, y, s, EpsSpec::Optimum);
            se += (w[0] - fu(x, y)).powi(2) + (w[1] - fv(x, y)).powi(2);
        }
        err.push((se / (2 * parts.len()) as f64).sqrt());
    }
    eprintln!("Taylor-Green + (1, 0.5), 32^2 periodic, RMS error per component:");
    for (s, e) in ALL.iter().zip(&err) {
        eprintln!("  {s:?}: {e:.3e} ({:.2}x bilinear)", e / err[0]);
    }
    assert!(err[4] < 0.1 * err[0], "bicubic");
    // cubic corner reconstruction (module docs): the ~7x over bilinear of
    // docs/derivations/rbf-flat-limit.md §4
    assert!(err[5] < 0.25 * err[0], "divfree");
    assert!(err[3] < 0.5 * err[0], "aniso");
    assert!(err.iter().all(|e| e.is_finite()));
}
