//! Particles as a structure of arrays, kept sorted by cell (a cell list).
//!
//! After [`Particles::sort_by_cell`], the particles of cell `c` are the index range
//! `cell_start[c]..cell_start[c + 1]`: neighbour searches visit a few cells, and the memory
//! order follows the grid (cache-friendly, deterministic for a fixed seed).
//!
//! Owns: storage, seeding, the cell list. Must not depend on the solver.

use crate::grid::MacGrid;
use serde::{Deserialize, Serialize};

/// Particle positions (L) and velocities (L/T).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Particles {
    /// x positions, L.
    pub x: Vec<f64>,
    /// y positions, L.
    pub y: Vec<f64>,
    /// x velocities, L/T.
    pub u: Vec<f64>,
    /// y velocities, L/T.
    pub v: Vec<f64>,
    /// Affine velocity of each particle (`transfer: apic`): `[du/dx, du/dy, dv/dx, dv/dy]`, 1/T.
    /// Zero (and unused) with the plain FLIP/PIC transfer. Absent in older checkpoints: use
    /// [`Particles::ensure_affine`] after loading.
    #[serde(default)]
    pub c: Vec<[f64; 4]>,
    /// Cell-list offsets (len = cells + 1), valid after `sort_by_cell`.
    #[serde(skip)]
    pub cell_start: Vec<usize>,
    #[serde(skip)]
    scratch: Scratch,
    #[serde(skip)]
    cell_of: Vec<usize>,
    #[serde(skip)]
    perm: Vec<usize>,
    #[serde(skip)]
    next: Vec<usize>,
}

/// Smallest parallel chunk of the per-particle loops.
const MIN_CHUNK: usize = 4096;

/// The gather's output arrays (swapped in), reused.
#[derive(Debug, Clone, Default)]
struct Scratch {
    x: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
    v: Vec<f64>,
    c: Vec<[f64; 4]>,
}

impl PartialEq for Scratch {
    /// Scratch space carries no state.
    fn eq(&self, _: &Scratch) -> bool {
        true
    }
}

/// SplitMix64: a small, fast, reproducible generator for jitter and reseeding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Append a particle at (x, y), L, with velocity (u, v), L/T, and zero affine velocity.
    pub fn push(&mut self, x: f64, y: f64, u: f64, v: f64) {
        self.x.push(x);
        self.y.push(y);
        self.u.push(u);
        self.v.push(v);
        self.c.push([0.0; 4]);
    }

    /// Reserve room for a quarter more particles (plus 64) in every array, the sort's scratch
    /// included, so that a count drifting within it never reallocates (the step allocates
    /// nothing; the cavity count stays within +-4% over 100k steps).
    pub fn reserve_headroom(&mut self) {
        let total = self.len() + self.len() / 4 + 64;
        let more = |len: usize| total.saturating_sub(len);
        self.x.reserve(more(self.x.len()));
        self.y.reserve(more(self.y.len()));
        self.u.reserve(more(self.u.len()));
        self.v.reserve(more(self.v.len()));
        self.c.reserve(more(self.c.len()));
        let s = &mut self.scratch;
        s.x.reserve(more(s.x.len()));
        s.y.reserve(more(s.y.len()));
        s.u.reserve(more(s.u.len()));
        s.v.reserve(more(s.v.len()));
        s.c.reserve(more(s.c.len()));
        self.cell_of.reserve(more(self.cell_of.len()));
        self.perm.reserve(more(self.perm.len()));
    }

    /// Give every particle an affine part (zero) when the array is missing or short (older
    /// checkpoints).
    pub fn ensure_affine(&mut self) {
        self.c.resize(self.x.len(), [0.0; 4]);
    }

    /// Seed a k x k lattice in every fluid cell (inside `region` when given; `cut` mode: the
    /// points in the fluid, `d > 0`), each point
    /// displaced by up to `jitter * l0 / 2` in each direction, with velocity `vel`.
    pub fn seed_lattice(
        grid: &MacGrid,
        k: usize,
        jitter: f64,
        region: Option<[f64; 4]>,
        vel: [f64; 2],
        rng: &mut SplitMix64,
    ) -> Particles {
        let mut p = Particles::default();
        let (lx, ly) = (grid.dx / k as f64, grid.dy / k as f64);
        for j in 0..grid.ny {
            for i in 0..grid.nx {
                if grid.solid[j * grid.nx + i] {
                    continue;
                }
                for b in 0..k {
                    for a in 0..k {
                        let mut x = i as f64 * grid.dx + (a as f64 + 0.5) * lx;
                        let mut y = j as f64 * grid.dy + (b as f64 + 0.5) * ly;
                        if jitter > 0.0 {
                            x += (rng.next_f64() - 0.5) * jitter * lx;
                            y += (rng.next_f64() - 0.5) * jitter * ly;
                        }
                        if let Some(r) = region
                            && !(x >= r[0] && x <= r[2] && y >= r[1] && y <= r[3])
                        {
                            continue;
                        }
                        // cut cells: only lattice points in the fluid
                        if let Some(c) = &grid.cut
                            && c.distance([x, y]) <= 0.0
                        {
                            continue;
                        }
                        p.push(x, y, vel[0], vel[1]);
                    }
                }
            }
        }
        p
    }

    /// Reorder the particles by cell (stable counting sort) and rebuild `cell_start`. The cell
    /// indices and the gather run in parallel, the counting pass serially (deterministic).
    pub fn sort_by_cell(&mut self, grid: &MacGrid) {
        use rayon::prelude::*;
        let n = self.len();
        let nc = grid.n_cells();
        self.cell_of.resize(n, 0);
        (&mut self.cell_of, &self.x, &self.y)
            .into_par_iter()
            .with_min_len(MIN_CHUNK)
            .for_each(|(c, &x, &y)| *c = grid.cell_of(x, y));
        self.cell_start.clear();
        self.cell_start.resize(nc + 1, 0);
        for &c in &self.cell_of {
            self.cell_start[c + 1] += 1;
        }
        for c in 0..nc {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        self.next.clear();
        // nc + 1: `compact_and_file` swaps it in as the cell list
        self.next.reserve(nc + 1);
        self.next.extend_from_slice(&self.cell_start[..nc]);
        self.perm.resize(n, 0);
        for (p, &c) in self.cell_of.iter().enumerate() {
            self.perm[self.next[c]] = p;
            self.next[c] += 1;
        }
        self.gather();
    }

    /// After [`Particles::sort_by_cell`]: drop the particles with `keep[p] == false` (`keep`
    /// covers the sorted particles) and file the particles pushed since, one per cell of
    /// `added_cells` (ascending), into the cell list, last in their cell. The result is what
    /// `retain` and a stable re-sort would give, at the cost of one gather.
    pub fn compact_and_file(&mut self, keep: &[bool], added_cells: &[usize]) {
        let nc = self.cell_start.len() - 1;
        let n = keep.len();
        debug_assert_eq!(self.len(), n + added_cells.len());
        self.ensure_affine();
        self.perm.clear();
        self.next.clear();
        let mut q = 0;
        for c in 0..nc {
            self.next.push(self.perm.len());
            let r = self.cell_start[c]..self.cell_start[c + 1];
            for (p, _) in r.clone().zip(&keep[r]).filter(|(_, k)| **k) {
                self.perm.push(p);
            }
            while q < added_cells.len() && added_cells[q] == c {
                self.perm.push(n + q);
                q += 1;
            }
        }
        debug_assert_eq!(q, added_cells.len());
        self.next.push(self.perm.len());
        std::mem::swap(&mut self.cell_start, &mut self.next);
        self.gather();
    }

    /// Reorder every array by `perm` (new position -> old index; may drop particles), in one
    /// parallel pass.
    fn gather(&mut self) {
        use rayon::prelude::*;
        let m = self.perm.len();
        self.c.resize(self.x.len(), [0.0; 4]);
        let s = &mut self.scratch;
        s.x.resize(m, 0.0);
        s.y.resize(m, 0.0);
        s.u.resize(m, 0.0);
        s.v.resize(m, 0.0);
        s.c.resize(m, [0.0; 4]);
        let (x, y, u, v, c) = (&self.x, &self.y, &self.u, &self.v, &self.c);
        (
            s.x.par_iter_mut(),
            s.y.par_iter_mut(),
            s.u.par_iter_mut(),
            s.v.par_iter_mut(),
            s.c.par_iter_mut(),
            self.perm.par_iter(),
        )
            .into_par_iter()
            .with_min_len(MIN_CHUNK)
            .for_each(|(sx, sy, su, sv, sc, &p)| {
                *sx = x[p];
                *sy = y[p];
                *su = u[p];
                *sv = v[p];
                *sc = c[p];
            });
        std::mem::swap(&mut self.x, &mut s.x);
        std::mem::swap(&mut self.y, &mut s.y);
        std::mem::swap(&mut self.u, &mut s.u);
        std::mem::swap(&mut self.v, &mut s.v);
        std::mem::swap(&mut self.c, &mut s.c);
    }

    /// Particle index range of cell `c` (after `sort_by_cell`).
    #[inline]
    pub fn in_cell(&self, c: usize) -> std::ops::Range<usize> {
        self.cell_start[c]..self.cell_start[c + 1]
    }

    /// Keep only the particles for which `keep` is true (order preserved; cell list invalidated).
    pub fn retain(&mut self, keep: &[bool]) {
        self.ensure_affine();
        let mut w = 0;
        for (r, &k) in keep.iter().enumerate().take(self.len()) {
            if k {
                self.x[w] = self.x[r];
                self.y[w] = self.y[r];
                self.u[w] = self.u[r];
                self.v[w] = self.v[r];
                self.c[w] = self.c[r];
                w += 1;
            }
        }
        self.x.truncate(w);
        self.y.truncate(w);
        self.u.truncate(w);
        self.v.truncate(w);
        self.c.truncate(w);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    #[test]
    fn compact_and_file_equals_retain_and_a_stable_resort() {
        let mut s = Scene::default();
        s.grid.nx = 7;
        s.grid.ny = 5;
        let g = MacGrid::from_scene(&s).unwrap();
        let mut r = SplitMix64(9);
        let mut p = Particles::default();
        for k in 0..400 {
            p.push(
                g.width * r.next_f64(),
                g.height * r.next_f64(),
                k as f64,
                -(k as f64),
            );
            if let Some(c) = p.c.last_mut() {
                *c = [k as f64, 1.0, 2.0, 3.0];
            }
        }
        p.sort_by_cell(&g);
        let keep: Vec<bool> = (0..p.len()).map(|_| r.next_f64() > 0.2).collect();
        let added = [0usize, 3, 4, 17, 34];
        let mut reference = p.clone();
        for q in [&mut p, &mut reference] {
            for (m, &c) in added.iter().enumerate() {
                let (i, j) = (c % g.nx, c / g.nx);
                q.push(
                    (i as f64 + 0.5) * g.dx,
                    (j as f64 + 0.5) * g.dy,
                    1e3 + m as f64,
                    0.0,
                );
            }
        }
        p.compact_and_file(&keep, &added);
        let mut keep_all = keep.clone();
        keep_all.extend([true; 5]);
        reference.retain(&keep_all);
        reference.sort_by_cell(&g);
        assert_eq!(p.x, reference.x);
        assert_eq!(p.y, reference.y);
        assert_eq!(p.u, reference.u);
        assert_eq!(p.v, reference.v);
        assert_eq!(p.c, reference.c);
        assert_eq!(p.cell_start, reference.cell_start);
    }
}
