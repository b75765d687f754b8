//! P2G `kernel`: normalised tent-weight average of particle velocities onto MAC faces.
//!
//! `u_f = sum_p w_p u_p / sum_p w_p`, `w_p = (1 - |x_p - x_f|/dx)+ (1 - |y_p - y_f|/dy)+` (the
//! bilinear hat, so each particle touches 4 u-faces and 4 v-faces). Mirror ghosts of the
//! particles within half a cell of a wall take part with the no-slip value `2 U_wall - u_p`
//! (measured necessary: without wall particles the prototype diverged); next to a resting solid
//! the image is `-u_p`, next to an outflow the even image `u_p` (zero gradient). Fixed faces
//! (walls, solid surfaces, inflows) take their prescribed normal velocity; inactive faces (in
//! solids) their ghost values. A face with no particle in its support keeps its previous
//! value and is counted as empty.
//!
//! Scatter in a fixed number of particle blocks (by cell row) into per-block buffers, summed in
//! block order: parallel, and the same bits for any thread count.

use crate::grid::{FaceKind, Ghost, MacGrid, Tangential, floor};
use crate::particles::Particles;
use crate::scene::Side;
use rayon::prelude::*;

/// Number of particle blocks (fixed, so sums do not depend on the thread count).
const BLOCKS: usize = 8;

/// Per-block accumulation buffers, allocated once.
#[derive(Debug, Default)]
pub struct P2gWorkspace {
    /// per block: (sum w u, sum w) on u-faces, (sum w v, sum w) on v-faces
    blocks: Vec<[Vec<f64>; 4]>,
}

/// Scatter `val` with bilinear weights onto a face grid with `na` nodes along its own axis
/// (index `a`, periodic `pa`) and `nb` nodes across it (`b`, ghosts skipped or wrapped).
/// `g = [ga, gb]` is the affine part in index units: the value sent to node (a, b) is
/// `val + ga (a - fa) + gb (b - fb)` (zero for the plain transfer).
#[inline]
#[allow(clippy::too_many_arguments)]
fn splat(
    sum: &mut [f64],
    wsum: &mut [f64],
    fa: f64,
    fb: f64,
    val: f64,
    g: [f64; 2],
    na: usize,
    pa: bool,
    nb: usize,
    pb: bool,
    idx: impl Fn(usize, usize) -> usize,
) {
    let a0f = floor(fa);
    let ta = fa - a0f;
    let a0 = a0f as isize;
    let b0f = floor(fb);
    let tb = fb - b0f;
    let b0 = b0f as isize;
    for (da, wa) in [(0isize, 1.0 - ta), (1, ta)] {
        let mut a = a0 + da;
        if pa {
            a = a.rem_euclid(na as isize);
        } else if a < 0 || a >= na as isize {
            continue;
        }
        for (db, wb) in [(0isize, 1.0 - tb), (1, tb)] {
            let mut b = b0 + db;
            if pb {
                b = b.rem_euclid(nb as isize);
            } else if b < 0 || b >= nb as isize {
                continue;
            }
            let w = wa * wb;
            if w > 0.0 {
                let k = idx(a as usize, b as usize);
                sum[k] += w * (val + g[0] * (da as f64 - ta) + g[1] * (db as f64 - tb));
                wsum[k] += w;
            }
        }
    }
}

/// Transfer the particle velocities to the faces. `u`, `v` hold the previous grid field on entry
/// (kept on empty faces) and the transferred field on exit. Returns the number of empty faces.
/// With `affine` (transfer `apic`) each particle sends its affine field `u_p + C_p (x_f - x_p)`;
/// its images send the mirrored affine field (odd images: the along-surface gradient changes
/// sign; even images at outflows: the normal gradient does).
pub fn p2g(
    grid: &MacGrid,
    parts: &Particles,
    u: &mut [f64],
    v: &mut [f64],
    ws: &mut P2gWorkspace,
    affine: bool,
) -> usize {
    let (dx, dy) = (grid.dx, grid.dy);
    let (nx, ny, nux, nvy) = (grid.nx, grid.ny, grid.nux, grid.nvy);
    let (px, py) = (grid.periodic_x(), grid.periodic_y());
    // Image of a tangential component across the surface next to cell (ci, cj) in direction
    // (di, dj): no-slip mirror 2 U - u at walls and resting solids (odd, `true`), even image u
    // at outflows (`false`), none in the fluid.
    let image = |ci: usize, cj: usize, di: isize, dj: isize, val: f64| -> Option<(f64, bool)> {
        let (ni, nj) = (ci as isize + di, cj as isize + dj);
        let side = match (di, dj) {
            (-1, _) => Side::Left,
            (1, _) => Side::Right,
            (_, -1) => Side::Bottom,
            _ => Side::Top,
        };
        let outside =
            (!px && !(0..nx as isize).contains(&ni)) || (!py && !(0..ny as isize).contains(&nj));
        if outside {
            return Some(match grid.tangential(side) {
                Tangential::NoSlip(w) => (2.0 * w - val, true),
                Tangential::Free => (val, false),
            });
        }
        let c = nj.rem_euclid(ny as isize) as usize * nx + ni.rem_euclid(nx as isize) as usize;
        grid.solid[c].then_some((-val, true))
    };
    // the affine part of an image: odd images flip the along-surface component (index a),
    // even images the normal one (index b)
    let mirror = |g: [f64; 2], odd: bool| if odd { [-g[0], g[1]] } else { [g[0], -g[1]] };
    let (n_u, n_v) = (grid.n_u(), grid.n_v());
    if ws.blocks.len() != BLOCKS || ws.blocks[0][0].len() != n_u || ws.blocks[0][2].len() != n_v {
        ws.blocks = (0..BLOCKS)
            .map(|_| {
                [
                    vec![0.0; n_u],
                    vec![0.0; n_u],
                    vec![0.0; n_v],
                    vec![0.0; n_v],
                ]
            })
            .collect();
    }
    let rows_per_block = ny.div_ceil(BLOCKS);
    // u nodes: a = i (x / dx), b = j (y / dy - 1/2); v nodes: a = j (y / dy), b = i (x / dx - 1/2)
    let uidx = |i: usize, j: usize| j * nux + i;
    let vidx = |j: usize, i: usize| j * nx + i;
    ws.blocks.par_iter_mut().enumerate().for_each(|(b, buf)| {
        let [su, wu, sv, wv] = buf;
        for x in su
            .iter_mut()
            .chain(wu.iter_mut())
            .chain(sv.iter_mut())
            .chain(wv.iter_mut())
        {
            *x = 0.0;
        }
        let (r0, r1) = (
            (b * rows_per_block).min(ny),
            ((b + 1) * rows_per_block).min(ny),
        );
        let range = parts.cell_start[r0 * nx]..parts.cell_start[r1 * nx];
        for p in range {
            let (x, y, pu, pv) = (parts.x[p], parts.y[p], parts.u[p], parts.v[p]);
            // affine parts in index units: u grid (a = x, b = y), v grid (a = y, b = x)
            let (gu, gv) = if affine {
                let c = parts.c[p];
                ([c[0] * dx, c[1] * dy], [c[3] * dy, c[2] * dx])
            } else {
                ([0.0; 2], [0.0; 2])
            };
            splat(su, wu, x / dx, y / dy - 0.5, pu, gu, nux, px, ny, py, uidx);
            splat(sv, wv, y / dy, x / dx - 0.5, pv, gv, nvy, py, nx, px, vidx);
            // mirror images within half a cell of a wall, solid surface or outflow
            let (fx, fy) = (x / dx, y / dy);
            let (ci, cj) = (
                (floor(fx).max(0.0) as usize).min(nx - 1),
                (floor(fy).max(0.0) as usize).min(ny - 1),
            );
            let (ox, oy) = (fx - ci as f64, fy - cj as f64);
            // the image across the nearer horizontal (u) and vertical (v) cell edge
            let (dj, fb) = if oy < 0.5 {
                (-1, 2.0 * cj as f64 - fy - 0.5)
            } else {
                (1, 2.0 * (cj + 1) as f64 - fy - 0.5)
            };
            if let Some((val, odd)) = image(ci, cj, 0, dj, pu) {
                let g = mirror(gu, odd);
                splat(su, wu, fx, fb, val, g, nux, px, ny, py, uidx);
            }
            let (di, fb) = if ox < 0.5 {
                (-1, 2.0 * ci as f64 - fx - 0.5)
            } else {
                (1, 2.0 * (ci + 1) as f64 - fx - 0.5)
            };
            if let Some((val, odd)) = image(ci, cj, di, 0, pv) {
                let g = mirror(gv, odd);
                splat(sv, wv, fy, fb, val, g, nvy, py, nx, px, vidx);
            }
        }
    });
    let blocks = &ws.blocks;
    let finish = |out: &mut [f64], s: usize, w: usize, kind: &[FaceKind], fixed: &[f64]| -> usize {
        out.par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .map(|(k, o)| {
                match kind[k] {
                    FaceKind::Active => {}
                    FaceKind::Fixed => {
                        *o = fixed[k];
                        return 0;
                    }
                    FaceKind::Inactive => {
                        *o = 0.0;
                        return 0;
                    }
                }
                let (mut sum, mut wsum) = (0.0, 0.0);
                for blk in blocks {
                    sum += blk[s][k];
                    wsum += blk[w][k];
                }
                if wsum > 0.0 {
                    *o = sum / wsum;
                    0
                } else {
                    1
                }
            })
            .sum()
    };
    let eu = finish(u, 0, 1, &grid.u_kind, &grid.u_fixed);
    let ev = finish(v, 2, 3, &grid.v_kind, &grid.v_fixed);
    grid.fill_ghosts(u, v, Ghost::Mirror);
    eu + ev
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Boundary, Scene};
    use crate::transfer::g2p_bilinear::{self, FacePair};
    use crate::transfer::g2p_interp::tests::cloud;

    /// Face fields of `fu`, `fv` (wall-normal faces zero).
    fn faces(
        g: &MacGrid,
        fu: impl Fn(f64, f64) -> f64,
        fv: impl Fn(f64, f64) -> f64,
    ) -> (Vec<f64>, Vec<f64>) {
        let mut u = vec![0.0; g.n_u()];
        let mut v = vec![0.0; g.n_v()];
        for j in 0..g.ny {
            for i in 0..g.nux {
                if !g.u_face_on_wall(i) {
                    u[j * g.nux + i] = fu(i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
                }
            }
        }
        for j in 0..g.nvy {
            for i in 0..g.nx {
                if !g.v_face_on_wall(j) {
                    v[j * g.nx + i] = fv((i as f64 + 0.5) * g.dx, j as f64 * g.dy);
                }
            }
        }
        (u, v)
    }

    /// G2P (PIC, flip 0) of (u, v) onto `parts`, then P2G back; returns the transferred fields.
    fn round_trip(
        g: &MacGrid,
        parts: &mut Particles,
        u: &[f64],
        v: &[f64],
        affine: bool,
    ) -> (Vec<f64>, Vec<f64>) {
        parts.sort_by_cell(g);
        let zu = vec![0.0; u.len()];
        let zv = vec![0.0; v.len()];
        g2p_bilinear::g2p(
            g,
            parts,
            FacePair { u, v },
            FacePair { u: &zu, v: &zv },
            0.0,
            affine,
            None,
        );
        let (mut u2, mut v2) = (zu.clone(), zv.clone());
        p2g(
            g,
            parts,
            &mut u2,
            &mut v2,
            &mut P2gWorkspace::default(),
            affine,
        );
        (u2, v2)
    }

    #[test]
    fn apic_round_trip_preserves_affine_fields() {
        // closed box: faces at least 2 cells from every wall see neither ghost rows (G2P) nor
        // mirror images (P2G), so the affine field must come back to round-off there
        let mut s = Scene::default();
        s.grid.nx = 16;
        s.grid.ny = 12;
        let g = MacGrid::from_scene(&s).unwrap();
        let fu = |x: f64, y: f64| 0.3 + 0.7 * x - 0.4 * y;
        let fv = |x: f64, y: f64| -0.2 + 0.5 * x + 0.9 * y;
        let (u, v) = faces(&g, fu, fv);
        let inner = |x: f64, y: f64| {
            x >= 2.0 * g.dx
                && x <= g.width - 2.0 * g.dx
                && y >= 2.0 * g.dy
                && y <= g.height - 2.0 * g.dy
        };
        let err = |u2: &[f64], v2: &[f64]| -> f64 {
            let mut m: f64 = 0.0;
            for j in 0..g.ny {
                for i in 0..g.nux {
                    let (x, y) = (i as f64 * g.dx, (j as f64 + 0.5) * g.dy);
                    if inner(x, y) {
                        m = m.max((u2[j * g.nux + i] - fu(x, y)).abs());
                    }
                }
            }
            for j in 0..g.nvy {
                for i in 0..g.nx {
                    let (x, y) = ((i as f64 + 0.5) * g.dx, j as f64 * g.dy);
                    if inner(x, y) {
                        m = m.max((v2[j * g.nx + i] - fv(x, y)).abs());
                    }
                }
            }
            m
        };
        let mut parts = cloud(3000, [0.0, 0.0, g.width, g.height], 21);
        let (u2, v2) = round_trip(&g, &mut parts, &u, &v, true);
        assert!(err(&u2, &v2) < 1e-12, "apic: {}", err(&u2, &v2));
        // the plain (PIC) transfer of the same cloud is not exact: the test can fail
        let (u3, v3) = round_trip(&g, &mut parts, &u, &v, false);
        assert!(err(&u3, &v3) > 1e-4, "pic: {}", err(&u3, &v3));
    }

    #[test]
    fn apic_round_trip_keeps_couette_exact_up_to_the_walls() {
        // periodic in x, still bottom wall, lid at U: u = U y / H satisfies the mirror ghosts of
        // G2P and the mirror images of P2G exactly, so APIC reproduces it on every face
        let mut s = Scene::default();
        s.grid.nx = 8;
        s.grid.ny = 10;
        s.boundaries.left = Boundary::Periodic;
        s.boundaries.right = Boundary::Periodic;
        s.boundaries.top = Boundary::Wall {
            velocity: [1.5, 0.0],
        };
        let g = MacGrid::from_scene(&s).unwrap();
        let (u, v) = faces(&g, |_, y| 1.5 * y, |_, _| 0.0);
        let mut parts = cloud(1500, [0.0, 0.0, g.width, g.height], 5);
        let (u2, v2) = round_trip(&g, &mut parts, &u, &v, true);
        let m = u2
            .iter()
            .zip(&u)
            .chain(v2.iter().zip(&v))
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        assert!(m < 1e-12, "{m}");
    }
}
