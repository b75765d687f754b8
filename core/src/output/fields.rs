//! Output fields sampled at cell centres, line probes, and bilinear sampling of those fields.
//!
//! Layout (DESIGN section 5): row-major, `value[j * nx + i]` at `(x0 + (i + 1/2) dx, y0 + (j + 1/2) dy)`;
//! solid cells are NaN (serialised as JSON `null`). Vorticity `omega = dv/dx - du/dy` is formed at
//! cell corners (wall ghosts included) and averaged to the centre.

use crate::grid::{Ghost, MacGrid, SideKind};
use crate::scene::Side;
use serde::{Deserialize, Serialize};

/// Geometry of the sampled fields.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridInfo {
    /// Cells in x.
    pub nx: usize,
    /// Cells in y.
    pub ny: usize,
    /// x of the domain's lower-left corner, L.
    pub x0: f64,
    /// y of the domain's lower-left corner, L.
    pub y0: f64,
    /// Cell width, L.
    pub dx: f64,
    /// Cell height, L.
    pub dy: f64,
}

/// The cell-centred fields (each `nx * ny`, row-major).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct FieldSet {
    /// x velocity at cell centres, L/T (NaN in solids).
    pub u: Vec<f64>,
    /// y velocity at cell centres, L/T (NaN in solids).
    pub v: Vec<f64>,
    /// Pressure at cell centres (NaN in solids).
    pub p: Vec<f64>,
    /// Speed |u| at cell centres, L/T (NaN in solids).
    pub speed: Vec<f64>,
    /// Vorticity dv/dx - du/dy at cell centres, 1/T (NaN in solids).
    pub vorticity: Vec<f64>,
}

/// Names of the fields, in wire order.
pub const FIELD_NAMES: [&str; 5] = ["u", "v", "p", "speed", "vorticity"];

impl FieldSet {
    /// The field called `name` (`u`, `v`, `p`, `speed`, `vorticity`).
    pub fn get(&self, name: &str) -> Option<&[f64]> {
        match name {
            "u" => Some(&self.u),
            "v" => Some(&self.v),
            "p" => Some(&self.p),
            "speed" => Some(&self.speed),
            "vorticity" => Some(&self.vorticity),
            _ => None,
        }
    }
}

/// Fields at one instant (or a window mean), as on the wire.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fields {
    /// Geometry of the fields.
    pub grid: GridInfo,
    /// Time of the fields (end of the window when averaged), T.
    pub t: f64,
    /// Step number of the fields.
    pub step: u64,
    /// True when these are the mean over `output.average_over`.
    #[serde(default)]
    pub averaged: bool,
    /// The field values.
    pub fields: FieldSet,
}

impl GridInfo {
    /// Geometry of `grid` (origin at 0, 0).
    pub fn of(grid: &MacGrid) -> GridInfo {
        GridInfo {
            nx: grid.nx,
            ny: grid.ny,
            x0: 0.0,
            y0: 0.0,
            dx: grid.dx,
            dy: grid.dy,
        }
    }
}

/// Cell-centred u, v, p, speed and vorticity from the face fields and the cell pressure.
pub fn cell_centred(grid: &MacGrid, u: &[f64], v: &[f64], p: &[f64]) -> FieldSet {
    let (nx, ny) = (grid.nx, grid.ny);
    let n = nx * ny;
    let mut f = FieldSet {
        u: vec![0.0; n],
        v: vec![0.0; n],
        p: p.to_vec(),
        speed: vec![0.0; n],
        vorticity: vec![0.0; n],
    };
    // vorticity at corners (i dx, j dy), i in 0..=nx, j in 0..=ny
    let mut corner = vec![0.0; (nx + 1) * (ny + 1)];
    for j in 0..=ny {
        for i in 0..=nx {
            let (x, y) = (i as f64 * grid.dx, j as f64 * grid.dy);
            let dvdx = (grid.sample_v(v, x + 0.5 * grid.dx, y, Ghost::Mirror)
                - grid.sample_v(v, x - 0.5 * grid.dx, y, Ghost::Mirror))
                / grid.dx;
            let dudy = (grid.sample_u(u, x, y + 0.5 * grid.dy, Ghost::Mirror)
                - grid.sample_u(u, x, y - 0.5 * grid.dy, Ghost::Mirror))
                / grid.dy;
            corner[j * (nx + 1) + i] = dvdx - dudy;
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            let c = j * nx + i;
            if grid.solid[c] {
                for a in [&mut f.u, &mut f.v, &mut f.p, &mut f.speed, &mut f.vorticity] {
                    a[c] = f64::NAN;
                }
                continue;
            }
            let ip = if grid.periodic_x() {
                (i + 1) % nx
            } else {
                i + 1
            };
            let jp = if grid.periodic_y() {
                (j + 1) % ny
            } else {
                j + 1
            };
            let uc = 0.5 * (u[j * grid.nux + i] + u[j * grid.nux + ip]);
            let vc = 0.5 * (v[j * nx + i] + v[jp * nx + i]);
            f.u[c] = uc;
            f.v[c] = vc;
            f.speed[c] = uc.hypot(vc);
            let k = |ii: usize, jj: usize| corner[jj * (nx + 1) + ii];
            f.vorticity[c] = 0.25 * (k(i, j) + k(i + 1, j) + k(i, j + 1) + k(i + 1, j + 1));
        }
    }
    f
}

/// Bilinear sampling of cell-centred fields, extended to the domain edges with boundary values
/// (wall velocity for u, v; zero-gradient for p and derived fields; periodic wrap).
#[derive(Debug)]
pub struct CentreSampler<'a> {
    grid: &'a MacGrid,
    f: &'a FieldSet,
}

impl<'a> CentreSampler<'a> {
    /// A sampler of `f` on `grid`.
    pub fn new(grid: &'a MacGrid, f: &'a FieldSet) -> Self {
        CentreSampler { grid, f }
    }

    /// Value of the boundary at a wall for field `name` (None = zero-gradient).
    fn wall_value(&self, name: &str, side: Side) -> Option<f64> {
        let kind = match side {
            Side::Left => self.grid.left,
            Side::Right => self.grid.right,
            Side::Bottom => self.grid.bottom,
            Side::Top => self.grid.top,
        };
        let SideKind::Wall { tangential } = kind else {
            return None;
        };
        let tangential_axis = 1 - side.normal_axis();
        match name {
            "u" => Some(if tangential_axis == 0 {
                tangential
            } else {
                0.0
            }),
            "v" => Some(if tangential_axis == 1 {
                tangential
            } else {
                0.0
            }),
            "speed" => Some(tangential.abs()),
            _ => None,
        }
    }

    /// Sample field `name` at (x, y). Returns NaN for unknown names.
    pub fn sample(&self, name: &str, x: f64, y: f64) -> f64 {
        let Some(a) = self.f.get(name) else {
            return f64::NAN;
        };
        let g = self.grid;
        let (nx, ny) = (g.nx, g.ny);
        // 1-D bracketing along an axis of cell centres, with edges at 0 and len.
        // returns (lo, hi, t) where lo/hi are Some(index) or None (= the edge).
        fn bracket(
            s: f64,
            h: f64,
            n: usize,
            periodic: bool,
        ) -> ((Option<usize>, Option<usize>), f64, bool, bool) {
            let f = s / h - 0.5;
            if periodic {
                let fl = f.floor();
                let t = f - fl;
                let i0 = (fl as isize).rem_euclid(n as isize) as usize;
                return ((Some(i0), Some((i0 + 1) % n)), t, false, false);
            }
            if f < 0.0 {
                // between the edge (at s = 0, f = -0.5) and centre 0
                let t = ((f + 0.5) / 0.5).clamp(0.0, 1.0);
                ((None, Some(0)), t, true, false)
            } else if f > (n - 1) as f64 {
                let t = ((f - (n - 1) as f64) / 0.5).clamp(0.0, 1.0);
                ((Some(n - 1), None), t, false, true)
            } else {
                let i0 = (f.floor() as usize).min(n - 2);
                ((Some(i0), Some(i0 + 1)), f - i0 as f64, false, false)
            }
        }
        let ((xi0, xi1), tx, at_left, at_right) = bracket(x, g.dx, nx, g.periodic_x());
        let ((yj0, yj1), ty, at_bottom, at_top) = bracket(y, g.dy, ny, g.periodic_y());
        let val = |i: Option<usize>, j: Option<usize>| -> f64 {
            match (i, j) {
                (Some(i), Some(j)) => a[j * nx + i],
                (None, Some(j)) => {
                    let side = if at_left { Side::Left } else { Side::Right };
                    let inner = if at_left { 0 } else { nx - 1 };
                    self.wall_value(name, side).unwrap_or(a[j * nx + inner])
                }
                (Some(i), None) => {
                    let side = if at_bottom { Side::Bottom } else { Side::Top };
                    let inner = if at_bottom { 0 } else { ny - 1 };
                    self.wall_value(name, side).unwrap_or(a[inner * nx + i])
                }
                (None, None) => {
                    let sx = if at_left { Side::Left } else { Side::Right };
                    let sy = if at_bottom { Side::Bottom } else { Side::Top };
                    let ii = if at_left { 0 } else { nx - 1 };
                    let jj = if at_bottom { 0 } else { ny - 1 };
                    self.wall_value(name, sy)
                        .or_else(|| self.wall_value(name, sx))
                        .unwrap_or(a[jj * nx + ii])
                }
            }
        };
        let _ = at_right;
        let _ = at_top;
        let a0 = val(xi0, yj0) * (1.0 - tx) + val(xi1, yj0) * tx;
        let a1 = val(xi0, yj1) * (1.0 - tx) + val(xi1, yj1) * tx;
        a0 * (1.0 - ty) + a1 * ty
    }
}

/// A sampled line probe.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeResult {
    /// x of each sample point, L.
    pub x: Vec<f64>,
    /// y of each sample point, L.
    pub y: Vec<f64>,
    /// x velocity at each point, L/T.
    pub u: Vec<f64>,
    /// y velocity at each point, L/T.
    pub v: Vec<f64>,
    /// Pressure at each point.
    pub p: Vec<f64>,
}

/// Sample `n` equally spaced points from `from` to `to`.
pub fn probe(sampler: &CentreSampler<'_>, from: [f64; 2], to: [f64; 2], n: usize) -> ProbeResult {
    let mut r = ProbeResult {
        x: Vec::with_capacity(n),
        y: Vec::with_capacity(n),
        u: Vec::with_capacity(n),
        v: Vec::with_capacity(n),
        p: Vec::with_capacity(n),
    };
    for k in 0..n {
        let s = if n > 1 {
            k as f64 / (n - 1) as f64
        } else {
            0.0
        };
        let x = from[0] + s * (to[0] - from[0]);
        let y = from[1] + s * (to[1] - from[1]);
        r.x.push(x);
        r.y.push(y);
        r.u.push(sampler.sample("u", x, y));
        r.v.push(sampler.sample("v", x, y));
        r.p.push(sampler.sample("p", x, y));
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Boundary, Scene};

    #[test]
    fn sampler_hits_wall_values_and_centres() {
        let mut s = Scene::default();
        s.grid.nx = 8;
        s.grid.ny = 8;
        s.boundaries.top = Boundary::Wall {
            velocity: [1.0, 0.0],
        };
        let g = MacGrid::from_scene(&s).unwrap();
        let u = vec![0.5; g.n_u()];
        let v = vec![0.0; g.n_v()];
        let p = vec![0.0; g.n_cells()];
        let f = cell_centred(&g, &u, &v, &p);
        let sm = CentreSampler::new(&g, &f);
        assert!((sm.sample("u", 0.5, 1.0) - 1.0).abs() < 1e-14);
        assert!(sm.sample("u", 0.5, 0.0).abs() < 1e-14);
        assert!((sm.sample("u", 0.5, 0.5) - 0.5).abs() < 1e-14);
        // uniform interior u: vorticity zero away from the walls
        assert!(f.vorticity[3 * 8 + 3].abs() < 1e-12);
    }
}
