//! Particle management (measured to decide stability): at most 2 k^2 particles per cell (the
//! extras, last in cell order, are removed), particles inside solid cells removed, and every
//! empty fluid cell reseeded on a lattice (`cut` mode: the points in the fluid) at the grid
//! velocity, k x k while the particle volume `N l0^2` is short of the fluid area (one particle
//! at least), so the volume the cap and the hit rule lose comes back where the flow diverges;
//! then the cell list is rebuilt (one sort, then the removals and the reseeded particles in a
//! single gather).

use super::g2p::FacePair;
use crate::grid::Ghost;
use crate::model::Model;

/// Manage the particles of `m`; `keep`, `empty` and `added` (the cell of each reseeded
/// particle) are reused buffers. Reseeded particles take the grid velocity (its gradient as the
/// affine part when `apic`) plus, under the `midpoint` split, the `carried` half impulse (odd
/// ghosts). Returns the number of empty fluid cells reseeded.
pub fn manage(
    m: &mut Model,
    keep: &mut Vec<bool>,
    empty: &mut Vec<usize>,
    added: &mut Vec<usize>,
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
    // every empty fluid cell is reseeded on an s x s lattice (`cut` mode: the points in the
    // fluid, as at the start), each point with the grid velocity there; s = k while the
    // particle count stays within the fluid area's k^2 per cell, fewer (at least one) when the
    // count is already near it, so reseeding never pushes the particle volume past 1 by more
    // than one particle per empty cell
    added.clear();
    let k = m.k;
    // the count budget is only needed (and only computed: O(cells)) when a cell is empty
    let s = if empty.is_empty() {
        k
    } else {
        let kept = keep.iter().filter(|k| **k).count();
        let target = (g.fluid_area() / m.particle_area()).round() as usize;
        let per_cell = (target.saturating_sub(kept) / empty.len()).clamp(1, k * k);
        (1..=k).rev().find(|s| s * s <= per_cell).unwrap_or(1)
    };
    let (lx, ly) = (g.dx / s as f64, g.dy / s as f64);
    let mut reseeded = 0;
    for &c in empty.iter() {
        let (i, j) = (c % g.nx, c / g.nx);
        let before = added.len();
        for b in 0..s {
            for a in 0..s {
                let x = i as f64 * g.dx + (a as f64 + 0.5) * lx;
                let y = j as f64 * g.dy + (b as f64 + 0.5) * ly;
                if let Some(cut) = &g.cut
                    && cut.distance([x, y]) <= 0.0
                {
                    continue;
                }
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
                if apic && let Some(cp) = m.parts.c.last_mut() {
                    *cp = [gu[1], gu[2], gv[1], gv[2]];
                }
                added.push(c);
            }
        }
        reseeded += usize::from(added.len() > before);
    }
    if removed || !added.is_empty() {
        // the reseeded particles were pushed in cell order: file them, drop the removed
        m.parts.compact_and_file(keep, added);
    }
    reseeded
}
