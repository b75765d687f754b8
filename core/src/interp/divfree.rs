//! Divergence-free velocity interpolation in a cell (docs/derivations/rbf-flat-limit.md §4, recipe
//! §6.3).
//!
//! * [`DivFreeCell`]: the divergence-free matrix-valued MQ interpolant (seed eq. 8, confirmed
//!   exact in D §4). Kernel `Psi = Phi / (-eps)`,
//!   `Phi = (-Lap I + grad grad^T) sqrt(1 + eps r^2)`; on the 4-node cell (local `X, Y` in
//!   `[-1, 1]^2`, nodes as in [`crate::interp::rbf_mq`]) with collocated `(u_k, v_k)` at the
//!   corners, `u = P0 + eps P1 + eps^2 P2`, `v = Q0 + eps Q1 + eps^2 Q2`, one shared eps
//!   (local units). Each `(P_k, Q_k)` is divergence free, so the field is divergence free
//!   *inside the cell* for any eps; the normal flux is discontinuous across cell edges. The flat
//!   limit is cubic (not bilinear); P0/Q0 reproduce the 5 linear divergence-free fields. Not
//!   Galilean invariant for eps != 0. Coefficients: `data/divfree4_polys.txt` (exact rationals
//!   from the exact sympy expansion, D §4, parsed once at first use).
//! * [`mac_linear`]: the MAC baseline, `u` linear in x between its two x-faces, `v` linear in
//!   y between its two y-faces; its divergence is the cell's discrete divergence (zero after a
//!   projection), constant in the cell.
//!
//! Non-square cells: [`DivFreeCell::physical`] interpolates the local-unit components
//! `(2u/dx, 2v/dy)`, which keeps `du/dx + dv/dy = 0` exactly for any aspect ratio.
//! Depends on [`crate::interp::shape`] (root rule, fallbacks).

use std::sync::OnceLock;

use super::shape::{self, EpsChoice, EpsParams, FallbackReason};

/// Source text of the coefficient table (the exact expansion of D §4).
const TABLE_SRC: &str = include_str!("data/divfree4_polys.txt");

/// Highest monomial degree per variable in the table (P2/Q2 reach degree 7).
const DEG: usize = 8;

/// Coefficient table: `[poly][data var][px][py]`, poly = 2k + (0: u, 1: v), data var
/// `u1..u4, v1..v4`.
type Table = [[[[f64; DEG]; DEG]; 8]; 6];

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

fn table() -> &'static Table {
    static TABLE: OnceLock<Table> = OnceLock::new();
    TABLE.get_or_init(|| match parse_table(TABLE_SRC) {
        Ok(t) => t,
        // The table is compiled in and its parse is unit-tested; this cannot happen at run time.
        Err(e) => panic!("embedded divfree4_polys.txt does not parse: {e}"),
    })
}

/// Velocity and its gradient at one point. Units: those of the input velocities, and
/// velocity per length unit of the constructor (local for [`DivFreeCell::new`], physical for
/// [`DivFreeCell::physical`] and [`mac_linear`]).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct VelocitySample {
    /// x component.
    pub u: f64,
    /// y component.
    pub v: f64,
    /// `du/dx`.
    pub du_dx: f64,
    /// `du/dy`.
    pub du_dy: f64,
    /// `dv/dx`.
    pub dv_dx: f64,
    /// `dv/dy`.
    pub dv_dy: f64,
}

impl VelocitySample {
    /// Analytic divergence `du/dx + dv/dy`.
    #[inline]
    pub fn div(&self) -> f64 {
        self.du_dx + self.dv_dy
    }
}

/// The divergence-free MQ interpolant of one cell, coefficients combined once per cell.
#[derive(Clone, Debug)]
pub struct DivFreeCell {
    /// `[k][0: u, 1: v][px][py]` polynomial coefficients of P_k / Q_k for this cell's data.
    c: [[[[f64; DEG]; DEG]; 2]; 3],
    /// Half-widths `(dx/2, dy/2)` (1 for local units).
    half: [f64; 2],
}

impl DivFreeCell {
    /// Cell with corner velocities `u`, `v` (node order of `rbf_mq`), local units: samples
    /// have derivatives d/dX, d/dY.
    pub fn new(u: [f64; 4], v: [f64; 4]) -> Self {
        Self::with_half_widths(u, v, [1.0, 1.0])
    }

    /// Cell of physical size `dx x dy`: interpolates `(2u/dx, 2v/dy)` in local coordinates so
    /// the physical divergence vanishes for any aspect ratio; samples are physical.
    pub fn physical(u: [f64; 4], v: [f64; 4], dx: f64, dy: f64) -> Self {
        Self::with_half_widths(u, v, [0.5 * dx, 0.5 * dy])
    }

    fn with_half_widths(u: [f64; 4], v: [f64; 4], half: [f64; 2]) -> Self {
        let tab = table();
        let mut data = [0.0; 8];
        for k in 0..4 {
            data[k] = u[k] / half[0];
            data[k + 4] = v[k] / half[1];
        }
        let mut c = [[[[0.0; DEG]; DEG]; 2]; 3];
        for (k, ck) in c.iter_mut().enumerate() {
            for (comp, cc) in ck.iter_mut().enumerate() {
                for (d, &val) in data.iter().enumerate() {
                    if val == 0.0 {
                        continue;
                    }
                    let t = &tab[2 * k + comp][d];
                    for px in 0..DEG {
                        for py in 0..DEG {
                            cc[px][py] += val * t[px][py];
                        }
                    }
                }
            }
        }
        Self { c, half }
    }

    /// Series values at local `(x, y)`: `([P0, P1, P2], [Q0, Q1, Q2])` in local velocity
    /// units (`2u/dx`, `2v/dy` for [`DivFreeCell::physical`]).
    pub fn series_at(&self, x: f64, y: f64) -> ([f64; 3], [f64; 3]) {
        let (xp, yp) = (powers(x), powers(y));
        let mut out = ([0.0; 3], [0.0; 3]);
        for k in 0..3 {
            out.0[k] = poly(&self.c[k][0], &xp, &yp);
            out.1[k] = poly(&self.c[k][1], &xp, &yp);
        }
        out
    }

    /// Velocity and gradient at local `(x, y)` for the shared eps (local units).
    ///
    /// The divergence of the result is zero up to rounding for every eps (no validity limit is
    /// applied here; use [`predict_eps`] or validate a fixed eps with [`shape::validate_fixed`]).
    pub fn eval(&self, x: f64, y: f64, eps: f64) -> VelocitySample {
        let (xp, yp) = (powers(x), powers(y));
        let (dxp, dyp) = (dpowers(x), dpowers(y));
        let mut acc = [[0.0; 3]; 2]; // [comp][value, d/dX, d/dY]
        let mut w = 1.0;
        for k in 0..3 {
            for (comp, a) in acc.iter_mut().enumerate() {
                let cc = &self.c[k][comp];
                a[0] += w * poly(cc, &xp, &yp);
                a[1] += w * poly(cc, &dxp, &yp);
                a[2] += w * poly(cc, &xp, &dyp);
            }
            w *= eps;
        }
        let [hx, hy] = self.half;
        VelocitySample {
            u: hx * acc[0][0],
            v: hy * acc[1][0],
            du_dx: acc[0][1],
            du_dy: hx / hy * acc[0][2],
            dv_dx: hy / hx * acc[1][1],
            dv_dy: acc[1][2],
        }
    }
}

#[inline]
fn powers(x: f64) -> [f64; DEG] {
    let mut p = [1.0; DEG];
    for k in 1..DEG {
        p[k] = p[k - 1] * x;
    }
    p
}

#[inline]
fn dpowers(x: f64) -> [f64; DEG] {
    let p = powers(x);
    let mut d = [0.0; DEG];
    for k in 1..DEG {
        d[k] = k as f64 * p[k - 1];
    }
    d
}

#[inline]
fn poly(c: &[[f64; DEG]; DEG], xp: &[f64; DEG], yp: &[f64; DEG]) -> f64 {
    let mut s = 0.0;
    for px in 0..DEG {
        let row: f64 = c[px].iter().zip(yp).map(|(a, b)| a * b).sum();
        s += xp[px] * row;
    }
    s
}

/// Nonzero coefficients of the table as `(monomial, c)` runs, one run per `(poly, data var)`
/// (about 500 terms in all; the dense table holds 3072 slots); monomial `DEG px + py` is
/// `x^px y^py`.
struct SparseTable {
    terms: Vec<(u16, f64)>,
    /// Run of `(poly, var)` is `terms[start[8 poly + var]..start[8 poly + var + 1]]`.
    start: [usize; 49],
}

fn sparse_table() -> &'static SparseTable {
    static SPARSE: OnceLock<SparseTable> = OnceLock::new();
    SPARSE.get_or_init(|| {
        let tab = table();
        let mut terms = Vec::new();
        let mut start = [0usize; 49];
        for (poly, tp) in tab.iter().enumerate() {
            for (var, tv) in tp.iter().enumerate() {
                for (px, row) in tv.iter().enumerate() {
                    for (py, &c) in row.iter().enumerate() {
                        if c != 0.0 {
                            terms.push(((DEG * px + py) as u16, c));
                        }
                    }
                }
                start[8 * poly + var + 1] = terms.len();
            }
        }
        SparseTable { terms, start }
    })
}

/// Cardinal basis of the series at local `(x, y)`: `b[k][comp][var]` is the value of the
/// eps^k coefficient of component `comp` (0: u = P, 1: v = Q) for unit data in variable `var`
/// (`u1..u4, v1..v4`, node order of `rbf_mq`), for `k <= order` (higher orders are 0;
/// `order` is capped at 2).
///
/// Allocation-free and about 6x cheaper than building a [`DivFreeCell`]: the G2P hot path
/// combines it with the data of several fields (e.g. a velocity and its increment). The
/// value for local-unit data `d` is `u = sum_k eps^k sum_var b[k][0][var] d[var]` (use
/// `d = (u_k / hx, v_k / hy)` and multiply back by `hx`, `hy` for a physical `dx x dy` cell,
/// as [`DivFreeCell::physical`] does).
pub fn basis_at(x: f64, y: f64, order: usize) -> [[[f64; 8]; 2]; 3] {
    let st = sparse_table();
    let (xp, yp) = (powers(x), powers(y));
    let mut mono = [0.0; DEG * DEG];
    for (px, row) in mono.chunks_exact_mut(DEG).enumerate() {
        for (m, y) in row.iter_mut().zip(&yp) {
            *m = xp[px] * y;
        }
    }
    let mut b = [[[0.0; 8]; 2]; 3];
    for (k, bk) in b.iter_mut().enumerate().take(order.min(2) + 1) {
        for (comp, bc) in bk.iter_mut().enumerate() {
            let poly = 2 * k + comp;
            for (var, out) in bc.iter_mut().enumerate() {
                let run = &st.terms[st.start[8 * poly + var]..st.start[8 * poly + var + 1]];
                *out = run.iter().map(|&(m, c)| c * mono[m as usize]).sum();
            }
        }
    }
    b
}

/// Physical velocity `(u, v)` at local `(x, y)` of a `dx x dy` cell with corner velocities
/// `u`, `v` (node order of `rbf_mq`) for the shared eps (local units), from a basis of
/// [`basis_at`] (with `order >= 2` unless `eps == 0`). Equals
/// `DivFreeCell::physical(u, v, dx, dy).eval(x, y, eps)` up to rounding.
#[inline]
pub fn combine(
    b: &[[[f64; 8]; 2]; 3],
    u: [f64; 4],
    v: [f64; 4],
    dx: f64,
    dy: f64,
    eps: f64,
) -> [f64; 2] {
    let (hx, hy) = (0.5 * dx, 0.5 * dy);
    let mut d = [0.0; 8];
    for k in 0..4 {
        d[k] = u[k] / hx;
        d[k + 4] = v[k] / hy;
    }
    let mut out = [0.0; 2];
    for (comp, o) in out.iter_mut().enumerate() {
        let s = |k: usize| -> f64 { b[k][comp].iter().zip(&d).map(|(a, c)| a * c).sum() };
        let val = if eps == 0.0 {
            s(0)
        } else {
            s(0) + eps * (s(1) + eps * s(2))
        };
        *o = val * if comp == 0 { hx } else { hy };
    }
    out
}

/// `([P0, P1, P2], [Q0, Q1, Q2])` at the cell centre in closed form (D §4):
/// `P0(0) = S_u/4 + 7 D_v/32`, `P1(0) = 9 S_u/32 + 27 D_v/64`, `P2(0) = -147 S_u/64 - 201 D_v/128`
/// with `S_u = u1+u2+u3+u4`, `D_v = v1-v2+v3-v4`; Q likewise with u and v swapped. Local units;
/// equals `DivFreeCell::new(u, v).series_at(0, 0)` (tested) at a fraction of its cost.
pub fn centre_series(u: [f64; 4], v: [f64; 4]) -> ([f64; 3], [f64; 3]) {
    let s = |a: [f64; 4]| a[0] + a[1] + a[2] + a[3];
    let d = |a: [f64; 4]| a[0] - a[1] + a[2] - a[3];
    let f = |sm: f64, dm: f64| {
        [
            sm / 4.0 + 7.0 * dm / 32.0,
            9.0 * sm / 32.0 + 27.0 * dm / 64.0,
            -147.0 * sm / 64.0 - 201.0 * dm / 128.0,
        ]
    };
    (f(s(u), d(v)), f(s(v), d(u)))
}

/// One shared eps for u and v (D §6.3): the smaller-magnitude real root of the u-ring and
/// v-ring quadratics `P0(0) + eps P1(0) + eps^2 P2(0) = u_t` (and Q for v) at the ring
/// centre, times `params.ring_to_inner`, then [`shape::limit`]. Ring values in node order;
/// `u_t`, `v_t` at the test node (ring centre). Fallback when neither has a real root.
pub fn predict_eps(
    ring_u: [f64; 4],
    ring_v: [f64; 4],
    u_t: f64,
    v_t: f64,
    params: &EpsParams,
) -> EpsChoice {
    let all = ring_u.iter().chain(&ring_v).chain([&u_t, &v_t]);
    if all.into_iter().any(|x| !x.is_finite()) {
        return EpsChoice::Fallback(FallbackReason::NonFinite);
    }
    let (p, q) = centre_series(ring_u, ring_v);
    let ru = shape::smaller_root(p[0] - u_t, p[1], p[2]);
    let rv = shape::smaller_root(q[0] - v_t, q[1], q[2]);
    let root = match (ru, rv) {
        (Ok(a), Ok(b)) => Ok(if a.abs() <= b.abs() { a } else { b }),
        (Ok(a), Err(_)) | (Err(_), Ok(a)) => Ok(a),
        (Err(e), Err(_)) => Err(e),
    };
    match root {
        Ok(e) => shape::limit(e * params.ring_to_inner, params),
        Err(r) => EpsChoice::Fallback(r),
    }
}

/// Face velocities of one MAC cell (velocity units).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MacFaces {
    /// u on the west face (X = -1).
    pub u_w: f64,
    /// u on the east face (X = +1).
    pub u_e: f64,
    /// v on the south face (Y = -1).
    pub v_s: f64,
    /// v on the north face (Y = +1).
    pub v_n: f64,
}

/// MAC baseline: `u = u_w (1 - X)/2 + u_e (1 + X)/2`, `v = v_s (1 - Y)/2 + v_n (1 + Y)/2`
/// at local `(xi, eta)` of a `dx x dy` cell with face velocities west/east (u) and
/// south/north (v). Physical derivatives; `div = (u_e - u_w)/dx + (v_n - v_s)/dy`.
pub fn mac_linear(faces: MacFaces, xi: f64, eta: f64, dx: f64, dy: f64) -> VelocitySample {
    let MacFaces { u_w, u_e, v_s, v_n } = faces;
    VelocitySample {
        u: 0.5 * (u_w * (1.0 - xi) + u_e * (1.0 + xi)),
        v: 0.5 * (v_s * (1.0 - eta) + v_n * (1.0 + eta)),
        du_dx: (u_e - u_w) / dx,
        du_dy: 0.0,
        dv_dx: 0.0,
        dv_dy: (v_n - v_s) / dy,
    }
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    const NODES: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];

    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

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

    #[test]
    fn nodal_interpolation_and_centre_values() {
        let u = [0.3, -1.2, 0.7, 2.0];
        let v = [-0.4, 0.9, 0.25, -1.1];
        let cell = DivFreeCell::new(u, v);
        for (k, n) in NODES.iter().enumerate() {
            let (p, q) = cell.series_at(n[0], n[1]);
            assert!((p[0] - u[k]).abs() < 1e-14 && (q[0] - v[k]).abs() < 1e-14);
            for m in 1..3 {
                assert!(p[m].abs() < 1e-13 && q[m].abs() < 1e-13, "P{m} at node {k}");
            }
        }
        // D §4: centre values used by the ring equation
        let su: f64 = u.iter().sum();
        let sv: f64 = v.iter().sum();
        let dv = v[0] - v[1] + v[2] - v[3];
        let du = u[0] - u[1] + u[2] - u[3];
        let (p, q) = cell.series_at(0.0, 0.0);
        let (pc, qc) = centre_series(u, v);
        for k in 0..3 {
            assert!(
                (pc[k] - p[k]).abs() < 1e-13 && (qc[k] - q[k]).abs() < 1e-13,
                "centre P{k}"
            );
        }
        let close = |a: f64, b: f64| (a - b).abs() < 1e-13;
        assert!(close(p[0], su / 4.0 + 7.0 * dv / 32.0));
        assert!(close(p[1], 9.0 * su / 32.0 + 27.0 * dv / 64.0));
        assert!(close(p[2], -147.0 * su / 64.0 - 201.0 * dv / 128.0));
        assert!(close(q[0], sv / 4.0 + 7.0 * du / 32.0));
        assert!(close(q[1], 9.0 * sv / 32.0 + 27.0 * du / 64.0));
        assert!(close(q[2], -147.0 * sv / 64.0 - 201.0 * du / 128.0));
    }

    /// Independent check of the table: the Laurent expansion of the full 8x8 system with the
    /// normalised kernel `Psi = [[1 + eps x^2, eps xy], [eps xy, 1 + eps y^2]] / q^3`, built
    /// from `Psi_k = b_k r^2k I + b_{k-1} r^2(k-1) [[x^2, xy], [xy, y^2]]`,
    /// `b_k = binom(-3/2, k)`, and solved by the block-Toeplitz method of `flat_limit` in
    /// double (no closed forms involved). Also checks the pole order 3 of D §4.
    #[test]
    fn table_matches_toeplitz_expansion() {
        use super::super::flat_limit::{FlatLimitParams, laurent_solve};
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

    /// 1e4 random points, data and eps: |div| / |grad u|_F < 1e-12.
    #[test]
    fn analytic_divergence_vanishes() {
        let mut rng = Rng(42);
        let mut worst: f64 = 0.0;
        for it in 0..10_000 {
            let u = [0; 4].map(|_| 2.0 * rng.next() - 1.0);
            let v = [0; 4].map(|_| 2.0 * rng.next() - 1.0);
            let (x, y) = (2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0);
            let eps = 0.02 * rng.next() - 0.01;
            let s = if it % 2 == 0 {
                DivFreeCell::new(u, v).eval(x, y, eps)
            } else {
                DivFreeCell::physical(u, v, 0.1, 0.037).eval(x, y, eps)
            };
            let g = (s.du_dx.powi(2) + s.du_dy.powi(2) + s.dv_dx.powi(2) + s.dv_dy.powi(2)).sqrt();
            worst = worst.max(s.div().abs() / g);
        }
        assert!(worst < 1e-12, "{worst}");
    }

    #[test]
    fn reproduces_linear_divergence_free_fields_in_flat_limit() {
        let fields: [&dyn Fn(f64, f64) -> (f64, f64); 6] = [
            &|_, _| (1.0, 0.0),
            &|_, _| (0.0, 1.0),
            &|x, y| (x, -y),
            &|_, y| (y, 0.0),
            &|x, _| (0.0, x),
            // psi = x^3 y - x y^3: u = psi_y, v = -psi_x
            &|x, y| (x.powi(3) - 3.0 * x * y * y, -(3.0 * x * x * y - y.powi(3))),
        ];
        for f in fields {
            let u = NODES.map(|n| f(n[0], n[1]).0);
            let v = NODES.map(|n| f(n[0], n[1]).1);
            let cell = DivFreeCell::new(u, v);
            for (x, y) in [(0.25, -0.75), (0.6, 0.1), (-0.3, 0.9)] {
                let s = cell.eval(x, y, 0.0);
                let (ue, ve) = f(x, y);
                assert!((s.u - ue).abs() < 1e-14 && (s.v - ve).abs() < 1e-14);
            }
        }
        // tiny eps: finite, equal to the flat limit
        let cell = DivFreeCell::new([1.0, 2.0, 3.0, 4.0], [0.5, 0.0, -1.0, 2.0]);
        let s0 = cell.eval(0.3, 0.2, 0.0);
        for eps in [1e-14, -1e-14] {
            let s = cell.eval(0.3, 0.2, eps);
            assert!(s.u.is_finite() && (s.u - s0.u).abs() < 1e-13);
        }
    }

    /// D §4 table: Taylor-Green, flat limit, L2 over 16 points per cell:
    /// 3.038e-3 (n = 9), 6.604e-4 (n = 17), bilinear 1.91e-2, 4.82e-3, all for the vector
    /// error `sqrt(mean(eu^2 + ev^2))` (the prototype analysis labelled it "per component"; D §4).
    #[test]
    fn taylor_green_flat_limit_matches_report() {
        use std::f64::consts::PI;
        let tg = |x: f64, y: f64| {
            (
                (PI * x).sin() * (PI * y).cos(),
                -(PI * x).cos() * (PI * y).sin(),
            )
        };
        for (n, expect, bil_expect) in [(9usize, 3.038e-3, 1.91e-2), (17, 6.604e-4, 4.82e-3)] {
            let h = 1.0 / (n as f64 - 1.0);
            let (mut e2, mut b2, mut cnt) = (0.0, 0.0, 0.0);
            for j in 0..n - 1 {
                for i in 0..n - 1 {
                    let corner = |k: usize| {
                        let (a, b) = ([0, 1, 1, 0][k], [0, 0, 1, 1][k]);
                        tg((i + a) as f64 * h, (j + b) as f64 * h)
                    };
                    let u = [0, 1, 2, 3].map(|k| corner(k).0);
                    let v = [0, 1, 2, 3].map(|k| corner(k).1);
                    let cell = DivFreeCell::physical(u, v, h, h);
                    for ey in [-0.75, -0.25, 0.25, 0.75] {
                        for ex in [-0.75, -0.25, 0.25, 0.75] {
                            let (x, y) = (
                                (i as f64 + 0.5 * (ex + 1.0)) * h,
                                (j as f64 + 0.5 * (ey + 1.0)) * h,
                            );
                            let s = cell.eval(ex, ey, 0.0);
                            let (ue, ve) = tg(x, y);
                            e2 += (s.u - ue).powi(2) + (s.v - ve).powi(2);
                            let bil = super::super::rbf_mq::bilinear;
                            b2 += (bil(u, ex, ey) - ue).powi(2) + (bil(v, ex, ey) - ve).powi(2);
                            cnt += 1.0;
                        }
                    }
                }
            }
            let (l2, bl2) = ((e2 / cnt).sqrt(), (b2 / cnt).sqrt());
            assert!((l2 / expect - 1.0).abs() < 2e-3, "n={n}: {l2}");
            assert!((bl2 / bil_expect - 1.0).abs() < 5e-3, "n={n}: {bl2}");
        }
    }

    #[test]
    fn shared_eps_prediction() {
        let p = EpsParams::default();
        // uniform flow: the interpolant is not Galilean invariant, but the ring quadratic for
        // exactly uniform data has c0 = P0(0) - u_t = 0 -> eps = 0
        let e = predict_eps([1.0; 4], [0.5; 4], 1.0, 0.5, &p);
        assert_eq!(e, EpsChoice::Predicted(0.0));
        let e = predict_eps([1.0, f64::NAN, 1.0, 1.0], [0.0; 4], 1.0, 0.0, &p);
        assert_eq!(e, EpsChoice::Fallback(FallbackReason::NonFinite));
        let e = predict_eps(
            [0.1, -0.2, 0.05, 0.3],
            [0.0, 0.1, -0.1, 0.2],
            0.04,
            -0.01,
            &p,
        );
        assert!(e.eps().is_finite());
    }

    #[test]
    fn sparse_basis_matches_cell_eval() {
        let mut r = Rng(0x1234_5678_9abc_def1);
        for _ in 0..200 {
            let u = [0; 4].map(|_| 2.0 * r.next() - 1.0);
            let v = [0; 4].map(|_| 2.0 * r.next() - 1.0);
            let (x, y) = (2.0 * r.next() - 1.0, 2.0 * r.next() - 1.0);
            let (dx, dy) = (0.5 + r.next(), 0.5 + r.next());
            let eps = 0.02 * (r.next() - 0.5);
            let cell = DivFreeCell::physical(u, v, dx, dy).eval(x, y, eps);
            let b = basis_at(x, y, 2);
            let [bu, bv] = combine(&b, u, v, dx, dy, eps);
            assert!((bu - cell.u).abs() < 1e-13 && (bv - cell.v).abs() < 1e-13);
            let flat = DivFreeCell::physical(u, v, dx, dy).eval(x, y, 0.0);
            let [fu, fv] = combine(&basis_at(x, y, 0), u, v, dx, dy, 0.0);
            assert!((fu - flat.u).abs() < 1e-13 && (fv - flat.v).abs() < 1e-13);
        }
    }

    #[test]
    fn mac_linear_divergence() {
        // discrete divergence zero -> interpolated divergence zero everywhere in the cell
        let (dx, dy) = (0.1, 0.05);
        let (u_w, u_e, v_s) = (0.3, 0.8, -0.2);
        let v_n = v_s - (u_e - u_w) / dx * dy;
        let mut rng = Rng(7);
        for _ in 0..1000 {
            let (x, y) = (2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0);
            let s = mac_linear(MacFaces { u_w, u_e, v_s, v_n }, x, y, dx, dy);
            assert!(s.div().abs() < 1e-13, "{}", s.div());
        }
        let s = mac_linear(
            MacFaces {
                u_w,
                u_e,
                v_s,
                v_n: 1.0,
            },
            -1.0,
            1.0,
            dx,
            dy,
        );
        assert_eq!((s.u, s.v), (u_w, 1.0));
        assert!((s.div() - ((u_e - u_w) / dx + (1.0 - v_s) / dy)).abs() < 1e-12);
    }
}
