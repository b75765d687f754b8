//! The cut segments of the exact rule: circle chords between the edge crossings, polygon
//! edges clipped to the cells.

#[allow(unused_imports)]
use super::*;

/// The surface of one shape cut into per-cell straight pieces (see [`FractionRule::Exact`]).
pub(super) fn shape_surface(s: &Shape, grid: &UniformGrid) -> Vec<CutSegment> {
    let (i0, i1, j0, j1) = grid.cells_overlapping(&s.bounds());
    let mut out = Vec::new();
    match s {
        Shape::Circle(c) => {
            for j in j0..j1 {
                for i in i0..i1 {
                    circle_in_cell(c, grid.cell(i, j), (i, j), &mut out);
                }
            }
        }
        Shape::Rectangle(r) => polygon_surface(&r.to_polygon(), grid, &mut out),
        Shape::Polygon(p) => polygon_surface(p, grid, &mut out),
    }
    out
}

/// Chords of the circle's arcs inside `cell` (closed box), each arc split into pieces of at
/// most pi/4; the outward normal of a chord is the radial direction at its mid-angle.
pub(super) fn circle_in_cell(
    c: &Circle,
    cell: Aabb,
    ij: (usize, usize),
    out: &mut Vec<CutSegment>,
) {
    let (cx, cy, r) = (c.centre[0], c.centre[1], c.radius);
    let mut angles: Vec<f64> = Vec::new();
    for x in [cell.x0, cell.x1] {
        if (x - cx).abs() <= r {
            let h = half_chord(r, x - cx);
            for y in [cy - h, cy + h] {
                if y >= cell.y0 && y <= cell.y1 {
                    angles.push((y - cy).atan2(x - cx));
                }
            }
        }
    }
    for y in [cell.y0, cell.y1] {
        if (y - cy).abs() <= r {
            let h = half_chord(r, y - cy);
            for x in [cx - h, cx + h] {
                if x >= cell.x0 && x <= cell.x1 {
                    angles.push((y - cy).atan2(x - cx));
                }
            }
        }
    }
    let point = |t: f64| [cx + r * t.cos(), cy + r * t.sin()];
    // Is the arc through angle t inside the cell? An arc between two consecutive crossings
    // does not cross the cell boundary; one whose midpoint rounds onto an edge (a near-tangent
    // edge: the arc bulges past it by less than the round-off) lies on the side its radial
    // direction points to, so exactly one of the two cells takes it.
    let inside = |t: f64| {
        let (p, n) = (point(t), [t.cos(), t.sin()]);
        let above = |v: f64, lo: f64, dir: f64| v > lo || (v == lo && dir > 0.0);
        let below = |v: f64, hi: f64, dir: f64| v < hi || (v == hi && dir < 0.0);
        above(p[0], cell.x0, n[0])
            && below(p[0], cell.x1, n[0])
            && above(p[1], cell.y0, n[1])
            && below(p[1], cell.y1, n[1])
    };
    let mut arcs: Vec<(f64, f64)> = Vec::new();
    if angles.is_empty() {
        if inside(0.0) {
            arcs.push((0.0, 2.0 * PI)); // the whole circle lies in this cell
        }
    } else {
        angles.sort_by(f64::total_cmp);
        angles.dedup();
        let n = angles.len();
        for k in 0..n {
            let t0 = angles[k];
            let t1 = if k + 1 < n {
                angles[k + 1]
            } else {
                angles[0] + 2.0 * PI
            };
            if t1 > t0 && inside(0.5 * (t0 + t1)) {
                arcs.push((t0, t1));
            }
        }
    }
    for (t0, t1) in arcs {
        let pieces = ((t1 - t0) / (0.25 * PI)).ceil().max(1.0) as usize;
        for p in 0..pieces {
            let ta = t0 + (t1 - t0) * p as f64 / pieces as f64;
            let tb = t0 + (t1 - t0) * (p + 1) as f64 / pieces as f64;
            let tm = 0.5 * (ta + tb);
            // clockwise along the circle: the fluid (outside) lies to the left
            out.push(CutSegment::new(
                ij,
                point(tb),
                point(ta),
                [tm.cos(), tm.sin()],
            ));
        }
    }
}

/// Polygon edges clipped to each cell they cross (Liang-Barsky). An edge lying on a grid line
/// belongs to the cells on its fluid side only.
pub(super) fn polygon_surface(p: &Polygon, grid: &UniformGrid, out: &mut Vec<CutSegment>) {
    let ccw = p.signed_area2() >= 0.0;
    for (a, b) in p.edges() {
        let n = p.edge_normal(a, b);
        // fluid on the left of a -> b
        let (a, b) = if ccw { (b, a) } else { (a, b) };
        let bb = Aabb {
            x0: a[0].min(b[0]),
            y0: a[1].min(b[1]),
            x1: a[0].max(b[0]),
            y1: a[1].max(b[1]),
        };
        if let Some(axis) = on_grid_line(a, b, grid) {
            aligned_edge(a, b, n, axis, grid, out);
            continue;
        }
        let (i0, i1, j0, j1) = grid.cells_overlapping(&bb);
        for j in j0..j1 {
            for i in i0..i1 {
                if let Some((t0, t1)) = clip_segment(a, b, &grid.cell(i, j)) {
                    out.push(CutSegment::new((i, j), lerp(a, b, t0), lerp(a, b, t1), n));
                }
            }
        }
    }
}

/// The axis (0: a line x = const, 1: y = const) when the edge lies on a grid line (to 1e-9 of
/// a cell).
pub(super) fn on_grid_line(a: Point, b: Point, grid: &UniformGrid) -> Option<usize> {
    let near = |v: f64, o: f64, h: f64| {
        let s = (v - o) / h;
        (s - s.round()).abs() < 1e-9
    };
    if a[0] == b[0] && near(a[0], grid.origin[0], grid.dx) {
        Some(0)
    } else if a[1] == b[1] && near(a[1], grid.origin[1], grid.dy) {
        Some(1)
    } else {
        None
    }
}

/// An edge on a grid line belongs to the cells on its fluid side (the side `n` points to).
pub(super) fn aligned_edge(
    a: Point,
    b: Point,
    n: Point,
    axis: usize,
    grid: &UniformGrid,
    out: &mut Vec<CutSegment>,
) {
    let (o, h, count) = if axis == 0 {
        (grid.origin[0], grid.dx, grid.nx)
    } else {
        (grid.origin[1], grid.dy, grid.ny)
    };
    let line = ((a[axis] - o) / h).round() as i64;
    let k = if n[axis] > 0.0 { line } else { line - 1 };
    if k < 0 || k >= count as i64 {
        return; // on the domain boundary, facing out of it
    }
    let k = k as usize;
    let other = 1 - axis;
    let (lo, hi) = (a[other].min(b[other]), a[other].max(b[other]));
    let (o2, h2, n2) = if other == 0 {
        (grid.origin[0], grid.dx, grid.nx)
    } else {
        (grid.origin[1], grid.dy, grid.ny)
    };
    let first = (((lo - o2) / h2).floor().max(0.0) as usize).min(n2);
    let last = ((((hi - o2) / h2).ceil()).max(0.0) as usize).min(n2);
    let span = b[other] - a[other];
    for m in first..last {
        let (c0, c1) = (o2 + m as f64 * h2, o2 + (m + 1) as f64 * h2);
        let (s0, s1) = (lo.max(c0), hi.min(c1));
        if s1 <= s0 {
            continue;
        }
        // keep the direction of a -> b
        let (t0, t1) = if span > 0.0 {
            ((s0 - a[other]) / span, (s1 - a[other]) / span)
        } else {
            ((s1 - a[other]) / span, (s0 - a[other]) / span)
        };
        let cell = if axis == 0 { (k, m) } else { (m, k) };
        out.push(CutSegment::new(cell, lerp(a, b, t0), lerp(a, b, t1), n));
    }
}

/// Liang-Barsky: the parameter range of `a + t (b - a)` inside the closed box, if of positive
/// length.
pub(super) fn clip_segment(a: Point, b: Point, bx: &Aabb) -> Option<(f64, f64)> {
    let d = [b[0] - a[0], b[1] - a[1]];
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (pk, qk) in [
        (-d[0], a[0] - bx.x0),
        (d[0], bx.x1 - a[0]),
        (-d[1], a[1] - bx.y0),
        (d[1], bx.y1 - a[1]),
    ] {
        if pk == 0.0 {
            if qk < 0.0 {
                return None;
            }
        } else {
            let t = qk / pk;
            if pk < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t1 > t0).then_some((t0, t1))
}
