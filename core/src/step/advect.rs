//! Advection `x += dt u_p` (under the `midpoint` pressure split u_p is the mid-step velocity)
//! with the wall/solid hit rule and outflow removal. A particle that would cross a wall (or the
//! wall part of an inflow side) is clamped just inside and loses its wall-normal velocity (else
//! FLIP keeps it stuck there); one that would enter a solid cell is stopped at the solid's
//! surface the same way (`cut` mode: at the true surface, [`stop_at_surface`]); periodic sides wrap; a particle that leaves through an outflow (or
//! back through an inflow) is removed.

use crate::grid::{CutGeometry, MacGrid, SideKind};
use crate::model::Model;
use crate::particles::Particles;
use rayon::prelude::*;

/// Move the particles of `m` by `dt` (T); `keep` is a reused flag buffer.
pub fn advect(m: &mut Model, keep: &mut Vec<bool>, dt: f64) {
    let g = &m.grid;
    let (w, h) = (g.width, g.height);
    let (mx, my) = (1e-6 * g.dx, 1e-6 * g.dy);
    let (px, py) = (g.periodic_x(), g.periodic_y());
    let exits = |k: SideKind| matches!(k, SideKind::Outflow | SideKind::Inflow);
    let (out_l, out_r, out_b, out_t) =
        (exits(g.left), exits(g.right), exits(g.bottom), exits(g.top));
    let Particles { x, y, u, v, .. } = &mut m.parts;
    keep.clear();
    // as much room as the particle arrays (their headroom): no reallocation per step
    keep.reserve(x.capacity());
    keep.resize(x.len(), true);
    let gone: usize = (
        x.par_iter_mut(),
        y.par_iter_mut(),
        u.par_iter_mut(),
        v.par_iter_mut(),
        keep.par_iter_mut(),
    )
        .into_par_iter()
        .with_min_len(1024)
        .map(|(x, y, u, v, keep)| {
            let mut nx = *x + dt * *u;
            let mut ny = *y + dt * *v;
            if px {
                nx = nx.rem_euclid(w);
            } else if (nx < 0.0 && out_l) || (nx > w && out_r) {
                *keep = false;
                return 1;
            } else if nx < mx || nx > w - mx {
                nx = nx.clamp(mx, w - mx);
                *u = 0.0;
            }
            if py {
                ny = ny.rem_euclid(h);
            } else if (ny < 0.0 && out_b) || (ny > h && out_t) {
                *keep = false;
                return 1;
            } else if ny < my || ny > h - my {
                ny = ny.clamp(my, h - my);
                *v = 0.0;
            }
            if let Some(cut) = &g.cut {
                (nx, ny) = stop_at_surface(g, cut, (*x, *y), (nx, ny), u, v);
            } else if g.has_solids && g.solid[g.cell_of(nx, ny)] {
                (nx, ny) = stop_at_solid(g, (*x, *y), (nx, ny), u, v);
            }
            *x = nx;
            *y = ny;
            0
        })
        .sum();
    if gone > 0 {
        m.parts.retain(keep);
    }
}

/// Stop a particle moving from `old` to the solid cell containing `new` at the solid's surface:
/// each blocked coordinate is clamped just inside the particle's old cell and its velocity
/// component zeroed.
fn stop_at_solid(
    g: &MacGrid,
    old: (f64, f64),
    new: (f64, f64),
    u: &mut f64,
    v: &mut f64,
) -> (f64, f64) {
    let (mx, my) = (1e-6 * g.dx, 1e-6 * g.dy);
    let c = g.cell_of(old.0, old.1);
    let (ci, cj) = (c % g.nx, c / g.nx);
    let (x0, x1) = (ci as f64 * g.dx + mx, (ci + 1) as f64 * g.dx - mx);
    let (y0, y1) = (cj as f64 * g.dy + my, (cj + 1) as f64 * g.dy - my);
    let (mut x, mut y) = new;
    if g.solid[g.cell_of(x, old.1)] {
        x = x.clamp(x0, x1);
        *u = 0.0;
    }
    if g.solid[g.cell_of(x, y)] {
        y = y.clamp(y0, y1);
        *v = 0.0;
    }
    if g.solid[g.cell_of(x, y)] {
        // a diagonal corner: stay in the old cell
        x = x.clamp(x0, x1);
        *u = 0.0;
    }
    (x, y)
}

/// `cut` mode: a move `old -> new` that enters a solid (the first solid interval of the segment,
/// exact) stops at the hit point pushed `1e-6 h` out along the surface normal, and the particle
/// loses its wall-normal velocity (the solids rest). A move can only hit when its length is at
/// least `d(old) + d(new)`, so most particles cost two distance evaluations.
fn stop_at_surface(
    g: &MacGrid,
    cut: &CutGeometry,
    old: (f64, f64),
    new: (f64, f64),
    u: &mut f64,
    v: &mut f64,
) -> (f64, f64) {
    let (a, b) = ([old.0, old.1], [new.0, new.1]);
    let (d0, d1) = (cut.distance(a), cut.distance(b));
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    if d1 > 0.0 && len < d0.max(0.0) + d1 {
        return new;
    }
    let t = match cut.first_hit(a, b) {
        Some(t) => t,
        None if d1 > 0.0 => return new,
        None => 1.0,
    };
    let hit = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
    let eps = 1e-6 * g.h();
    let s = cut.solids.project(hit);
    let n = cut.solids.normal(hit);
    let un = *u * n[0] + *v * n[1];
    *u -= un * n[0];
    *v -= un * n[1];
    (s[0] + eps * n[0], s[1] + eps * n[1])
}
