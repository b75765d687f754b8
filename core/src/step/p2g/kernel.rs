//! P2G `kernel`: normalised tent-weight average of particle velocities onto MAC faces.
//!
//! `u_f = sum_p w_p u_p / sum_p w_p`, `w_p = (1 - |x_p - x_f|/dx)+ (1 - |y_p - y_f|/dy)+` (the
//! bilinear hat, so each particle touches 4 u-faces and 4 v-faces). Mirror ghosts of the
//! particles within half a cell of a wall take part with the no-slip value `2 U_wall - u_p`
//! (measured necessary: without wall particles the prototype diverged,
//! docs/derivations/prototype-findings.md §2.2); next to a resting solid the image is `-u_p`, next
//! to an outflow the even image `u_p` (zero gradient). `cut` mode sends no images across cell
//! edges; with `surface_p2g: mirrored` a particle within one cell (`h = min(dx, dy)`) of a
//! solid's true surface sends its image mirrored across that surface: at `x_p - 2 d n` (`d` the
//! signed distance, `n` its gradient), value `2 a(x_p) - u_p` (`a` the carried half impulse
//! under `midpoint`, which does not vanish on the wall, so it is reflected even; 0 under
//! `end`), affine part `-C_p R` (`R = I - 2 n n^T`), so the tent average of a particle and its
//! image has the no-slip value on the tangent line. Fixed faces (walls, solid surfaces, inflows)
//! take their prescribed normal velocity; inactive faces (in solids) their ghost values. A face
//! with no particle in its support keeps its previous value and is counted as empty.
//!
//! Scatter in a fixed number of particle blocks (by cell row), each into its own band of rows of
//! a node array padded by two ghost nodes on every side (no per-node boundary branches; periodic
//! ghosts are folded back afterwards), summed in block order: parallel, and the same bits for
//! any thread count.

use crate::grid::{FaceKind, Ghost, MacGrid, Tangential, floor};
use crate::particles::Particles;
use crate::scene::{Side, SurfaceP2g};
use crate::step::g2p::FacePair;
use rayon::prelude::*;

/// Number of particle blocks (fixed, so sums do not depend on the thread count).
const BLOCKS: usize = 8;
/// Ghost nodes on each side of the padded accumulators.
/// Three: a surface image lies up to two cells from its particle (`2 d < 2 h`), and its splat
/// one row beyond that.
const PAD: usize = 3;

/// The mirror image a particle sends across one cell edge.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Image {
    /// Fluid beyond the edge: no image.
    None,
    /// No-slip wall moving at U: `2 U - u_p` (the constant is 2 U), odd.
    Wall(f64),
    /// Resting solid: `-u_p`, odd.
    Solid,
    /// Outflow: `u_p`, even (zero gradient).
    Even,
}

/// One block's band of padded rows: `[sum w u, sum w]` per node, u-grid then v-grid.
#[derive(Debug, Default)]
struct Band {
    /// The block's cell rows (its particles).
    rows: std::ops::Range<usize>,
    /// First logical row of the band (may be negative: a ghost row).
    row0: isize,
    u: Vec<[f64; 2]>,
    v: Vec<[f64; 2]>,
}

/// Accumulation buffers and the per-cell image rules, allocated on first use. A workspace
/// belongs to one grid (the image rules are computed once).
#[derive(Debug, Default)]
pub struct P2gWorkspace {
    bands: Vec<Band>,
    acc_u: Vec<[f64; 2]>,
    acc_v: Vec<[f64; 2]>,
    /// Per cell: the images across its bottom, top (u) and left, right (v) edges.
    images: Vec<[Image; 4]>,
    /// `surface_p2g: mirrored`: images across the true surface of cut-cell solids.
    mirrored: bool,
    /// Per cell (`mirrored`): whether a particle in it can lie within one cell of a solid's
    /// surface (its centre's distance below `h (1 + sqrt 2 / 2)`), so it may send an image.
    near_surface: Vec<bool>,
}

/// A padded node array: `cols` nodes per row plus [`PAD`] ghosts on each side.
#[derive(Clone, Copy)]
struct Layout {
    stride: usize,
}

impl Layout {
    fn new(cols: usize) -> Layout {
        Layout {
            stride: cols + 2 * PAD,
        }
    }
}

/// Scatter `val` with bilinear weights at index-space position (fx, fy) into `buf`, a band of a
/// padded node array whose first row is logical row `row0`. `g = [gx, gy]` is the affine part
/// in index units: node (i, j) receives `val + gx (i - fx) + gy (j - fy)` (zero for the plain
/// transfer); `Y_FIRST` adds the y term first (the v-grid's own axis, as the unpadded kernel did).
#[inline]
#[allow(clippy::too_many_arguments)]
fn splat<const Y_FIRST: bool>(
    buf: &mut [[f64; 2]],
    lay: Layout,
    row0: isize,
    fx: f64,
    fy: f64,
    val: f64,
    g: [f64; 2],
) {
    let (i0f, j0f) = (floor(fx), floor(fy));
    let (tx, ty) = (fx - i0f, fy - j0f);
    let col = (i0f as isize + PAD as isize) as usize;
    let row = (j0f as isize - row0) as usize;
    // a position outside the padded band (never produced by the stepper) sends nothing
    // instead of panicking; negative indices wrapped to huge values above
    if col + 2 > lay.stride || (row + 2) * lay.stride > buf.len() {
        return;
    }
    for (dj, wy) in [(0usize, 1.0 - ty), (1, ty)] {
        let base = (row + dj) * lay.stride + col;
        let cells = &mut buf[base..base + 2];
        for (di, (wx, node)) in [1.0 - tx, tx].into_iter().zip(cells).enumerate() {
            let (ox, oy) = (di as f64 - tx, dj as f64 - ty);
            let (w, aff) = if Y_FIRST {
                (wy * wx, val + g[1] * oy + g[0] * ox)
            } else {
                (wx * wy, val + g[0] * ox + g[1] * oy)
            };
            node[0] += w * aff;
            node[1] += w;
        }
    }
}

/// The image rules of every cell edge (see [`Image`]).
fn image_rules(grid: &MacGrid) -> Vec<[Image; 4]> {
    let (nx, ny) = (grid.nx, grid.ny);
    let (px, py) = (grid.periodic_x(), grid.periodic_y());
    let rule = |ci: usize, cj: usize, di: isize, dj: isize| -> Image {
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
            return match grid.tangential(side) {
                Tangential::NoSlip(w) => Image::Wall(2.0 * w),
                Tangential::Free => Image::Even,
            };
        }
        let c = nj.rem_euclid(ny as isize) as usize * nx + ni.rem_euclid(nx as isize) as usize;
        // cut cells: no image across a cell edge (the true surface lies elsewhere; APIC's
        // affine transfer is exact one-sided for linear fields)
        if grid.solid[c] && grid.cut.is_none() {
            Image::Solid
        } else {
            Image::None
        }
    };
    (0..grid.n_cells())
        .map(|c| {
            let (i, j) = (c % nx, c / nx);
            [
                rule(i, j, 0, -1),
                rule(i, j, 0, 1),
                rule(i, j, -1, 0),
                rule(i, j, 1, 0),
            ]
        })
        .collect()
}

/// `cut` mode: the cells whose particles may lie within `h` of a solid surface.
fn near_surface(grid: &MacGrid) -> Vec<bool> {
    let Some(cut) = &grid.cut else {
        return Vec::new();
    };
    let reach = grid.h() + 0.5 * grid.dx.hypot(grid.dy);
    (0..grid.n_cells())
        .map(|c| {
            let (i, j) = (c % grid.nx, c / grid.nx);
            let centre = [(i as f64 + 0.5) * grid.dx, (j as f64 + 0.5) * grid.dy];
            cut.distance(centre) < reach
        })
        .collect()
}

/// The image of a particle at `x` (L) across the true surface of the nearest solid, when it
/// lies within `h` of it: the image position (L) and the reflection `R = I - 2 n n^T`.
#[inline]
fn surface_image(
    cut: &crate::grid::CutGeometry,
    x: [f64; 2],
    h: f64,
) -> Option<([f64; 2], [f64; 4])> {
    let (d, k) = cut.solids.nearest(x);
    let k = k?;
    if !(d > 0.0 && d < h) {
        return None;
    }
    let n = cut.solids.shapes[k].normal(x);
    let img = [x[0] - 2.0 * d * n[0], x[1] - 2.0 * d * n[1]];
    let r = [
        1.0 - 2.0 * n[0] * n[0],
        -2.0 * n[0] * n[1],
        -2.0 * n[0] * n[1],
        1.0 - 2.0 * n[1] * n[1],
    ];
    Some((img, r))
}

/// Add the ghost nodes of a padded array back onto the nodes they wrap to (periodic axes) and
/// clear them.
fn fold_periodic(acc: &mut [[f64; 2]], lay: Layout, cols: usize, rows: usize, px: bool, py: bool) {
    let p = PAD as isize;
    let at = |i: isize, j: isize| ((j + p) as usize) * lay.stride + (i + p) as usize;
    let add = |acc: &mut [[f64; 2]], from: usize, to: usize| {
        let a = acc[from];
        acc[to][0] += a[0];
        acc[to][1] += a[1];
        acc[from] = [0.0; 2];
    };
    let (n, m) = (cols as isize, rows as isize);
    if px {
        for j in -p..m + p {
            for i in (-p..0).chain(n..n + p) {
                add(acc, at(i, j), at(i.rem_euclid(n), j));
            }
        }
    }
    if py {
        for j in (-p..0).chain(m..m + p) {
            for i in -p..n + p {
                add(acc, at(i, j), at(i, j.rem_euclid(m)));
            }
        }
    }
}

/// Transfer the particle velocities to the faces. `u`, `v` hold the previous grid field on entry
/// (kept on empty faces) and the transferred field on exit. Returns the number of empty faces.
/// With `affine` (transfer `apic`) each particle sends its affine field `u_p + C_p (x_f - x_p)`;
/// its images send the mirrored affine field (odd images: the along-surface gradient changes
/// sign; even images at outflows: the normal gradient does). `carried`: the half impulse the
/// particles carry (`midpoint`), the even part of their surface images (`mirrored` only).
pub fn p2g(
    grid: &MacGrid,
    parts: &Particles,
    carried: Option<FacePair<'_>>,
    u: &mut [f64],
    v: &mut [f64],
    ws: &mut P2gWorkspace,
    affine: bool,
) -> usize {
    let (dx, dy) = (grid.dx, grid.dy);
    let (nx, ny, nux, nvy) = (grid.nx, grid.ny, grid.nux, grid.nvy);
    let (px, py) = (grid.periodic_x(), grid.periodic_y());
    let (lu, lv) = (Layout::new(nux), Layout::new(nx));
    let rows_per_block = ny.div_ceil(BLOCKS);
    let p = PAD as isize;
    if ws.images.len() != grid.n_cells() || ws.bands.len() != BLOCKS {
        ws.images = image_rules(grid);
        ws.near_surface = if ws.mirrored {
            near_surface(grid)
        } else {
            Vec::new()
        };
        ws.bands = (0..BLOCKS)
            .map(|b| {
                let rows = (b * rows_per_block).min(ny)..((b + 1) * rows_per_block).min(ny);
                let n_rows = rows.len() + 2 * PAD + 1;
                Band {
                    row0: rows.start as isize - p,
                    rows,
                    u: vec![[0.0; 2]; n_rows * lu.stride],
                    v: vec![[0.0; 2]; n_rows * lv.stride],
                }
            })
            .collect();
        ws.acc_u = vec![[0.0; 2]; (ny + 2 * PAD) * lu.stride];
        ws.acc_v = vec![[0.0; 2]; (nvy + 2 * PAD) * lv.stride];
    }
    // the affine part of an image: odd images flip the along-surface component, even images
    // the normal one (`along` = the x component for u images, the y component for v images)
    let mirror = |g: [f64; 2], odd: bool, along_x: bool| match (odd, along_x) {
        (true, true) | (false, false) => [-g[0], g[1]],
        _ => [g[0], -g[1]],
    };
    let image_value = |r: Image, val: f64| -> Option<(f64, bool)> {
        match r {
            Image::None => None,
            Image::Wall(a) => Some((a - val, true)),
            Image::Solid => Some((-val, true)),
            Image::Even => Some((val, false)),
        }
    };
    let images = &ws.images;
    let near = &ws.near_surface;
    let h = grid.h();
    ws.bands.par_iter_mut().for_each(|band| {
        band.u.iter_mut().for_each(|x| *x = [0.0; 2]);
        band.v.iter_mut().for_each(|x| *x = [0.0; 2]);
        let row0 = band.row0;
        for q in parts.cell_start[band.rows.start * nx]..parts.cell_start[band.rows.end * nx] {
            let (x, y, pu, pv) = (parts.x[q], parts.y[q], parts.u[q], parts.v[q]);
            // affine parts in index units, [x, y] components
            let (gu, gv) = if affine {
                let c = parts.c[q];
                ([c[0] * dx, c[1] * dy], [c[2] * dx, c[3] * dy])
            } else {
                ([0.0; 2], [0.0; 2])
            };
            let (fx, fy) = (x / dx, y / dy);
            splat::<false>(&mut band.u, lu, row0, fx, fy - 0.5, pu, gu);
            splat::<true>(&mut band.v, lv, row0, fx - 0.5, fy, pv, gv);
            // mirror images within half a cell of a wall, solid surface or outflow
            let (ci, cj) = (
                (floor(fx).max(0.0) as usize).min(nx - 1),
                (floor(fy).max(0.0) as usize).min(ny - 1),
            );
            if let (Some(cut), true) = (&grid.cut, near.get(cj * nx + ci) == Some(&true))
                && let Some((img, r)) = surface_image(cut, [x, y], h)
            {
                // odd image of a resting solid: -u_p, affine part -C_p R (physical
                // units, then index units)
                let refl = |g: [f64; 2]| {
                    [
                        -(g[0] * r[0] + g[1] * r[2]) * dx,
                        -(g[0] * r[1] + g[1] * r[3]) * dy,
                    ]
                };
                let (cu, cv) = if affine {
                    let c = parts.c[q];
                    (refl([c[0], c[1]]), refl([c[2], c[3]]))
                } else {
                    ([0.0; 2], [0.0; 2])
                };
                // the carried half impulse a is even: 2 a(x_p) - u_p
                let (au, av) = match carried {
                    Some(a) => (
                        2.0 * grid.sample_u(a.u, x, y, Ghost::Copy),
                        2.0 * grid.sample_v(a.v, x, y, Ghost::Copy),
                    ),
                    _ => (0.0, 0.0),
                };
                let (gx, gy) = (img[0] / dx, img[1] / dy);
                splat::<false>(&mut band.u, lu, row0, gx, gy - 0.5, au - pu, cu);
                splat::<true>(&mut band.v, lv, row0, gx - 0.5, gy, av - pv, cv);
            }
            let rules = images[cj * nx + ci];
            if rules == [Image::None; 4] {
                continue;
            }
            let (ox, oy) = (fx - ci as f64, fy - cj as f64);
            // the image across the nearer horizontal (u) and vertical (v) cell edge
            let (r, fb) = if oy < 0.5 {
                (rules[0], 2.0 * cj as f64 - fy - 0.5)
            } else {
                (rules[1], 2.0 * (cj + 1) as f64 - fy - 0.5)
            };
            if let Some((val, odd)) = image_value(r, pu) {
                let g = mirror(gu, odd, true);
                splat::<false>(&mut band.u, lu, row0, fx, fb, val, g);
            }
            let (r, fb) = if ox < 0.5 {
                (rules[2], 2.0 * ci as f64 - fx - 0.5)
            } else {
                (rules[3], 2.0 * (ci + 1) as f64 - fx - 0.5)
            };
            if let Some((val, odd)) = image_value(r, pv) {
                let g = mirror(gv, odd, false);
                splat::<true>(&mut band.v, lv, row0, fb, fy, val, g);
            }
        }
    });
    // sum the bands in block order, row by row
    let bands = &ws.bands;
    let reduce = |acc: &mut [[f64; 2]], lay: Layout, pick: fn(&Band) -> &[[f64; 2]]| {
        acc.par_chunks_mut(lay.stride)
            .enumerate()
            .with_min_len(8)
            .for_each(|(r, row)| {
                let j = r as isize - p;
                row.iter_mut().for_each(|x| *x = [0.0; 2]);
                for band in bands {
                    let data = pick(band);
                    let k = j - band.row0;
                    if k < 0 || (k as usize + 1) * lay.stride > data.len() {
                        continue;
                    }
                    let src = &data[k as usize * lay.stride..(k as usize + 1) * lay.stride];
                    for (a, s) in row.iter_mut().zip(src) {
                        a[0] += s[0];
                        a[1] += s[1];
                    }
                }
            });
    };
    reduce(&mut ws.acc_u, lu, |b| &b.u);
    reduce(&mut ws.acc_v, lv, |b| &b.v);
    fold_periodic(&mut ws.acc_u, lu, nux, ny, px, py);
    fold_periodic(&mut ws.acc_v, lv, nx, nvy, px, py);
    let finish = |out: &mut [f64],
                  acc: &[[f64; 2]],
                  lay: Layout,
                  cols: usize,
                  kind: &[FaceKind],
                  fixed: &[f64]|
     -> usize {
        out.par_chunks_mut(cols)
            .enumerate()
            .with_min_len(16)
            .map(|(j, row)| {
                let mut empty = 0;
                let arow = &acc[(j + PAD) * lay.stride + PAD..][..cols];
                for (i, (o, &[sum, wsum])) in row.iter_mut().zip(arow).enumerate() {
                    let k = j * cols + i;
                    match kind[k] {
                        FaceKind::Active => {
                            if wsum > 0.0 {
                                *o = sum / wsum;
                            } else {
                                empty += 1;
                            }
                        }
                        FaceKind::Fixed => *o = fixed[k],
                        FaceKind::Inactive => *o = 0.0,
                    }
                }
                empty
            })
            .sum()
    };
    let eu = finish(u, &ws.acc_u, lu, nux, &grid.u_kind, &grid.u_fixed);
    let ev = finish(v, &ws.acc_v, lv, nx, &grid.v_kind, &grid.v_fixed);
    grid.fill_ghosts(u, v, Ghost::Mirror);
    eu + ev
}

/// The `kernel` scheme (the default) with its reused buffers.
#[derive(Debug, Default)]
pub struct Kernel {
    ws: P2gWorkspace,
    affine: bool,
}

impl Kernel {
    /// The scheme; `affine`: particles send their affine field (transfer `apic`); `surface`:
    /// whether they send images across cut-cell surfaces.
    pub fn new(affine: bool, surface: SurfaceP2g) -> Kernel {
        Kernel {
            ws: P2gWorkspace {
                mirrored: surface == SurfaceP2g::Mirrored,
                ..P2gWorkspace::default()
            },
            affine,
        }
    }
}

impl super::P2g for Kernel {
    fn scheme(&self) -> crate::scene::P2gScheme {
        crate::scene::P2gScheme::Kernel
    }

    fn p2g(
        &mut self,
        grid: &MacGrid,
        parts: &Particles,
        carried: Option<FacePair<'_>>,
        u: &mut [f64],
        v: &mut [f64],
    ) -> Option<super::P2gInfo> {
        p2g(grid, parts, carried, u, v, &mut self.ws, self.affine);
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Boundary, Scene};
    use crate::step::g2p::FacePair;
    use crate::step::g2p::bilinear as g2p_bilinear;
    use crate::step::g2p::tests::cloud;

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
            &mut Default::default(),
        );
        let (mut u2, mut v2) = (zu.clone(), zv.clone());
        p2g(
            g,
            parts,
            None,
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

    #[test]
    fn mirrored_images_keep_a_linear_field_exact_at_an_oblique_cut_wall() {
        // the cut wall x + y = 0.7 (a triangle), the field u = 2 d, v = -3 d with d the
        // distance to it: zero on the wall, linear, so a particle's affine field and its image
        // -u(R x) are the same field and every face near the wall must come back exact; a wrong
        // reflection (position, value or -C R) would not
        let text = r#"{"grid": {"nx": 16, "ny": 16}, "solids_method": "cut",
            "solids": [{"shape": "polygon", "vertices": [[0, 0], [0.7, 0], [0, 0.7]]}],
            "schemes": {"surface_p2g": "mirrored"}}"#;
        let scene = Scene::from_json(text).unwrap();
        let g = MacGrid::from_scene(&scene).unwrap();
        let r2 = std::f64::consts::SQRT_2;
        let d = |x: f64, y: f64| (x + y - 0.7) / r2;
        let h = g.dx;
        let mut parts = Particles::default();
        let mut cloud_parts = cloud(4000, [2.0 * h, 2.0 * h, 1.0 - 2.0 * h, 1.0 - 2.0 * h], 3);
        cloud_parts.sort_by_cell(&g);
        for q in 0..cloud_parts.x.len() {
            let (x, y) = (cloud_parts.x[q], cloud_parts.y[q]);
            if d(x, y) > 0.0 {
                parts.push(x, y, 2.0 * d(x, y), -3.0 * d(x, y));
            }
        }
        let grad = [2.0 / r2, 2.0 / r2, -3.0 / r2, -3.0 / r2];
        parts.c.iter_mut().for_each(|c| *c = grad);
        parts.sort_by_cell(&g);
        let near = |(x, y): (f64, f64)| {
            d(x, y).abs() < 1.5 * h && x.min(y) > 3.0 * h && x.max(y) < 1.0 - 3.0 * h
        };
        // max error against (a d, b d + c) over the active faces near the wall
        let run = |parts: &Particles, surface: SurfaceP2g, [a, b, c]: [f64; 3]| {
            let (mut u, mut v) = (vec![0.0; g.n_u()], vec![0.0; g.n_v()]);
            let mut k = Kernel::new(true, surface);
            p2g(&g, parts, None, &mut u, &mut v, &mut k.ws, true);
            let (mut err, mut n) = (0.0f64, 0);
            for (kf, &val) in u.iter().enumerate() {
                let p = g.u_position(kf);
                if g.u_kind[kf] == FaceKind::Active && near((p[0], p[1])) {
                    err = err.max((val - a * d(p[0], p[1])).abs());
                    n += 1;
                }
            }
            for (kf, &val) in v.iter().enumerate() {
                let p = g.v_position(kf);
                if g.v_kind[kf] == FaceKind::Active && near((p[0], p[1])) {
                    err = err.max((val - b * d(p[0], p[1]) - c).abs());
                    n += 1;
                }
            }
            (err, n)
        };
        let (err, n) = run(&parts, SurfaceP2g::Mirrored, [2.0, -3.0, 0.0]);
        assert!(n > 20, "{n} faces");
        assert!(err < 1e-12, "mirrored: {err}");
        let (e1, _) = run(&parts, SurfaceP2g::OneSided, [2.0, -3.0, 0.0]);
        assert!(e1 < 1e-12, "one-sided: {e1}");
        // the images take part: a uniform v = 1 (not zero on the wall) comes back exact from
        // the particles alone, and pulled towards 0 at the wall with the images
        parts.v.iter_mut().for_each(|v| *v = 1.0);
        parts.u.iter_mut().for_each(|u| *u = 0.0);
        parts.c.iter_mut().for_each(|c| *c = [0.0; 4]);
        let (e2, _) = run(&parts, SurfaceP2g::OneSided, [0.0, 0.0, 1.0]);
        let (e3, _) = run(&parts, SurfaceP2g::Mirrored, [0.0, 0.0, 1.0]);
        assert!(e2 < 1e-12 && e3 > 0.5, "one-sided {e2}, mirrored {e3}");
    }
}
