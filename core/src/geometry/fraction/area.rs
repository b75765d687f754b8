//! Exact solid areas inside a box: the union (recursive split), circles (closed-form chord
//! integral), rectangles and polygons (Sutherland-Hodgman clipping).

#[allow(unused_imports)]
use super::*;

/// Solid area of the union inside `rect`, L^2 (see [`FractionRule::Exact`]).
pub(super) fn union_solid_area(shapes: &[Shape], rect: Aabb, depth: u32) -> f64 {
    let c = [(rect.x0 + rect.x1) * 0.5, (rect.y0 + rect.y1) * 0.5];
    let half_diag = 0.5 * (rect.x1 - rect.x0).hypot(rect.y1 - rect.y0);
    let mut cutting: Vec<&Shape> = Vec::new();
    for s in shapes {
        let d = s.distance(c);
        if d < -half_diag {
            return rect.area();
        }
        if d <= half_diag {
            cutting.push(s);
        }
    }
    match cutting.len() {
        0 => 0.0,
        1 => shape_solid_area(cutting[0], &rect),
        _ if depth == 0 => {
            if cutting.iter().any(|s| s.distance(c) < 0.0) {
                rect.area()
            } else {
                0.0
            }
        }
        _ => {
            let owned: Vec<Shape> = cutting.into_iter().cloned().collect();
            let quads = [
                Aabb {
                    x1: c[0],
                    y1: c[1],
                    ..rect
                },
                Aabb {
                    x0: c[0],
                    y1: c[1],
                    ..rect
                },
                Aabb {
                    x1: c[0],
                    y0: c[1],
                    ..rect
                },
                Aabb {
                    x0: c[0],
                    y0: c[1],
                    ..rect
                },
            ];
            quads
                .iter()
                .map(|q| union_solid_area(&owned, *q, depth - 1))
                .sum()
        }
    }
}

/// Exact solid area of one shape inside `rect`, L^2.
pub fn shape_solid_area(s: &Shape, rect: &Aabb) -> f64 {
    match s {
        Shape::Rectangle(r) => {
            let w = (r.x1.min(rect.x1) - r.x0.max(rect.x0)).max(0.0);
            let h = (r.y1.min(rect.y1) - r.y0.max(rect.y0)).max(0.0);
            w * h
        }
        Shape::Circle(c) => disc_rect_area(c, rect),
        Shape::Polygon(p) => polygon_area(&clip_to_box(&p.vertices, rect)),
    }
}

/// Half the chord of a circle of radius `r` at distance `d` from its centre, L:
/// `sqrt((r - |d|)(r + |d|))` (0 beyond r), the product form that keeps a tangent line exact
/// (`r^2 - d^2` loses its digits there). Every circle computation here uses it, so that cell
/// areas, face lengths and cut segments agree at tangencies.
pub(super) fn half_chord(r: f64, d: f64) -> f64 {
    let d = d.abs();
    if d >= r {
        0.0
    } else {
        ((r - d) * (r + d)).sqrt()
    }
}

/// Area of the disc inside `rect`, L^2: `int (min(y1, s) - max(y0, -s))+ dx` with
/// `s = sqrt(r^2 - x^2)` (centre at the origin), split at the breakpoints where the integrand
/// changes form and integrated in closed form with `int s dx = (x s + r^2 asin(x / r)) / 2`.
pub(super) fn disc_rect_area(c: &Circle, rect: &Aabb) -> f64 {
    let r = c.radius;
    let (xa, xb) = (
        (rect.x0 - c.centre[0]).max(-r),
        (rect.x1 - c.centre[0]).min(r),
    );
    let (y0, y1) = (rect.y0 - c.centre[1], rect.y1 - c.centre[1]);
    if xa >= xb || y0 >= r || y1 <= -r {
        return 0.0;
    }
    let s = |x: f64| half_chord(r, x);
    // asin(x / r) as atan2(x, s): well conditioned near x = +-r, where asin is not
    let g = |x: f64| {
        let sx = s(x);
        0.5 * (x * sx + r * r * x.atan2(sx))
    };
    let mut cuts = vec![xa, xb];
    for y in [y0, y1] {
        if y.abs() < r {
            let x = s(y);
            for x in [-x, x] {
                if x > xa && x < xb {
                    cuts.push(x);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in cuts.windows(2) {
        let (p, q) = (w[0], w[1]);
        if q <= p {
            continue;
        }
        let m = 0.5 * (p + q);
        let sm = s(m);
        if sm.min(y1) <= (-sm).max(y0) {
            continue;
        }
        let top = if sm < y1 { g(q) - g(p) } else { y1 * (q - p) };
        let bottom = if -sm > y0 {
            -(g(q) - g(p))
        } else {
            y0 * (q - p)
        };
        area += (top - bottom).max(0.0);
    }
    area.min(rect.area())
}

/// Sutherland-Hodgman clip of a polygon (either orientation, possibly concave) to a box; the
/// result may contain zero-width bridges but its shoelace area is the area of the overlap.
pub(super) fn clip_to_box(poly: &[Point], b: &Aabb) -> Vec<Point> {
    // (axis, bound, keep_below)
    let planes = [
        (0, b.x0, false),
        (0, b.x1, true),
        (1, b.y0, false),
        (1, b.y1, true),
    ];
    let mut out: Vec<Point> = poly.to_vec();
    for (axis, bound, below) in planes {
        let inside = |p: &Point| {
            if below {
                p[axis] <= bound
            } else {
                p[axis] >= bound
            }
        };
        let input = std::mem::take(&mut out);
        let n = input.len();
        for k in 0..n {
            let (p, q) = (input[k], input[(k + 1) % n]);
            let (ip, iq) = (inside(&p), inside(&q));
            if ip {
                out.push(p);
            }
            if ip != iq {
                let t = (bound - p[axis]) / (q[axis] - p[axis]);
                let mut x = lerp(p, q, t);
                x[axis] = bound;
                out.push(x);
            }
        }
        if out.is_empty() {
            break;
        }
    }
    out
}

pub(super) fn polygon_area(v: &[Point]) -> f64 {
    let n = v.len();
    if n < 3 {
        return 0.0;
    }
    (0.5 * (0..n).map(|k| cross(v[k], v[(k + 1) % n])).sum::<f64>()).abs()
}
