//! The seed's optimum shape parameter (docs/derivations/rbf-flat-limit.md §6.1), the eps policy and
//! its fallbacks.
//!
//! Prediction: around a test node `t` (a grid node, interior to the domain), take the *ring*,
//! the cell of twice the size centred on `t` (nodes `t +- (1,1)` grid steps, in the usual node
//! order). The ring's 4-node MQ series at its centre is `s_r(eps) = m_r (1 - eps + 4.5 eps^2)`
//! (`m_r` = mean of the ring values). Solve `s_r(eps) = f_t`, take the smaller-magnitude real
//! root and scale it by `(r_inner / r_outer)^2 = 1/4`: this keeps `eps_phys` the same for both
//! stencils (ring half-width h, inner half-width h/2), so the result is the inner cell's eps in
//! *local* units, ready for [`crate::interp::rbf_mq::eval`].
//!
//! Real roots exist iff `f_t / m_r >= 17/18`. The scheme is **not** invariant under
//! `f -> f + C` (D §5.4): prefer [`crate::interp::bubble`] for near-zero data.
//!
//! Fallback rules (every fallback means eps = 0, i.e. bilinear): no real root; ring outside the
//! domain or touching a solid (signalled by the caller, which owns the grid); predicted
//! `|eps| > 0.01` (series validity, D §6.1 step 6; or clamp, see [`OutOfRange`]);
//! degenerate data (`m_r = 0`); non-finite data.
//!
//! Depends only on [`crate::interp::rbf_mq`].

use super::rbf_mq;

/// Radius of convergence of the 4-node eps-series in local units (branch point of
/// `sqrt(1 + 8 eps)`): `|eps| < 1/8`.
pub const SERIES_RADIUS: f64 = 0.125;

/// Largest `|eps|` (local units) for which the truncation after eps^2 is trusted
/// (D §6.1 step 6). Default validity limit of [`EpsParams`].
pub const SERIES_VALIDITY: f64 = 0.01;

/// Ring -> inner scaling `(r_inner / r_outer)^2` for a ring of twice the size.
pub const RING_TO_INNER: f64 = 0.25;

/// Why a prediction fell back to eps = 0 (bilinear). `as_str` gives a stable snake_case code.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FallbackReason {
    /// The quadratic `s(eps) = target` has no real root (`f_t / m_r < 17/18` for the ring).
    NoRealRoot,
    /// The ring (or the test node) leaves the domain; signalled by the caller.
    RingOutsideDomain,
    /// The ring touches a solid cell; signalled by the caller.
    RingTouchesSolid,
    /// `|eps|` beyond the series validity ([`EpsParams::validity`], default 0.01 local).
    BeyondSeriesValidity,
    /// Degenerate data: all quadratic coefficients zero, or `m_r = 0`.
    Degenerate,
    /// Some input was NaN or infinite.
    NonFinite,
}

impl FallbackReason {
    /// Stable snake_case code for diagnostics and JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::NoRealRoot => "no_real_root",
            Self::RingOutsideDomain => "ring_outside_domain",
            Self::RingTouchesSolid => "ring_touches_solid",
            Self::BeyondSeriesValidity => "beyond_series_validity",
            Self::Degenerate => "degenerate",
            Self::NonFinite => "non_finite",
        }
    }
}

/// Outcome of an eps choice; [`EpsChoice::eps`] is the value to use (0 on fallback).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EpsChoice {
    /// Predicted (or exact) eps in local units, within the validity limit.
    Predicted(f64),
    /// The raw value exceeded the validity limit and was clamped to `+-validity`
    /// (only with [`OutOfRange::Clamp`]).
    Clamped {
        /// The raw value (local units).
        raw: f64,
        /// The value used (local units).
        used: f64,
    },
    /// No usable value: use eps = 0 (bilinear).
    Fallback(FallbackReason),
}

impl EpsChoice {
    /// The eps to use, local units: the prediction, the clamped value, or 0 on fallback.
    #[inline]
    pub fn eps(self) -> f64 {
        match self {
            Self::Predicted(e) => e,
            Self::Clamped { used, .. } => used,
            Self::Fallback(_) => 0.0,
        }
    }

    /// True for [`EpsChoice::Fallback`] (counted in the fallback-fraction diagnostic).
    #[inline]
    pub fn is_fallback(self) -> bool {
        matches!(self, Self::Fallback(_))
    }
}

/// What to do with a predicted `|eps|` above the validity limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum OutOfRange {
    /// Fall back to eps = 0 (D §6.1 step 6). Default.
    #[default]
    Fallback,
    /// Clamp to `+-validity` and report [`EpsChoice::Clamped`].
    Clamp,
}

/// Parameters of the eps prediction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpsParams {
    /// Ring -> inner factor `(r_inner/r_outer)^2`. Default: 0.25 (ring of twice the size).
    pub ring_to_inner: f64,
    /// Largest accepted `|eps|` of the inner cell, local units. Default: 0.01.
    pub validity: f64,
    /// Action beyond `validity`. Default: [`OutOfRange::Fallback`].
    pub out_of_range: OutOfRange,
}

impl Default for EpsParams {
    fn default() -> Self {
        Self {
            ring_to_inner: RING_TO_INNER,
            validity: SERIES_VALIDITY,
            out_of_range: OutOfRange::Fallback,
        }
    }
}

/// How eps is chosen for the RBF-MQ transfer (the scene's `eps` policy maps to this).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EpsPolicy {
    /// A fixed eps in local units; validate it with [`validate_fixed`].
    Fixed(f64),
    /// The seed's ring prediction ([`predict_eps`]).
    Optimum,
    /// The eps that makes the interpolant exact at the evaluation point ([`exact_eps`]);
    /// needs the exact value, so for studies only.
    Exact,
}

/// Error of a user-given fixed eps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FixedEpsError {
    /// NaN or infinite.
    NonFinite,
    /// `|eps| >= 1/8`: the series diverges.
    BeyondSeriesRadius {
        /// The rejected value (local units).
        eps: f64,
    },
}

/// Validates a user-given fixed eps (local units): rejects non-finite values and
/// `|eps| >= 1/8` (series radius); a value within `params.validity` comes back as
/// `Predicted`, one between the validity limit and the radius as `params.out_of_range` says
/// (`Fallback(BeyondSeriesValidity)` by default, or `Clamped`).
///
/// # Errors
/// [`FixedEpsError`] when the value is non-finite or outside the series radius.
pub fn validate_fixed(eps: f64, params: &EpsParams) -> Result<EpsChoice, FixedEpsError> {
    if !eps.is_finite() {
        return Err(FixedEpsError::NonFinite);
    }
    if eps.abs() >= SERIES_RADIUS {
        return Err(FixedEpsError::BeyondSeriesRadius { eps });
    }
    Ok(limit(eps, params))
}

/// Applies the validity limit of `params` to a raw inner eps (local units).
pub fn limit(eps: f64, params: &EpsParams) -> EpsChoice {
    if !eps.is_finite() {
        return EpsChoice::Fallback(FallbackReason::NonFinite);
    }
    if eps.abs() <= params.validity {
        return EpsChoice::Predicted(eps);
    }
    match params.out_of_range {
        OutOfRange::Fallback => EpsChoice::Fallback(FallbackReason::BeyondSeriesValidity),
        OutOfRange::Clamp => EpsChoice::Clamped {
            raw: eps,
            used: params.validity.copysign(eps),
        },
    }
}

/// The smaller-magnitude real root of `c2 eps^2 + c1 eps + c0 = 0`, without cancellation
/// (`q = -(c1 + sign(c1) sqrt(disc))/2`, roots `q/c2`, `c0/q`).
///
/// # Errors
/// `NoRealRoot` for a negative discriminant (or `c2 = c1 = 0 != c0`), `Degenerate` when all
/// coefficients vanish, `NonFinite` for NaN/infinite coefficients.
pub fn smaller_root(c0: f64, c1: f64, c2: f64) -> Result<f64, FallbackReason> {
    if !(c0.is_finite() && c1.is_finite() && c2.is_finite()) {
        return Err(FallbackReason::NonFinite);
    }
    if c0 == 0.0 {
        // eps = 0 is a root; it is the smallest possible.
        return if c1 == 0.0 && c2 == 0.0 {
            Err(FallbackReason::Degenerate)
        } else {
            Ok(0.0)
        };
    }
    if c2 == 0.0 {
        return if c1 == 0.0 {
            Err(FallbackReason::NoRealRoot)
        } else {
            Ok(-c0 / c1)
        };
    }
    // disc = c1^2 - 4 c2 c0, scaled to avoid overflow
    let sc = c0.abs().max(c1.abs()).max(c2.abs());
    let (a0, a1, a2) = (c0 / sc, c1 / sc, c2 / sc);
    let disc = a1 * a1 - 4.0 * a2 * a0;
    if disc < 0.0 {
        return Err(FallbackReason::NoRealRoot);
    }
    let sgn = if a1 >= 0.0 { 1.0 } else { -1.0 };
    let q = -0.5 * (a1 + sgn * disc.sqrt());
    // q != 0 here: q = 0 needs a1 = 0 and disc = 0, i.e. a2 a0 = 0, excluded above.
    let (r1, r2) = (q / a2, a0 / q);
    let r = if r1.abs() <= r2.abs() { r1 } else { r2 };
    if r.is_finite() {
        Ok(r)
    } else {
        Err(FallbackReason::NonFinite)
    }
}

/// Ring quadratic `[c0, c1, c2]` of `s_r(eps) - f_t` with the test node at the ring centre:
/// `c2 = 4.5 m_r`, `c1 = -m_r`, `c0 = m_r - f_t` (exact, from the closed forms).
#[inline]
pub fn ring_quadratic(ring: [f64; 4], f_t: f64) -> [f64; 3] {
    let m = 0.25 * (ring[0] + ring[1] + ring[2] + ring[3]);
    [m - f_t, -m, 4.5 * m]
}

/// The seed's predicted eps for the inner cell (local units), from the ring values (node
/// order as in [`crate::interp::rbf_mq`]) and the test-node value `f_t` at the ring centre.
///
/// Recipe 6.1: smaller-magnitude real root of `m_r (1 - eps + 4.5 eps^2) = f_t`, times
/// `params.ring_to_inner`, then [`limit`]. The caller signals a ring outside the domain by not
/// calling this and using [`FallbackReason::RingOutsideDomain`] itself.
pub fn predict_eps(ring: [f64; 4], f_t: f64, params: &EpsParams) -> EpsChoice {
    let [c0, c1, c2] = ring_quadratic(ring, f_t);
    if !(c0.is_finite() && c2.is_finite()) {
        return EpsChoice::Fallback(FallbackReason::NonFinite);
    }
    if c2 == 0.0 {
        return EpsChoice::Fallback(FallbackReason::Degenerate);
    }
    match smaller_root(c0, c1, c2) {
        Ok(e) => limit(e * params.ring_to_inner, params),
        Err(r) => EpsChoice::Fallback(r),
    }
}

/// Like [`predict_eps`] but with the test node at ring-local `(xi_t, eta_t)` (general
/// position inside the ring), using the full closed forms.
pub fn predict_eps_at(
    ring: [f64; 4],
    f_t: f64,
    xi_t: f64,
    eta_t: f64,
    params: &EpsParams,
) -> EpsChoice {
    let [p0, p1, p2] = rbf_mq::cell_series(ring, xi_t, eta_t);
    match smaller_root(p0 - f_t, p1, p2) {
        Ok(e) => limit(e * params.ring_to_inner, params),
        Err(r) => EpsChoice::Fallback(r),
    }
}

/// The "exact" eps at one evaluation point: the smaller-magnitude real root of
/// `P0 + eps P1 + eps^2 P2 = target` (local units), then [`limit`]. Studies only.
pub fn exact_eps(f: [f64; 4], xi: f64, eta: f64, target: f64, params: &EpsParams) -> EpsChoice {
    let [p0, p1, p2] = rbf_mq::cell_series(f, xi, eta);
    match smaller_root(p0 - target, p1, p2) {
        Ok(e) => limit(e, params),
        Err(r) => EpsChoice::Fallback(r),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seed_f(x: f64, y: f64) -> f64 {
        25.0 / (25.0 + (x - 0.2).powi(2) + 2.0 * y * y)
    }

    /// D §2: the seed's worked example, every printed number.
    #[test]
    fn worked_example() {
        let ring = [
            seed_f(0.25, 0.25),
            seed_f(0.5, 0.25),
            seed_f(0.5, 0.5),
            seed_f(0.25, 0.5),
        ];
        let f_t = seed_f(0.375, 0.375);
        assert!((f_t - 0.98767871).abs() < 5e-9);
        // ring series at the test node, from the general closed forms
        let [q0, q1, q2] = rbf_mq::cell_series(ring, 0.0, 0.0);
        assert!((q0 - 0.98590984).abs() < 5e-9 && (q1 + 0.98590984).abs() < 5e-9);
        assert!((q2 - 4.4365943).abs() < 5e-8);
        let [c0, c1, c2] = ring_quadratic(ring, f_t);
        assert!((c2 - q2).abs() < 1e-14 && (c1 - q1).abs() < 1e-15);
        // both roots
        let disc = (c1 * c1 - 4.0 * c2 * c0).sqrt();
        let big = (-c1 + disc) / (2.0 * c2);
        assert!((big - 0.22400211).abs() < 5e-9, "{big}");
        let small = smaller_root(c0, c1, c2).expect("real root");
        assert!((small + 1.779888e-3).abs() < 5e-10, "{small}");
        // predicted inner eps (the seed prints this one as "exact")
        let p = EpsParams::default();
        let eps = predict_eps(ring, f_t, &p);
        let EpsChoice::Predicted(e) = eps else {
            panic!("{eps:?}")
        };
        assert!((e + 4.44972e-4).abs() < 5e-10, "{e}");
        assert_eq!(predict_eps_at(ring, f_t, 0.0, 0.0, &p).eps(), e);
        let h = 0.125;
        let inner = [
            seed_f(0.25, 0.25),
            seed_f(0.25 + h, 0.25),
            seed_f(0.25 + h, 0.25 + h),
            seed_f(0.25, 0.25 + h),
        ];
        let s = rbf_mq::eval(inner, 0.0, 0.0, e);
        assert!((s - 0.99174085).abs() < 5e-9, "{s}");
        let err = s - seed_f(0.3125, 0.3125);
        assert!((err + 9.02875e-6).abs() < 5e-11, "{err}");
        // exact eps (the seed prints this one as "predicted")
        let ex = exact_eps(inner, 0.0, 0.0, seed_f(0.3125, 0.3125), &p).eps();
        assert!((ex + 4.540433e-4).abs() < 5e-10, "{ex}");
        // eps_phys = eps_local / a^2 is the same for both stencils: -0.113913
        assert!((small / 0.125f64.powi(2) + 0.113913).abs() < 5e-7);
        assert!((e / 0.0625f64.powi(2) + 0.113913).abs() < 5e-7);
    }

    #[test]
    fn root_condition_is_17_over_18() {
        let p = EpsParams::default();
        let ring = [1.0; 4];
        // f_t/m_r slightly below 17/18: no root; slightly above: a root (possibly too large)
        let below = predict_eps(ring, 17.0 / 18.0 - 1e-9, &p);
        assert_eq!(below, EpsChoice::Fallback(FallbackReason::NoRealRoot));
        let above = predict_eps(ring, 17.0 / 18.0 + 1e-9, &p);
        assert_eq!(
            above,
            EpsChoice::Fallback(FallbackReason::BeyondSeriesValidity)
        );
        let clamp = EpsParams {
            out_of_range: OutOfRange::Clamp,
            ..p
        };
        match predict_eps(ring, 17.0 / 18.0 + 1e-9, &clamp) {
            EpsChoice::Clamped { raw, used } => {
                assert!((raw - 0.25 / 9.0).abs() < 1e-4 && used == 0.01, "{raw}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn fallbacks_and_tiny_eps() {
        let p = EpsParams::default();
        assert_eq!(
            predict_eps([0.0; 4], 0.0, &p),
            EpsChoice::Fallback(FallbackReason::Degenerate)
        );
        assert_eq!(
            predict_eps([0.0; 4], 1.0, &p),
            EpsChoice::Fallback(FallbackReason::Degenerate)
        );
        assert_eq!(
            predict_eps([1.0, f64::NAN, 1.0, 1.0], 1.0, &p),
            EpsChoice::Fallback(FallbackReason::NonFinite)
        );
        // linear/constant data: f_t == m_r exactly -> eps = 0, not a fallback
        assert_eq!(
            predict_eps([1.0, 2.0, 3.0, 2.0], 2.0, &p),
            EpsChoice::Predicted(0.0)
        );
        // tiny eps: finite and tiny
        for d in [1e-14, -1e-14, 1e-300] {
            let e = predict_eps([1.0; 4], 1.0 - d, &p).eps();
            assert!(e.is_finite() && e.abs() < 1e-13, "{e}");
        }
        assert_eq!(smaller_root(1.0, 0.0, 0.0), Err(FallbackReason::NoRealRoot));
        assert_eq!(smaller_root(2.0, -4.0, 0.0), Ok(0.5));
        assert_eq!(smaller_root(0.0, 0.0, 0.0), Err(FallbackReason::Degenerate));
        assert_eq!(
            smaller_root(1e300, 1e300, 1e-300).map(|r| r < 0.0),
            Ok(true)
        );
        assert_eq!(FallbackReason::NoRealRoot.as_str(), "no_real_root");
    }

    #[test]
    fn fixed_eps_validation() {
        let p = EpsParams::default();
        assert_eq!(validate_fixed(5e-3, &p), Ok(EpsChoice::Predicted(5e-3)));
        assert_eq!(
            validate_fixed(0.2, &p),
            Err(FixedEpsError::BeyondSeriesRadius { eps: 0.2 })
        );
        assert_eq!(validate_fixed(f64::NAN, &p), Err(FixedEpsError::NonFinite));
        assert_eq!(
            validate_fixed(-0.05, &p),
            Ok(EpsChoice::Fallback(FallbackReason::BeyondSeriesValidity))
        );
        let clamp = EpsParams {
            out_of_range: OutOfRange::Clamp,
            ..p
        };
        assert_eq!(
            validate_fixed(-0.05, &clamp),
            Ok(EpsChoice::Clamped {
                raw: -0.05,
                used: -0.01
            })
        );
    }
}
