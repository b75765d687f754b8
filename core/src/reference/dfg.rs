//! The DFG benchmark "flow around a cylinder" (Schäfer & Turek 1996), cases 2D-1 (Re 20,
//! steady) and 2D-2 (Re 100, periodic): reference values read from
//! `reference/data/cylinder_dfg.csv` (copied with its source header from the shared reference
//! data; one row per value with its source and confidence grade).
//!
//! Definitions (from the CSV header): cD = 2 F_D / (rho Ubar^2 D), cL = 2 F_L / (rho Ubar^2 D),
//! dp = p(0.15, 0.2) - p(0.25, 0.2), La = x_r - 0.25 (L), St = D f / Ubar; D = 0.1, rho = 1.
//!
//! Owns: parsing the table into typed values. Nothing is retyped: every number comes from the
//! CSV.

/// The DFG table (`case,quantity,value,lower,upper,kind,source_id,confidence,notes`).
pub const DFG_CSV: &str = include_str!("data/cylinder_dfg.csv");

/// What a row of the table is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// Schäfer & Turek's "estimated interval for the exact result" (`lower`, `upper`).
    Interval,
    /// A high-accuracy computed value (`value`).
    HighAccuracy,
    /// An older page table, superseded (`value`).
    PageTable,
}

/// One row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct DfgRow {
    /// `2D-1` or `2D-2`.
    pub case: String,
    /// `cD`, `cL`, `La`, `dp`, `St`, `cD_max`, `cD_min`, `cL_max`, `cL_min`.
    pub quantity: String,
    /// The value (None for an interval row or a missing value).
    pub value: Option<f64>,
    /// The interval `[lower, upper]` (interval rows).
    pub interval: Option<[f64; 2]>,
    /// What the row is.
    pub kind: RowKind,
    /// Source key, explained in the CSV header (`ST96`, `FF1`, `FF2new`, `FF2pg`, `none`).
    pub source: String,
    /// `A`, `B`, `C` (see the CSV header) or `-`.
    pub confidence: String,
    /// Free-text notes.
    pub notes: String,
}

/// A benchmark quantity: the high-accuracy value and Schäfer & Turek's interval, where given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quantity {
    /// High-accuracy value (FF1 for 2D-1, FF2new for 2D-2).
    pub value: Option<f64>,
    /// Schäfer & Turek (1996) interval `[lower, upper]`.
    pub interval: Option<[f64; 2]>,
}

impl Quantity {
    /// The value to compare with: the high-accuracy value, else the interval's midpoint.
    pub fn reference(&self) -> Option<f64> {
        self.value
            .or_else(|| self.interval.map(|[lo, hi]| 0.5 * (lo + hi)))
    }
}

/// Case 2D-1 (Re 20, steady).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dfg2d1 {
    /// Drag coefficient cD.
    pub cd: Quantity,
    /// Lift coefficient cL.
    pub cl: Quantity,
    /// Pressure difference dp, M/(L T^2) with rho = 1.
    pub delta_p: Quantity,
    /// Recirculation length La, L (no high-accuracy value: interval only).
    pub recirculation_length: Quantity,
}

/// Case 2D-2 (Re 100, periodic).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dfg2d2 {
    /// Strouhal number St = D f / Ubar.
    pub strouhal: Quantity,
    /// Maximum drag coefficient over a period.
    pub cd_max: Quantity,
    /// Minimum drag coefficient over a period.
    pub cd_min: Quantity,
    /// Maximum lift coefficient over a period.
    pub cl_max: Quantity,
    /// Minimum lift coefficient over a period.
    pub cl_min: Quantity,
    /// dp at t0 + 1/(2f), t0 the time of cL max.
    pub delta_p: Quantity,
}

fn number(s: &str) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() { None } else { s.parse().ok() }
}

/// Every data row of the table, in file order (comment lines and the header skipped; rows
/// whose `kind` is unknown are skipped too).
pub fn rows() -> Vec<DfgRow> {
    DFG_CSV
        .lines()
        .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
        .skip(1)
        .filter_map(|l| {
            let f: Vec<&str> = l.splitn(9, ',').map(str::trim).collect();
            if f.len() < 8 {
                return None;
            }
            let kind = match f[5] {
                "interval" => RowKind::Interval,
                "high-accuracy" => RowKind::HighAccuracy,
                "page-table" => RowKind::PageTable,
                _ => return None,
            };
            let interval = match (number(f[3]), number(f[4])) {
                (Some(lo), Some(hi)) => Some([lo, hi]),
                _ => None,
            };
            Some(DfgRow {
                case: f[0].to_string(),
                quantity: f[1].to_string(),
                value: number(f[2]),
                interval,
                kind,
                source: f[6].to_string(),
                confidence: f[7].to_string(),
                notes: f.get(8).unwrap_or(&"").to_string(),
            })
        })
        .collect()
}

/// The high-accuracy value and the interval of `quantity` in `case` (superseded page-table
/// rows are not used).
pub fn quantity(case: &str, quantity: &str) -> Quantity {
    let rows = rows();
    let of = |kind: RowKind| {
        rows.iter()
            .find(|r| r.case == case && r.quantity == quantity && r.kind == kind)
    };
    Quantity {
        value: of(RowKind::HighAccuracy).and_then(|r| r.value),
        interval: of(RowKind::Interval).and_then(|r| r.interval),
    }
}

/// Case 2D-1.
pub fn dfg_2d1() -> Dfg2d1 {
    Dfg2d1 {
        cd: quantity("2D-1", "cD"),
        cl: quantity("2D-1", "cL"),
        delta_p: quantity("2D-1", "dp"),
        recirculation_length: quantity("2D-1", "La"),
    }
}

/// Case 2D-2.
pub fn dfg_2d2() -> Dfg2d2 {
    Dfg2d2 {
        strouhal: quantity("2D-2", "St"),
        cd_max: quantity("2D-2", "cD_max"),
        cd_min: quantity("2D-2", "cD_min"),
        cl_max: quantity("2D-2", "cL_max"),
        cl_min: quantity("2D-2", "cL_min"),
        delta_p: quantity("2D-2", "dp"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_loads_into_typed_values() {
        assert_eq!(rows().len(), 21, "every data row of the CSV");
        let a = dfg_2d1();
        // the gates of issue 14 round these: 5.5795, 0.11752, 0.010619
        assert!((a.cd.value.unwrap() - 5.5795).abs() < 5e-5);
        assert!((a.delta_p.value.unwrap() - 0.11752).abs() < 5e-6);
        assert!((a.cl.value.unwrap() - 0.010619).abs() < 5e-7);
        assert_eq!(a.cd.interval, Some([5.57, 5.59]));
        assert_eq!(a.recirculation_length.value, None);
        assert_eq!(a.recirculation_length.interval, Some([0.0842, 0.0852]));
        assert!((a.recirculation_length.reference().unwrap() - 0.0847).abs() < 1e-12);
        let b = dfg_2d2();
        assert!((b.strouhal.value.unwrap() - 0.3018).abs() < 5e-5);
        assert!((b.cd_max.value.unwrap() - 3.2274).abs() < 5e-5);
        assert!((b.cl_max.value.unwrap() - 0.9866).abs() < 5e-5);
        assert!(b.cd_min.value.unwrap() < b.cd_max.value.unwrap());
        assert!(b.cl_min.value.unwrap() < 0.0 && b.cl_min.interval.is_none());
        assert_eq!(b.delta_p.interval, Some([2.46, 2.50]));
        // the 2014 cL_max lies below the 1996 interval (the trap in cylinder.md)
        let [lo, _] = b.cl_max.interval.unwrap();
        assert!(b.cl_max.value.unwrap() < lo);
        // superseded rows are kept in rows() but not used
        let pg: Vec<_> = rows()
            .into_iter()
            .filter(|r| r.kind == RowKind::PageTable)
            .collect();
        assert_eq!(pg.len(), 3);
        assert!(pg.iter().all(|r| r.source == "FF2pg"));
    }
}
