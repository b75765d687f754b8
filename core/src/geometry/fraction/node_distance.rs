//! The node-distance rule (Batty, Bertails & Bridson 2007): fractions from the signed distance
//! at the grid nodes, linear along the edges (marching squares).

#[allow(unused_imports)]
use super::*;

pub(super) fn node_distance(solids: &Union, grid: &UniformGrid) -> Fractions {
    let (nx, ny) = (grid.nx, grid.ny);
    let phi: Vec<f64> = (0..=ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| solids.distance(grid.node(i, j)))
        .collect();
    let at = |i: usize, j: usize| phi[j * (nx + 1) + i];
    // Batty et al. (2007): fluid part of an edge from its end-node distances
    let edge = |pa: f64, pb: f64| {
        if pa > 0.0 && pb > 0.0 {
            1.0
        } else if pa <= 0.0 && pb <= 0.0 {
            0.0
        } else {
            snap(pa.max(pb) / (pa - pb).abs())
        }
    };
    let u_face: Vec<f64> = (0..ny)
        .flat_map(|j| (0..=nx).map(move |i| (i, j)))
        .map(|(i, j)| edge(at(i, j), at(i, j + 1)))
        .collect();
    let v_face: Vec<f64> = (0..=ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .map(|(i, j)| edge(at(i, j), at(i + 1, j)))
        .collect();
    let area = grid.dx * grid.dy;
    let mut cell = vec![1.0; nx * ny];
    let mut surface = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let p: Vec<Point> = corners.iter().map(|&(a, b)| grid.node(a, b)).collect();
            let f: Vec<f64> = corners.iter().map(|&(a, b)| at(a, b)).collect();
            if f.iter().all(|&v| v > 0.0) {
                continue;
            }
            // walk the boundary counter-clockwise: fluid corners and sign changes
            let mut poly: Vec<Point> = Vec::new();
            let mut crossings: Vec<usize> = Vec::new(); // indices in poly of crossing points
            for k in 0..4 {
                let (fa, fb) = (f[k], f[(k + 1) % 4]);
                if fa > 0.0 {
                    poly.push(p[k]);
                }
                if (fa > 0.0) != (fb > 0.0) {
                    let t = (fa / (fa - fb)).clamp(0.0, 1.0);
                    crossings.push(poly.len());
                    poly.push(lerp(p[k], p[(k + 1) % 4], t));
                }
            }
            cell[j * nx + i] = snap(polygon_area(&poly) / area);
            // the cut segments: polygon edges between two consecutive crossings (not on the
            // cell boundary); the fluid lies to their left (the walk is counter-clockwise), so
            // the outward normal of the solid is the left normal
            let m = poly.len();
            for k in 0..m {
                let (a, b) = (poly[k], poly[(k + 1) % m]);
                if crossings.contains(&k) && crossings.contains(&((k + 1) % m)) {
                    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                    if len > 0.0 {
                        let n = [(a[1] - b[1]) / len, (b[0] - a[0]) / len];
                        let solid = solids.nearest(lerp(a, b, 0.5)).1.unwrap_or(0);
                        surface.push(CutSegment {
                            solid,
                            ..CutSegment::new((i, j), a, b, n)
                        });
                    }
                }
            }
        }
    }
    Fractions {
        grid: *grid,
        cell,
        u_face,
        v_face,
        surface,
    }
}
