//! Metrics of a periodic flow from its force history (the DFG 2D-2 quantities, Schäfer & Turek
//! 1996): the Strouhal number, the extremes of the force coefficients over a period and the
//! pressure difference half a period after the lift maximum.
//!
//! **Rule.** The history is judged on its *settled window*, the second half of the recorded
//! time span `[t_first + (t_last - t_first) / 2, t_last]` (a run starts from rest; its first
//! half holds the onset of shedding). In the window:
//! - the mean level of the lift is the midrange `m = (max cl + min cl) / 2`;
//! - the upward crossings of `cl - m` are located by linear interpolation between samples,
//!   with hysteresis ([`HYSTERESIS`]: noise about the mean adds no crossing):
//!   `t_0 < t_1 < ... < t_P`, `P >= 1` whole periods; the frequency is `f = P / (t_P - t_0)`
//!   and `St = f L / U` (`L`, `U` the reference length and velocity of `output.forces`);
//! - `cd_max`, `cd_min`, `cl_max`, `cl_min` are the extremes over each whole period
//!   `[t_{i-1}, t_i]` of the least-squares trigonometric series of [`HARMONICS`] harmonics of
//!   that period's own frequency, fitted to its samples (a period with too few samples: the
//!   extreme sample refined by the parabola through it and its neighbours), averaged over the
//!   `P` periods, with the period-to-period scatter `cd_max_std`, `cl_max_std`. The per-step
//!   forces carry particle noise, and the largest sample of a noisy period is biased outward
//!   (DFG 2D-2 at 20 cells per D: per-period `cl_max` 0.956-1.008 by samples); the sampled
//!   extremes are kept beside the fitted ones ([`PeriodicMetrics::sampled`]);
//! - `delta_p` is taken at `t* = t_max + 1 / (2 f)` (`t_max` the time of a period's lift
//!   maximum, from the series), the DFG definition, and averaged over the periods; when `t*` lies past the end of
//!   the history, one period earlier, `t* - 1 / f` (the flow is periodic); linear interpolation
//!   in time;
//! - `cl_max_drift = (cl_max(P) - cl_max(P-1)) / cl_max(P)`, the change of the lift maximum
//!   between the last two periods (needs `P >= 2`; NaN otherwise): how far from settled the
//!   oscillation still is.
//!
//! Owns: this rule and the history it reads. Must not depend on the step or the run controller.

use serde::{Deserialize, Serialize};

/// Hysteresis of the crossing rule, relative to the lift's range `max cl - min cl` over the
/// settled window: after a crossing, the lift must fall below `m - HYSTERESIS (max - min)`
/// before the next upward crossing of `m` counts (a quarter of the half-amplitude).
pub const HYSTERESIS: f64 = 0.125;

/// One sample per step of the force coefficients and the pressure difference (dimensionless,
/// and M/(L T^2)), for the periodic metrics; part of the checkpoint.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ForceHistory {
    /// Time of each sample, T (increasing).
    pub t: Vec<f64>,
    /// Drag coefficient.
    pub cd: Vec<f64>,
    /// Lift coefficient.
    pub cl: Vec<f64>,
    /// Pressure difference between the scene's two DFG points, M/(L T^2).
    pub delta_p: Vec<f64>,
}

impl ForceHistory {
    /// Append one sample (non-finite samples are kept: the metrics then report nothing).
    pub fn push(&mut self, t: f64, cd: f64, cl: f64, delta_p: f64) {
        self.t.push(t);
        self.cd.push(cd);
        self.cl.push(cl);
        self.delta_p.push(delta_p);
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no sample was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The periodic metrics of a history (see the module docs for the rule).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeriodicMetrics {
    /// Strouhal number `f L / U`.
    pub strouhal: f64,
    /// Shedding frequency `f`, 1/T.
    pub frequency: f64,
    /// Whole periods `P` the frequency was measured over.
    pub periods: usize,
    /// Largest drag coefficient of a period (mean over the periods).
    pub cd_max: f64,
    /// Smallest drag coefficient of a period (mean over the periods).
    pub cd_min: f64,
    /// Largest lift coefficient of a period (mean over the periods).
    pub cl_max: f64,
    /// Smallest lift coefficient of a period (mean over the periods).
    pub cl_min: f64,
    /// Pressure difference half a period after the lift maximum (mean over the periods),
    /// M/(L T^2).
    pub delta_p: f64,
    /// Standard deviation of the per-period `cd_max` (the period-to-period scatter).
    pub cd_max_std: f64,
    /// Standard deviation of the per-period `cl_max`.
    pub cl_max_std: f64,
    /// Relative change of `cl_max` between the last two periods (NaN with one period).
    pub cl_max_drift: f64,
    /// `cd_max`, `cd_min`, `cl_max`, `cl_min` by the largest or smallest sample of each period
    /// (parabolic refinement) instead of the series fit: the noise biases these outward.
    pub sampled: [f64; 4],
}

/// The periodic metrics of `h` with reference length `length` (L) and velocity `velocity`
/// (L/T); `None` when the settled window holds no whole period, a sample is non-finite, or the
/// lift does not oscillate (constant).
///
/// A last sample whose step is shorter than half the one before is left out (the step control
/// no longer cuts the last step to a sliver, `step::dt::land_on`; a fixed or falling dt still
/// can): the projection's pressure carries the transfer's divergence over dt, so
/// a short step spikes the forces (measured: DFG 2D-2 at 40 cells per D, a last step of
/// 9.6e-6 against 1e-3, gave cd 197 and cl 52, and the midrange of that lift found no period).
pub fn periodic_metrics(h: &ForceHistory, length: f64, velocity: f64) -> Option<PeriodicMetrics> {
    let mut n = h.len();
    if n < 3 || h.cd.len() != n || h.cl.len() != n || h.delta_p.len() != n {
        return None;
    }
    if h.t[n - 1] - h.t[n - 2] < 0.5 * (h.t[n - 2] - h.t[n - 3]) {
        n -= 1;
    }
    let cut;
    let h = if n < h.len() {
        cut = ForceHistory {
            t: h.t[..n].to_vec(),
            cd: h.cd[..n].to_vec(),
            cl: h.cl[..n].to_vec(),
            delta_p: h.delta_p[..n].to_vec(),
        };
        &cut
    } else {
        h
    };
    let (t_first, t_last) = (h.t[0], h.t[n - 1]);
    let start =
        h.t.partition_point(|&t| t < t_first + 0.5 * (t_last - t_first));
    let window = start..n;
    let finite = |v: &[f64]| v[window.clone()].iter().all(|x| x.is_finite());
    if !(finite(&h.t) && finite(&h.cd) && finite(&h.cl) && finite(&h.delta_p)) {
        return None;
    }
    let (lo, hi) = h.cl[window.clone()]
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if hi <= lo {
        return None;
    }
    let m = 0.5 * (lo + hi);
    // upward crossings of cl - m, as (time, index of the sample after the crossing), with
    // hysteresis: a crossing counts only once the lift has been below m - band since the last
    // one, so particle noise about the mean does not add crossings
    let band = HYSTERESIS * (hi - lo);
    let mut armed = false;
    let mut crossings: Vec<(f64, usize)> = Vec::new();
    for k in start.max(1)..n {
        let (a, b) = (h.cl[k - 1] - m, h.cl[k] - m);
        if a < -band {
            armed = true;
        }
        if armed && a < 0.0 && b >= 0.0 {
            let s = -a / (b - a);
            crossings.push((h.t[k - 1] + s * (h.t[k] - h.t[k - 1]), k));
            armed = false;
        }
    }
    let periods = crossings.len().checked_sub(1).filter(|&p| p >= 1)?;
    let (t0, _) = crossings[0];
    let (tp, _) = crossings[periods];
    let frequency = periods as f64 / (tp - t0);
    // per-period extremes and the delta_p half a period after each lift maximum
    let period = 1.0 / frequency;
    let mut per: Vec<[f64; 9]> = Vec::with_capacity(periods);
    for w in crossings.windows(2) {
        let r = (w[0].1 - 1)..w[1].1;
        let sampled = |y: &[f64], sign: f64| extreme(&h.t, y, r.clone(), sign);
        let raw = [
            sampled(&h.cd, 1.0),
            sampled(&h.cd, -1.0),
            sampled(&h.cl, 1.0),
            sampled(&h.cl, -1.0),
        ];
        // the series fit over the samples of the period itself (from the first at or after
        // its start), the sampled extremes where a period has too few samples
        let inside = w[0].1..w[1].1;
        let fit = |y: &[f64], j: usize| {
            fitted_extremes(&h.t, y, inside.clone(), w[0].0, w[1].0)
                .map_or([raw[2 * j], raw[2 * j + 1]], |e| e)
        };
        let [cd_max, cd_min] = fit(&h.cd, 0);
        let [cl_max, cl_min] = fit(&h.cl, 1);
        let mut t_star = cl_max.1 + 0.5 * period;
        if t_star > t_last {
            t_star -= period;
        }
        per.push([
            cd_max.0,
            cd_min.0,
            cl_max.0,
            cl_min.0,
            at_time(&h.t, &h.delta_p, t_star)?,
            raw[0].0,
            raw[1].0,
            raw[2].0,
            raw[3].0,
        ]);
    }
    let mean = |c: usize| per.iter().map(|x| x[c]).sum::<f64>() / periods as f64;
    let std = |c: usize| {
        let m = mean(c);
        let var = per.iter().map(|x| (x[c] - m).powi(2)).sum::<f64>() / periods as f64;
        var.sqrt()
    };
    let cl_max_drift = if periods >= 2 {
        (per[periods - 1][2] - per[periods - 2][2]) / per[periods - 1][2]
    } else {
        f64::NAN
    };
    Some(PeriodicMetrics {
        strouhal: frequency * length / velocity,
        frequency,
        periods,
        cd_max: mean(0),
        cd_min: mean(1),
        cl_max: mean(2),
        cl_min: mean(3),
        delta_p: mean(4),
        cd_max_std: std(0),
        cl_max_std: std(2),
        cl_max_drift,
        sampled: [mean(5), mean(6), mean(7), mean(8)],
    })
}

/// The largest (`sign` 1) or smallest (`sign` -1) value of `y` over the sample range `r`,
/// refined by the parabola through the extreme sample and its neighbours, and its time.
fn extreme(t: &[f64], y: &[f64], r: std::ops::Range<usize>, sign: f64) -> (f64, f64) {
    let k = r
        .clone()
        .max_by(|&a, &b| (sign * y[a]).total_cmp(&(sign * y[b])))
        .unwrap_or(r.start);
    if k == 0 || k + 1 >= y.len() {
        return (y[k], t[k]);
    }
    let (t0, t1, t2) = (t[k - 1], t[k], t[k + 1]);
    let (y0, y1, y2) = (y[k - 1], y[k], y[k + 1]);
    // Newton form of the parabola through the three samples (uneven spacing allowed)
    let d01 = (y1 - y0) / (t1 - t0);
    let d12 = (y2 - y1) / (t2 - t1);
    let c = (d12 - d01) / (t2 - t0);
    if sign * c >= 0.0 || !c.is_finite() {
        return (y1, t1);
    }
    // y(s) = y1 + b (s - t1) + c (s - t1)^2 with b the slope at t1
    let b = d01 + c * (t1 - t0);
    let s = (-b / (2.0 * c)).clamp(t0 - t1, t2 - t1);
    (y1 + b * s + c * s * s, t1 + s)
}

/// Harmonics of a period's own frequency in the least-squares series that each period's
/// extremes are read from ([`fitted_extremes`]): the drag oscillates at twice the lift's
/// frequency, so 8 harmonics hold the lift to its 8th and the drag to its 4th.
pub const HARMONICS: usize = 8;

/// Fewest samples per period for the series fit: four per coefficient; a period with fewer is
/// read from its samples alone.
const MIN_SAMPLES_PER_COEFFICIENT: usize = 4;

/// The largest and smallest value, with their times, of the least-squares trigonometric series
/// `y(t) ~ a_0 + sum_{k=1}^{K} a_k cos(k w s) + b_k sin(k w s)`, `s = t - t_a`,
/// `w = 2 pi / (t_b - t_a)`, `K` = [`HARMONICS`], fitted to the samples `r` of the whole period
/// `[t_a, t_b]`. The series is evaluated at 1024 phases and each extreme refined by the
/// parabola through its neighbours. `None` with fewer than
/// `MIN_SAMPLES_PER_COEFFICIENT (2K + 1)` samples or a singular fit.
///
/// Why: the per-step force carries particle noise (2D-2 at 20 cells per D: std 0.023 in cd, 0.7
/// % of its value, about a running mean), and the largest of ~170 noisy samples is biased up by
/// about two standard deviations; the series averages the noise over the period (its value
/// carries `sqrt((2K + 1) / n)` of the noise).
fn fitted_extremes(
    t: &[f64],
    y: &[f64],
    r: std::ops::Range<usize>,
    t_a: f64,
    t_b: f64,
) -> Option<[(f64, f64); 2]> {
    use nalgebra::{DMatrix, DVector};
    const NCOEF: usize = 2 * HARMONICS + 1;
    let n = r.len();
    if n < MIN_SAMPLES_PER_COEFFICIENT * NCOEF || t_b <= t_a {
        return None;
    }
    let w = 2.0 * std::f64::consts::PI / (t_b - t_a);
    // 1, cos(k w s), sin(k w s) for k = 1..=K
    let basis = |s: f64| {
        let mut row = [1.0; NCOEF];
        for k in 1..=HARMONICS {
            let (sn, cs) = (k as f64 * w * s).sin_cos();
            row[2 * k - 1] = cs;
            row[2 * k] = sn;
        }
        row
    };
    let rows: Vec<[f64; NCOEF]> = r.clone().map(|k| basis(t[k] - t_a)).collect();
    let a = DMatrix::from_fn(n, NCOEF, |i, j| rows[i][j]);
    let b = DVector::from_iterator(n, r.map(|k| y[k]));
    let c = (a.transpose() * &a).cholesky()?.solve(&(a.transpose() * b));
    let value = |s: f64| {
        basis(s)
            .iter()
            .zip(c.iter())
            .map(|(x, y)| x * y)
            .sum::<f64>()
    };
    const PHASES: usize = 1024;
    let ds = (t_b - t_a) / PHASES as f64;
    let v: Vec<f64> = (0..PHASES).map(|i| value(i as f64 * ds)).collect();
    let pick = |sign: f64| {
        let i = (0..PHASES)
            .max_by(|&p, &q| (sign * v[p]).total_cmp(&(sign * v[q])))
            .unwrap_or(0);
        // the parabola through the neighbours (the series is periodic: indices wrap)
        let (y0, y1, y2) = (v[(i + PHASES - 1) % PHASES], v[i], v[(i + 1) % PHASES]);
        let den = y0 - 2.0 * y1 + y2;
        let x = if den.abs() > 0.0 {
            0.5 * (y0 - y2) / den
        } else {
            0.0
        };
        let x = x.clamp(-1.0, 1.0);
        let s = (i as f64 + x) * ds;
        (value(s), t_a + s)
    };
    Some([pick(1.0), pick(-1.0)])
}

/// `y` at time `s` by linear interpolation (None outside the samples).
fn at_time(t: &[f64], y: &[f64], s: f64) -> Option<f64> {
    let k = t.partition_point(|&x| x < s);
    if k == 0 {
        return (t.first() == Some(&s)).then(|| y[0]);
    }
    if k >= t.len() {
        return None;
    }
    let w = (s - t[k - 1]) / (t[k] - t[k - 1]);
    Some(y[k - 1] + w * (y[k] - y[k - 1]))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A shedding-like history: cl = a sin(2 pi f t) + c0, cd = d0 + b sin(4 pi f t + 0.3)
    /// (drag at twice the frequency), dp = p0 + q sin(2 pi f t), after a start-up transient.
    fn synthetic(f: f64, dt: f64, t_end: f64) -> ForceHistory {
        let mut h = ForceHistory::default();
        let n = (t_end / dt).round() as usize;
        for k in 0..=n {
            let t = k as f64 * dt;
            let ramp = if t < 2.0 { t / 2.0 } else { 1.0 };
            let w = 2.0 * PI * f * t;
            h.push(
                t,
                3.2 + 0.02 * ramp * (2.0 * w + 0.3).sin(),
                0.01 + ramp * w.sin(),
                2.48 + 0.1 * w.sin(),
            );
        }
        h
    }

    #[test]
    fn a_sinusoid_gives_its_frequency_and_extremes() {
        // f = 3.018 (St 0.3018 with L 0.1, U 1), 30 samples per period
        let f = 3.018;
        let h = synthetic(f, 1.0 / (30.0 * f), 8.0);
        let m = periodic_metrics(&h, 0.1, 1.0).expect("periodic");
        assert!((m.strouhal - 0.3018).abs() < 1e-6, "{m:?}");
        assert!((m.frequency - f).abs() < 1e-5, "{m:?}");
        // upward crossings in the settled window [4, 8] at t = k / f, k = 13..=24: 11 periods
        assert_eq!(m.periods, 11);
        // parabolic refinement at 30 samples per period: error ~ (2 pi / 30)^2 / 8 ~ 5e-3 of
        // the amplitude before refinement, 1e-4 after
        assert!((m.cl_max - 1.01).abs() < 2e-4, "{}", m.cl_max);
        assert!((m.cl_min + 0.99).abs() < 2e-4, "{}", m.cl_min);
        assert!((m.cd_max - 3.22).abs() < 2e-5, "{}", m.cd_max);
        assert!((m.cd_min - 3.18).abs() < 2e-5, "{}", m.cd_min);
        // half a period after the lift maximum (w = pi/2) dp = p0 + q sin(3 pi / 2) = p0 - q
        assert!((m.delta_p - 2.38).abs() < 1e-3, "{}", m.delta_p);
        assert!(m.cl_max_drift.abs() < 1e-4, "{}", m.cl_max_drift);
    }

    /// A last step cut short to land on t_end with a force spike (as measured: cd 197, cl 52
    /// after a step of 1e-2 of the one before) is left out: the metrics are those without it.
    #[test]
    fn a_short_last_step_with_a_spike_is_left_out() {
        let f = 3.018;
        let dt = 1.0 / (30.0 * f);
        let h = synthetic(f, dt, 8.0);
        let clean = periodic_metrics(&h, 0.1, 1.0).expect("periodic");
        let mut spiked = h.clone();
        let t = spiked.t[spiked.len() - 1] + 0.01 * dt;
        spiked.push(t, 197.0, 52.0, 40.0);
        assert_eq!(periodic_metrics(&spiked, 0.1, 1.0), Some(clean));
        // a last step of ordinary length is kept (the spike then spoils the midrange: no period)
        let mut kept = h.clone();
        let t = kept.t[kept.len() - 1] + 0.6 * dt;
        kept.push(t, 197.0, 52.0, 40.0);
        assert_eq!(periodic_metrics(&kept, 0.1, 1.0), None);
    }

    /// A uniform noise of standard deviation `std` from the project's generator.
    fn noise(rng: &mut crate::particles::SplitMix64, std: f64) -> f64 {
        (rng.next_f64() - 0.5) * std * 12f64.sqrt()
    }

    /// The 2D-2 signal at 20 cells per D: ~166 samples per period, noise std 0.023 in cd and
    /// 0.025 in cl (as measured about a running mean). Measured: the series fit's extremes lie
    /// 0.0083, -0.0087, 0.0016, 0.0016 off (cd_max, cd_min, cl_max, cl_min: the drag has two
    /// peaks per period, and the larger of two noisy peaks keeps some bias); the largest
    /// samples 0.039, -0.040, 0.035, -0.033 (about 1.5 noise std outward). Pinned: fitted
    /// within half a noise std, sampled beyond 0.03.
    #[test]
    fn the_series_fit_removes_the_noise_bias_of_the_extremes() {
        let f = 3.018;
        let mut h = synthetic(f, 1.0 / (166.0 * f), 8.0);
        let mut state = crate::particles::SplitMix64(12345);
        for k in 0..h.len() {
            h.cd[k] += noise(&mut state, 0.023);
            h.cl[k] += noise(&mut state, 0.025);
        }
        let m = periodic_metrics(&h, 0.1, 1.0).expect("periodic");
        assert!((m.strouhal - 0.3018).abs() < 1e-3, "{m:?}");
        let fitted = [
            m.cd_max - 3.22,
            m.cd_min - 3.18,
            m.cl_max - 1.01,
            m.cl_min + 0.99,
        ];
        let sampled = [
            m.sampled[0] - 3.22,
            m.sampled[1] - 3.18,
            m.sampled[2] - 1.01,
            m.sampled[3] + 0.99,
        ];
        println!("fitted errors {fitted:?}, sampled errors {sampled:?}");
        for (e, std) in fitted.iter().zip([0.023, 0.023, 0.025, 0.025]) {
            assert!(e.abs() < std / 2.0, "fitted {fitted:?}");
        }
        for (e, sign) in sampled.iter().zip([1.0, -1.0, 1.0, -1.0]) {
            assert!(sign * e > 0.03, "sampled {sampled:?}");
        }
    }

    /// A clean signal with enough samples goes through the fit: its extremes to 1e-9.
    #[test]
    fn the_series_fit_is_exact_for_a_trigonometric_signal() {
        let f = 3.018;
        let h = synthetic(f, 1.0 / (100.0 * f), 8.0);
        let m = periodic_metrics(&h, 0.1, 1.0).expect("periodic");
        for (got, want) in [
            (m.cd_max, 3.22),
            (m.cd_min, 3.18),
            (m.cl_max, 1.01),
            (m.cl_min, -0.99),
        ] {
            assert!((got - want).abs() < 1e-9, "{got} vs {want}");
        }
        // half a period after the lift maximum: dp = p0 - q, to the linear interpolation
        assert!((m.delta_p - 2.38).abs() < 1e-4, "{}", m.delta_p);
    }

    #[test]
    fn a_growing_oscillation_reports_its_drift() {
        let mut h = synthetic(3.0, 0.01, 6.0);
        for k in 0..h.len() {
            h.cl[k] *= 1.0 + 0.05 * h.t[k];
        }
        let m = periodic_metrics(&h, 0.1, 1.0).expect("periodic");
        // cl_max grows by 5% per unit time: one period (1/3) apart, ~1.3% of the value
        assert!(m.cl_max_drift > 0.01 && m.cl_max_drift < 0.02, "{m:?}");
    }

    #[test]
    fn noise_about_the_mean_adds_no_crossing() {
        // samples within 0.2 of the mean lift alternate by +-0.25 (a quarter of the
        // amplitude): each true crossing becomes two or three crossings of the mean, which
        // the hysteresis counts once
        let f = 3.0;
        let mut h = synthetic(f, 1.0 / (60.0 * f), 8.0);
        for k in 0..h.len() {
            if (h.cl[k] - 0.01).abs() < 0.2 {
                h.cl[k] += if k % 2 == 0 { 0.25 } else { -0.25 };
            }
        }
        let m = periodic_metrics(&h, 0.1, 1.0).expect("periodic");
        assert!((m.frequency - f).abs() < 1e-2 * f, "{m:?}");
        assert!(m.cl_max_drift.abs() < 1e-3, "{m:?}");
    }

    #[test]
    fn steady_or_short_histories_have_no_period() {
        let mut h = ForceHistory::default();
        for k in 0..100 {
            h.push(k as f64 * 0.01, 5.58, 0.0106, 0.1175);
        }
        assert_eq!(periodic_metrics(&h, 0.1, 0.2), None, "constant lift");
        let h = synthetic(1.0, 0.01, 2.5); // window [1.25, 2.5]: one crossing only
        assert_eq!(periodic_metrics(&h, 0.1, 1.0), None);
        let mut h = synthetic(3.0, 0.01, 6.0);
        let last = h.len() - 1;
        h.cd[last] = f64::NAN;
        assert_eq!(periodic_metrics(&h, 0.1, 1.0), None, "non-finite sample");
    }

    #[test]
    fn parabolic_refinement_is_exact_for_a_parabola() {
        let t: Vec<f64> = [0.0, 0.1, 0.25, 0.3].to_vec();
        let y: Vec<f64> = t.iter().map(|&s| 2.0 - (s - 0.17f64).powi(2)).collect();
        let (v, at) = extreme(&t, &y, 0..4, 1.0);
        assert!(
            (v - 2.0).abs() < 1e-12 && (at - 0.17).abs() < 1e-12,
            "{v} {at}"
        );
    }
}
