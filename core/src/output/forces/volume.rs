//! The volume ("weighted residual") form of the force on a solid in `cut` mode (John 2004;
//! docs/cylinder.md "The volume form of the forces"):
//!
//! `F_k = -d/dt int rho u_k phi + int rho u_k (u . grad phi) + int mu u_k lap phi
//!        + int p d_k phi + int rho f_k phi`
//!
//! over the fluid, with `phi = 1` on the solid's surface and 0 away from it. It is the weak
//! form of the momentum equation tested with `e_k phi`, integrated by parts until no field is
//! differentiated: the advective and viscous terms use `div u = 0` and `u = 0` on the resting
//! surface, so only point values of u and p enter, and only where `grad phi != 0`: a ring
//! [`RING_FROM`]..[`RING_TO`] cells out from the surface, where every cell is whole fluid and
//! the fields are smooth. The near-wall cells enter through the rate term alone.
//!
//! Why: the surface integral samples u and p within 3 cells of the wall, where the cut
//! cells' fields are least accurate; on DFG 2D-1 (`midpoint`) it gave cd -6.86 % / -4.72 % /
//! -2.18 % at 10 / 20 / 40 cells per D, this form +2.08 % / +0.36 % / -0.105 % (observed order
//! 1.9), in line with momentum balances on boxes around the body (docs/cylinder.md).
//!
//! `phi(x) = psi(d(x))`, d the solid's signed distance, `psi = 1 - S((d - a1) / (a2 - a1))`
//! with the 9th-degree smoothstep `S(s) = s^5 (126 - 420 s + 540 s^2 - 315 s^3 + 70 s^4)`
//! (`S' = 630 s^4 (1 - s)^4`: C^4, so `lap phi` is smooth and the midpoint rule on the cells
//! converges fast). The ring is 10 cells wide: with the quintic smoothstep on 5 cells the
//! exact Poiseuille profile gave the wall force 2-5 % off at 16 rows (the midpoint rule on the
//! kinks of `psi''`); with this one on 10 cells, 2e-4 (tests below and core/tests/forces.rs).
//! `grad phi = psi' n` (n = grad d, the shape's normal) and `lap phi = psi'' + psi' lap d`,
//! with `lap d` (the curvature of the level set) a central difference of d over
//! [`FD_STEP`] cells.
//!
//! A solid whose ring would reach another solid or a non-periodic side of the domain (their
//! tractions would enter the integral) gets a ring that ends a cell short of it, and none
//! narrower than [`MIN_WIDTH`] cells: then the surface form is used for that solid.
//!
//! Owns: the weight of the volume form and its integrals. Must not depend on the step.

use crate::geometry::shape::Shape;
use crate::grid::{CutGeometry, MacGrid};

/// Inner edge of the ring, cells from the surface (`phi = 1` inside).
pub const RING_FROM: f64 = 1.0;
/// Outer edge of the ring, cells from the surface (`phi = 0` beyond).
pub const RING_TO: f64 = 11.0;
/// Narrowest ring (cells) for which the volume form is used.
pub const MIN_WIDTH: f64 = 3.0;
/// Step of the central differences of the distance's Laplacian (the curvature term of
/// `lap phi`), cells: d is smooth on the scale of the shape, not of the ring.
pub const FD_STEP: f64 = 0.5;

/// One fluid cell where `phi > 0`.
#[derive(Debug, Clone, Copy)]
struct WeightedCell {
    /// Cell index `j * nx + i`.
    cell: usize,
    /// Fluid area of the cell, L^2.
    area: f64,
    /// phi at the centre.
    phi: f64,
    /// grad phi at the centre, 1/L.
    grad: [f64; 2],
    /// lap phi at the centre, 1/L^2.
    lap: f64,
}

/// The weights of every solid (None: the ring does not fit; use the surface form).
#[derive(Debug, Clone)]
pub struct ForceWeights {
    per_solid: Vec<Option<Vec<WeightedCell>>>,
}

/// `psi(d)` for a ring `[a1, a2]` and its first two derivatives (1/L, 1/L^2).
fn psi(d: f64, a1: f64, a2: f64) -> [f64; 3] {
    let w = a2 - a1;
    let s = ((d - a1) / w).clamp(0.0, 1.0);
    let (s2, t) = (s * s, 1.0 - s);
    let (s4, t3) = (s2 * s2, t * t * t);
    [
        1.0 - s4 * s * (126.0 + s * (-420.0 + s * (540.0 + s * (-315.0 + 70.0 * s)))),
        -630.0 * s4 * t3 * t / w,
        -2520.0 * s2 * s * t3 * (1.0 - 2.0 * s) / (w * w),
    ]
}

impl ForceWeights {
    /// The weights of the solids of `cut` on `grid`.
    pub fn new(grid: &MacGrid, cut: &CutGeometry) -> ForceWeights {
        let shapes = &cut.solids.shapes;
        let per_solid = (0..shapes.len())
            .map(|s| solid_weights(grid, cut, s))
            .collect();
        debug_assert_eq!(shapes.len(), grid.n_solids);
        ForceWeights { per_solid }
    }

    /// True when solid `s` has a ring (its force comes from the volume form).
    pub fn has_ring(&self, s: usize) -> bool {
        self.per_solid.get(s).is_some_and(Option::is_some)
    }

    /// `int rho u phi` per solid (zero without a ring), M L/T per unit depth, of the
    /// cell-centred velocity `centre(c) = [u, v, ..]`.
    pub fn momentum(&self, rho: f64, centre: &impl Fn(usize) -> [f64; 3]) -> Vec<[f64; 2]> {
        self.per_solid
            .iter()
            .map(|cells| {
                let mut m = [0.0; 2];
                for w in cells.iter().flatten() {
                    let [u, v, _] = centre(w.cell);
                    if u.is_finite() && v.is_finite() {
                        m[0] += rho * w.area * w.phi * u;
                        m[1] += rho * w.area * w.phi * v;
                    }
                }
                m
            })
            .collect()
    }

    /// The volume form without its rate term, per solid (None without a ring), M L/T^2 per
    /// unit depth: `int rho u_k (u . grad phi) + mu u_k lap phi + p d_k phi + rho f_k phi`
    /// of the cell-centred `centre(c) = [u, v, p]` and the body force `f` (L/T^2).
    pub fn steady_part(
        &self,
        rho: f64,
        mu: f64,
        body_force: [f64; 2],
        centre: &impl Fn(usize) -> [f64; 3],
    ) -> Vec<Option<[f64; 2]>> {
        self.per_solid
            .iter()
            .map(|cells| {
                cells.as_ref().map(|cells| {
                    let mut f = [0.0; 2];
                    for w in cells {
                        f[0] += rho * w.area * w.phi * body_force[0];
                        f[1] += rho * w.area * w.phi * body_force[1];
                        if w.grad == [0.0; 2] && w.lap == 0.0 {
                            continue;
                        }
                        let [u, v, p] = centre(w.cell);
                        let adv = rho * (u * w.grad[0] + v * w.grad[1]);
                        f[0] += w.area * ((adv + mu * w.lap) * u + p * w.grad[0]);
                        f[1] += w.area * ((adv + mu * w.lap) * v + p * w.grad[1]);
                    }
                    f
                })
            })
            .collect()
    }
}

/// The weighted cells of solid `s`, or None when its ring does not fit.
fn solid_weights(grid: &MacGrid, cut: &CutGeometry, s: usize) -> Option<Vec<WeightedCell>> {
    let shapes = &cut.solids.shapes;
    let shape: &Shape = &shapes[s];
    let h = grid.dx.max(grid.dy);
    let (nx, ny) = (grid.nx, grid.ny);
    let b = shape.bounds();
    let reach = (RING_TO + 1.0) * h;
    let range = |lo: f64, hi: f64, d: f64, n: usize| {
        let a = ((lo - reach) / d - 0.5).floor().max(0.0) as usize;
        let z = (((hi + reach) / d - 0.5).ceil().max(0.0) as usize).min(n - 1);
        a..=z
    };
    let (ri, rj) = (
        range(b.x0, b.x1, grid.dx, nx),
        range(b.y0, b.y1, grid.dy, ny),
    );
    let centre = |i: usize, j: usize| [(i as f64 + 0.5) * grid.dx, (j as f64 + 0.5) * grid.dy];
    // the gap to what the ring must not reach: other solids and the non-periodic sides
    let mut gap = f64::INFINITY;
    for j in rj.clone() {
        for i in ri.clone() {
            let c = j * nx + i;
            if cut.fractions.cell[c] <= 0.0 {
                continue;
            }
            let x = centre(i, j);
            let d = shape.distance(x);
            if d >= reach {
                continue;
            }
            let at_side = (!grid.periodic_x() && (i == 0 || i == nx - 1))
                || (!grid.periodic_y() && (j == 0 || j == ny - 1));
            let near_other = shapes
                .iter()
                .enumerate()
                .any(|(t, o)| t != s && o.distance(x) < h);
            if at_side || near_other {
                gap = gap.min(d);
            }
        }
    }
    let a1 = RING_FROM * h;
    let a2 = (RING_TO * h).min(gap - h);
    if a2 - a1 < MIN_WIDTH * h - 1e-12 * h {
        return None;
    }
    let e = FD_STEP * h;
    let mut cells = Vec::new();
    for j in rj {
        for i in ri.clone() {
            let c = j * nx + i;
            let frac = cut.fractions.cell[c];
            if frac <= 0.0 {
                continue;
            }
            let x = centre(i, j);
            let d = shape.distance(x);
            if d >= a2 {
                continue;
            }
            let [phi, dpsi, d2psi] = psi(d, a1, a2);
            let (grad, lap) = if d > a1 {
                // grad phi = psi' grad d, lap phi = psi'' |grad d|^2 + psi' lap d
                let n = shape.normal(x);
                let lap_d = (shape.distance([x[0] + e, x[1]])
                    + shape.distance([x[0] - e, x[1]])
                    + shape.distance([x[0], x[1] + e])
                    + shape.distance([x[0], x[1] - e])
                    - 4.0 * d)
                    / (e * e);
                ([dpsi * n[0], dpsi * n[1]], d2psi + dpsi * lap_d)
            } else {
                ([0.0; 2], 0.0)
            };
            cells.push(WeightedCell {
                cell: c,
                area: frac * grid.dx * grid.dy,
                phi,
                grad,
                lap,
            });
        }
    }
    Some(cells)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shape::Circle;
    use crate::output::forces::forces;
    use crate::scene::{Scene, Solid, SolidsMethod};

    /// A unit box on `n x n` cells with a cut circle of radius 0.15 at (0.47, 0.52) (off the
    /// grid lines).
    fn circle_grid(n: usize) -> (MacGrid, [f64; 2], f64) {
        let (c, r) = ([0.47, 0.52], 0.15);
        let mut s = Scene::default();
        s.grid.nx = n;
        s.grid.ny = n;
        s.solids = vec![Solid::new(Shape::Circle(Circle {
            centre: c,
            radius: r,
        }))];
        s.solids_method = SolidsMethod::Cut;
        (MacGrid::from_scene(&s).expect("grid"), c, r)
    }

    fn cell_centre(g: &MacGrid, c: usize) -> [f64; 2] {
        [
            ((c % g.nx) as f64 + 0.5) * g.dx,
            ((c / g.nx) as f64 + 0.5) * g.dy,
        ]
    }

    /// Hydrostatics, `p = rho f . x`, `u = 0`: the force on the body is `-rho f` times its
    /// area (the pressure term and the body-force term of the ring cancel but for it).
    /// Measured relative error 1.52e-4, 1.06e-5, 6.16e-6 at 32^2, 64^2, 128^2 (the midpoint
    /// rule on the ring); pinned at 1.25x.
    #[test]
    fn a_body_at_rest_feels_its_buoyancy() {
        let (rho, f) = (1.3, [2.0, -9.81]);
        let mut errs = Vec::new();
        for n in [32, 64, 128] {
            let (g, _, r) = circle_grid(n);
            let w = ForceWeights::new(&g, g.cut.as_ref().expect("cut"));
            assert!(w.has_ring(0));
            let centre = |c: usize| {
                let x = cell_centre(&g, c);
                [0.0, 0.0, rho * (f[0] * x[0] + f[1] * x[1])]
            };
            let got = forces(&g, Some(&w), rho, 0.1, f, &centre, None)[0];
            let area = std::f64::consts::PI * r * r;
            let e = (0..2)
                .map(|k| ((got[k] + rho * f[k] * area) / (rho * f[k] * area)).abs())
                .fold(0.0, f64::max);
            errs.push(e);
        }
        println!("buoyancy error: {errs:?}");
        for (e, bar) in errs.iter().zip([1.52e-4, 1.06e-5, 6.16e-6]) {
            assert!(*e < 1.25 * bar, "{errs:?}");
        }
    }

    /// Potential flow past the circle with circulation `Gamma` (a steady Euler solution with
    /// `u . n = 0` on the surface): no drag, and the Kutta-Joukowski lift `-rho U Gamma`
    /// (the advective and pressure terms; measured error 1.07e-5 and 2.27e-6 of `rho U Gamma`
    /// at 32^2 and 64^2, drag below 1e-3 of it; pinned at 1.25x).
    #[test]
    fn potential_flow_with_circulation_has_the_kutta_joukowski_lift() {
        let (rho, u0, gamma) = (1.0, 1.0, 0.8);
        let mut errs = Vec::new();
        for n in [32, 64] {
            let (g, c, r) = circle_grid(n);
            let w = ForceWeights::new(&g, g.cut.as_ref().expect("cut"));
            let centre = |k: usize| {
                let x = cell_centre(&g, k);
                let (dx, dy) = (x[0] - c[0], x[1] - c[1]);
                let r2 = dx * dx + dy * dy;
                let (cos2, sin2) = ((dx * dx - dy * dy) / r2, 2.0 * dx * dy / r2);
                let tau = gamma / (2.0 * std::f64::consts::PI * r2);
                let u = u0 * (1.0 - r * r / r2 * cos2) - tau * dy;
                let v = -u0 * r * r / r2 * sin2 + tau * dx;
                [u, v, 0.5 * rho * (u0 * u0 - u * u - v * v)]
            };
            let f = forces(&g, Some(&w), rho, 0.0, [0.0; 2], &centre, None)[0];
            let lift = -rho * u0 * gamma;
            errs.push(((f[1] - lift) / lift).abs());
            assert!(f[0].abs() < 1e-3 * lift.abs(), "n {n}: drag {}", f[0]);
        }
        println!("Kutta-Joukowski lift error: {errs:?}");
        assert!(
            errs[0] < 1.25 * 1.07e-5 && errs[1] < 1.25 * 2.27e-6,
            "{errs:?}"
        );
    }
}
