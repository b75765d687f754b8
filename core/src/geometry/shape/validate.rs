//! Validation of the shapes: each shape on its own (pointers relative to the solid) and the
//! error helpers.

#[allow(unused_imports)]
use super::*;

pub(super) fn validate_polygon(p: &Polygon, e: &mut Vec<SceneError>) {
    let v = &p.vertices;
    let n = v.len();
    if n < 3 {
        e.push(error(
            "/vertices",
            format!("a polygon needs at least 3 vertices (got {n})"),
            v,
        ));
        return;
    }
    let mut finite = true;
    for (k, q) in v.iter().enumerate() {
        if !(q[0].is_finite() && q[1].is_finite()) {
            finite = false;
            e.push(error(
                format!("/vertices/{k}"),
                "coordinates must be finite numbers",
                q,
            ));
        }
    }
    if !finite {
        return;
    }
    let mut degenerate = false;
    for k in 0..n {
        let next = (k + 1) % n;
        if v[k] == v[next] {
            degenerate = true;
            e.push(error(
                format!("/vertices/{next}"),
                format!("vertex {next} repeats vertex {k}: a zero-length edge"),
                v[next],
            ));
        }
    }
    if degenerate {
        return;
    }
    // zero area: every vertex on one line (the fan of triangles from vertex 0 has no area)
    let b = Shape::Polygon(p.clone()).bounds();
    let scale = (b.x1 - b.x0).max(b.y1 - b.y0);
    let fan: f64 = (1..n - 1)
        .map(|k| cross(sub(v[k], v[0]), sub(v[k + 1], v[0])).abs())
        .sum();
    if fan <= 1e-12 * scale * scale {
        e.push(error(
            "/vertices",
            "the polygon has zero area (its vertices are collinear)",
            v,
        ));
        return;
    }
    // O(n^2) test of every pair of edges: non-adjacent edges must not touch, adjacent edges
    // must not fold back onto each other.
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (v[i], v[(i + 1) % n]);
            let (c, d) = (v[j], v[(j + 1) % n]);
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let bad = if adjacent {
                // shared vertex s; the others must not lie on a common ray from s
                let (s, x, y) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (ex, ey) = (sub(x, s), sub(y, s));
                cross(ex, ey) == 0.0 && dot(ex, ey) > 0.0
            } else {
                segments_touch(a, b, c, d)
            };
            if bad {
                e.push(error(
                    format!("/vertices/{i}"),
                    format!(
                        "the polygon intersects itself: edge {i} (vertices {i}-{}) meets edge \
                         {j} (vertices {j}-{})",
                        (i + 1) % n,
                        (j + 1) % n
                    ),
                    serde_json::json!([[i, (i + 1) % n], [j, (j + 1) % n]]),
                ));
            }
        }
    }
}

/// True when the closed segments `[a, b]` and `[c, d]` share a point.
pub(super) fn segments_touch(a: Point, b: Point, c: Point, d: Point) -> bool {
    let o = |p: Point, q: Point, r: Point| cross(sub(q, p), sub(r, p));
    let on = |p: Point, q: Point, r: Point| {
        r[0] >= p[0].min(q[0])
            && r[0] <= p[0].max(q[0])
            && r[1] >= p[1].min(q[1])
            && r[1] <= p[1].max(q[1])
    };
    let (d1, d2, d3, d4) = (o(c, d, a), o(c, d, b), o(a, b, c), o(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && on(c, d, a))
        || (d2 == 0.0 && on(c, d, b))
        || (d3 == 0.0 && on(a, b, c))
        || (d4 == 0.0 && on(a, b, d))
}

pub(super) fn error(
    pointer: impl Into<String>,
    message: impl Into<String>,
    value: impl Serialize,
) -> SceneError {
    SceneError {
        pointer: pointer.into(),
        message: message.into(),
        value: serde_json::to_value(value).unwrap_or(Value::Null),
    }
}

/// The errors with `prefix` (e.g. `/solids/2`) put in front of their pointers.
pub fn prefixed(prefix: &str, errors: Vec<SceneError>) -> Vec<SceneError> {
    errors
        .into_iter()
        .map(|mut e| {
            e.pointer = format!("{prefix}{}", e.pointer);
            e
        })
        .collect()
}
