//! Reference solutions: published tables copied into the project (with their source headers, in
//! `reference/data/`) and the analytic series of `reference/data/analytic.md`.
//!
//! Nothing here reads files at run time: the tables are compiled in with `include_str!`.

pub mod dfg;

/// Ghia, Ghia & Shin (1982), Table I: u on x = 0.5 (`y,Re100,Re400,Re1000`).
pub const GHIA_U_CSV: &str = include_str!("data/ghia1982_u_vertical.csv");
/// Ghia et al. (1982), Table II: v on y = 0.5 (`x,Re100,Re400,Re1000`).
pub const GHIA_V_CSV: &str = include_str!("data/ghia1982_v_horizontal.csv");
/// Entries of Ghia's tables to mask (misprints).
pub const GHIA_SUSPECT_CSV: &str = include_str!("data/ghia1982_suspect_points.csv");

/// 2-D reference reattachment lengths of the backward-facing step (Armaly geometry), with the
/// spread of the 2-D references (`Re,x1_over_S,range_lo,range_hi`).
pub const BFS_2D_CSV: &str = include_str!("data/bfs_2d_targets.csv");
/// Armaly et al. (1983), experimental x1/S vs Re (digitised; partly 3-D above Re 400).
pub const ARMALY_CSV: &str = include_str!("data/armaly1983_reattachment.csv");

/// The 2-D reference x1/S for the step at `re` and its spread (lo, hi), when tabulated.
pub fn bfs_reattachment(re: f64) -> Option<(f64, f64, f64)> {
    let (_, data) = rows(BFS_2D_CSV);
    data.iter()
        .find(|r| r.len() >= 4 && (parse(&r[0]) - re).abs() < 0.5)
        .map(|r| (parse(&r[1]), parse(&r[2]), parse(&r[3])))
}

/// Armaly's experimental points (Re, x1/S).
pub fn armaly_reattachment() -> Vec<(f64, f64)> {
    let (_, data) = rows(ARMALY_CSV);
    data.iter()
        .filter(|r| r.len() >= 2)
        .map(|r| (parse(&r[0]), parse(&r[1])))
        .collect()
}

/// Development length L/H of laminar channel flow from a uniform inlet, Durst et al. (2005)
/// (analytic.md section 3): `L/H = [0.631^1.6 + (0.0442 Re_H)^1.6]^(1/1.6)`, Re_H = U_mean H / nu;
/// L is where the centreline velocity reaches 0.99 x 1.5 U_mean.
pub fn durst_development_length(re_h: f64) -> f64 {
    (0.631f64.powf(1.6) + (0.0442 * re_h).powf(1.6)).powf(1.0 / 1.6)
}

/// A centreline table: coordinate along the line and the reference value.
#[derive(Debug, Clone, PartialEq)]
pub struct Centreline {
    /// Coordinate along the line (y for u on x = 0.5, x for v on y = 0.5).
    pub coord: Vec<f64>,
    /// Reference value at each coordinate.
    pub value: Vec<f64>,
    /// True where the point is one of the 15 interior points and not masked.
    pub used: Vec<bool>,
}

/// Data rows of a CSV with `#` comments and one header line.
fn rows(csv: &str) -> (Vec<String>, Vec<Vec<String>>) {
    let mut lines = csv
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty());
    let header = lines
        .next()
        .map(|h| h.split(',').map(|s| s.trim().to_string()).collect())
        .unwrap_or_default();
    (
        header,
        lines
            .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
            .collect(),
    )
}

fn parse(s: &str) -> f64 {
    s.parse().unwrap_or(f64::NAN)
}

/// Ghia's centreline for `re` (100, 400, 1000): `component` is `'u'` (on x = 0.5) or `'v'` (on y = 0.5).
/// The two wall points (exact by the boundary condition) and the masked misprints are marked unused.
pub fn ghia(re: u32, component: char) -> Option<Centreline> {
    let csv = match component {
        'u' => GHIA_U_CSV,
        'v' => GHIA_V_CSV,
        _ => return None,
    };
    let (header, data) = rows(csv);
    let col = header.iter().position(|h| h == &format!("Re{re}"))?;
    let table = if component == 'u' { "I_u" } else { "II_v" };
    let (_, suspects) = rows(GHIA_SUSPECT_CSV);
    let masked: Vec<f64> = suspects
        .iter()
        .filter(|r| r.len() > 6 && r[0] == table && r[1] == re.to_string() && r[6] == "MASK")
        .map(|r| parse(&r[3]))
        .collect();
    let mut c = Centreline {
        coord: Vec::new(),
        value: Vec::new(),
        used: Vec::new(),
    };
    for r in &data {
        let s = parse(&r[0]);
        let v = parse(&r[col]);
        let interior = s > 0.0 && s < 1.0;
        let is_masked = masked.iter().any(|m| (m - s).abs() < 1e-9);
        c.coord.push(s);
        c.value.push(v);
        c.used.push(interior && !is_masked);
    }
    Some(c)
}

/// Plane Couette start-up (analytic.md section 1): wall at y = 0 fixed, wall at y = h moving at
/// `u_wall` from t = 0, fluid at rest initially. Returns u(y, t), L/T.
pub fn couette(y: f64, t: f64, h: f64, u_wall: f64, nu: f64) -> f64 {
    let mut s = u_wall * y / h;
    if t <= 0.0 {
        return if y >= h { u_wall } else { 0.0 };
    }
    let tau = nu * t / (h * h);
    let pi = std::f64::consts::PI;
    for n in 1..=4000 {
        let nf = n as f64;
        let decay = (-nf * nf * pi * pi * tau).exp();
        if decay < 1e-18 {
            break;
        }
        let sign = if n % 2 == 0 { 1.0 } else { -1.0 };
        s += 2.0 * u_wall / pi * sign / nf * (nf * pi * y / h).sin() * decay;
    }
    s
}

/// Plane Poiseuille start-up (analytic.md section 2): walls at y = 0 and y = `height`, body force
/// `f` per unit mass switched on at t = 0. Returns u(y, t), L/T.
pub fn poiseuille(y: f64, t: f64, height: f64, f: f64, nu: f64) -> f64 {
    let steady = f / (2.0 * nu) * y * (height - y);
    let pi = std::f64::consts::PI;
    let tau = nu * t / (height * height);
    let mut s = steady;
    let mut n = 1;
    loop {
        let nf = n as f64;
        let decay = (-nf * nf * pi * pi * tau).exp();
        if decay < 1e-18 || n > 20001 {
            break;
        }
        s -= 4.0 * f * height * height / (nu * pi.powi(3)) / nf.powi(3)
            * (nf * pi * y / height).sin()
            * decay;
        n += 2;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ghia_tables_load_with_masks() {
        let u = ghia(100, 'u').unwrap();
        assert_eq!(u.coord.len(), 17);
        assert_eq!(u.used.iter().filter(|&&b| b).count(), 15);
        let v400 = ghia(400, 'v').unwrap();
        assert_eq!(
            v400.used.iter().filter(|&&b| b).count(),
            14,
            "x = 0.9063 is masked"
        );
        assert!(ghia(200, 'u').is_none());
    }

    #[test]
    fn step_and_channel_references() {
        let (x, lo, hi) = bfs_reattachment(100.0).unwrap();
        assert!(lo <= x && x <= hi);
        assert!(bfs_reattachment(389.0).is_some() && bfs_reattachment(200.0).is_none());
        assert_eq!(armaly_reattachment().len(), 11);
        // analytic.md cross-check: Durst gives 4.54 H at Re_H = 100 and 22.15 H at 500
        assert!((durst_development_length(100.0) - 4.54).abs() < 0.01);
        assert!((durst_development_length(500.0) - 22.15).abs() < 0.02);
    }

    #[test]
    fn series_match_the_quoted_checkpoints() {
        // analytic.md: Couette mid-gap deficit 1 - u(h/2)/(U/2) = 0.474 at tau 0.1, 0.177 at 0.2
        let d = |tau: f64| 1.0 - couette(0.5, tau, 1.0, 1.0, 1.0) / 0.5;
        assert!((d(0.1) - 0.474).abs() < 5e-4, "{}", d(0.1));
        assert!((d(0.2) - 0.177).abs() < 5e-4, "{}", d(0.2));
        // Poiseuille centreline ratio 0.615 at 0.1, 0.857 at 0.2, 0.993 at 0.5
        let r =
            |tau: f64| poiseuille(0.5, tau, 1.0, 1.0, 1.0) / poiseuille(0.5, 1e9, 1.0, 1.0, 1.0);
        assert!((r(0.1) - 0.615).abs() < 5e-4, "{}", r(0.1));
        assert!((r(0.2) - 0.857).abs() < 5e-4, "{}", r(0.2));
        assert!((r(0.5) - 0.993).abs() < 5e-4, "{}", r(0.5));
    }
}
