//! The time-dependent amplitude of an inflow (issue 14, item 4): the scale factor `U(t)`
//! (L/T) of the inflow profile.
//!
//! JSON forms (the names the rest of the project relies on):
//! - a number: constant `U` (as inflows were before issue 14);
//! - `{"ramp": {"to": U, "over": T}}`: `U(t) = U min(1, t / T)`, from rest;
//! - `{"sine": {"amplitude": A, "omega": w, "phase": phi, "offset": c}}`:
//!   `U(t) = A sin(w t + phi) + c` (w in rad/T, phi in rad);
//! - `{"table": [[t, U], ...]}`: linear between rows, the first value before the first row and
//!   the last after the last row (times strictly increasing).
//!
//! Owns: evaluation, validation and the extremes over an interval. Must not depend on the
//! scene or the grid (the scene wires it into its boundaries and prefixes the pointers).

use std::f64::consts::PI;
use std::fmt;

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use serde_json::Value;

use crate::input_error::SceneError;

/// A linear ramp from 0 to `to` over `over`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Ramp {
    /// The amplitude reached at `t = over` and kept after, L/T.
    pub to: f64,
    /// Duration of the ramp, T (> 0).
    pub over: f64,
}

/// `A sin(omega t + phase) + offset`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Sine {
    /// A, L/T.
    pub amplitude: f64,
    /// Angular frequency omega, rad/T.
    pub omega: f64,
    /// Phase phi, rad. Default: 0.
    #[serde(default)]
    pub phase: f64,
    /// Offset c, L/T. Default: 0.
    #[serde(default)]
    pub offset: f64,
}

/// The inflow amplitude `U(t)`, L/T.
#[derive(Debug, Clone, PartialEq)]
pub enum Amplitude {
    /// Constant.
    Constant(f64),
    /// Linear ramp from rest.
    Ramp(Ramp),
    /// Sinusoid.
    Sine(Sine),
    /// Piecewise-linear table of `[t, U]` rows.
    Table(Vec<[f64; 2]>),
}

/// The object forms, externally tagged (one key: `ramp`, `sine` or `table`).
#[derive(Serialize, Deserialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Varying {
    /// `{"ramp": {"to": U, "over": T}}`.
    Ramp(Ramp),
    /// `{"sine": {"amplitude": A, "omega": w, "phase": phi, "offset": c}}`.
    Sine(Sine),
    /// `{"table": [[t, U], ...]}`: rows `[t (T), U (L/T)]`, times strictly increasing.
    Table(Vec<[f64; 2]>),
}

// The wire form of an `Amplitude` for the OpenAPI schema only; parsing goes through
// `Amplitude`'s own `Deserialize`, whose errors name the form that was expected.
/// Mean inflow speed U(t), L/T: a number (constant) or one of the time-dependent forms `ramp`,
/// `sine`, `table`.
#[derive(Serialize)]
#[cfg_attr(feature = "utoipa", derive(utoipa::ToSchema), schema(as = Amplitude))]
#[serde(untagged)]
pub enum AmplitudeRepr {
    /// A constant amplitude, L/T.
    Constant(f64),
    /// A time-dependent amplitude.
    Varying(Varying),
}

impl Serialize for Amplitude {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Amplitude::Constant(u) => s.serialize_f64(*u),
            Amplitude::Ramp(r) => Varying::Ramp(*r).serialize(s),
            Amplitude::Sine(w) => Varying::Sine(*w).serialize(s),
            Amplitude::Table(t) => Varying::Table(t.clone()).serialize(s),
        }
    }
}

impl<'de> Deserialize<'de> for Amplitude {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Amplitude, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Amplitude;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "an inflow velocity: a number or one of {\"ramp\": ...}, {\"sine\": ...}, {\"table\": ...}",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Amplitude, E> {
                Ok(Amplitude::Constant(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Amplitude, E> {
                Ok(Amplitude::Constant(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Amplitude, E> {
                Ok(Amplitude::Constant(v as f64))
            }
            fn visit_map<M: MapAccess<'de>>(self, m: M) -> Result<Amplitude, M::Error> {
                // through a Value, so that the message can say where inside the amplitude the
                // problem is: inside a boundary (an internally tagged enum) the parser's own
                // path stops at the side
                let value = Value::deserialize(de::value::MapAccessDeserializer::new(m))?;
                let v = serde_path_to_error::deserialize::<_, Varying>(value).map_err(|e| {
                    // `ramp.from`, `table[1]` -> `ramp/from`, `table/1`
                    let at: String = e
                        .path()
                        .to_string()
                        .chars()
                        .filter(|&c| c != ']')
                        .map(|c| if c == '.' || c == '[' { '/' } else { c })
                        .collect();
                    de::Error::custom(format!("velocity/{at}: {}", e.inner()))
                })?;
                Ok(match v {
                    Varying::Ramp(r) => Amplitude::Ramp(r),
                    Varying::Sine(s) => Amplitude::Sine(s),
                    Varying::Table(t) => Amplitude::Table(t),
                })
            }
        }
        d.deserialize_any(V)
    }
}

fn error(
    pointer: impl Into<String>,
    message: impl Into<String>,
    value: impl Serialize,
) -> SceneError {
    SceneError {
        pointer: pointer.into(),
        message: message.into(),
        value: serde_json::to_value(value).unwrap_or(Value::Null),
    }
}

impl Amplitude {
    /// `U(t)`, L/T, at time `t` (T).
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Amplitude::Constant(u) => *u,
            Amplitude::Ramp(r) => r.to * (t / r.over).clamp(0.0, 1.0),
            Amplitude::Sine(s) => s.amplitude * (s.omega * t + s.phase).sin() + s.offset,
            Amplitude::Table(rows) => {
                let Some(first) = rows.first() else {
                    return 0.0;
                };
                if t <= first[0] {
                    return first[1];
                }
                for w in rows.windows(2) {
                    let ([t0, u0], [t1, u1]) = (w[0], w[1]);
                    if t <= t1 {
                        return u0 + (u1 - u0) * (t - t0) / (t1 - t0);
                    }
                }
                rows[rows.len() - 1][1]
            }
        }
    }

    /// True when `U` depends on time (every form but a number).
    pub fn varies(&self) -> bool {
        !matches!(self, Amplitude::Constant(_))
    }

    /// The mean `(1 / (t1 - t0)) int_{t0}^{t1} U dt` over a step, L/T (`U(t0)` when
    /// `t1 == t0`): exact for every form. The piecewise-linear forms sum trapezoids between
    /// their breakpoints (inside one linear piece: `(U(t0) + U(t1)) / 2`, so a constant comes
    /// back bit for bit); the sine is `A sin(w t_m + phi) sinc(w h) + c` with `t_m` the
    /// midpoint and `h = (t1 - t0) / 2` (the difference of cosines without cancellation).
    pub fn mean_over(&self, t0: f64, t1: f64) -> f64 {
        if t1 == t0 {
            return self.at(t0);
        }
        match self {
            Amplitude::Constant(u) => *u,
            Amplitude::Sine(s) => {
                let (tm, h) = (0.5 * (t0 + t1), 0.5 * (t1 - t0));
                let x = s.omega * h;
                let sinc = if x.abs() < 1e-4 {
                    1.0 - x * x / 6.0
                } else {
                    x.sin() / x
                };
                s.amplitude * (s.omega * tm + s.phase).sin() * sinc + s.offset
            }
            Amplitude::Ramp(r) => self.trapezoids(&[0.0, r.over], t0, t1),
            Amplitude::Table(rows) => {
                // breakpoints only: no allocation per step for tables up to 64 rows
                let mut b = [0.0; 64];
                if rows.len() <= b.len() {
                    for (x, r) in b.iter_mut().zip(rows) {
                        *x = r[0];
                    }
                    self.trapezoids(&b[..rows.len()], t0, t1)
                } else {
                    let b: Vec<f64> = rows.iter().map(|r| r[0]).collect();
                    self.trapezoids(&b, t0, t1)
                }
            }
        }
    }

    /// Mean of a piecewise-linear `U` with the (increasing) breakpoints `breaks` over
    /// `[t0, t1]` (either order).
    fn trapezoids(&self, breaks: &[f64], t0: f64, t1: f64) -> f64 {
        let (a, b) = (t0.min(t1), t0.max(t1));
        let inside = breaks.iter().filter(|&&t| t > a && t < b);
        if inside.clone().next().is_none() {
            return 0.5 * (self.at(a) + self.at(b));
        }
        let (mut sum, mut prev) = (0.0, a);
        for &t in inside.chain(std::iter::once(&b)) {
            sum += 0.5 * (self.at(prev) + self.at(t)) * (t - prev);
            prev = t;
        }
        sum / (b - a)
    }

    /// The largest `|U|` over `[0, t_end]`, L/T: the speed scale of the inflow (velocity
    /// scale, adaptive dt, physical range). A `t_end` that is not a positive finite time
    /// (refused elsewhere) gives the bound over all `t >= 0`; NaN when a parameter is NaN.
    pub fn peak(&self, t_end: f64) -> f64 {
        if !self.is_finite() {
            return f64::NAN;
        }
        if let Amplitude::Constant(u) = self {
            return u.abs();
        }
        let t_end = if t_end.is_finite() && t_end > 0.0 {
            t_end
        } else {
            match self {
                Amplitude::Sine(s) => return s.offset.abs() + s.amplitude.abs(),
                Amplitude::Ramp(r) => r.over,
                Amplitude::Table(rows) => rows.last().map_or(0.0, |r| r[0].max(0.0)),
                Amplitude::Constant(_) => 0.0,
            }
        };
        self.maximum(t_end).0.abs().max(self.minimum(t_end).0.abs())
    }

    /// True when every parameter is a finite number (and a table has a row).
    pub fn is_finite(&self) -> bool {
        match self {
            Amplitude::Constant(u) => u.is_finite(),
            Amplitude::Ramp(r) => r.to.is_finite() && r.over.is_finite(),
            Amplitude::Sine(s) => [s.amplitude, s.omega, s.phase, s.offset]
                .iter()
                .all(|x| x.is_finite()),
            Amplitude::Table(rows) => {
                !rows.is_empty() && rows.iter().flatten().all(|x| x.is_finite())
            }
        }
    }

    /// Every problem of the amplitude, pointers relative to it (`/ramp/over`, `/table/2/0`).
    pub fn validate(&self) -> Vec<SceneError> {
        let mut e = Vec::new();
        let finite = |e: &mut Vec<SceneError>, p: &str, v: f64| {
            if !v.is_finite() {
                e.push(error(p, "must be a finite number", v));
            }
        };
        match self {
            Amplitude::Constant(u) => finite(&mut e, "", *u),
            Amplitude::Ramp(r) => {
                finite(&mut e, "/ramp/to", r.to);
                if !(r.over.is_finite() && r.over > 0.0) {
                    e.push(error(
                        "/ramp/over",
                        "must be a finite duration greater than 0",
                        r.over,
                    ));
                }
            }
            Amplitude::Sine(s) => {
                finite(&mut e, "/sine/amplitude", s.amplitude);
                finite(&mut e, "/sine/omega", s.omega);
                finite(&mut e, "/sine/phase", s.phase);
                finite(&mut e, "/sine/offset", s.offset);
            }
            Amplitude::Table(rows) => {
                if rows.is_empty() {
                    e.push(error("/table", "needs at least one [t, U] row", rows));
                }
                for (k, r) in rows.iter().enumerate() {
                    finite(&mut e, &format!("/table/{k}/0"), r[0]);
                    finite(&mut e, &format!("/table/{k}/1"), r[1]);
                    if k > 0
                        && r[0].is_finite()
                        && rows[k - 1][0].is_finite()
                        && r[0] <= rows[k - 1][0]
                    {
                        e.push(error(
                            format!("/table/{k}/0"),
                            format!(
                                "times must increase (row {} has t = {})",
                                k - 1,
                                rows[k - 1][0]
                            ),
                            r[0],
                        ));
                    }
                }
            }
        }
        e
    }

    /// The minimum of `U` over `[0, t_end]` and a time where it is attained (exact: the
    /// piecewise-linear forms at their breakpoints and the interval ends; the sine at the ends
    /// and at the first phase `w t + phi = -sign(A) pi / 2 + 2 pi k` inside the interval,
    /// where it is `c - |A|`). Call on a valid amplitude with `t_end >= 0`.
    pub fn minimum(&self, t_end: f64) -> (f64, f64) {
        self.extreme(t_end, 1.0)
    }

    /// The maximum of `U` over `[0, t_end]` and a time where it is attained (as
    /// [`Amplitude::minimum`]; the sine's is `c + |A|`): the speed the adaptive dt must allow.
    pub fn maximum(&self, t_end: f64) -> (f64, f64) {
        self.extreme(t_end, -1.0)
    }

    /// Minimum of `sign * U` (sign 1: the minimum, -1: the maximum), returned as U.
    fn extreme(&self, t_end: f64, sign: f64) -> (f64, f64) {
        let mut candidates = vec![0.0, t_end];
        match self {
            Amplitude::Constant(_) => {}
            Amplitude::Ramp(r) => candidates.push(r.over.min(t_end)),
            Amplitude::Table(rows) => {
                candidates.extend(rows.iter().map(|r| r[0]).filter(|&t| t > 0.0 && t < t_end))
            }
            Amplitude::Sine(s) => {
                if s.omega != 0.0 && s.amplitude != 0.0 {
                    // phases swept over [0, t_end], and the phase of the wanted extreme
                    let (a, b) = (s.phase, s.omega * t_end + s.phase);
                    let (lo, hi) = (a.min(b), a.max(b));
                    let target = -sign * s.amplitude.signum() * 0.5 * PI;
                    let k = ((lo - target) / (2.0 * PI)).ceil();
                    let theta = target + 2.0 * PI * k;
                    if theta <= hi {
                        let t = ((theta - s.phase) / s.omega).clamp(0.0, t_end);
                        // the analytic value, free of the round-off of evaluating at t
                        return (s.offset - sign * s.amplitude.abs(), t);
                    }
                }
            }
        }
        candidates
            .into_iter()
            .map(|t| (self.at(t), t))
            .fold((f64::INFINITY * sign, 0.0), |m, c| {
                if sign * c.0 < sign * m.0 { c } else { m }
            })
    }

    /// An error (pointer relative to the amplitude, i.e. `""`) when `U` falls below 0 somewhere
    /// in `[0, t_end]` (T): an inflow must not turn into an outflow.
    ///
    /// For a table the pointer names the row to change (`/table/K`): the row at the time of
    /// the minimum, or the lower end of the segment holding it (whose value is negative).
    pub fn check_non_negative(&self, t_end: f64) -> Option<SceneError> {
        let (u, t) = self.minimum(t_end);
        if u >= 0.0 {
            return None;
        }
        let message = format!(
            "the inflow amplitude falls to {u} at t = {t} within [0, {t_end}]; it must stay >= 0"
        );
        Some(match self {
            Amplitude::Table(rows) => {
                let k = Self::offending_row(rows, t);
                error(format!("/table/{k}"), message, rows[k])
            }
            _ => error("", message, self),
        })
    }

    /// The row of a (non-empty, increasing) table that makes its value at `t` lowest: the
    /// row at `t`, else the lower of the two rows around `t` (the first / last outside them).
    fn offending_row(rows: &[[f64; 2]], t: f64) -> usize {
        let n = rows.len();
        if let Some(k) = rows.iter().position(|r| r[0] == t) {
            return k;
        }
        match rows.iter().position(|r| r[0] > t) {
            Some(0) => 0,
            None => n - 1,
            Some(k) if rows[k][1] < rows[k - 1][1] => k,
            Some(k) => k - 1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn parse(v: Value) -> Result<Amplitude, (String, String)> {
        serde_path_to_error::deserialize::<_, Amplitude>(v)
            .map_err(|e| (e.path().to_string(), e.inner().to_string()))
    }

    #[test]
    fn all_forms_deserialize_and_round_trip() {
        let forms = [
            json!(0.2),
            json!(1),
            json!({"ramp": {"to": 1.5, "over": 1.0}}),
            json!({"sine": {"amplitude": 0.5, "omega": 6.0, "phase": 0.1, "offset": 1.0}}),
            json!({"table": [[0.0, 0.0], [1.0, 2.0], [3.0, 2.0]]}),
        ];
        for f in forms {
            let a = parse(f.clone()).unwrap();
            let back = serde_json::to_value(&a).unwrap();
            assert_eq!(parse(back).unwrap(), a, "{f}");
        }
        assert_eq!(parse(json!(1)).unwrap(), Amplitude::Constant(1.0));
        let s = parse(json!({"sine": {"amplitude": 2.0, "omega": 1.0}})).unwrap();
        assert_eq!(
            s,
            Amplitude::Sine(Sine {
                amplitude: 2.0,
                omega: 1.0,
                phase: 0.0,
                offset: 0.0
            })
        );
    }

    #[test]
    fn bad_forms_name_the_field() {
        // the message names the place inside the amplitude (the parser's path cannot: inside
        // a boundary it stops at the side)
        let (_, msg) = parse(json!({"ramp": {"to": 1.0, "over": 1.0, "from": 0.0}})).unwrap_err();
        assert!(
            msg.starts_with("velocity/ramp/from: unknown field `from`"),
            "{msg}"
        );
        let (_, msg) = parse(json!({"square": {}})).unwrap_err();
        assert!(msg.contains("unknown variant `square`"), "{msg}");
        let (_, msg) = parse(json!({"table": [[0.0, 1.0], [1.0]]})).unwrap_err();
        assert!(msg.starts_with("velocity/table/1: "), "{msg}");
        let (_, msg) = parse(json!("fast")).unwrap_err();
        assert!(msg.contains("a number or one of"), "{msg}");
    }

    #[test]
    fn evaluation() {
        let ramp = Amplitude::Ramp(Ramp { to: 1.5, over: 2.0 });
        assert_eq!(
            [ramp.at(0.0), ramp.at(1.0), ramp.at(2.0), ramp.at(9.0)],
            [0.0, 0.75, 1.5, 1.5]
        );
        let sine = Amplitude::Sine(Sine {
            amplitude: 2.0,
            omega: PI,
            phase: 0.5 * PI,
            offset: 1.0,
        });
        assert!((sine.at(0.0) - 3.0).abs() < 1e-15 && (sine.at(1.0) + 1.0).abs() < 1e-15);
        let table = Amplitude::Table(vec![[1.0, 0.0], [2.0, 4.0], [4.0, 1.0]]);
        assert_eq!(
            [
                table.at(0.0),
                table.at(1.5),
                table.at(3.0),
                table.at(4.0),
                table.at(10.0)
            ],
            [0.0, 2.0, 2.5, 1.0, 1.0]
        );
        assert_eq!(Amplitude::Constant(0.3).at(5.0), 0.3);
    }

    #[test]
    fn step_means_are_exact() {
        // hand integrals: ramp 2 min(1, t / 4); 2 sin(pi t) + 1; the table of `evaluation`
        let ramp = Amplitude::Ramp(Ramp { to: 2.0, over: 4.0 });
        assert_eq!(ramp.mean_over(1.0, 3.0), 1.0);
        assert_eq!(ramp.mean_over(2.0, 6.0), 1.75); // (3 + 4) / 4
        assert_eq!(ramp.mean_over(-1.0, 1.0), 0.125); // 0 before t = 0
        assert_eq!(ramp.mean_over(5.0, 7.0), 2.0);
        let sine = Amplitude::Sine(Sine {
            amplitude: 2.0,
            omega: PI,
            phase: 0.0,
            offset: 1.0,
        });
        assert!((sine.mean_over(0.0, 1.0) - (4.0 / PI + 1.0)).abs() < 1e-15);
        assert!(
            (sine.mean_over(0.3, 2.3) - 1.0).abs() < 1e-15,
            "a whole period"
        );
        // a tiny step: the midpoint value, no cancellation (the cosine difference would lose
        // 9 digits here)
        let (t, h) = (0.37, 1e-9);
        assert!((sine.mean_over(t, t + h) - sine.at(t + 0.5 * h)).abs() < 1e-15);
        assert_eq!(sine.mean_over(0.5, 0.5), sine.at(0.5));
        let table = Amplitude::Table(vec![[1.0, 0.0], [2.0, 4.0], [4.0, 1.0]]);
        assert_eq!(table.mean_over(0.0, 3.0), 1.75); // (0 + 2 + 3.25) / 3
        assert_eq!(table.mean_over(3.0, 10.0), 7.75 / 7.0); // (1.75 + 6) / 7
        assert_eq!(table.mean_over(2.5, 3.5), 2.5); // inside one piece
        // a constant in any form comes back bit for bit
        let u = 0.1 + 0.2;
        for a in [
            Amplitude::Constant(u),
            Amplitude::Table(vec![[0.0, u]]),
            Amplitude::Table(vec![[0.0, u], [5.0, u]]),
        ] {
            assert_eq!(a.mean_over(0.013, 0.0261), u, "{a:?}");
            assert_eq!(a.at(0.7), u, "{a:?}");
        }
        // every form against a fine midpoint sum
        for a in [ramp, sine, table] {
            for (t0, t1) in [(0.0, 0.9), (0.8, 2.7), (1.9, 4.6)] {
                let n = 200_000;
                let dt = (t1 - t0) / n as f64;
                let mid = (0..n)
                    .map(|k| a.at(t0 + (k as f64 + 0.5) * dt))
                    .sum::<f64>()
                    / n as f64;
                assert!((a.mean_over(t0, t1) - mid).abs() < 1e-9, "{a:?} {t0} {t1}");
            }
        }
    }

    #[test]
    fn peak_is_the_largest_speed_of_the_run() {
        let s = Amplitude::Sine(Sine {
            amplitude: -0.5,
            omega: 2.0,
            phase: 0.0,
            offset: 1.0,
        });
        assert_eq!(s.peak(3.0), 1.5);
        assert_eq!(
            s.peak(f64::NAN),
            1.5,
            "no valid t_end: the bound over all time"
        );
        assert_eq!(Amplitude::Ramp(Ramp { to: 2.0, over: 4.0 }).peak(1.0), 0.5);
        assert_eq!(Amplitude::Ramp(Ramp { to: 2.0, over: 4.0 }).peak(9.0), 2.0);
        assert_eq!(
            Amplitude::Table(vec![[0.0, 1.0], [2.0, 3.0], [4.0, 0.0]]).peak(10.0),
            3.0
        );
        assert_eq!(Amplitude::Constant(-0.25).peak(1.0), 0.25);
        assert!(
            Amplitude::Ramp(Ramp {
                to: f64::NAN,
                over: 1.0
            })
            .peak(1.0)
            .is_nan()
        );
    }

    #[test]
    fn validation_pointers() {
        let p =
            |a: Amplitude| -> Vec<String> { a.validate().into_iter().map(|e| e.pointer).collect() };
        assert_eq!(
            p(Amplitude::Ramp(Ramp { to: 1.0, over: 0.0 })),
            ["/ramp/over"]
        );
        assert_eq!(
            p(Amplitude::Table(vec![
                [0.0, 1.0],
                [2.0, f64::NAN],
                [1.0, 1.0]
            ])),
            ["/table/1/1", "/table/2/0"]
        );
        assert_eq!(p(Amplitude::Table(vec![])), ["/table"]);
        assert_eq!(
            p(Amplitude::Sine(Sine {
                amplitude: 1.0,
                omega: f64::INFINITY,
                phase: 0.0,
                offset: 0.0
            })),
            ["/sine/omega"]
        );
        assert!(p(Amplitude::Constant(0.2)).is_empty());
    }

    #[test]
    fn ramp_and_table_minimum_is_exact() {
        assert!(
            Amplitude::Ramp(Ramp { to: 1.0, over: 1.0 })
                .check_non_negative(5.0)
                .is_none()
        );
        let down = Amplitude::Ramp(Ramp {
            to: -1.0,
            over: 4.0,
        });
        assert_eq!(down.minimum(2.0), (-0.5, 2.0));
        assert!(down.check_non_negative(2.0).is_some());
        // dips below zero between t = 1 and t = 3 only
        let t = Amplitude::Table(vec![[0.0, 1.0], [2.0, -1.0], [4.0, 1.0]]);
        assert_eq!(t.minimum(10.0), (-1.0, 2.0));
        assert_eq!(t.minimum(1.0), (0.0, 1.0));
        assert!(t.check_non_negative(1.0).is_none());
        let e = t.check_non_negative(1.5).unwrap();
        // the row that brings the value down: [2, -1]
        assert_eq!(e.pointer, "/table/1");
        assert!(e.message.contains("-0.5 at t = 1.5"), "{}", e.message);
        assert!(Amplitude::Constant(-0.1).check_non_negative(0.0).is_some());
    }

    #[test]
    fn maximum_bounds_the_speed() {
        let s = Amplitude::Sine(Sine {
            amplitude: -0.5,
            omega: 2.0,
            phase: 0.0,
            offset: 1.0,
        });
        // -0.5 sin(2 t) + 1 peaks at 1.5 where 2 t = 3 pi / 2
        let (u, t) = s.maximum(3.0);
        assert!(
            (u - 1.5).abs() < 1e-15 && (t - 0.75 * PI).abs() < 1e-15,
            "{u} {t}"
        );
        assert_eq!(
            s.maximum(0.5).0,
            s.at(0.0),
            "not reached: the start is the largest"
        );
        let t = Amplitude::Table(vec![[0.0, 1.0], [2.0, 3.0], [4.0, 0.0]]);
        assert_eq!(t.maximum(10.0), (3.0, 2.0));
        assert_eq!(t.maximum(1.0), (2.0, 1.0));
        assert_eq!(
            Amplitude::Ramp(Ramp { to: 2.0, over: 4.0 }).maximum(1.0),
            (0.5, 1.0)
        );
    }

    proptest::proptest! {
        #[test]
        fn extremes_match_a_dense_sample(
            a in -2.0f64..2.0, w in -6.0f64..6.0, ph in -4.0f64..4.0, c in -1.0f64..1.0,
            te in 0.0f64..5.0,
            rows in proptest::collection::vec((0.01f64..1.0, -1.0f64..1.0), 1..6),
        ) {
            let mut t = -0.5;
            let table: Vec<[f64; 2]> = rows.iter().map(|&(dt, u)| { t += dt; [t, u] }).collect();
            let forms = [
                Amplitude::Sine(Sine { amplitude: a, omega: w, phase: ph, offset: c }),
                Amplitude::Table(table),
                Amplitude::Ramp(Ramp { to: a, over: 0.1 + ph.abs() }),
            ];
            for f in forms {
                let n = 20_000;
                // a dense sample plus the breakpoints (there a piecewise-linear form peaks)
                let mut times: Vec<f64> = (0..=n).map(|k| te * (k as f64 / n as f64)).collect();
                match &f {
                    Amplitude::Table(rows) => times.extend(rows.iter().map(|r| r[0])),
                    Amplitude::Ramp(r) => times.push(r.over),
                    _ => {}
                }
                let samples: Vec<f64> = times
                    .into_iter()
                    .filter(|t| (0.0..=te).contains(t))
                    .map(|t| f.at(t))
                    .collect();
                let lo = samples.iter().cloned().fold(f64::INFINITY, f64::min);
                let hi = samples.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                let (m, tm) = f.minimum(te);
                let (x, tx) = f.maximum(te);
                // the extremes bound every sample and are attained (to the sine's sampling
                // error, A w^2 (te / n)^2 / 8 < 2e-7)
                proptest::prop_assert!(m <= lo + 1e-12 && lo - m < 1e-6, "{f:?}: {m} {lo}");
                proptest::prop_assert!(x >= hi - 1e-12 && x - hi < 1e-6, "{f:?}: {x} {hi}");
                proptest::prop_assert!((0.0..=te).contains(&tm) && (0.0..=te).contains(&tx));
                proptest::prop_assert!((f.at(tm) - m).abs() < 1e-9 && (f.at(tx) - x).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn sine_minimum_is_analytic() {
        // 0.5 sin(2 t) + 0.4: minimum -0.1 at 2 t = 3 pi / 2, i.e. t = 2.356...
        let s = Amplitude::Sine(Sine {
            amplitude: 0.5,
            omega: 2.0,
            phase: 0.0,
            offset: 0.4,
        });
        assert!(
            s.check_non_negative(2.0).is_none(),
            "min on [0, 2] is at t = 2: {:?}",
            s.minimum(2.0)
        );
        assert!((s.minimum(2.0).0 - (0.5 * 4f64.sin() + 0.4)).abs() < 1e-15);
        let (u, t) = s.minimum(3.0);
        assert!(
            (u + 0.1).abs() < 1e-15 && (t - 0.75 * PI).abs() < 1e-15,
            "{u} {t}"
        );
        assert!(s.check_non_negative(3.0).is_some());
        // negative amplitude and negative omega: -0.5 sin(-t + 1) + 0.5 >= 0 always, = 0 at a minimum
        let n = Amplitude::Sine(Sine {
            amplitude: -0.5,
            omega: -1.0,
            phase: 1.0,
            offset: 0.5,
        });
        assert_eq!(n.minimum(10.0).0, 0.0);
        assert!(n.check_non_negative(10.0).is_none());
        // brute force agrees on a dense sample
        for (a, w, ph, c, te) in [
            (1.0, 3.0, 0.2, 0.9, 1.7),
            (-2.0, 0.5, -1.0, 0.0, 0.3),
            (0.7, -4.0, 2.0, 0.1, 6.0),
        ] {
            let s = Amplitude::Sine(Sine {
                amplitude: a,
                omega: w,
                phase: ph,
                offset: c,
            });
            let brute = (0..=100_000)
                .map(|k| s.at(te * k as f64 / 100_000.0))
                .fold(f64::INFINITY, f64::min);
            let (m, _) = s.minimum(te);
            assert!(m <= brute + 1e-15 && brute - m < 1e-8, "{m} {brute}");
        }
    }
}
