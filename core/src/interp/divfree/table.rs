//! The coefficient table of the divergence-free cell interpolant: the exact expansion of D §4
//! (`data/divfree4_polys.txt`, exact rationals from sympy) parsed once at first use, and the
//! monomial evaluation of its polynomials.

use std::sync::OnceLock;

/// Source text of the coefficient table (the exact expansion of D §4).
const TABLE_SRC: &str = include_str!("../data/divfree4_polys.txt");

/// Highest monomial degree per variable in the table (P2/Q2 reach degree 7).
pub(super) const DEG: usize = 8;

/// Coefficient table: `[poly][data var][px][py]`, poly = 2k + (0: u, 1: v), data var
/// `u1..u4, v1..v4`.
pub(super) type Table = [[[[f64; DEG]; DEG]; 8]; 6];

fn parse_term(t: &str) -> Result<(f64, usize, usize), String> {
    let t = t.trim();
    let (neg, t) = match t.strip_prefix('-') {
        Some(r) => (true, r),
        None => (false, t),
    };
    let t = t.replace("**", "^");
    let (num, den) = match t.split_once('/') {
        Some((a, b)) => (
            a.to_string(),
            b.parse::<f64>().map_err(|e| format!("{t}: {e}"))?,
        ),
        None => (t.clone(), 1.0),
    };
    let (mut c, mut px, mut py) = (1.0, 0usize, 0usize);
    for fac in num.split('*') {
        let (base, pw) = match fac.split_once('^') {
            Some((b, p)) => (b, p.parse::<usize>().map_err(|e| format!("{fac}: {e}"))?),
            None => (fac, 1),
        };
        match base {
            "X" => px += pw,
            "Y" => py += pw,
            n => c *= n.parse::<f64>().map_err(|e| format!("{fac}: {e}"))?,
        }
    }
    if px >= DEG || py >= DEG {
        return Err(format!("degree too high in {t}"));
    }
    Ok((if neg { -c } else { c } / den, px, py))
}

fn parse_table(src: &str) -> Result<Table, String> {
    let mut tab = [[[[0.0; DEG]; DEG]; 8]; 6];
    let mut seen = [false; 6];
    for line in src.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (name, expr) = line.split_once(" = ").ok_or(format!("bad line {line}"))?;
        let poly = match name {
            "P0" => 0,
            "Q0" => 1,
            "P1" => 2,
            "Q1" => 3,
            "P2" => 4,
            "Q2" => 5,
            _ => return Err(format!("unknown polynomial {name}")),
        };
        seen[poly] = true;
        let mut rest = expr.trim();
        while !rest.is_empty() {
            rest = rest.trim_start_matches(['+', ' ']);
            let open = rest.find("*(").ok_or("missing '*('")?;
            let var = match &rest[..open] {
                "u1" => 0,
                "u2" => 1,
                "u3" => 2,
                "u4" => 3,
                "v1" => 4,
                "v2" => 5,
                "v3" => 6,
                "v4" => 7,
                other => return Err(format!("unknown data variable {other}")),
            };
            let close = rest[open..].find(')').ok_or("missing ')'")? + open;
            let inner = rest[open + 2..close].replace(" - ", " + -");
            for term in inner.split(" + ") {
                let (c, px, py) = parse_term(term)?;
                tab[poly][var][px][py] += c;
            }
            rest = &rest[close + 1..];
        }
    }
    if seen.iter().all(|&s| s) {
        Ok(tab)
    } else {
        Err("table incomplete".into())
    }
}
/// The parsed table (parsed once).
pub(super) fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| match parse_table(TABLE_SRC) {
        Ok(t) => t,
        // The table is compiled in and its parse is unit-tested; this cannot happen at run time.
        Err(e) => panic!("embedded divfree4_polys.txt does not parse: {e}"),
    })
}

/// `[1, x, x^2, ..., x^(DEG-1)]`.
#[inline]
pub(super) fn powers(x: f64) -> [f64; DEG] {
    let mut p = [1.0; DEG];
    for k in 1..DEG {
        p[k] = p[k - 1] * x;
    }
    p
}

/// Derivatives of [`powers`]: `[0, 1, 2x, ..., (DEG-1) x^(DEG-2)]`.
#[inline]
pub(super) fn dpowers(x: f64) -> [f64; DEG] {
    let p = powers(x);
    let mut d = [0.0; DEG];
    for k in 1..DEG {
        d[k] = k as f64 * p[k - 1];
    }
    d
}

/// `sum_{px, py} c[px][py] x^px y^py` from the powers of x and y.
#[inline]
pub(super) fn poly(c: &[[f64; DEG]; DEG], xp: &[f64; DEG], yp: &[f64; DEG]) -> f64 {
    let mut s = 0.0;
    for px in 0..DEG {
        let row: f64 = c[px].iter().zip(yp).map(|(a, b)| a * b).sum();
        s += xp[px] * row;
    }
    s
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::super::super::test_rng::Rng;
    use super::super::{DivFreeCell, NODES};
    use super::*;

    #[test]
    fn table_parses_and_is_divergence_free_term_by_term() {
        let tab = parse_table(TABLE_SRC).expect("parse");
        let nonzero = tab
            .iter()
            .flatten()
            .flatten()
            .flatten()
            .filter(|c| **c != 0.0)
            .count();
        assert!(nonzero > 400, "{nonzero}");
        // d/dX P_k + d/dY Q_k = 0, coefficient by coefficient, for every data variable
        for k in 0..3 {
            for d in 0..8 {
                let (p, q) = (&tab[2 * k][d], &tab[2 * k + 1][d]);
                for a in 0..DEG - 1 {
                    for b in 0..DEG - 1 {
                        let c = (a + 1) as f64 * p[a + 1][b] + (b + 1) as f64 * q[a][b + 1];
                        assert!(c.abs() < 1e-14, "k{k} d{d} X^{a}Y^{b}: {c}");
                    }
                }
            }
        }
        assert!(parse_term("-3*X*Y**2/16") == Ok((-3.0 / 16.0, 1, 2)));
        assert!(parse_table("P0 = w1*(X)").is_err());
    }

    /// Independent check of the table: the Laurent expansion of the full 8x8 system with the
    /// normalised kernel `Psi = [[1 + eps x^2, eps xy], [eps xy, 1 + eps y^2]] / q^3`, built
    /// from `Psi_k = b_k r^2k I + b_{k-1} r^2(k-1) [[x^2, xy], [xy, y^2]]`,
    /// `b_k = binom(-3/2, k)`, and solved by the block-Toeplitz method of `flat_limit` in
    /// double (no closed forms involved). Also checks the pole order 3 of D §4.
    #[test]
    fn table_matches_toeplitz_expansion() {
        use crate::interp::flat_limit::FlatLimitParams;
        use crate::interp::flat_limit::laurent::laurent_solve;
        // internal units: coordinates / sqrt(8) (max r^2 = 1), eps_int = 8 eps_local
        let sc = 1.0 / 8f64.sqrt();
        let pts = NODES.map(|p| [p[0] * sc, p[1] * sc]);
        let nb = 12;
        let mut bk = vec![1.0; nb];
        for k in 1..nb {
            bk[k] = bk[k - 1] * (-1.5 - (k as f64 - 1.0)) / k as f64;
        }
        let psi_k = |k: usize, d: [f64; 2]| -> [f64; 4] {
            let r2 = d[0] * d[0] + d[1] * d[1];
            let iso = bk[k] * r2.powi(k as i32);
            let m = if k == 0 {
                0.0
            } else {
                bk[k - 1] * r2.powi(k as i32 - 1)
            };
            [
                iso + m * d[0] * d[0],
                m * d[0] * d[1],
                m * d[0] * d[1],
                iso + m * d[1] * d[1],
            ]
        };
        let blocks = |k: usize| -> Vec<f64> {
            let mut a = vec![0.0; 64];
            for i in 0..4 {
                for j in 0..4 {
                    let d = [pts[i][0] - pts[j][0], pts[i][1] - pts[j][1]];
                    let m = psi_k(k, d);
                    a[i * 8 + j] = m[0];
                    a[i * 8 + 4 + j] = m[1];
                    a[(i + 4) * 8 + j] = m[2];
                    a[(i + 4) * 8 + 4 + j] = m[3];
                }
            }
            a
        };
        let mut rng = Rng(2024);
        let params = FlatLimitParams {
            terms: 2,
            ..FlatLimitParams::default()
        };
        for _ in 0..5 {
            let u = [0; 4].map(|_| 2.0 * rng.next() - 1.0);
            let v = [0; 4].map(|_| 2.0 * rng.next() - 1.0);
            let data: Vec<f64> = u.iter().chain(&v).copied().collect();
            let (s, alpha) = laurent_solve(&blocks, 8, &data, &params).expect("expansion");
            assert_eq!(s, 3);
            let cell = DivFreeCell::new(u, v);
            for x in [[0.37, -0.61], [-0.75, 0.25], [0.0, 0.0], [0.9, 0.95]] {
                let xi = [x[0] * sc, x[1] * sc];
                let (p, q) = cell.series_at(x[0], x[1]);
                for m in -3i32..=2 {
                    let (mut su, mut sv) = (0.0, 0.0);
                    for j in 0..=((m + 3) as usize) {
                        let blk = (m - j as i32 + 3) as usize;
                        let al = &alpha[blk * 8..(blk + 1) * 8];
                        for i in 0..4 {
                            let ps = psi_k(j, [xi[0] - pts[i][0], xi[1] - pts[i][1]]);
                            su += ps[0] * al[i] + ps[1] * al[4 + i];
                            sv += ps[2] * al[i] + ps[3] * al[4 + i];
                        }
                    }
                    let f = 8f64.powi(m);
                    let (su, sv) = (su * f, sv * f);
                    if m < 0 {
                        assert!(su.abs() < 1e-9 && sv.abs() < 1e-9, "singular part {m}");
                    } else {
                        let k = m as usize;
                        let tol = 1e-9 * (1.0 + p[k].abs().max(q[k].abs()));
                        assert!((su - p[k]).abs() < tol, "P{k}: {su} vs {}", p[k]);
                        assert!((sv - q[k]).abs() < tol, "Q{k}: {sv} vs {}", q[k]);
                    }
                }
            }
        }
    }
}
