//! The 4-node flat limit in closed form (the P2G `rbf_mq` hot path): no dense algebra, checked
//! against the general expansion ([`super::expansion`]).

use super::FlatLimitError;

/// The flat limit (eps -> 0) of the MQ interpolant on 4 nodes in closed form: the interpolant
/// from `span{1, x, y, q}` with
///
/// `q(x) = sum_j w_j (|x_j|^2 |x|^2 + (x . x_j)^2)`, `w` the null vector of `[1, x_j, y_j]^T`
/// (`sum w_j = sum w_j x_j = 0`).
///
/// Derivation: with `phi = a0 + a1 eps r^2 + a2 eps^2 r^4 + ...` the coefficients behave as
/// `lambda = c w / eps^2 + O(1 / eps)`; the bounded part of the interpolant is a linear
/// polynomial plus `c [(2 a2 - a1^2 / a0) (w . |x_j|^2) |x|^2 + 4 a2 sum_j w_j (x . x_j)^2]`,
/// and for MQ (`a0, a1, a2 = 1, 1/2, -1/8`) both coefficients are `-c / 2`. (For the Gaussian the
/// first vanishes: de Boor and Ron's least interpolant, the known flat limit of GA.) The
/// quadratic part of `q` has `sum_i w_i q(x_i) = (w . |x|^2)^2 + |sum_i w_i x_i x_i^T|_F^2 > 0`
/// for non-collinear nodes, so the limit exists and is unique for every such stencil; on the
/// unit square `q` is `8 xy` and the limit is the bilinear interpolant (`rbf_mq`'s P0). Checked
/// against the general expansion [`interpolate`] at eps = 0 on random clouds (tests). About
/// 60 flops, no allocation.
///
/// # Errors
/// `NonFiniteInput`, `CoincidentNodes`, `CollinearNodes`, `NonFiniteResult`.
pub fn four_node_limit(
    nodes: &[[f64; 2]; 4],
    values: &[f64; 4],
    x: [f64; 2],
) -> Result<f64, FlatLimitError> {
    let finite = nodes.iter().all(|p| p[0].is_finite() && p[1].is_finite())
        && values.iter().all(|v| v.is_finite())
        && x[0].is_finite()
        && x[1].is_finite();
    if !finite {
        return Err(FlatLimitError::NonFiniteInput);
    }
    // coordinates relative to x, scaled to a unit largest node distance
    let mut rmax2: f64 = 0.0;
    let mut rmin2 = f64::INFINITY;
    for i in 0..4 {
        for j in i + 1..4 {
            let d = (nodes[i][0] - nodes[j][0]).powi(2) + (nodes[i][1] - nodes[j][1]).powi(2);
            rmax2 = rmax2.max(d);
            rmin2 = rmin2.min(d);
        }
    }
    if rmax2 == 0.0 || rmin2 < 1e-20 * rmax2 || !rmax2.is_finite() {
        return Err(FlatLimitError::CoincidentNodes);
    }
    let inv = 1.0 / rmax2.sqrt();
    let p = nodes.map(|n| [(n[0] - x[0]) * inv, (n[1] - x[1]) * inv]);
    // w_i = (-1)^i det(rows [1, x_k, y_k], k != i): twice the signed triangle areas
    let tri = |a: usize, b: usize, c: usize| -> f64 {
        (p[b][0] - p[a][0]) * (p[c][1] - p[a][1]) - (p[c][0] - p[a][0]) * (p[b][1] - p[a][1])
    };
    let w = [tri(1, 2, 3), -tri(0, 2, 3), tri(0, 1, 3), -tri(0, 1, 2)];
    let wmax = w.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // the largest triangle of 4 points within unit distance has area <= 0.43; demand a
    // non-degenerate one (relative area 1e-10)
    if wmax < 1e-10 {
        return Err(FlatLimitError::CollinearNodes);
    }
    let r2 = p.map(|n| n[0] * n[0] + n[1] * n[1]);
    let w2: f64 = (0..4).map(|j| w[j] * r2[j]).sum();
    let q = |y: [f64; 2]| -> f64 {
        let ry = y[0] * y[0] + y[1] * y[1];
        w2 * ry
            + (0..4)
                .map(|j| {
                    let d = y[0] * p[j][0] + y[1] * p[j][1];
                    w[j] * d * d
                })
                .sum::<f64>()
    };
    let qn = p.map(q);
    let wq: f64 = (0..4).map(|i| w[i] * qn[i]).sum();
    let wf: f64 = (0..4).map(|i| w[i] * values[i]).sum();
    let c3 = wf / wq;
    // the residual f - c3 q is linear on the nodes; fit it on the largest triangle (the nodes
    // other than argmax |w_i|) and evaluate at x (the origin, where q = 0)
    let drop = (0..4).fold(0, |b, i| if w[i].abs() > w[b].abs() { i } else { b });
    let k: Vec<usize> = (0..4).filter(|&i| i != drop).collect();
    let (a, b, c) = (k[0], k[1], k[2]);
    let g = |i: usize| values[i] - c3 * qn[i];
    // barycentric weights of the origin in triangle (a, b, c)
    let area = tri(a, b, c);
    let o = [0.0, 0.0];
    let sub = |u: [f64; 2], v: [f64; 2], z: [f64; 2]| -> f64 {
        (v[0] - u[0]) * (z[1] - u[1]) - (z[0] - u[0]) * (v[1] - u[1])
    };
    let la = sub(o, p[b], p[c]) / area;
    let lb = sub(p[a], o, p[c]) / area;
    let lc = sub(p[a], p[b], o) / area;
    let value = la * g(a) + lb * g(b) + lc * g(c);
    if value.is_finite() {
        Ok(value)
    } else {
        Err(FlatLimitError::NonFiniteResult)
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::super::super::rbf_mq;
    use super::super::super::test_rng::Rng;
    use super::super::{FlatLimitParams, SQUARE, interpolate};
    use super::*;

    /// The closed-form 4-node limit against the general Laurent expansion at eps = 0, on
    /// random clouds (one node per quadrant, as P2G picks them) and on the unit square.
    #[test]
    fn four_node_closed_form_matches_the_expansion() {
        let p = FlatLimitParams {
            terms: 0,
            ..FlatLimitParams::default()
        };
        let f = [0.3, -1.2, 0.7, 2.0];
        for x in [[0.37, -0.61], [-0.75, 0.25], [0.0, 0.0]] {
            let c = four_node_limit(&SQUARE, &f, x).unwrap();
            let b = rbf_mq::cell_series(f, x[0], x[1])[0];
            assert!((c - b).abs() < 1e-14, "square {x:?}: {c} vs bilinear {b}");
        }
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut n, mut worst) = (0, 0.0f64);
        for _ in 0..20_000 {
            let q = |sx: f64, sy: f64, r: &mut Rng| [sx * r.next(), sy * r.next()];
            let nodes = [
                q(-1.0, -1.0, &mut rng),
                q(1.0, -1.0, &mut rng),
                q(1.0, 1.0, &mut rng),
                q(-1.0, 1.0, &mut rng),
            ];
            let vals = [rng.next(), rng.next() - 0.5, 2.0 * rng.next(), -rng.next()];
            let (Ok(c), Ok(e)) = (
                four_node_limit(&nodes, &vals, [0.0, 0.0]),
                interpolate(&nodes, &vals, [0.0, 0.0], 0.0, &p),
            ) else {
                continue;
            };
            let scale = vals.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let d = (c - e.value).abs() / scale;
            worst = worst.max(d);
            n += 1;
        }
        println!("closed form vs expansion: {n} stencils, worst relative difference {worst:.2e}");
        assert!(n > 15_000, "{n}");
        assert!(worst < 1e-8, "worst {worst}");
        // exact on linear data, translation invariant, and degenerate sets are refused
        let nodes = [[-0.3, -0.8], [0.9, -0.2], [0.4, 0.7], [-0.6, 0.5]];
        let lin = nodes.map(|n| 1.5 - 2.0 * n[0] + 0.25 * n[1]);
        let v = four_node_limit(&nodes, &lin, [0.1, -0.05]).unwrap();
        assert!((v - (1.5 - 0.2 - 0.0125)).abs() < 1e-13, "{v}");
        let shifted = nodes.map(|n| [n[0] + 1e3, n[1] - 7.0]);
        let (a, b) = (
            four_node_limit(&nodes, &f, [0.1, 0.2]).unwrap(),
            four_node_limit(&shifted, &f, [1e3 + 0.1, -6.8]).unwrap(),
        );
        assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        let line = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0]];
        assert_eq!(
            four_node_limit(&line, &f, [0.5, 0.5]),
            Err(FlatLimitError::CollinearNodes)
        );
        let twin = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            four_node_limit(&twin, &f, [0.5, 0.5]),
            Err(FlatLimitError::CoincidentNodes)
        );
    }
}
