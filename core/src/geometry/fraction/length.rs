//! Exact solid intervals along a segment (face lengths): circle roots, polygon crossings,
//! interval union and complement.

#[allow(unused_imports)]
use super::*;

/// Parameter intervals `(t0, t1)` of `a + t (b - a)`, t in [0, 1], that lie inside the solid,
/// sorted (a circle's tangent touches nothing; a piece on a polygon's edge is solid).
pub fn solid_intervals(s: &Shape, a: Point, b: Point) -> Vec<(f64, f64)> {
    match s {
        Shape::Circle(c) if a[0] == b[0] || a[1] == b[1] => {
            // a grid face: the chord in the form shared with the cell areas
            let axis = if a[0] == b[0] { 0 } else { 1 };
            let other = 1 - axis;
            let h = half_chord(c.radius, a[axis] - c.centre[axis]);
            let span = b[other] - a[other];
            if h == 0.0 || span == 0.0 {
                return Vec::new();
            }
            let lo = (c.centre[other] - h - a[other]) / span;
            let hi = (c.centre[other] + h - a[other]) / span;
            let (t0, t1) = (lo.min(hi).max(0.0), lo.max(hi).min(1.0));
            if t1 > t0 { vec![(t0, t1)] } else { Vec::new() }
        }
        Shape::Circle(c) => {
            let d = [b[0] - a[0], b[1] - a[1]];
            let f = [a[0] - c.centre[0], a[1] - c.centre[1]];
            let qa = d[0] * d[0] + d[1] * d[1];
            let qb = 2.0 * (f[0] * d[0] + f[1] * d[1]);
            let qc = f[0] * f[0] + f[1] * f[1] - c.radius * c.radius;
            let disc = qb * qb - 4.0 * qa * qc;
            if qa == 0.0 || disc <= 0.0 {
                return Vec::new();
            }
            // stable roots
            let sq = disc.sqrt();
            let q = -0.5 * (qb + qb.signum() * sq);
            let (mut t0, mut t1) = if q != 0.0 {
                (q / qa, qc / q)
            } else {
                (-0.5 * sq / qa, 0.5 * sq / qa)
            };
            if t0 > t1 {
                std::mem::swap(&mut t0, &mut t1);
            }
            let (t0, t1) = (t0.max(0.0), t1.min(1.0));
            if t1 > t0 { vec![(t0, t1)] } else { Vec::new() }
        }
        Shape::Rectangle(r) => polygon_intervals(&r.to_polygon(), a, b),
        Shape::Polygon(p) => polygon_intervals(p, a, b),
    }
}

/// Polygon intervals: crossings with the edges, each piece classified by its midpoint; a piece
/// within 1e-9 of its length of the surface counts as solid (a face on the surface is a wall).
pub(super) fn polygon_intervals(p: &Polygon, a: Point, b: Point) -> Vec<(f64, f64)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let tol = 1e-9 * d[0].hypot(d[1]);
    let solid = Shape::Polygon(p.clone());
    let mut ts = vec![0.0, 1.0];
    for (e0, e1) in p.edges() {
        let e = [e1[0] - e0[0], e1[1] - e0[1]];
        let den = cross(d, e);
        if den == 0.0 {
            continue; // parallel: the midpoint test below decides collinear overlaps
        }
        let w = [e0[0] - a[0], e0[1] - a[1]];
        let t = cross(w, e) / den;
        let u = cross(w, d) / den;
        if (0.0..=1.0).contains(&u) && t > 0.0 && t < 1.0 {
            ts.push(t);
        }
    }
    ts.sort_by(f64::total_cmp);
    let mut out: Vec<(f64, f64)> = Vec::new();
    for w in ts.windows(2) {
        if w[1] > w[0] && solid.distance(lerp(a, b, 0.5 * (w[0] + w[1]))) <= tol {
            match out.last_mut() {
                Some(last) if last.1 == w[0] => last.1 = w[1],
                _ => out.push((w[0], w[1])),
            }
        }
    }
    out
}

/// Sorted, disjoint union of intervals.
pub(super) fn merge(mut iv: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    iv.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out: Vec<(f64, f64)> = Vec::new();
    for (a, b) in iv {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

/// [0, 1] minus sorted disjoint intervals.
pub(super) fn complement(iv: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut t = 0.0;
    for (a, b) in iv {
        if a > t {
            out.push((t, a));
        }
        t = t.max(b);
    }
    if t < 1.0 {
        out.push((t, 1.0));
    }
    out
}

/// Solid length of the segment `[a, b]` covered by the union, L.
pub(super) fn union_solid_length(shapes: &[Shape], a: Point, b: Point) -> f64 {
    let m = lerp(a, b, 0.5);
    let half = 0.5 * (b[0] - a[0]).hypot(b[1] - a[1]);
    let mut iv = Vec::new();
    for s in shapes {
        let d = s.distance(m);
        if d < -half {
            return 2.0 * half;
        }
        if d <= half {
            iv.extend(solid_intervals(s, a, b));
        }
    }
    merge(iv).iter().map(|(t0, t1)| t1 - t0).sum::<f64>() * 2.0 * half
}
