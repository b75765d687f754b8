//! The staircase surface of the solids: every face between a fluid cell and a solid cell,
//! with the solid it belongs to, its unit normal out of the solid into the fluid, and the
//! fluid cells behind it (for one-sided differences along the normal).
//!
//! Forces are integrated over these faces ([`crate::output::forces`]). Owns geometry only.

use super::MacGrid;

/// One face of the staircase surface (between a solid cell and a fluid cell).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallFace {
    /// Index of the solid (scene order) that owns the solid cell.
    pub solid: usize,
    /// The fluid cell on the face, index `j * nx + i`.
    pub fluid: usize,
    /// The next cell along the normal, when it is fluid (None at a domain side or a solid).
    pub beyond: Option<usize>,
    /// Unit normal out of the solid into the fluid: `[+-1, 0]` or `[0, +-1]`.
    pub normal: [f64; 2],
    /// Face length, L (dy for a normal along x, dx for one along y).
    pub length: f64,
}

impl MacGrid {
    /// The cell `(i + di, j + dj)`, wrapped across periodic sides; None outside the domain.
    pub fn neighbour_cell(&self, c: usize, di: isize, dj: isize) -> Option<usize> {
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        let (mut i, mut j) = ((c % self.nx) as isize + di, (c / self.nx) as isize + dj);
        if self.periodic_x() {
            i = i.rem_euclid(nx);
        }
        if self.periodic_y() {
            j = j.rem_euclid(ny);
        }
        ((0..nx).contains(&i) && (0..ny).contains(&j)).then(|| (j * nx + i) as usize)
    }

    /// The staircase faces of the solid cells, given the owning solid of each cell
    /// (`owner[c]`, None for fluid), in cell order then left, right, below, above.
    pub(crate) fn staircase_surface(&self, owner: &[Option<usize>]) -> Vec<WallFace> {
        let mut out = Vec::new();
        for (c, o) in owner.iter().enumerate() {
            let Some(solid) = *o else { continue };
            for (di, dj) in [(-1isize, 0isize), (1, 0), (0, -1), (0, 1)] {
                let Some(f) = self.neighbour_cell(c, di, dj) else {
                    continue;
                };
                if owner[f].is_some() {
                    continue;
                }
                let beyond = self
                    .neighbour_cell(f, di, dj)
                    .filter(|&b| owner[b].is_none());
                out.push(WallFace {
                    solid,
                    fluid: f,
                    beyond,
                    normal: [di as f64, dj as f64],
                    length: if di != 0 { self.dy } else { self.dx },
                });
            }
        }
        out
    }
}
