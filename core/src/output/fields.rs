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

/// Field names (`mlemp_core::fields::FIELD_NAMES`): one of the cell-centred output fields.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema), schema(as = FieldName))]
pub enum FieldKind {
    /// x velocity, L/T.
    U,
    /// y velocity, L/T.
    V,
    /// Pressure.
    P,
    /// Speed |u|, L/T.
    Speed,
    /// Vorticity dv/dx - du/dy, 1/T.
    Vorticity,
}

impl FieldKind {
    /// Every field, in [`FIELD_NAMES`] order.
    pub const ALL: [FieldKind; 5] = [
        FieldKind::U,
        FieldKind::V,
        FieldKind::P,
        FieldKind::Speed,
        FieldKind::Vorticity,
    ];

    /// The name on the wire (as in [`FIELD_NAMES`]).
    pub fn name(self) -> &'static str {
        FIELD_NAMES[self as usize]
    }

    /// The field called `name`, if any.
    pub fn parse(name: &str) -> Option<FieldKind> {
        FieldKind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// Cell-centred u, v, p, speed and vorticity from the face fields and the cell pressure.
pub fn cell_centred(grid: &MacGrid, u: &[f64], v: &[f64], p: &[f64]) -> FieldSet {
    let one = |kind| cell_field(grid, u, v, p, kind);
    FieldSet {
        u: one(FieldKind::U),
        v: one(FieldKind::V),
        p: one(FieldKind::P),
        speed: one(FieldKind::Speed),
        vorticity: one(FieldKind::Vorticity),
    }
}

/// The one cell-centred field `kind` (NaN in solids), computed alone: what [`cell_centred`]
/// holds for it, at the cost of that field only (the live frames of a running job render
/// one field per subscriber).
///
/// u and v are the means of the two faces of the cell; speed is `hypot(u, v)`; vorticity is
/// the mean of the four corner values `dv/dx - du/dy` ([`corner_vorticity`]).
pub fn cell_field(grid: &MacGrid, u: &[f64], v: &[f64], p: &[f64], kind: FieldKind) -> Vec<f64> {
    let (nx, ny) = (grid.nx, grid.ny);
    let corner = match kind {
        FieldKind::Vorticity => corner_vorticity(grid, u, v),
        _ => Vec::new(),
    };
    let mut out = vec![f64::NAN; nx * ny];
    for j in 0..ny {
        let jp = if grid.periodic_y() {
            (j + 1) % ny
        } else {
            j + 1
        };
        for i in 0..nx {
            let c = j * nx + i;
            if grid.solid[c] {
                continue;
            }
            let ip = if grid.periodic_x() {
                (i + 1) % nx
            } else {
                i + 1
            };
            let uc = || 0.5 * (u[j * grid.nux + i] + u[j * grid.nux + ip]);
            let vc = || 0.5 * (v[j * nx + i] + v[jp * nx + i]);
            out[c] = match kind {
                FieldKind::U => uc(),
                FieldKind::V => vc(),
                FieldKind::P => p[c],
                FieldKind::Speed => uc().hypot(vc()),
                FieldKind::Vorticity => {
                    let k = |ii: usize, jj: usize| corner[jj * (nx + 1) + ii];
                    0.25 * (k(i, j) + k(i + 1, j) + k(i, j + 1) + k(i + 1, j + 1))
                }
            };
        }
    }
    out
}

/// Vorticity `dv/dx - du/dy` at the cell corners `(i dx, j dy)`, `i in 0..=nx`, `j in 0..=ny`
/// (row-major, `nx + 1` per row), 1/T: central differences of the two faces on either side of
/// the corner. An interior corner has them on the grid; a corner on the domain edge takes the
/// missing face from the wall ghost (`Ghost::Mirror`: `2 U_wall - u_inside` for no-slip) or
/// the periodic image, by bilinear sampling at the face position.
pub fn corner_vorticity(grid: &MacGrid, u: &[f64], v: &[f64]) -> Vec<f64> {
    let (nx, ny) = (grid.nx, grid.ny);
    let (dx, dy) = (grid.dx, grid.dy);
    let mut corner = vec![0.0; (nx + 1) * (ny + 1)];
    for j in 0..=ny {
        let edge_row = j == 0 || j == ny;
        for i in 0..=nx {
            corner[j * (nx + 1) + i] = if edge_row || i == 0 || i == nx {
                let (x, y) = (i as f64 * dx, j as f64 * dy);
                let dvdx = (grid.sample_v(v, x + 0.5 * dx, y, Ghost::Mirror)
                    - grid.sample_v(v, x - 0.5 * dx, y, Ghost::Mirror))
                    / dx;
                let dudy = (grid.sample_u(u, x, y + 0.5 * dy, Ghost::Mirror)
                    - grid.sample_u(u, x, y - 0.5 * dy, Ghost::Mirror))
                    / dy;
                dvdx - dudy
            } else {
                let dvdx = (v[j * nx + i] - v[j * nx + i - 1]) / dx;
                let dudy = (u[j * grid.nux + i] - u[(j - 1) * grid.nux + i]) / dy;
                dvdx - dudy
            };
        }
    }
    corner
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

    /// Value of the boundary at a wall for field `name` (None = zero-gradient); at a free-slip
    /// wall only the normal velocity component has a value (0).
    fn wall_value(&self, name: &str, side: Side) -> Option<f64> {
        let kind = match side {
            Side::Left => self.grid.left,
            Side::Right => self.grid.right,
            Side::Bottom => self.grid.bottom,
            Side::Top => self.grid.top,
        };
        let tangential = match kind {
            SideKind::Wall { tangential } => tangential,
            // free slip: the normal component is zero, the tangential one (and the speed)
            // has zero gradient
            SideKind::Slip => {
                let normal = ["u", "v"][side.normal_axis()];
                return (name == normal).then_some(0.0);
            }
            _ => return None,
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

    #[test]
    fn sampler_at_a_slip_wall_keeps_the_tangential_value_and_zeroes_the_normal_one() {
        let mut s = Scene::default();
        s.grid.nx = 8;
        s.grid.ny = 8;
        s.boundaries.top = Boundary::Slip;
        s.boundaries.right = Boundary::Slip;
        let g = MacGrid::from_scene(&s).unwrap();
        let u = vec![0.5; g.n_u()];
        let v = vec![0.0; g.n_v()];
        let p = vec![0.0; g.n_cells()];
        let f = cell_centred(&g, &u, &v, &p);
        let sm = CentreSampler::new(&g, &f);
        // tangential u at the slip top: zero gradient; at the no-slip bottom: 0
        assert!((sm.sample("u", 0.5, 1.0) - 0.5).abs() < 1e-14);
        assert!(sm.sample("u", 0.5, 0.0).abs() < 1e-14);
        // normal u at the slip right side: 0
        assert!(sm.sample("u", 1.0, 0.5).abs() < 1e-14);
        // no shear at the slip top
        assert!(f.vorticity[7 * 8 + 3].abs() < 1e-12);
    }

    /// The corner vorticity by bilinear sampling at every corner (the former implementation,
    /// kept as the oracle of the direct differences).
    fn sampled_corners(g: &MacGrid, u: &[f64], v: &[f64]) -> Vec<f64> {
        let mut c = Vec::new();
        for j in 0..=g.ny {
            for i in 0..=g.nx {
                let (x, y) = (i as f64 * g.dx, j as f64 * g.dy);
                let dvdx = (g.sample_v(v, x + 0.5 * g.dx, y, Ghost::Mirror)
                    - g.sample_v(v, x - 0.5 * g.dx, y, Ghost::Mirror))
                    / g.dx;
                let dudy = (g.sample_u(u, x, y + 0.5 * g.dy, Ghost::Mirror)
                    - g.sample_u(u, x, y - 0.5 * g.dy, Ghost::Mirror))
                    / g.dy;
                c.push(dvdx - dudy);
            }
        }
        c
    }

    #[test]
    fn direct_corner_differences_equal_the_sampled_ones_to_round_off() {
        let scenes = [
            r#"{"grid": {"nx": 13, "ny": 9}, "domain": {"width": 1.3, "height": 0.7},
                "boundaries": {"top": {"type": "wall", "velocity": [1, 0]}},
                "solids": [{"x0": 0.3, "y0": 0.2, "x1": 0.6, "y1": 0.4}]}"#,
            r#"{"grid": {"nx": 12, "ny": 10},
                "boundaries": {"left": {"type": "periodic"}, "right": {"type": "periodic"},
                               "bottom": {"type": "periodic"}, "top": {"type": "periodic"}}}"#,
        ];
        for text in scenes {
            let s = Scene::from_json(text).unwrap();
            let g = MacGrid::from_scene(&s).unwrap();
            // a deterministic pseudo-random field
            let mut x = 0x9e37_79b9_7f4a_7c15_u64;
            let mut next = || {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            };
            let u: Vec<f64> = (0..g.n_u()).map(|_| next()).collect();
            let v: Vec<f64> = (0..g.n_v()).map(|_| next()).collect();
            let fast = corner_vorticity(&g, &u, &v);
            let slow = sampled_corners(&g, &u, &v);
            let scale = 1.0 / g.dx.min(g.dy);
            for (a, b) in fast.iter().zip(&slow) {
                assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
            }
        }
    }

    #[test]
    fn a_shear_flow_has_its_vorticity_at_every_interior_centre_and_one_field_equals_the_set() {
        // u = 3 y, v = 2 x: omega = dv/dx - du/dy = 2 - 3 = -1 exactly (linear fields)
        let mut s = Scene::default();
        s.grid.nx = 10;
        s.grid.ny = 8;
        let g = MacGrid::from_scene(&s).unwrap();
        let mut u = vec![0.0; g.n_u()];
        let mut v = vec![0.0; g.n_v()];
        for j in 0..g.ny {
            for i in 0..g.nux {
                u[j * g.nux + i] = 3.0 * (j as f64 + 0.5) * g.dy;
            }
        }
        for j in 0..=g.ny {
            for i in 0..g.nx {
                v[j * g.nx + i] = 2.0 * (i as f64 + 0.5) * g.dx;
            }
        }
        let p: Vec<f64> = (0..g.n_cells()).map(|c| c as f64).collect();
        let set = cell_centred(&g, &u, &v, &p);
        for j in 1..g.ny - 1 {
            for i in 1..g.nx - 1 {
                assert!((set.vorticity[j * g.nx + i] + 1.0).abs() < 1e-12);
            }
        }
        for kind in FieldKind::ALL {
            assert_eq!(FieldKind::parse(kind.name()), Some(kind));
            let one = cell_field(&g, &u, &v, &p, kind);
            let all = set.get(kind.name()).unwrap();
            assert!(one.iter().zip(all).all(|(a, b)| a.to_bits() == b.to_bits()));
        }
        assert_eq!(FieldKind::parse("w"), None);
    }
}
