//! Particle management (measured to decide stability): at most 2 k^2 particles per cell (the
//! extras, last in cell order, are removed), particles inside solid cells removed, and one
//! particle with the grid velocity at the centre of every empty fluid cell; then the cell list
//! is rebuilt (one sort, then the removals and the reseeded particles in a single gather).

use super::g2p::FacePair;
use crate::grid::Ghost;
use crate::model::Model;

/// Manage the particles of `m`; `keep` and `empty` are reused buffers. Reseeded particles take
/// the grid velocity (its gradient as the affine part when `apic`) plus, under the `midpoint`
/// split, the `carried` half impulse (odd ghosts). Returns the number of empty fluid cells.
pub fn manage(
    m: &mut Model,
    keep: &mut Vec<bool>,
    empty: &mut Vec<usize>,
    apic: bool,
    carried: Option<FacePair<'_>>,
) -> usize {
    let g = &m.grid;
    m.parts.sort_by_cell(g);
    let cap = 2 * m.k * m.k;
    let n = m.parts.len();
    keep.clear();
    keep.reserve(m.parts.x.capacity());
    keep.resize(n, true);
    let mut removed = false;
    empty.clear();
    for c in 0..g.n_cells() {
        let r = m.parts.in_cell(c);
        if g.solid[c] {
            for p in r {
                keep[p] = false;
                removed = true;
            }
            continue;
        }
        if r.is_empty() {
            empty.push(c);
        } else if r.len() > cap {
            keep[r.start + cap..r.end].fill(false);
            removed = true;
        }
    }
    // cut cells: a cell whose centre lies within h/4 of the surface (or in the solid) is not
    // reseeded (its faces keep the previous grid field, as P2G does for empty faces)
    if let Some(cut) = &g.cut {
        let q = 0.25 * g.h();
        empty.retain(|&c| {
            let (i, j) = (c % g.nx, c / g.nx);
            cut.distance([(i as f64 + 0.5) * g.dx, (j as f64 + 0.5) * g.dy]) > q
        });
    }
    for &c in empty.iter() {
        let (i, j) = (c % g.nx, c / g.nx);
        let x = (i as f64 + 0.5) * g.dx;
        let y = (j as f64 + 0.5) * g.dy;
        let gu = g.eval_u_grad(&g.u_stencil(x, y), &m.u, Ghost::Mirror);
        let gv = g.eval_v_grad(&g.v_stencil(x, y), &m.v, Ghost::Mirror);
        let half = match carried {
            Some(h) => [
                g.sample_u(h.u, x, y, Ghost::Odd),
                g.sample_v(h.v, x, y, Ghost::Odd),
            ],
            None => [0.0, 0.0],
        };
        m.parts.push(x, y, gu[0] + half[0], gv[0] + half[1]);
        if apic && let Some(c) = m.parts.c.last_mut() {
            *c = [gu[1], gu[2], gv[1], gv[2]];
        }
    }
    if removed || !empty.is_empty() {
        // the reseeded particles were pushed in cell order: file them, drop the removed
        m.parts.compact_and_file(keep, empty);
    }
    empty.len()
}
