//! Point values of the cell-centred fields next to the solids.
//!
//! A point farther than `1.5 h` from every solid (h the larger cell side) is sampled
//! bilinearly. A point closer (distance `d` from the surface) is evaluated by linear
//! extrapolation along the outward normal n of its nearest surface point `x_s` from two
//! samples in the fluid, `a = 1.5 h`: `f = f(x_s + a n) + (d - a) / a [f(x_s + 2 a n) -
//! f(x_s + a n)]`; a point on the surface or inside a solid is evaluated at `x_s` (d = 0). Both bilinear stencils then hold fluid cells only (each of
//! their cell centres is within `sqrt(2) h < a` of the sample point, so at a positive
//! distance from the surface), and the value is exact for a field linear along the normal.
//! This is how the DFG pressure difference, whose points lie on the cylinder, is measured.
//!
//! Owns: this sampling rule. Must not depend on the step or the run controller.

use crate::geometry::shape::Union;
use crate::output::fields::CentreSampler;

/// Field `name` at `x` (L) by the rule of this module; `h` the larger cell side, L.
pub fn sample_near_solids(
    sampler: &CentreSampler,
    solids: &Union,
    name: &str,
    x: [f64; 2],
    h: f64,
) -> f64 {
    let a = 1.5 * h;
    if solids.shapes.is_empty() || solids.distance(x) > a {
        return sampler.sample(name, x[0], x[1]);
    }
    let xs = solids.project(x);
    let n = solids.normal(xs);
    let at = |s: f64| sampler.sample(name, xs[0] + s * n[0], xs[1] + s * n[1]);
    let d = solids.distance(x).max(0.0);
    let (f1, f2) = (at(a), at(2.0 * a));
    f1 + (d - a) / a * (f2 - f1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::shape::{Circle, Shape};
    use crate::grid::MacGrid;
    use crate::output::fields::cell_centred;
    use crate::scene::{Scene, Solid};

    #[test]
    fn a_linear_field_is_recovered_on_the_surface_and_inside() {
        let mut s = Scene::default();
        s.grid.nx = 40;
        s.grid.ny = 40;
        let c = Shape::Circle(Circle {
            centre: [0.5, 0.45],
            radius: 0.15,
        });
        s.solids = vec![Solid::new(c.clone())];
        let g = MacGrid::from_scene(&s).unwrap();
        let p: Vec<f64> = (0..g.n_cells())
            .map(|k| {
                let (x, y) = (
                    ((k % g.nx) as f64 + 0.5) * g.dx,
                    ((k / g.nx) as f64 + 0.5) * g.dy,
                );
                2.0 - 3.0 * x + 0.5 * y
            })
            .collect();
        let fs = cell_centred(&g, &vec![0.0; g.n_u()], &vec![0.0; g.n_v()], &p);
        let sampler = CentreSampler::new(&g, &fs);
        let u = Union::new(vec![c]);
        // on the surface (front and back points, as the DFG dp), just outside, and inside
        for (x, want) in [
            ([0.35, 0.45], [0.35, 0.45]),
            ([0.65, 0.45], [0.65, 0.45]),
            ([0.5, 0.61], [0.5, 0.61]),
            ([0.5, 0.5], [0.5, 0.6]),
        ] {
            let got = sample_near_solids(&sampler, &u, "p", x, g.dx);
            let exact = 2.0 - 3.0 * want[0] + 0.5 * want[1];
            assert!((got - exact).abs() < 1e-12, "{x:?}: {got} vs {exact}");
        }
    }
}
