//! P2G `rbf_mq`: the flat-limit MQ interpolant (docs/derivations/rbf-flat-limit.md §6.4,
//! [`flat_limit`]) of the nearest particle per quadrant around each face, with the kernel scheme as
//! the fallback.
//!
//! For each face at `x_f`, the candidates are exactly the particles in the support of the
//! `kernel` scheme's tent weight (`|x_p - x_f| < dx`, `|y_p - y_f| < dy`, periodic images
//! included), plus the same no-slip mirror ghosts as [`super::kernel`] (particles within
//! half a cell of a wall, reflected, carrying `2 U_wall - u_p`). In each quadrant around the
//! face (`>= 0` counts as +, the order of [`flat_limit`]) the nearest candidate in cell-scaled
//! distance `(dx_p/dx)^2 + (dy_p/dy)^2` is taken (ties: first in the deterministic cell-list
//! order). The 4-node flat-limit interpolant (eps = 0: the optimum-eps ring for scattered
//! particles, D §6.4 step 5, is not implemented) is evaluated at the face, with node
//! coordinates relative to the face (no cancellation), in closed form
//! ([`flat_limit::four_node_limit`], checked against the general Laurent expansion).
//!
//! Fallback: on **any** [`FlatLimitError`] (empty quadrant, coincident nodes such as a
//! particle exactly on a wall and its own ghost, failed validity checks) the face takes the
//! kernel value computed in the same pass, and a fallback is counted. A face with no particle
//! in its support keeps its previous value and is counted as empty (as in `kernel`; such a
//! face is also a fallback). Wall-normal faces keep the wall's normal velocity (zero) and are
//! not stencils. `Ok` values of `flat_limit` are finite by contract, kernel values are convex
//! combinations of particle values: no non-finite value is produced from finite particles.
//!
//! The interpolant reproduces constants and linear fields exactly (the flat limit of 4 nodes in
//! general position contains the linear polynomials). Unlike the kernel average it is not a
//! convex combination: it can overshoot the particle values (it interpolates, it does not
//! smooth). Cost: the candidate scan plus about 60 flops per face, no allocation; parallel
//! over face rows, deterministic.

use crate::grid::{MacGrid, SideKind};
use crate::interp::flat_limit::{self, FlatLimitError};
use crate::particles::Particles;
use crate::scene::Side;
use rayon::prelude::*;

/// Candidate cells along an axis: `c + lo ..= c + hi` restricted to the grid, wrapped when
/// periodic, with the coordinate shift (L) of the image (as in `kernel`).
#[inline]
fn neighbours(
    c: isize,
    lo: isize,
    hi: isize,
    n: usize,
    period: Option<f64>,
) -> impl Iterator<Item = (usize, f64)> {
    (c + lo..=c + hi).filter_map(move |k| {
        if (0..n as isize).contains(&k) {
            Some((k as usize, 0.0))
        } else if let Some(len) = period {
            if k < 0 {
                Some(((k + n as isize) as usize, -len))
            } else {
                Some(((k - n as isize) as usize, len))
            }
        } else {
            None
        }
    })
}

/// Per-face accumulator: kernel sums and the nearest candidate per quadrant.
struct Face {
    idx: f64,
    idy: f64,
    sw: f64,
    swf: f64,
    best: [(f64, [f64; 2], f64); 4],
}

impl Face {
    fn new(idx: f64, idy: f64) -> Face {
        Face {
            idx,
            idy,
            sw: 0.0,
            swf: 0.0,
            best: [(f64::INFINITY, [0.0; 2], 0.0); 4],
        }
    }

    /// A candidate at offset `(rx, ry)` from the face with value `f`.
    #[inline]
    fn add(&mut self, rx: f64, ry: f64, f: f64) {
        let (sx, sy) = (rx * self.idx, ry * self.idy);
        let wx = 1.0 - sx.abs();
        let wy = 1.0 - sy.abs();
        if !(wx > 0.0 && wy > 0.0) {
            return;
        }
        self.sw += wx * wy;
        self.swf += wx * wy * f;
        let q = match (rx >= 0.0, ry >= 0.0) {
            (false, false) => 0,
            (true, false) => 1,
            (true, true) => 2,
            (false, true) => 3,
        };
        let r2 = sx * sx + sy * sy;
        if r2 < self.best[q].0 {
            self.best[q] = (r2, [rx, ry], f);
        }
    }

    /// `(value, empty, fallback)`: the flat-limit value, else the kernel value, else `None`.
    fn finish(&self) -> (Option<f64>, bool, bool) {
        let kernel = (self.sw > 0.0).then(|| self.swf / self.sw);
        let rbf = if let Some(q) = self.best.iter().position(|b| b.0 == f64::INFINITY) {
            Err(FlatLimitError::EmptyQuadrant { quadrant: q })
        } else {
            let nodes = self.best.map(|b| b.1);
            let vals = self.best.map(|b| b.2);
            flat_limit::four_node_limit(&nodes, &vals, [0.0, 0.0])
        };
        match rbf {
            Ok(v) if v.is_finite() => (Some(v), false, false),
            _ => (kernel, kernel.is_none(), true),
        }
    }
}

/// Transfer the particle velocities to the faces with the flat-limit RBF-MQ scheme. `u`, `v`
/// hold the previous grid field on entry (kept on empty faces) and the transferred field on
/// exit. Returns `(empty_faces, stencils, fallbacks)`: faces with no particle in the kernel
/// support, faces attempted (all non-wall faces), faces that used the kernel value or stayed
/// empty.
pub fn p2g(grid: &MacGrid, parts: &Particles, u: &mut [f64], v: &mut [f64]) -> (usize, u64, u64) {
    let (dx, dy) = (grid.dx, grid.dy);
    let (nx, ny) = (grid.nx, grid.ny);
    let px = grid.periodic_x().then_some(grid.width);
    let py = grid.periodic_y().then_some(grid.height);
    let bottom_wall = matches!(grid.bottom, SideKind::Wall { .. });
    let top_wall = matches!(grid.top, SideKind::Wall { .. });
    let left_wall = matches!(grid.left, SideKind::Wall { .. });
    let right_wall = matches!(grid.right, SideKind::Wall { .. });
    let (ub, ut) = (grid.wall_speed(Side::Bottom), grid.wall_speed(Side::Top));
    let (vl, vr) = (grid.wall_speed(Side::Left), grid.wall_speed(Side::Right));
    let (idx, idy) = (1.0 / dx, 1.0 / dy);
    let add3 = |a: (usize, u64, u64), b: (usize, u64, u64)| (a.0 + b.0, a.1 + b.1, a.2 + b.2);

    let su = u
        .par_chunks_mut(grid.nux)
        .enumerate()
        .map(|(j, row)| {
            let mut acc = (0usize, 0u64, 0u64);
            let yf = (j as f64 + 0.5) * dy;
            for (i, out) in row.iter_mut().enumerate() {
                if grid.u_face_on_wall(i) {
                    *out = 0.0;
                    continue;
                }
                let xf = i as f64 * dx;
                let mut face = Face::new(idx, idy);
                for (cj, sy) in neighbours(j as isize, -1, 1, ny, py) {
                    for (ci, sx) in neighbours(i as isize, -1, 0, nx, px) {
                        for p in parts.in_cell(cj * nx + ci) {
                            face.add(parts.x[p] + sx - xf, parts.y[p] + sy - yf, parts.u[p]);
                        }
                    }
                }
                let mirror = if j == 0 && bottom_wall {
                    Some((0usize, 0.0, ub))
                } else if j + 1 == ny && top_wall {
                    Some((ny - 1, 2.0 * grid.height, ut))
                } else {
                    None
                };
                if let Some((cj, off, uw)) = mirror {
                    for (ci, sx) in neighbours(i as isize, -1, 0, nx, px) {
                        for p in parts.in_cell(cj * nx + ci) {
                            face.add(
                                parts.x[p] + sx - xf,
                                off - parts.y[p] - yf,
                                2.0 * uw - parts.u[p],
                            );
                        }
                    }
                }
                let (val, empty, fb) = face.finish();
                if let Some(val) = val {
                    *out = val;
                }
                acc = add3(acc, (usize::from(empty), 1, u64::from(fb)));
            }
            acc
        })
        .reduce(|| (0, 0, 0), add3);

    let sv = v
        .par_chunks_mut(nx)
        .enumerate()
        .map(|(j, row)| {
            let mut acc = (0usize, 0u64, 0u64);
            if grid.v_face_on_wall(j) {
                row.iter_mut().for_each(|x| *x = 0.0);
                return acc;
            }
            let yf = j as f64 * dy;
            for (i, out) in row.iter_mut().enumerate() {
                let xf = (i as f64 + 0.5) * dx;
                let mut face = Face::new(idx, idy);
                for (cj, sy) in neighbours(j as isize, -1, 0, ny, py) {
                    for (ci, sx) in neighbours(i as isize, -1, 1, nx, px) {
                        for p in parts.in_cell(cj * nx + ci) {
                            face.add(parts.x[p] + sx - xf, parts.y[p] + sy - yf, parts.v[p]);
                        }
                    }
                }
                let mirror = if i == 0 && left_wall {
                    Some((0usize, 0.0, vl))
                } else if i + 1 == nx && right_wall {
                    Some((nx - 1, 2.0 * grid.width, vr))
                } else {
                    None
                };
                if let Some((ci, off, vw)) = mirror {
                    for (cj, sy) in neighbours(j as isize, -1, 0, ny, py) {
                        for p in parts.in_cell(cj * nx + ci) {
                            face.add(
                                off - parts.x[p] - xf,
                                parts.y[p] + sy - yf,
                                2.0 * vw - parts.v[p],
                            );
                        }
                    }
                }
                let (val, empty, fb) = face.finish();
                if let Some(val) = val {
                    *out = val;
                }
                acc = add3(acc, (usize::from(empty), 1, u64::from(fb)));
            }
            acc
        })
        .reduce(|| (0, 0, 0), add3);
    let t = add3(su, sv);
    (t.0, t.1, t.2)
}

/// The `rbf_mq` scheme.
#[derive(Debug, Default, Clone, Copy)]
pub struct RbfMq;

impl super::P2g for RbfMq {
    fn scheme(&self) -> crate::scene::P2gScheme {
        crate::scene::P2gScheme::RbfMq
    }

    fn p2g(
        &mut self,
        grid: &MacGrid,
        parts: &Particles,
        _carried: Option<crate::step::g2p::FacePair<'_>>,
        u: &mut [f64],
        v: &mut [f64],
    ) -> Option<super::P2gInfo> {
        let (_, stencils, fallbacks) = p2g(grid, parts, u, v);
        Some(super::P2gInfo {
            stencils,
            fallbacks,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::SplitMix64;
    use crate::step::g2p::tests::{faces, grid};

    fn lattice(
        g: &MacGrid,
        k: usize,
        jitter: f64,
        seed: u64,
        f: impl Fn(f64, f64) -> [f64; 2],
    ) -> Particles {
        let mut r = SplitMix64(seed);
        let mut p = Particles::seed_lattice(g, k, jitter, None, [0.0, 0.0], &mut r);
        for q in 0..p.len() {
            [p.u[q], p.v[q]] = f(p.x[q], p.y[q]);
        }
        p.sort_by_cell(g);
        p
    }

    fn non_wall_faces(g: &MacGrid) -> u64 {
        let nu = (0..g.nux).filter(|&i| !g.u_face_on_wall(i)).count() * g.ny;
        let nv = (0..g.nvy).filter(|&j| !g.v_face_on_wall(j)).count() * g.nx;
        (nu + nv) as u64
    }

    #[test]
    fn reproduces_a_uniform_field() {
        for (kind, vel) in [("periodic", [1.3, -0.7]), ("channel", [1.5, 0.0])] {
            let g = grid(kind, 12, 10, 1.2, vel[0]);
            for (k, jitter) in [(2, 0.9), (3, 0.5), (1, 1.0)] {
                let p = lattice(&g, k, jitter, 7, |_, _| vel);
                let (mut u, mut v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
                let (empty, stencils, fallbacks) = p2g(&g, &p, &mut u, &mut v);
                assert_eq!(empty, 0);
                assert_eq!(stencils, non_wall_faces(&g));
                eprintln!(
                    "{kind} {k}x{k} jitter {jitter}: fallback fraction {:.3}",
                    fallbacks as f64 / stencils as f64
                );
                for j in 0..g.ny {
                    for i in 0..g.nux {
                        let e = if g.u_face_on_wall(i) { 0.0 } else { vel[0] };
                        assert!(
                            (u[j * g.nux + i] - e).abs() < 1e-12,
                            "{kind} u({i},{j}) {}",
                            u[j * g.nux + i]
                        );
                    }
                }
                for j in 0..g.nvy {
                    for i in 0..g.nx {
                        let e = if g.v_face_on_wall(j) { 0.0 } else { vel[1] };
                        assert!((v[j * g.nx + i] - e).abs() < 1e-12, "{kind} v({i},{j})");
                    }
                }
            }
        }
    }

    /// Away from walls every face that did not fall back reproduces a linear field exactly
    /// (the kernel average does not, so the count is a real check).
    #[test]
    fn reproduces_linear_fields_where_it_does_not_fall_back() {
        let g = grid("box", 12, 12, 1.0, 0.0);
        let f = |x: f64, y: f64| [0.3 + x - 2.0 * y, -0.5 + 0.7 * x + 0.2 * y];
        let p = lattice(&g, 2, 0.8, 3, f);
        let (mut u, mut v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
        let (_, stencils, fallbacks) = p2g(&g, &p, &mut u, &mut v);
        let (eu, ev) = faces(&g, |x, y| f(x, y)[0], |x, y| f(x, y)[1]);
        let mut interior = 0u64;
        let mut exact = 0u64;
        for j in 1..g.ny - 1 {
            for i in 1..g.nux - 1 {
                interior += 1;
                exact += u64::from((u[j * g.nux + i] - eu[j * g.nux + i]).abs() < 1e-11);
            }
        }
        for j in 1..g.nvy - 1 {
            for i in 1..g.nx - 1 {
                interior += 1;
                exact += u64::from((v[j * g.nx + i] - ev[j * g.nx + i]).abs() < 1e-11);
            }
        }
        eprintln!(
            "linear: {exact}/{interior} interior faces exact, {fallbacks}/{stencils} fallbacks"
        );
        assert!(
            exact + fallbacks >= interior,
            "{exact} + {fallbacks} < {interior}"
        );
        assert!(exact > interior / 2);
    }

    /// Random clouds (uniform, clustered, on walls and faces, duplicated, sparse, empty) on
    /// random small grids: every face value finite, counts consistent.
    #[test]
    fn random_clouds_never_give_non_finite_values() {
        let mut r = SplitMix64(99);
        let mut total = (0u64, 0u64);
        for case in 0..300 {
            let kind = ["box", "channel", "periodic"][case % 3];
            let (nx, ny) = (
                2 + (r.next_u64() % 7) as usize,
                2 + (r.next_u64() % 7) as usize,
            );
            let g = grid(
                kind,
                nx,
                ny,
                0.5 + 2.0 * r.next_f64(),
                2.0 * r.next_f64() - 1.0,
            );
            let mut p = Particles::default();
            let n = (r.next_u64() % (6 * (nx * ny) as u64)) as usize;
            let mode = r.next_u64() % 4;
            for _ in 0..n {
                let (mut x, mut y) = (r.next_f64() * g.width, r.next_f64() * g.height);
                match mode {
                    // clustered in a tiny patch
                    1 => {
                        (x, y) = (
                            0.3 * g.width + 1e-9 * r.next_f64(),
                            0.6 * g.height + 1e-9 * r.next_f64(),
                        )
                    }
                    // snapped to face positions / walls
                    2 => {
                        x = (x / g.dx * 2.0).round() * 0.5 * g.dx;
                        y = (y / g.dy * 2.0).round() * 0.5 * g.dy;
                        x = x.min(g.width * (1.0 - 1e-15));
                        y = y.min(g.height * (1.0 - 1e-15));
                    }
                    _ => {}
                }
                let s = if mode == 3 { 1e3 } else { 1.0 };
                p.push(
                    x,
                    y,
                    s * (2.0 * r.next_f64() - 1.0),
                    s * (2.0 * r.next_f64() - 1.0),
                );
                if mode == 2 && r.next_u64().is_multiple_of(3) {
                    p.push(x, y, 2.0 * r.next_f64() - 1.0, 0.0); // exact duplicate position
                }
            }
            p.sort_by_cell(&g);
            let (mut u, mut v) = (vec![0.25; g.n_u()], vec![-0.25; g.n_v()]);
            let (empty, stencils, fallbacks) = p2g(&g, &p, &mut u, &mut v);
            assert!(u.iter().chain(&v).all(|x| x.is_finite()), "case {case}");
            assert_eq!(stencils, non_wall_faces(&g));
            assert!(empty as u64 <= fallbacks && fallbacks <= stencils);
            total = (total.0 + stencils, total.1 + fallbacks);
        }
        eprintln!(
            "random clouds: {} fallbacks of {} stencils",
            total.1, total.0
        );
    }
}
