//! P2G `kernel`: normalised tent-weight average of particle velocities onto MAC faces.
//!
//! `u_f = sum_p w_p u_p / sum_p w_p`, `w_p = (1 - |x_p - x_f|/dx)+ (1 - |y_p - y_f|/dy)+` (the
//! bilinear hat, so each particle touches 4 u-faces and 4 v-faces). Mirror ghosts of the
//! particles within half a cell of a wall take part with the no-slip value `2 U_wall - u_p`
//! (measured necessary: without wall particles the prototype diverged). Wall-normal faces keep
//! the wall's normal velocity (zero). A face with no particle in its support keeps its previous
//! value and is counted as empty.
//!
//! Scatter in a fixed number of particle blocks (by cell row) into per-block buffers, summed in
//! block order: parallel, and the same bits for any thread count.

use crate::grid::{MacGrid, SideKind};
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
    let wall = |s: Side| match s {
        Side::Left => grid.left,
        Side::Right => grid.right,
        Side::Bottom => grid.bottom,
        Side::Top => grid.top,
    };
    let is_wall = |s: Side| matches!(wall(s), SideKind::Wall { .. });
    let (bottom_wall, top_wall, left_wall, right_wall) = (
        is_wall(Side::Bottom),
        is_wall(Side::Top),
        is_wall(Side::Left),
        is_wall(Side::Right),
    );
    let (ub, ut) = (grid.wall_speed(Side::Bottom), grid.wall_speed(Side::Top));
    let (vl, vr) = (grid.wall_speed(Side::Left), grid.wall_speed(Side::Right));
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
            // no-slip mirror images within half a cell of a wall
            if bottom_wall && y < 0.5 * dy {
                splat(
                    su,
                    wu,
                    x / dx,
                    -y / dy - 0.5,
                    2.0 * ub - pu,
                    nux,
                    px,
                    ny,
                    false,
                    uidx,
                );
            }
            if top_wall && y > grid.height - 0.5 * dy {
                splat(
                    su,
                    wu,
                    x / dx,
                    (2.0 * grid.height - y) / dy - 0.5,
                    2.0 * ut - pu,
                    nux,
                    px,
                    ny,
                    false,
                    uidx,
                );
            }
            if left_wall && x < 0.5 * dx {
                splat(
                    sv,
                    wv,
                    y / dy,
                    -x / dx - 0.5,
                    2.0 * vl - pv,
                    nvy,
                    py,
                    nx,
                    false,
                    vidx,
                );
            }
            if right_wall && x > grid.width - 0.5 * dx {
                splat(
                    sv,
                    wv,
                    y / dy,
                    (2.0 * grid.width - x) / dx - 0.5,
                    2.0 * vr - pv,
                    nvy,
                    py,
                    nx,
                    false,
                    vidx,
                );
            }
        }
    });
    let blocks = &ws.blocks;
    let finish =
        |out: &mut [f64], s: usize, w: usize, on_wall: &(dyn Fn(usize) -> bool + Sync)| -> usize {
            out.par_iter_mut()
                .enumerate()
                .with_min_len(1024)
                .map(|(k, o)| {
                    if on_wall(k) {
                        *o = 0.0;
                        return 0;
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
    let eu = finish(u, 0, 1, &|k| grid.u_face_on_wall(k % nux));
    let ev = finish(v, 2, 3, &|k| grid.v_face_on_wall(k / nx));
    eu + ev
}
