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

use crate::grid::{FaceKind, Ghost, MacGrid, Tangential};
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
#[inline]
#[allow(clippy::too_many_arguments)]
fn splat(
    sum: &mut [f64],
    wsum: &mut [f64],
    fa: f64,
    fb: f64,
    val: f64,
    na: usize,
    pa: bool,
    nb: usize,
    pb: bool,
    idx: impl Fn(usize, usize) -> usize,
) {
    let a0f = fa.floor();
    let ta = fa - a0f;
    let a0 = a0f as isize;
    let b0f = fb.floor();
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
                sum[k] += w * val;
                wsum[k] += w;
            }
        }
    }
}

/// Transfer the particle velocities to the faces. `u`, `v` hold the previous grid field on entry
/// (kept on empty faces) and the transferred field on exit. Returns the number of empty faces.
pub fn p2g(
    grid: &MacGrid,
    parts: &Particles,
    u: &mut [f64],
    v: &mut [f64],
    ws: &mut P2gWorkspace,
) -> usize {
    let (dx, dy) = (grid.dx, grid.dy);
    let (nx, ny, nux, nvy) = (grid.nx, grid.ny, grid.nux, grid.nvy);
    let (px, py) = (grid.periodic_x(), grid.periodic_y());
    // Image value of a tangential component across the surface next to cell (ci, cj) in
    // direction (di, dj): no-slip mirror 2 U - u at walls and resting solids, even image u at
    // outflows, none in the fluid.
    let image = |ci: usize, cj: usize, di: isize, dj: isize, val: f64| -> Option<f64> {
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
                Tangential::NoSlip(w) => 2.0 * w - val,
                Tangential::Free => val,
            });
        }
        let c = nj.rem_euclid(ny as isize) as usize * nx + ni.rem_euclid(nx as isize) as usize;
        grid.solid[c].then_some(-val)
    };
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
            splat(su, wu, x / dx, y / dy - 0.5, pu, nux, px, ny, py, uidx);
            splat(sv, wv, y / dy, x / dx - 0.5, pv, nvy, py, nx, px, vidx);
            // mirror images within half a cell of a wall, solid surface or outflow
            let (fx, fy) = (x / dx, y / dy);
            let (ci, cj) = (
                (fx.floor().max(0.0) as usize).min(nx - 1),
                (fy.floor().max(0.0) as usize).min(ny - 1),
            );
            let (ox, oy) = (fx - ci as f64, fy - cj as f64);
            if oy < 0.5 {
                if let Some(val) = image(ci, cj, 0, -1, pu) {
                    splat(
                        su,
                        wu,
                        fx,
                        2.0 * cj as f64 - fy - 0.5,
                        val,
                        nux,
                        px,
                        ny,
                        py,
                        uidx,
                    );
                }
            } else if let Some(val) = image(ci, cj, 0, 1, pu) {
                splat(
                    su,
                    wu,
                    fx,
                    2.0 * (cj + 1) as f64 - fy - 0.5,
                    val,
                    nux,
                    px,
                    ny,
                    py,
                    uidx,
                );
            }
            if ox < 0.5 {
                if let Some(val) = image(ci, cj, -1, 0, pv) {
                    splat(
                        sv,
                        wv,
                        fy,
                        2.0 * ci as f64 - fx - 0.5,
                        val,
                        nvy,
                        py,
                        nx,
                        px,
                        vidx,
                    );
                }
            } else if let Some(val) = image(ci, cj, 1, 0, pv) {
                splat(
                    sv,
                    wv,
                    fy,
                    2.0 * (ci + 1) as f64 - fx - 0.5,
                    val,
                    nvy,
                    py,
                    nx,
                    px,
                    vidx,
                );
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
