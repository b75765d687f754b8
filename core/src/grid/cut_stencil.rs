//! The cut-cell viscous stencil (docs/design/cut-cells.md section 3): at each velocity
//! unknown (an active face whose centre lies in the fluid, `d > 0`) the 5-point Laplacian with
//! the Shortley-Weller rule where the wall crosses a grid line between the face and its
//! neighbour at `theta h` (theta from [`CutGeometry::first_hit`], exact for circles and
//! polygons):
//!
//! `d2u/ds2 = 2 / (theta_l + theta_r) [ (u_r - u_c) / (theta_r h^2) + (u_l - u_c) / (theta_l h^2) ]`
//!
//! with `u = U_s = 0` at a wall crossing (resting solids) and theta = 1 for a neighbour in the
//! fluid (then it is the plain 5-point difference, bit for bit `1/h^2`). Exact for quadratics
//! along each line, so the wall shear is second order (Ng, Chen, Min & Gibou 2009); the rows
//! are not symmetric (LU). A face with theta < [`THETA_MIN`] is pinned at the wall value.
//!
//! The faces beyond the wall next to an unknown get ghost values for G2P and the forces: the
//! quadratic through `u_o` (at -h), `u_c` (0) and the wall (theta h) evaluated at h when
//! theta >= 1/2, the line through `u_o` and the wall otherwise (bounded coefficients for small
//! theta); averaged over the unknowns that reach the ghost.

use super::{FaceKind, MacGrid, Nb};
use std::collections::BTreeMap;

/// Faces whose wall crossing lies closer than `THETA_MIN h` are pinned at the wall velocity
/// (an error of `THETA_MIN h` times the wall gradient; keeps the entries finite).
pub const THETA_MIN: f64 = 1e-6;

/// One row of the cut-cell Laplacian at an unknown face:
/// `lap u_c = sum_k a_k u_k + rhs - diag u_c` (1/L^2; `rhs` in (L/T)/L^2).
#[derive(Debug, Clone, PartialEq)]
pub struct CutRow {
    /// The face (index into the component's face array).
    pub face: usize,
    /// Coefficient of `-u_c`, 1/L^2.
    pub diag: f64,
    /// Unknown neighbours and their coefficients, 1/L^2.
    pub cols: Vec<(usize, f64)>,
    /// Known part (fixed faces, domain ghosts' constants, walls at rest), (L/T)/L^2.
    pub rhs: f64,
    /// The fixed-face neighbours in `rhs` and their coefficients (face, 1/L^2), so that a
    /// time-dependent inflow can be re-read ([`CutRow::rhs_at`]).
    pub fixed: Vec<(usize, f64)>,
    /// `rhs` without the fixed faces' terms, (L/T)/L^2.
    pub rhs_ghosts: f64,
    /// The face lies within `THETA_MIN h` of the wall: `u_c = 0`.
    pub pinned: bool,
}

impl CutRow {
    /// The known part with the fixed faces' current values `fixed` (the component's face
    /// array, e.g. [`MacGrid::u_fixed`] after [`MacGrid::set_inflow_time`]), (L/T)/L^2.
    pub fn rhs_at(&self, fixed: &[f64]) -> f64 {
        self.fixed
            .iter()
            .fold(self.rhs_ghosts, |r, &(f, a)| r + a * fixed[f])
    }
}

/// A ghost face and its value `sum coef * u_src` over unknown faces.
pub type GhostStencil = (usize, Vec<(usize, f64)>);

/// Rows of the unknowns (face order) and the ghosts of one velocity component.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CutStencil {
    /// One row per unknown, in face order.
    pub rows: Vec<CutRow>,
    /// Ghost values of the non-active faces next to the wall.
    pub ghosts: Vec<GhostStencil>,
}

/// Which velocity component.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// u on the x-faces.
    U,
    /// v on the y-faces.
    V,
}

impl MacGrid {
    /// The neighbour faces [left, right, below, above] of face `k` of `comp` (wrapped across
    /// periodic sides; None beyond a domain side).
    fn neighbour_faces(&self, comp: Component, k: usize) -> [Option<usize>; 4] {
        let (cols, rows) = match comp {
            Component::U => (self.nux, self.ny),
            Component::V => (self.nx, self.nvy),
        };
        let (i, j) = ((k % cols) as isize, (k / cols) as isize);
        let (px, py) = (self.periodic_x(), self.periodic_y());
        let at = |ii: isize, jj: isize| -> Option<usize> {
            let ii = if px { ii.rem_euclid(cols as isize) } else { ii };
            let jj = if py { jj.rem_euclid(rows as isize) } else { jj };
            ((0..cols as isize).contains(&ii) && (0..rows as isize).contains(&jj))
                .then(|| (jj * cols as isize + ii) as usize)
        };
        [at(i - 1, j), at(i + 1, j), at(i, j - 1), at(i, j + 1)]
    }

    /// The cut-cell stencil of `comp` (None in `staircase` mode).
    pub fn cut_stencil(&self, comp: Component) -> Option<CutStencil> {
        let cut = self.cut.as_ref()?;
        let (n, kind) = match comp {
            Component::U => (self.n_u(), &self.u_kind),
            Component::V => (self.n_v(), &self.v_kind),
        };
        let pos = |k: usize| match comp {
            Component::U => self.u_position(k),
            Component::V => self.v_position(k),
        };
        let unknown = |k: usize| kind[k] == FaceKind::Active && cut.distance(pos(k)) > 0.0;
        let dirs = [
            [-self.dx, 0.0],
            [self.dx, 0.0],
            [0.0, -self.dy],
            [0.0, self.dy],
        ];
        let mut out = CutStencil::default();
        let mut ghosts: BTreeMap<usize, (Vec<(usize, f64)>, f64)> = BTreeMap::new();
        for k in (0..n).filter(|&k| unknown(k)) {
            let xc = pos(k);
            let nb = match comp {
                Component::U => self.u_neighbours(k),
                Component::V => self.v_neighbours(k),
            };
            let idx = self.neighbour_faces(comp, k);
            let mut theta = [1.0f64; 4];
            let mut wall = [false; 4];
            for s in 0..4 {
                let p = [xc[0] + dirs[s][0], xc[1] + dirs[s][1]];
                match cut.first_hit(xc, p) {
                    Some(t) if t < 1.0 => {
                        theta[s] = t;
                        wall[s] = true;
                    }
                    _ => {
                        // the neighbour sits on or in a solid, or is not an unknown
                        let inner = matches!(nb[s], Nb::Face(kk) if !unknown(kk));
                        wall[s] = cut.distance(p) <= 0.0 || inner;
                    }
                }
            }
            let mut row = CutRow {
                face: k,
                diag: 0.0,
                cols: Vec::new(),
                rhs: 0.0,
                fixed: Vec::new(),
                rhs_ghosts: 0.0,
                pinned: theta.iter().any(|&t| t < THETA_MIN),
            };
            for axis in 0..2 {
                let h = if axis == 0 { self.dx } else { self.dy };
                let sum = theta[2 * axis] + theta[2 * axis + 1];
                for s in [2 * axis, 2 * axis + 1] {
                    let a = 2.0 / (h * h * theta[s] * sum);
                    if wall[s] {
                        row.diag += a; // u_w = 0
                        continue;
                    }
                    match nb[s] {
                        Nb::Face(kk) => {
                            row.diag += a;
                            row.cols.push((kk, a));
                        }
                        Nb::Value(x) => {
                            row.diag += a;
                            row.rhs += a * x;
                            if let Some(f) = idx[s] {
                                row.fixed.push((f, a));
                            }
                        }
                        Nb::Ghost { sign, c } => {
                            row.diag += (1.0 - sign) * a;
                            row.rhs += a * c;
                            row.rhs_ghosts += a * c;
                        }
                    }
                }
            }
            // ghosts of the non-active faces beyond the wall
            for s in 0..4 {
                let Some(g) = idx[s] else { continue };
                if !wall[s] || kind[g] == FaceKind::Active {
                    continue;
                }
                let t = theta[s];
                let o = s ^ 1;
                let opposite = match nb[o] {
                    Nb::Face(ko) if !wall[o] => Some(ko),
                    _ => None,
                };
                let st: Vec<(usize, f64)> = match opposite {
                    Some(ko) if t >= 0.5 => {
                        vec![(ko, (1.0 - t) / (1.0 + t)), (k, -2.0 * (1.0 - t) / t)]
                    }
                    Some(ko) => vec![(ko, -(1.0 - t) / (1.0 + t))],
                    None => vec![(k, -((1.0 - t) / t).min(1.0))],
                };
                let e = ghosts.entry(g).or_insert((Vec::new(), 0.0));
                e.0.extend(st);
                e.1 += 1.0;
            }
            out.rows.push(row);
        }
        out.ghosts = ghosts
            .into_iter()
            .map(|(g, (st, count))| (g, st.into_iter().map(|(f, c)| (f, c / count)).collect()))
            .collect();
        Some(out)
    }

    /// `cut` mode: overwrite the ghost faces next to the wall with their extrapolated values
    /// (the module doc); no-op in `staircase` mode.
    pub(super) fn fill_cut_ghosts(&self, u: &mut [f64], v: &mut [f64]) {
        let Some(c) = &self.cut else { return };
        for (f, ghosts) in [(&mut *u, &c.u_ghosts), (&mut *v, &c.v_ghosts)] {
            for (g, st) in ghosts {
                f[*g] = st.iter().map(|&(s, a)| a * f[s]).sum();
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shape::{Circle, Shape};
    use crate::scene::{Scene, Solid, SolidsMethod};
    use crate::step::viscous::lu::{LuFactor, LuSymbolic};
    use faer::sparse::{SparseColMat, Triplet};
    use std::f64::consts::PI;

    const C: [f64; 2] = [0.47, 0.52];
    const R: f64 = 0.21;

    /// u_e = sin(pi x) sin(pi y) q, q = |x - c|^2 - R^2: zero on the circle and on the box.
    fn exact(p: [f64; 2]) -> (f64, [f64; 2], f64) {
        let (x, y) = (p[0] - C[0], p[1] - C[1]);
        let q = x * x + y * y - R * R;
        let (sx, cx, sy, cy) = (
            (PI * p[0]).sin(),
            (PI * p[0]).cos(),
            (PI * p[1]).sin(),
            (PI * p[1]).cos(),
        );
        let s = sx * sy;
        let (gsx, gsy) = (PI * cx * sy, PI * sx * cy);
        let grad = [gsx * q + s * 2.0 * x, gsy * q + s * 2.0 * y];
        let lap = -2.0 * PI * PI * s * q + 2.0 * (gsx * 2.0 * x + gsy * 2.0 * y) + 4.0 * s;
        (s * q, grad, lap)
    }

    /// Solve `-lap_cut u = -lap u_e` on the u-faces of an n x n box around a circle; returns
    /// (max |u - u_e|, max error of the wall derivative along the grid lines).
    fn solve(n: usize) -> (f64, f64) {
        let mut s = Scene::default();
        s.grid.nx = n;
        s.grid.ny = n;
        s.solids_method = SolidsMethod::Cut;
        s.solids = vec![Solid::new(Shape::Circle(Circle {
            centre: C,
            radius: R,
        }))];
        let g = MacGrid::from_scene(&s).expect("grid");
        let st = g.cut_stencil(Component::U).expect("cut");
        let mut index = vec![usize::MAX; g.n_u()];
        for (r, row) in st.rows.iter().enumerate() {
            index[row.face] = r;
        }
        let m = st.rows.len();
        let mut trip = Vec::new();
        let mut b = vec![0.0; m];
        for (r, row) in st.rows.iter().enumerate() {
            if row.pinned {
                trip.push(Triplet::new(r, r, 1.0));
                continue;
            }
            trip.push(Triplet::new(r, r, row.diag));
            for &(f, a) in &row.cols {
                trip.push(Triplet::new(r, index[f], -a));
            }
            b[r] = -exact(g.u_position(row.face)).2 + row.rhs;
        }
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &trip).unwrap();
        let mut lu = LuFactor::new(&LuSymbolic::new(&a).unwrap(), &a).unwrap();
        lu.solve_in_place(&mut b);
        let mut err: f64 = 0.0;
        for (row, x) in st.rows.iter().zip(&b) {
            err = err.max((x - exact(g.u_position(row.face)).0).abs());
        }
        // the wall derivative along each grid line that crosses the circle next to an unknown
        // whose opposite neighbour is an unknown: the quadratic through the wall, u_c and u_o
        let cut = g.cut.as_ref().unwrap();
        let dirs = [[-g.dx, 0.0], [g.dx, 0.0], [0.0, -g.dy], [0.0, g.dy]];
        let mut gerr: f64 = 0.0;
        for (row, uc) in st.rows.iter().zip(&b) {
            let xc = g.u_position(row.face);
            let idx = g.neighbour_faces(Component::U, row.face);
            for s in 0..4 {
                let e = dirs[s];
                let Some(t) = cut.first_hit(xc, [xc[0] + e[0], xc[1] + e[1]]) else {
                    continue;
                };
                let Some(o) = idx[s ^ 1].filter(|&o| index[o] != usize::MAX) else {
                    continue;
                };
                if !(0.05..1.0).contains(&t) {
                    continue;
                }
                let h = e[0].abs() + e[1].abs();
                let (d1, d2) = (t * h, (1.0 + t) * h);
                let (u1, u2) = (*uc, b[index[o]]);
                let du = (d2 * u1 / d1 - d1 * u2 / d2) / (d2 - d1);
                let xw = [xc[0] + t * e[0], xc[1] + t * e[1]];
                let gr = exact(xw).1;
                // s points from the wall into the fluid: -e / h
                let du_exact = -(gr[0] * e[0] + gr[1] * e[1]) / h;
                gerr = gerr.max((du - du_exact).abs());
            }
        }
        (err, gerr)
    }

    /// Measured (max |u - u_e| over the unknowns; max error of the wall derivative along the
    /// grid lines): 1.854e-3, 4.877e-4, 1.248e-4 (order 1.93, 1.97) and 2.166e-2, 5.215e-3,
    /// 1.260e-3 (order 2.05, 2.05) at n = 20, 40, 80. Pinned within 15 %.
    #[test]
    fn shortley_weller_is_second_order_at_a_circle() {
        let r: Vec<(f64, f64)> = [20, 40, 80].iter().map(|&n| solve(n)).collect();
        for (n, (e, ge)) in [20, 40, 80].iter().zip(&r) {
            println!("n {n}: max error {e:.3e}, wall derivative error {ge:.3e}");
        }
        let order = |a: f64, b: f64| (a / b).log2();
        let (o1, o2) = (order(r[0].0, r[1].0), order(r[1].0, r[2].0));
        let (g1, g2) = (order(r[0].1, r[1].1), order(r[1].1, r[2].1));
        println!("solution order {o1:.2} {o2:.2}; wall derivative order {g1:.2} {g2:.2}");
        assert!(o1 > 1.8 && o2 > 1.8, "{o1} {o2}");
        assert!(g1 > 1.9 && g2 > 1.9, "{g1} {g2}");
        let pinned = [
            (1.854e-3, 2.166e-2),
            (4.877e-4, 5.215e-3),
            (1.248e-4, 1.260e-3),
        ];
        for ((e, ge), (pe, pg)) in r.iter().zip(pinned) {
            assert!((e / pe - 1.0).abs() < 0.15, "error {e} vs {pe}");
            assert!(
                (ge / pg - 1.0).abs() < 0.15,
                "wall derivative error {ge} vs {pg}"
            );
        }
    }
}
