//! The union of several solids, and the domain-level checks of a set of solids.

#[allow(unused_imports)]
use super::*;

/// Several solids: the fluid is what lies outside all of them.
///
/// `d(p) = min_k d_k(p)`: exact outside the solids and on their surfaces; inside a region
/// where two solids overlap it is the distance to the nearer surface of either, a lower bound
/// of the true depth (only the sign is used there).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Union {
    /// The solids, in scene order.
    pub shapes: Vec<Shape>,
}

impl Union {
    /// The union of `shapes`.
    pub fn new(shapes: Vec<Shape>) -> Union {
        Union { shapes }
    }

    /// Signed distance (L) and the index of the solid that attains the minimum; `None` without
    /// solids (all fluid: `+inf`).
    pub fn nearest(&self, p: Point) -> (f64, Option<usize>) {
        self.shapes
            .iter()
            .enumerate()
            .fold((f64::INFINITY, None), |best, (k, s)| {
                let d = s.distance(p);
                if d < best.0 { (d, Some(k)) } else { best }
            })
    }

    /// Signed distance `min_k d_k(p)`, L (`+inf` without solids).
    pub fn distance(&self, p: Point) -> f64 {
        self.nearest(p).0
    }

    /// Unit outward normal of the nearest solid at `p` (`[0, 0]` without solids).
    pub fn normal(&self, p: Point) -> Point {
        match self.nearest(p).1 {
            Some(k) => self.shapes[k].normal(p),
            None => [0.0, 0.0],
        }
    }

    /// The closest surface point `p - d(p) n(p)` (exact outside the solids), L.
    pub fn project(&self, p: Point) -> Point {
        let (d, k) = self.nearest(p);
        match k {
            Some(k) => {
                let n = self.shapes[k].normal(p);
                [p[0] - d * n[0], p[1] - d * n[1]]
            }
            None => p,
        }
    }

    /// Every problem of every solid, pointers `/solids/{k}/...`.
    pub fn validate(&self) -> Vec<SceneError> {
        self.shapes
            .iter()
            .enumerate()
            .flat_map(|(k, s)| prefixed(&format!("/solids/{k}"), s.validate()))
            .collect()
    }
}

/// Solids that do not lie within the closed domain box (the rule rectangles have always had),
/// pointer `/solids/{k}`. Call on shapes that passed [`Shape::validate`].
pub fn check_inside_domain(solids: &Union, domain: &Aabb) -> Vec<SceneError> {
    solids
        .shapes
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            let b = s.bounds();
            !(b.x0 >= domain.x0 && b.y0 >= domain.y0 && b.x1 <= domain.x1 && b.y1 <= domain.y1)
        })
        .map(|(k, s)| {
            error(
                format!("/solids/{k}"),
                format!(
                    "the solid must lie inside the domain [{}, {}] x [{}, {}]",
                    domain.x0, domain.x1, domain.y0, domain.y1
                ),
                s,
            )
        })
        .collect()
}

/// An error at `/solids` when no cell centre of `grid` lies in the fluid (`d >= 0`: today's
/// staircase rule, where a centre on a surface is fluid). A cell whose centre is in fluid has
/// a positive fluid fraction, so this also leaves fluid for the cut-cell method.
pub fn check_leaves_fluid(solids: &Union, grid: &UniformGrid) -> Option<SceneError> {
    if solids.shapes.is_empty() {
        return None;
    }
    let any_fluid = (0..grid.ny)
        .flat_map(|j| (0..grid.nx).map(move |i| (i, j)))
        .any(|(i, j)| solids.distance(grid.cell_centre(i, j)) >= 0.0);
    (!any_fluid).then(|| {
        error(
            "/solids",
            "the solids cover every cell: no fluid left",
            &solids.shapes,
        )
    })
}
