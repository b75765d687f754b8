//! `mlemp-client interp-study --function f|f1|f3 --n 9,17,33,65 [--offset C] [--json]`: the
//! seed's interpolation study (issue 3 item 6), a thin front end over
//! [`mlemp_core::interp::study::interp_study`].
//!
//! Table: one row per (n, scheme) with the RMS error over the 4 x 4 evaluation points per cell,
//! the observed order against the previous n (`-` for the first n or at rounding level) and
//! the fraction of evaluation points that fell back. JSON (`--json`):
//! `{"function": "f", "rows": [{"n": 9, "scheme": "bilinear", "l2": ..., "order": null,
//! "fallback_fraction": 0.0}, ...]}`.

use clap::Args;
use mlemp_core::interp::study::{StudyFunction, StudyRow, interp_study};
use std::process::ExitCode;

#[derive(Args, Debug)]
pub struct InterpStudyArgs {
    /// Test function: f = 25/(25+(x-0.2)^2+2y^2), f1 = sqrt(1+0.04((x-0.5)^2+(y-1)^2)), f3 = cubic.
    #[arg(long, value_parser = parse_function)]
    pub function: StudyFunction,
    /// Nodes per direction, comma separated (each >= 2).
    #[arg(long, value_delimiter = ',', default_value = "9,17,33,65", value_parser = parse_n)]
    pub n: Vec<usize>,
    /// Interpolate f + C instead of f (shows the seed scheme's non-invariance).
    #[arg(long, default_value_t = 0.0, value_parser = parse_offset, allow_hyphen_values = true)]
    pub offset: f64,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn parse_function(s: &str) -> Result<StudyFunction, String> {
    StudyFunction::parse(s).ok_or_else(|| format!("unknown function `{s}` (expected f, f1 or f3)"))
}

fn parse_n(s: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a node count"))?;
    if !(2..=4097).contains(&n) {
        return Err(format!("n = {n}: must be in 2..=4097"));
    }
    Ok(n)
}

fn parse_offset(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(c) if c.is_finite() => Ok(c),
        _ => Err(format!("`{s}` is not a finite number")),
    }
}

/// The JSON document of issue 3 item 6.
pub fn to_json(function: StudyFunction, rows: &[StudyRow]) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = rows
        .iter()
        .map(|r| {
            serde_json::json!({
                "n": r.n,
                "scheme": r.scheme,
                "l2": r.l2,
                "order": r.order,
                "fallback_fraction": r.fallback_fraction,
            })
        })
        .collect();
    serde_json::json!({ "function": function.name(), "rows": rows })
}

/// The plain-text table.
pub fn to_table(function: StudyFunction, offset: f64, rows: &[StudyRow]) -> String {
    let mut s = format!("function {}, offset {offset}\n", function.name());
    s.push_str(&format!(
        "{:<5} {:<13} {:>11} {:>6} {:>9}\n",
        "n", "scheme", "l2", "order", "fallback"
    ));
    for r in rows {
        let order = r
            .order
            .map_or_else(|| "-".to_string(), |o| format!("{o:.2}"));
        s.push_str(&format!(
            "{:<5} {:<13} {:>11.3e} {:>6} {:>9.3}\n",
            r.n, r.scheme, r.l2, order, r.fallback_fraction
        ));
    }
    s
}

pub fn run(args: &InterpStudyArgs) -> ExitCode {
    let rows = interp_study(args.function, &args.n, args.offset);
    if args.json {
        println!("{}", to_json(args.function, &rows));
    } else {
        print!("{}", to_table(args.function, args.offset, &rows));
    }
    ExitCode::SUCCESS
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_shape_matches_the_issue() {
        let rows = interp_study(StudyFunction::F, &[9, 17], 0.0);
        let j = to_json(StudyFunction::F, &rows);
        assert_eq!(j["function"], "f");
        let r = j["rows"].as_array().expect("rows");
        assert_eq!(r.len(), 12);
        assert_eq!(r[0]["n"], 9);
        assert_eq!(r[0]["scheme"], "bilinear");
        assert!(r[0]["order"].is_null());
        assert_eq!(r[0]["fallback_fraction"], 0.0);
        let l2 = r[0]["l2"].as_f64().expect("l2");
        assert!((l2 - 2.916e-4).abs() < 1e-7, "{l2}");
        assert!(
            r[6]["order"]
                .as_f64()
                .is_some_and(|o| (o - 2.0).abs() < 0.01)
        );
        let keys: Vec<&String> = r[0].as_object().expect("obj").keys().collect();
        assert_eq!(keys.len(), 5);
        assert!(to_table(StudyFunction::F, 0.0, &rows).contains("rbf_optimum"));
    }

    #[test]
    fn bad_arguments_are_errors() {
        assert!(parse_function("g").is_err());
        assert!(parse_n("1").is_err() && parse_n("x").is_err() && parse_n("9").is_ok());
        assert!(parse_offset("nan").is_err() && parse_offset("-0.98") == Ok(-0.98));
    }
}
