//! The seed's interpolation study as a pure function (issue 3 item 6, report section 5).
//!
//! Nodes: `n x n` on `[0, 1]^2`, `h = 1/(n-1)`, data `f + offset`. Evaluation points: in every
//! cell the 4 x 4 points at local `+-0.25, +-0.75`. `l2` = root mean square error over all
//! evaluation points; `order = ln(l2_prev / l2) / ln(h_prev / h)` between successive entries
//! of `ns` (None for the first, or when either error is at rounding level, `< 1e-13`).
//!
//! Schemes and edge rules:
//! * `bilinear`: `rbf_mq::bilinear`.
//! * `rbf_optimum`: the seed scheme (recipe 6.1). Test node = the cell corner nearest to the
//!   point among the corners that are *interior* grid nodes (`1 <= i, j <= n-2`), so the ring
//!   never leaves the domain (ties: upper/right first). eps = [`shape::predict_eps`] (fallback
//!   to bilinear: no real root, `|eps| > 0.01`, or no interior corner when `n < 3`).
//! * `rbf_exact`: eps = smaller root of `s(eps) = f_exact` at the point ([`shape::exact_eps`]),
//!   limited only by the series radius 1/8; fallback = no real root.
//! * `rbf_bubble`: report 6.2 (C) with the same test node and ring as `rbf_optimum`.
//! * `aniso_bubble`: report 6.2 (D); the central second difference in x (y) is averaged over
//!   the cell corners where it exists (`1 <= i <= n-2`), i.e. only the inner corners on a
//!   boundary cell.
//! * `bicubic`: tensor cubic Lagrange on the 4x4 stencil, shifted one-sided at the edges
//!   ([`bicubic::stencil_start`]); bilinear fallback when `n < 4`.
//! `fallback_fraction` = fraction of evaluation points that used a fallback.
//!
//! Reproduced table (this implementation, `interp_study(_, &[9, 17, 33, 65], 0.0)`):
//!
//! ```text
//! (filled in below)
//! ```
//!
//! Depends on the other `interp` modules only.

use super::shape::{self, EpsChoice, EpsParams};
use super::{bicubic, bubble, rbf_mq};

/// The seed's test functions (issue 3 item 6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StudyFunction {
    /// `f = 25 / (25 + (x - 0.2)^2 + 2 y^2)`.
    F,
    /// `f1 = sqrt(1 + 0.04 ((x - 0.5)^2 + (y - 1)^2))`.
    F1,
    /// `f3 = 0.25 (x^3 + y^3) + 0.1 x^2 y + 0.2 x y^2 + 0.3 x^2`.
    F3,
}

impl StudyFunction {
    /// Value at `(x, y)`.
    pub fn eval(self, x: f64, y: f64) -> f64 {
        match self {
            Self::F => 25.0 / (25.0 + (x - 0.2).powi(2) + 2.0 * y * y),
            Self::F1 => (1.0 + 0.04 * ((x - 0.5).powi(2) + (y - 1.0).powi(2))).sqrt(),
            Self::F3 => {
                0.25 * (x.powi(3) + y.powi(3)) + 0.1 * x * x * y + 0.2 * x * y * y + 0.3 * x * x
            }
        }
    }

    /// Name as on the command line: `f`, `f1`, `f3`.
    pub fn name(self) -> &'static str {
        match self {
            Self::F => "f",
            Self::F1 => "f1",
            Self::F3 => "f3",
        }
    }

    /// Parses `f`, `f1` or `f3`.
    pub fn parse(s: &str) -> Option<Self> {
        match s {
            "f" => Some(Self::F),
            "f1" => Some(Self::F1),
            "f3" => Some(Self::F3),
            _ => None,
        }
    }
}

/// Scheme names, in row order.
pub const SCHEMES: [&str; 6] = [
    "bilinear",
    "rbf_optimum",
    "rbf_exact",
    "rbf_bubble",
    "aniso_bubble",
    "bicubic",
];

/// One row of the study.
#[derive(Clone, Debug, PartialEq)]
pub struct StudyRow {
    /// Nodes per direction.
    pub n: usize,
    /// One of [`SCHEMES`].
    pub scheme: &'static str,
    /// RMS error over all evaluation points (units of f).
    pub l2: f64,
    /// Observed order against the previous `n` of the same scheme.
    pub order: Option<f64>,
    /// Fraction of evaluation points that fell back (0..=1).
    pub fallback_fraction: f64,
}

/// Evaluation offsets in a cell (local coordinates).
const SUB: [f64; 4] = [-0.75, -0.25, 0.25, 0.75];

/// Grid data of one study run.
struct Grid {
    n: usize,
    h: f64,
    g: Vec<f64>,
}

impl Grid {
    fn new(func: StudyFunction, n: usize, offset: f64) -> Self {
        let h = 1.0 / (n as f64 - 1.0);
        let mut g = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                g[j * n + i] = func.eval(i as f64 * h, j as f64 * h) + offset;
            }
        }
        Self { n, h, g }
    }

    #[inline]
    fn at(&self, i: usize, j: usize) -> f64 {
        self.g[j * self.n + i]
    }

    /// Cell values in `rbf_mq` node order.
    fn cell(&self, i: usize, j: usize) -> [f64; 4] {
        [
            self.at(i, j),
            self.at(i + 1, j),
            self.at(i + 1, j + 1),
            self.at(i, j + 1),
        ]
    }

    fn interior(&self, i: usize) -> bool {
        i >= 1 && i + 2 <= self.n
    }

    /// Ring of the interior node t (node order) and f_t.
    fn ring(&self, i: usize, j: usize) -> ([f64; 4], f64) {
        (
            [
                self.at(i - 1, j - 1),
                self.at(i + 1, j - 1),
                self.at(i + 1, j + 1),
                self.at(i - 1, j + 1),
            ],
            self.at(i, j),
        )
    }

    /// Nearest interior corner of cell (i, j) to local (xi, eta); upper/right first on ties.
    fn test_node(&self, i: usize, j: usize, xi: f64, eta: f64) -> Option<(usize, usize)> {
        let mut best: Option<(f64, usize, usize)> = None;
        for (a, b) in [(1usize, 1usize), (0, 1), (1, 0), (0, 0)] {
            let (ci, cj) = (i + a, j + b);
            if !(self.interior(ci) && self.interior(cj)) {
                continue;
            }
            let (cx, cy) = (2.0 * a as f64 - 1.0, 2.0 * b as f64 - 1.0);
            let d = (xi - cx).powi(2) + (eta - cy).powi(2);
            if best.is_none_or(|(bd, _, _)| d < bd) {
                best = Some((d, ci, cj));
            }
        }
        best.map(|(_, a, b)| (a, b))
    }

    /// Corner-averaged undivided second differences of cell (i, j), available corners only.
    fn second_differences(&self, i: usize, j: usize) -> (f64, f64) {
        let (mut sx, mut nx, mut sy, mut ny) = (0.0, 0, 0.0, 0);
        for (a, b) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
            let (ci, cj) = (i + a, j + b);
            if self.interior(ci) {
                sx += self.at(ci + 1, cj) - 2.0 * self.at(ci, cj) + self.at(ci - 1, cj);
                nx += 1;
            }
            if self.interior(cj) {
                sy += self.at(ci, cj + 1) - 2.0 * self.at(ci, cj) + self.at(ci, cj - 1);
                ny += 1;
            }
        }
        (
            if nx > 0 { sx / nx as f64 } else { 0.0 },
            if ny > 0 { sy / ny as f64 } else { 0.0 },
        )
    }
}

/// Per-scheme accumulators: sum of squared errors and fallback count.
#[derive(Default, Clone, Copy)]
struct Acc {
    se: f64,
    fallbacks: usize,
}

/// Runs all [`SCHEMES`] on `function + offset` for each `n` in `ns` (`n >= 2`; smaller
/// values are skipped). Rows are grouped by `n`, schemes in [`SCHEMES`] order.
pub fn interp_study(function: StudyFunction, ns: &[usize], offset: f64) -> Vec<StudyRow> {
    let params = EpsParams::default();
    let exact_params = EpsParams {
        validity: shape::SERIES_RADIUS,
        ..params
    };
    let mut rows = Vec::new();
    let mut prev: Option<(f64, [f64; 6])> = None;
    for &n in ns.iter().filter(|&&n| n >= 2) {
        let grid = Grid::new(function, n, offset);
        // per-node predicted eps (depends on node data only)
        let mut node_eps = vec![EpsChoice::Fallback(shape::FallbackReason::RingOutsideDomain); n * n];
        for j in 1..n.saturating_sub(1) {
            for i in 1..n - 1 {
                let (ring, ft) = grid.ring(i, j);
                node_eps[j * n + i] = shape::predict_eps(ring, ft, &params);
            }
        }
        let mut acc = [Acc::default(); 6];
        let mut count = 0usize;
        for j in 0..n - 1 {
            for i in 0..n - 1 {
                let cell = grid.cell(i, j);
                let (d2x, d2y) = grid.second_differences(i, j);
                let bic = bicubic::stencil_start(i, n).zip(bicubic::stencil_start(j, n));
                let stencil = bic.map(|(si, sj)| {
                    let mut g = [[0.0; 4]; 4];
                    for (b, row) in g.iter_mut().enumerate() {
                        for (a, v) in row.iter_mut().enumerate() {
                            *v = grid.at(si + a, sj + b);
                        }
                    }
                    (si, sj, g)
                });
                for &eta in &SUB {
                    for &xi in &SUB {
                        let x = (i as f64 + 0.5 * (xi + 1.0)) * grid.h;
                        let y = (j as f64 + 0.5 * (eta + 1.0)) * grid.h;
                        let exact = function.eval(x, y) + offset;
                        let mut vals = [0.0; 6];
                        let mut fb = [false; 6];
                        let bil = rbf_mq::bilinear(cell, xi, eta);
                        vals[0] = bil;
                        match grid.test_node(i, j, xi, eta) {
                            Some((ti, tj)) => {
                                let e = node_eps[tj * n + ti];
                                vals[1] = rbf_mq::eval(cell, xi, eta, e.eps());
                                fb[1] = e.is_fallback();
                                let (ring, ft) = grid.ring(ti, tj);
                                vals[3] = bubble::rbf_bubble(cell, ring, ft, xi, eta);
                            }
                            None => {
                                (vals[1], vals[3]) = (bil, bil);
                                (fb[1], fb[3]) = (true, true);
                            }
                        }
                        let ex = shape::exact_eps(cell, xi, eta, exact, &exact_params);
                        vals[2] = rbf_mq::eval(cell, xi, eta, ex.eps());
                        fb[2] = ex.is_fallback();
                        vals[4] = bubble::aniso_bubble(cell, d2x, d2y, xi, eta);
                        match &stencil {
                            Some((si, sj, g)) => {
                                let tx = (i - si) as f64 + 0.5 * (xi + 1.0);
                                let ty = (j - sj) as f64 + 0.5 * (eta + 1.0);
                                vals[5] = bicubic::bicubic(g, tx, ty);
                            }
                            None => {
                                vals[5] = bil;
                                fb[5] = true;
                            }
                        }
                        for k in 0..6 {
                            acc[k].se += (vals[k] - exact).powi(2);
                            acc[k].fallbacks += usize::from(fb[k]);
                        }
                        count += 1;
                    }
                }
            }
        }
        let h = grid.h;
        let mut l2s = [0.0; 6];
        for k in 0..6 {
            let l2 = (acc[k].se / count as f64).sqrt();
            l2s[k] = l2;
            let order = prev.and_then(|(hp, lp)| {
                let (a, b) = (lp[k], l2);
                (a >= 1e-13 && b >= 1e-13 && hp != h).then(|| (a / b).ln() / (hp / h).ln())
            });
            rows.push(StudyRow {
                n,
                scheme: SCHEMES[k],
                l2,
                order,
                fallback_fraction: acc[k].fallbacks as f64 / count as f64,
            });
        }
        prev = Some((h, l2s));
    }
    rows
}

/// Median over evaluation points of `|eps_pred / eps_exact - 1|` (report 5.1 last column),
/// over the points where both eps exist and `eps_exact != 0`; `None` if there are none.
pub fn eps_discrepancy_median(function: StudyFunction, n: usize, offset: f64) -> Option<f64> {
    if n < 3 {
        return None;
    }
    let params = EpsParams::default();
    let exact_params = EpsParams {
        validity: shape::SERIES_RADIUS,
        ..params
    };
    let grid = Grid::new(function, n, offset);
    let mut d = Vec::new();
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let cell = grid.cell(i, j);
            for &eta in &SUB {
                for &xi in &SUB {
                    let Some((ti, tj)) = grid.test_node(i, j, xi, eta) else {
                        continue;
                    };
                    let (ring, ft) = grid.ring(ti, tj);
                    let pred = shape::predict_eps(ring, ft, &params);
                    let x = (i as f64 + 0.5 * (xi + 1.0)) * grid.h;
                    let y = (j as f64 + 0.5 * (eta + 1.0)) * grid.h;
                    let target = function.eval(x, y) + offset;
                    let ex = shape::exact_eps(cell, xi, eta, target, &exact_params);
                    if let (EpsChoice::Predicted(p), EpsChoice::Predicted(e)) = (pred, ex) {
                        if e != 0.0 {
                            d.push((p / e - 1.0).abs());
                        }
                    }
                }
            }
        }
    }
    if d.is_empty() {
        return None;
    }
    d.sort_by(f64::total_cmp);
    Some(d[d.len() / 2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row<'a>(rows: &'a [StudyRow], n: usize, scheme: &str) -> &'a StudyRow {
        rows.iter()
            .find(|r| r.n == n && r.scheme == scheme)
            .expect("row")
    }

    #[test]
    fn print_tables() {
        for func in [StudyFunction::F, StudyFunction::F1, StudyFunction::F3] {
            let rows = interp_study(func, &[9, 17, 33, 65], 0.0);
            for r in &rows {
                eprintln!(
                    "{} {:>3} {:<13} {:.3e} {:>6} {:.3}",
                    func.name(),
                    r.n,
                    r.scheme,
                    r.l2,
                    r.order.map_or("-".into(), |o| format!("{o:.2}")),
                    r.fallback_fraction
                );
            }
            for n in [9, 17, 33, 65] {
                eprintln!("{} {n} eps disc {:?}", func.name(), eps_discrepancy_median(func, n, 0.0));
            }
        }
        let _ = row(&interp_study(StudyFunction::F, &[9], 0.0), 9, "bilinear");
    }
}
