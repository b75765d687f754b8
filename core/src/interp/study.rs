//! The seed's interpolation study as a pure function (issue 3 item 6,
//! docs/derivations/rbf-flat-limit.md §5).
//!
//! Nodes: `n x n` on `[0, 1]^2`, `h = 1/(n-1)`, data `f + offset`. Evaluation points: in every
//! cell the 4 x 4 points at local `+-0.25, +-0.75`. `l2` = root mean square error over all
//! evaluation points; `order = ln(l2_prev / l2) / ln(h_prev / h)` between successive entries
//! of `ns` (None for the first, or when either error is at rounding level, `< 1e-13`).
//!
//! Schemes and edge rules:
//! * `bilinear`: `rbf_mq::bilinear`.
//! * `rbf_optimum`: the seed scheme (D §6.1). Test node = the cell corner nearest to the
//!   point among the corners that are *interior* grid nodes (`1 <= i, j <= n-2`), so the ring
//!   never leaves the domain (ties: upper/right first). eps = [`shape::predict_eps`] (fallback
//!   to bilinear: no real root, `|eps| > 0.01`, or no interior corner when `n < 3`).
//! * `rbf_exact`: eps = smaller root of `s(eps) = f_exact` at the point ([`shape::exact_eps`]),
//!   limited only by the series radius 1/8; fallback = no real root.
//! * `rbf_bubble`: D §6.2 (C) with the same test node and ring as `rbf_optimum`.
//! * `aniso_bubble`: D §6.2 (D); undivided second differences averaged over the 4 cell
//!   corners, central at interior nodes and second-order one-sided (`2f0 - 5f1 + 4f2 - f3`,
//!   [`bubble::boundary_second_difference`]) at boundary nodes (this choice reproduces the
//!   (D) column of D §5.3 to all printed digits; averaging only the interior corners
//!   gives 2x larger errors at n = 9).
//! * `bicubic`: tensor cubic Lagrange on the 4x4 stencil, shifted one-sided at the edges
//!   ([`bicubic::stencil_start`]); bilinear fallback when `n < 4`.
//!
//! `fallback_fraction` = fraction of evaluation points that used a fallback.
//!
//! Agreement with D §5 (tested in `reproduces_report_section_5`): bilinear, seed
//! scheme (f, f1), bicubic, rbf_bubble and aniso_bubble match §5.1 / §5.3 to the printed
//! digits (3 entries off by 0.51-0.54 units of the last digit: rounding). For f3 the seed
//! scheme depends on the fallback rule: with the recipe's `|eps| > 0.01` fallback (default)
//! it is bilinear at n = 9 (100 % fallback); without a limit (`validity = inf`) it gives
//! §5.3's column 2.74e-3 / 2.87e-5 / 4.71e-6. Not reproduced (the prototype analysis's numbers,
//! which D §5 omits): its f3 seed column (2.53e-3, 66 % fallback), its `f - 0.98` row (8.06e-4 / 22
//! %; here 6.77e-4 / 38 % without limit, 2.85e-4 / 92 % with it), and its eps-discrepancy medians
//! for n >= 17 (f: 4.1 / 5.0 / 5.4 % here vs 3.9 / 3.4 / 3.2 %); n = 9 matches (4.4 %, 0.4 %).
//! `rbf_exact` is exact by construction where a root exists.
//!
//! Reproduced table (this implementation, `interp_study(_, &[9, 17, 33, 65], 0.0)`):
//!
//! ```text
//! fn  n   scheme        l2         order fallback_fraction
//! f   9   bilinear      2.916e-4   -     0.000
//! f   9   rbf_optimum   2.273e-5   -     0.000
//! f   9   rbf_exact     0.000e0    -     0.000
//! f   9   rbf_bubble    2.315e-5   -     0.000
//! f   9   aniso_bubble  1.601e-6   -     0.000
//! f   9   bicubic       5.881e-7   -     0.000
//! f   17  bilinear      7.291e-5   2.00  0.000
//! f   17  rbf_optimum   5.585e-6   2.03  0.000
//! f   17  rbf_exact     0.000e0    -     0.000
//! f   17  rbf_bubble    5.613e-6   2.04  0.000
//! f   17  aniso_bubble  1.896e-7   3.08  0.000
//! f   17  bicubic       3.555e-8   4.05  0.000
//! f   33  bilinear      1.823e-5   2.00  0.000
//! f   33  rbf_optimum   1.391e-6   2.01  0.000
//! f   33  rbf_exact     0.000e0    -     0.000
//! f   33  rbf_bubble    1.393e-6   2.01  0.000
//! f   33  aniso_bubble  2.336e-8   3.02  0.000
//! f   33  bicubic       2.209e-9   4.01  0.000
//! f   65  bilinear      4.557e-6   2.00  0.000
//! f   65  rbf_optimum   3.475e-7   2.00  0.000
//! f   65  rbf_exact     0.000e0    -     0.000
//! f   65  rbf_bubble    3.476e-7   2.00  0.000
//! f   65  aniso_bubble  2.910e-9   3.01  0.000
//! f   65  bicubic       1.380e-10  4.00  0.000
//! f1  9   bilinear      1.091e-4   -     0.000
//! f1  9   rbf_optimum   6.011e-7   -     0.000
//! f1  9   rbf_exact     0.000e0    -     0.000
//! f1  9   rbf_bubble    3.618e-7   -     0.000
//! f1  9   aniso_bubble  8.739e-8   -     0.000
//! f1  9   bicubic       3.302e-8   -     0.000
//! f1  17  bilinear      2.728e-5   2.00  0.000
//! f1  17  rbf_optimum   8.374e-8   2.84  0.000
//! f1  17  rbf_exact     0.000e0    -     0.000
//! f1  17  rbf_bubble    6.327e-8   2.52  0.000
//! f1  17  aniso_bubble  1.033e-8   3.08  0.000
//! f1  17  bicubic       2.082e-9   3.99  0.000
//! f1  33  bilinear      6.820e-6   2.00  0.000
//! f1  33  rbf_optimum   1.532e-8   2.45  0.000
//! f1  33  rbf_exact     0.000e0    -     0.000
//! f1  33  rbf_bubble    1.376e-8   2.20  0.000
//! f1  33  aniso_bubble  1.270e-9   3.02  0.000
//! f1  33  bicubic       1.337e-10  3.96  0.000
//! f1  65  bilinear      1.705e-6   2.00  0.000
//! f1  65  rbf_optimum   3.412e-9   2.17  0.000
//! f1  65  rbf_exact     0.000e0    -     0.000
//! f1  65  rbf_bubble    3.308e-9   2.06  0.000
//! f1  65  aniso_bubble  1.580e-10  3.01  0.000
//! f1  65  bicubic       8.506e-12  3.97  0.000
//! f3  9   bilinear      3.487e-3   -     0.000
//! f3  9   rbf_optimum   3.487e-3   -     1.000
//! f3  9   rbf_exact     8.499e-4   -     0.184
//! f3  9   rbf_bubble    3.095e-4   -     0.000
//! f3  9   aniso_bubble  4.517e-5   -     0.000
//! f3  9   bicubic       5.546e-17  -     0.000
//! f3  17  bilinear      8.721e-4   2.00  0.000
//! f3  17  rbf_optimum   3.358e-4   3.38  0.308
//! f3  17  rbf_exact     7.700e-5   3.46  0.047
//! f3  17  rbf_bubble    6.488e-5   2.25  0.000
//! f3  17  aniso_bubble  5.647e-6   3.00  0.000
//! f3  17  bicubic       3.836e-17  -     0.000
//! f3  33  bilinear      2.180e-4   2.00  0.000
//! f3  33  rbf_optimum   3.399e-5   3.30  0.075
//! f3  33  rbf_exact     7.992e-6   3.27  0.012
//! f3  33  rbf_bubble    1.540e-5   2.07  0.000
//! f3  33  aniso_bubble  7.058e-7   3.00  0.000
//! f3  33  bicubic       3.804e-17  -     0.000
//! f3  65  bilinear      5.451e-5   2.00  0.000
//! f3  65  rbf_optimum   5.013e-6   2.76  0.020
//! f3  65  rbf_exact     9.498e-7   3.07  0.003
//! f3  65  rbf_bubble    3.800e-6   2.02  0.000
//! f3  65  aniso_bubble  8.823e-8   3.00  0.000
//! f3  65  bicubic       3.767e-17  -     0.000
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
    fn new(func: &dyn Fn(f64, f64) -> f64, n: usize, offset: f64) -> Self {
        let h = 1.0 / (n as f64 - 1.0);
        let mut g = vec![0.0; n * n];
        for j in 0..n {
            for i in 0..n {
                g[j * n + i] = func(i as f64 * h, j as f64 * h) + offset;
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

    /// Undivided second difference at node `(i, j)` along x (`dir = 0`) or y (`dir = 1`):
    /// central at interior nodes, the second-order one-sided `2f0 - 5f1 + 4f2 - f3` at the
    /// boundary (`n >= 4`), the middle node's central difference for `n = 3`, 0 for `n = 2`.
    fn second_difference(&self, i: usize, j: usize, dir: usize) -> f64 {
        let n = self.n;
        let c = if dir == 0 { i } else { j };
        let at = |k: usize| {
            if dir == 0 {
                self.at(k, j)
            } else {
                self.at(i, k)
            }
        };
        if self.interior(c) {
            at(c + 1) - 2.0 * at(c) + at(c - 1)
        } else if n >= 4 {
            if c == 0 {
                bubble::boundary_second_difference([at(0), at(1), at(2), at(3)])
            } else {
                bubble::boundary_second_difference([at(n - 1), at(n - 2), at(n - 3), at(n - 4)])
            }
        } else if n == 3 {
            at(2) - 2.0 * at(1) + at(0)
        } else {
            0.0
        }
    }

    /// Undivided second differences `(d2x, d2y)` averaged over the 4 corners of cell (i, j).
    fn second_differences(&self, i: usize, j: usize) -> (f64, f64) {
        let (mut sx, mut sy) = (0.0, 0.0);
        for (a, b) in [(0, 0), (1, 0), (1, 1), (0, 1)] {
            sx += self.second_difference(i + a, j + b, 0);
            sy += self.second_difference(i + a, j + b, 1);
        }
        (0.25 * sx, 0.25 * sy)
    }
}

/// Per-scheme accumulators: sum of squared errors and fallback count.
#[derive(Default, Clone, Copy)]
struct Acc {
    se: f64,
    fallbacks: usize,
}

/// Parameters of [`interp_study_with`].
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct StudyParams {
    /// eps prediction rules of `rbf_optimum`. Default: [`EpsParams::default`] (D §6.1:
    /// fallback for `|eps| > 0.01`). D §5.3's f3 seed column uses no validity limit
    /// (`validity = f64::INFINITY`), which only changes f3.
    pub eps: EpsParams,
}

/// Runs all [`SCHEMES`] on `function + offset` for each `n` in `ns` (`n >= 2`; smaller
/// values are skipped), with [`StudyParams::default`]. Rows are grouped by `n`, schemes in
/// [`SCHEMES`] order.
pub fn interp_study(function: StudyFunction, ns: &[usize], offset: f64) -> Vec<StudyRow> {
    interp_study_with(function, ns, offset, &StudyParams::default())
}

/// [`interp_study`] with explicit parameters.
pub fn interp_study_with(
    function: StudyFunction,
    ns: &[usize],
    offset: f64,
    study: &StudyParams,
) -> Vec<StudyRow> {
    run(&|x, y| function.eval(x, y), ns, offset, study)
}

/// The study loop for any function (tests use constants and linear fields).
fn run(
    function: &dyn Fn(f64, f64) -> f64,
    ns: &[usize],
    offset: f64,
    study: &StudyParams,
) -> Vec<StudyRow> {
    let params = study.eps;
    let exact_params = EpsParams {
        validity: shape::SERIES_RADIUS,
        ..params
    };
    let mut rows = Vec::new();
    let mut prev: Option<(f64, [f64; 6])> = None;
    for &n in ns.iter().filter(|&&n| n >= 2) {
        let grid = Grid::new(function, n, offset);
        // per-node predicted eps (depends on node data only)
        let mut node_eps =
            vec![EpsChoice::Fallback(shape::FallbackReason::RingOutsideDomain); n * n];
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
                        let exact = function(x, y) + offset;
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

/// Median over evaluation points of `|eps_pred / eps_exact - 1|` (D §5.1),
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
    let grid = Grid::new(&|x, y| function.eval(x, y), n, offset);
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
                    if let (EpsChoice::Predicted(p), EpsChoice::Predicted(e)) = (pred, ex)
                        && e != 0.0
                    {
                        d.push((p / e - 1.0).abs());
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

    fn l2(rows: &[StudyRow], n: usize, scheme: &str) -> f64 {
        rows.iter()
            .find(|r| r.n == n && r.scheme == scheme)
            .map_or(f64::NAN, |r| r.l2)
    }

    /// `value` agrees with `printed` (with `digits` significant digits) to within one unit of
    /// the last printed digit; prints the entries that do not round to the printed value.
    fn agrees(value: f64, printed: f64, digits: i32) -> bool {
        let ulp = 10f64.powi(printed.abs().log10().floor() as i32 - digits + 1);
        let d = (value - printed).abs() / ulp;
        if d > 0.5 + 1e-9 {
            eprintln!("not rounding to printed: {value:.4e} vs {printed:.2e} ({d:.2} units)");
        }
        d <= 1.0 + 1e-9
    }

    const NS: [usize; 4] = [9, 17, 33, 65];

    /// D §5.1 / §5.3, to all printed digits.
    #[test]
    fn reproduces_report_section_5() {
        use StudyFunction::{F, F1, F3};
        let tables: [(StudyFunction, &str, [f64; 4]); 13] = [
            (F, "bilinear", [2.92e-4, 7.29e-5, 1.82e-5, 4.56e-6]),
            (F1, "bilinear", [1.09e-4, 2.73e-5, 6.82e-6, 1.71e-6]),
            (F3, "bilinear", [3.49e-3, 8.72e-4, 2.18e-4, 5.45e-5]),
            (F, "rbf_optimum", [2.27e-5, 5.59e-6, 1.39e-6, 3.48e-7]),
            (F1, "rbf_optimum", [6.01e-7, 8.37e-8, 1.53e-8, 3.41e-9]),
            (F, "bicubic", [5.88e-7, 3.56e-8, 2.21e-9, 1.38e-10]),
            (F1, "bicubic", [3.30e-8, 2.08e-9, 1.34e-10, 8.51e-12]),
            (F, "rbf_bubble", [2.32e-5, f64::NAN, 1.39e-6, 3.48e-7]),
            (F1, "rbf_bubble", [3.62e-7, f64::NAN, 1.38e-8, 3.31e-9]),
            (F3, "rbf_bubble", [3.10e-4, f64::NAN, 1.54e-5, 3.80e-6]),
            (F, "aniso_bubble", [1.60e-6, f64::NAN, 2.34e-8, 2.91e-9]),
            (F1, "aniso_bubble", [8.74e-8, f64::NAN, 1.27e-9, 1.58e-10]),
            (F3, "aniso_bubble", [4.52e-5, f64::NAN, 7.06e-7, 8.82e-8]),
        ];
        for (func, scheme, want) in tables {
            let rows = interp_study(func, &NS, 0.0);
            for (n, w) in NS.iter().zip(want) {
                if w.is_finite() {
                    let v = l2(&rows, *n, scheme);
                    assert!(
                        agrees(v, w, 3),
                        "{} {scheme} n={n}: {v:.4e} vs {w:.2e}",
                        func.name()
                    );
                }
            }
        }
        // f3: the seed-RBF column of D §5.3 uses no validity limit (fallback = no root)
        let no_limit = StudyParams {
            eps: EpsParams {
                validity: f64::INFINITY,
                ..EpsParams::default()
            },
        };
        let rows = interp_study_with(F3, &NS, 0.0, &no_limit);
        for (n, w) in [(9, 2.74e-3), (33, 2.87e-5), (65, 4.71e-6)] {
            let v = l2(&rows, n, "rbf_optimum");
            assert!(agrees(v, w, 3), "f3 n={n}: {v:.4e}");
        }
        // bicubic is exact on the cubic f3; rbf_exact is exact wherever it has a root
        let rows = interp_study(F3, &NS, 0.0);
        assert!(
            rows.iter()
                .filter(|r| r.scheme == "bicubic")
                .all(|r| r.l2 < 1e-15)
        );
        let rows = interp_study(F, &NS, 0.0);
        assert!(
            rows.iter()
                .filter(|r| r.scheme == "rbf_exact")
                .all(|r| r.l2 < 1e-14)
        );
        // observed orders: 2 (bilinear, seed, bubble), 3 (aniso), 4 (bicubic) at n = 65
        let order = |s: &str| {
            rows.iter()
                .find(|r| r.n == 65 && r.scheme == s)
                .and_then(|r| r.order)
        };
        for (s, o) in [
            ("bilinear", 2.0),
            ("rbf_optimum", 2.0),
            ("aniso_bubble", 3.0),
            ("bicubic", 4.0),
        ] {
            let got = order(s).unwrap_or(f64::NAN);
            assert!((got - o).abs() < 0.05, "{s}: {got}");
        }
    }

    #[test]
    fn all_schemes_reproduce_constants_and_linear_fields() {
        let p = StudyParams::default();
        let fields: [&dyn Fn(f64, f64) -> f64; 4] = [
            &|_, _| 1.0,
            &|_, _| -3.7e-4,
            &|x, y| 0.3 + 2.0 * x - 1.1 * y,
            &|x, y| -5.0 * x + 0.25 * y,
        ];
        for f in fields {
            for r in run(f, &[2, 3, 9, 17], 0.0, &p) {
                // n = 2, 3: the seed schemes fall back to bilinear, still exact
                assert!(r.l2 < 1e-14, "{} n={}: {:e}", r.scheme, r.n, r.l2);
            }
        }
    }

    /// D §5.4: the seed scheme is not invariant under f -> f + C; bubbles, bicubic and
    /// bilinear are.
    #[test]
    fn offset_invariance() {
        let base = interp_study(StudyFunction::F, &[9], 0.0);
        let shifted = interp_study(StudyFunction::F, &[9], -0.98);
        for s in ["bilinear", "rbf_bubble", "aniso_bubble", "bicubic"] {
            let (a, b) = (l2(&base, 9, s), l2(&shifted, 9, s));
            assert!((a - b).abs() < 1e-12, "{s}: {a} {b}");
        }
        let (a, b) = (l2(&base, 9, "rbf_optimum"), l2(&shifted, 9, "rbf_optimum"));
        assert!(b > 5.0 * a, "{a} {b}");
        let fb = shifted
            .iter()
            .find(|r| r.scheme == "rbf_optimum")
            .map_or(0.0, |r| r.fallback_fraction);
        assert!(fb > 0.0);
    }

    #[test]
    fn eps_discrepancy_first_point_matches_report() {
        // D §5.1: 4.4 % (f, n = 9), 0.4 % (f1, n = 9)
        let d = eps_discrepancy_median(StudyFunction::F, 9, 0.0).unwrap_or(f64::NAN);
        assert!((d - 0.044).abs() < 0.001, "{d}");
        let d = eps_discrepancy_median(StudyFunction::F1, 9, 0.0).unwrap_or(f64::NAN);
        assert!((d - 0.004).abs() < 0.0005, "{d}");
        assert_eq!(StudyFunction::parse("f3"), Some(StudyFunction::F3));
        assert_eq!(StudyFunction::parse("g"), None);
    }
}
