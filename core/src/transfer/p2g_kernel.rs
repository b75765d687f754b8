//! P2G `kernel`: normalised tent-weight average of particle velocities onto MAC faces.
//!
//! `u_f = sum_p w_p u_p / sum_p w_p`, `w_p = (1 - |x_p - x_f|/dx)+ (1 - |y_p - y_f|/dy)+`, gathered
//! per face over the cell list (deterministic, parallel over face rows). Mirror ghosts of the
//! particles within half a cell of a wall take part with the no-slip value `2 U_wall - u_p`
//! (measured necessary: without wall particles the prototype diverged). Wall-normal faces keep
//! the wall's normal velocity (zero). A face with no particle in its support keeps its previous
//! value and is counted as empty.

use crate::grid::{MacGrid, SideKind};
use crate::particles::Particles;
use crate::scene::Side;
use rayon::prelude::*;

/// Candidate cell indices along an axis: `c - 1 ..= c + 1` restricted to the grid, wrapped when
/// periodic. Returns the cell index and the coordinate shift (L) of its image.
#[inline]
fn neighbours(c: isize, lo: isize, hi: isize, n: usize, period: Option<f64>) -> impl Iterator<Item = (usize, f64)> {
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

/// Transfer the particle velocities to the faces. `u`, `v` hold the previous grid field on entry
/// (kept on empty faces) and the transferred field on exit. Returns the number of empty faces.
pub fn p2g(grid: &MacGrid, parts: &Particles, u: &mut [f64], v: &mut [f64]) -> usize {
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

    let empty_u: usize = u
        .par_chunks_mut(grid.nux)
        .enumerate()
        .map(|(j, row)| {
            let mut empty = 0;
            let yf = (j as f64 + 0.5) * dy;
            for (i, out) in row.iter_mut().enumerate() {
                if grid.u_face_on_wall(i) {
                    *out = 0.0;
                    continue;
                }
                let xf = i as f64 * dx;
                let (mut sw, mut swu) = (0.0, 0.0);
                for (cj, sy) in neighbours(j as isize, -1, 1, ny, py) {
                    for (ci, sx) in neighbours(i as isize, -1, 0, nx, px) {
                        for p in parts.in_cell(cj * nx + ci) {
                            let wx = 1.0 - ((parts.x[p] + sx - xf) * idx).abs();
                            if wx <= 0.0 {
                                continue;
                            }
                            let wy = 1.0 - ((parts.y[p] + sy - yf) * idy).abs();
                            if wy > 0.0 {
                                sw += wx * wy;
                                swu += wx * wy * parts.u[p];
                            }
                        }
                    }
                }
                // mirror ghosts below the bottom wall / above the top wall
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
                            let wx = 1.0 - ((parts.x[p] + sx - xf) * idx).abs();
                            let yg = off - parts.y[p];
                            let wy = 1.0 - ((yg - yf) * idy).abs();
                            if wx > 0.0 && wy > 0.0 {
                                sw += wx * wy;
                                swu += wx * wy * (2.0 * uw - parts.u[p]);
                            }
                        }
                    }
                }
                if sw > 0.0 {
                    *out = swu / sw;
                } else {
                    empty += 1;
                }
            }
            empty
        })
        .sum();

    let empty_v: usize = v
        .par_chunks_mut(nx)
        .enumerate()
        .map(|(j, row)| {
            let mut empty = 0;
            if grid.v_face_on_wall(j) {
                row.iter_mut().for_each(|x| *x = 0.0);
                return 0;
            }
            let yf = j as f64 * dy;
            for (i, out) in row.iter_mut().enumerate() {
                let xf = (i as f64 + 0.5) * dx;
                let (mut sw, mut swv) = (0.0, 0.0);
                for (cj, sy) in neighbours(j as isize, -1, 0, ny, py) {
                    for (ci, sx) in neighbours(i as isize, -1, 1, nx, px) {
                        for p in parts.in_cell(cj * nx + ci) {
                            let wy = 1.0 - ((parts.y[p] + sy - yf) * idy).abs();
                            if wy <= 0.0 {
                                continue;
                            }
                            let wx = 1.0 - ((parts.x[p] + sx - xf) * idx).abs();
                            if wx > 0.0 {
                                sw += wx * wy;
                                swv += wx * wy * parts.v[p];
                            }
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
                            let wy = 1.0 - ((parts.y[p] + sy - yf) * idy).abs();
                            let xg = off - parts.x[p];
                            let wx = 1.0 - ((xg - xf) * idx).abs();
                            if wx > 0.0 && wy > 0.0 {
                                sw += wx * wy;
                                swv += wx * wy * (2.0 * vw - parts.v[p]);
                            }
                        }
                    }
                }
                if sw > 0.0 {
                    *out = swv / sw;
                } else {
                    empty += 1;
                }
            }
            empty
        })
        .sum();
    empty_u + empty_v
}
