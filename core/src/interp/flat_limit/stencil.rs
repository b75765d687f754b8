//! The P2G stencil: the nearest particle per quadrant around a grid node, and the flat-limit
//! value there from those four nodes.

use super::{FlatLimitError, FlatLimitParams, FlatLimitValue, interpolate};

/// Quadrant of `d = p - target`: 0: (-,-), 1: (+,-), 2: (+,+), 3: (-,+) (`>= 0` counts as +),
/// matching the 4-node order of [`crate::interp::rbf_mq`].
#[inline]
fn quadrant(dx: f64, dy: f64) -> usize {
    match (dx >= 0.0, dy >= 0.0) {
        (false, false) => 0,
        (true, false) => 1,
        (true, true) => 2,
        (false, true) => 3,
    }
}

/// Indices of the nearest point in each quadrant around `target` within distance `max_dist`
/// (physical units), in quadrant order (see [`FlatLimitError::EmptyQuadrant`]). Non-finite
/// points are skipped.
///
/// # Errors
/// `NonFiniteInput` for a non-finite target; `EmptyQuadrant` for the first empty quadrant.
pub fn quadrant_stencil(
    points: &[[f64; 2]],
    target: [f64; 2],
    max_dist: f64,
) -> Result<[usize; 4], FlatLimitError> {
    if !(target[0].is_finite() && target[1].is_finite()) || max_dist.is_nan() {
        return Err(FlatLimitError::NonFiniteInput);
    }
    let lim = max_dist * max_dist;
    let mut best = [(f64::INFINITY, usize::MAX); 4];
    for (k, p) in points.iter().enumerate() {
        let (dx, dy) = (p[0] - target[0], p[1] - target[1]);
        let r2 = dx * dx + dy * dy;
        if !r2.is_finite() || r2 > lim {
            continue;
        }
        let q = quadrant(dx, dy);
        if r2 < best[q].0 {
            best[q] = (r2, k);
        }
    }
    let mut out = [0usize; 4];
    for (q, &(_, k)) in best.iter().enumerate() {
        if k == usize::MAX {
            return Err(FlatLimitError::EmptyQuadrant { quadrant: q });
        }
        out[q] = k;
    }
    Ok(out)
}

/// Particle -> grid: the flat-limit MQ value at grid node `target` from the nearest particle
/// per quadrant (within `max_dist`), eps in local units of that 4-node stencil.
///
/// # Errors
/// Any [`FlatLimitError`]; the caller then uses its kernel scheme and counts a fallback.
pub fn p2g(
    points: &[[f64; 2]],
    values: &[f64],
    target: [f64; 2],
    max_dist: f64,
    eps: f64,
    params: &FlatLimitParams,
) -> Result<FlatLimitValue, FlatLimitError> {
    if points.len() != values.len() {
        return Err(FlatLimitError::LengthMismatch);
    }
    let idx = quadrant_stencil(points, target, max_dist)?;
    let nodes = idx.map(|k| points[k]);
    let vals = idx.map(|k| values[k]);
    interpolate(&nodes, &vals, target, eps, params)
}

#[cfg(test)]
mod tests {
    use super::super::super::test_rng::Rng;
    use super::super::SQUARE;
    use super::*;

    #[test]
    fn quadrant_selection_and_errors() {
        let pts = [
            [0.5, 0.5],
            [-0.2, 0.1],
            [0.3, -0.4],
            [-0.6, -0.6],
            [0.1, 0.1],
            [-0.1, -0.1],
        ];
        assert_eq!(quadrant_stencil(&pts, [0.0, 0.0], 1.0), Ok([5, 2, 4, 1]));
        assert_eq!(
            quadrant_stencil(&pts[..2], [0.0, 0.0], 1.0),
            Err(FlatLimitError::EmptyQuadrant { quadrant: 0 })
        );
        assert_eq!(
            quadrant_stencil(&pts, [0.0, 0.0], 0.05),
            Err(FlatLimitError::EmptyQuadrant { quadrant: 0 })
        );
        let p = FlatLimitParams::default();
        assert_eq!(
            interpolate(&[], &[], [0.0, 0.0], 0.0, &p).err(),
            Some(FlatLimitError::TooFewNodes)
        );
        let dup = [[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert_eq!(
            interpolate(&dup, &[1.0; 4], [0.2, 0.2], 0.0, &p).err(),
            Some(FlatLimitError::CoincidentNodes)
        );
        let one = interpolate(&[[0.3, 0.3]], &[2.5], [0.0, 0.0], 0.0, &p).expect("one");
        assert_eq!(one.value, 2.5);
        assert_eq!(
            interpolate(&SQUARE, &[1.0, 2.0, f64::NAN, 0.0], [0.0, 0.0], 0.0, &p).err(),
            Some(FlatLimitError::NonFiniteInput)
        );
        let big = interpolate(&SQUARE, &[1.0, 2.0, 3.0, 0.0], [0.0, 0.0], 0.05, &p);
        assert!(
            matches!(big, Err(FlatLimitError::EpsBeyondRadius { .. })),
            "{big:?}"
        );
    }

    /// Property test: 1e5 random particle clouds (degenerate draws mixed in) through the P2G
    /// path never give a non-finite value; fallbacks are counted by reason.
    #[test]
    fn random_clouds_never_non_finite() {
        let mut rng = Rng(0xDEAD_BEEF_CAFE_F00D);
        let p = FlatLimitParams::default();
        let n_clouds = 100_000;
        let mut fallbacks = std::collections::BTreeMap::<&str, usize>::new();
        let (mut ok, mut worst) = (0usize, 0.0f64);
        for c in 0..n_clouds {
            let scale = 10f64.powf(6.0 * rng.next() - 3.0);
            let mut u = |lo: f64, hi: f64| scale * (lo + (hi - lo) * rng.next());
            // 80 %: one particle per quadrant plus up to 5 extra; 20 %: 2..9 uniform particles
            let mut pts: Vec<[f64; 2]> = if c % 5 != 0 {
                let mut v = vec![
                    [u(-1.0, 0.0), u(-1.0, 0.0)],
                    [u(0.0, 1.0), u(-1.0, 0.0)],
                    [u(0.0, 1.0), u(0.0, 1.0)],
                    [u(-1.0, 0.0), u(0.0, 1.0)],
                ];
                let extra = (c / 5) % 6;
                v.extend((0..extra).map(|_| [u(-1.0, 1.0), u(-1.0, 1.0)]));
                v
            } else {
                (0..2 + (c / 5) % 8)
                    .map(|_| [u(-1.0, 1.0), u(-1.0, 1.0)])
                    .collect()
            };
            let k = pts.len();
            match c % 20 {
                // duplicate inside one quadrant (the nearest-per-quadrant rule drops one)
                3 => pts[k - 1] = pts[2],
                // near-collinear
                7 => pts
                    .iter_mut()
                    .for_each(|q| q[1] = 1e-9 * q[0] + 1e-12 * scale * q[1].signum()),
                // nearly coincident pair straddling the quadrant boundary x = 0
                11 => {
                    pts[0] = [-1e-14 * scale, -0.5 * scale];
                    pts[1] = [1e-14 * scale, -0.5 * scale];
                }
                // near-lattice
                13 => {
                    for (m, q) in pts.iter_mut().enumerate() {
                        let (i, j) = ((m % 3) as f64 - 1.0, (m / 3 % 3) as f64 - 1.0);
                        q[0] = scale * (i + 0.5 + 1e-3 * rng.next());
                        q[1] = scale * (j + 0.5 + 1e-3 * rng.next());
                    }
                }
                _ => {}
            }
            let vals: Vec<f64> = pts.iter().map(|_| 2.0 * rng.next() - 1.0).collect();
            let eps = if c % 2 == 0 {
                0.0
            } else {
                4e-3 * (2.0 * rng.next() - 1.0)
            };
            match p2g(&pts, &vals, [0.0, 0.0], 3.0 * scale, eps, &p) {
                Ok(v) => {
                    assert!(v.value.is_finite(), "cloud {c}: {v:?}");
                    worst = worst.max(v.value.abs());
                    ok += 1;
                }
                Err(e) => *fallbacks.entry(e.as_str()).or_default() += 1,
            }
        }
        let total_fb: usize = fallbacks.values().sum();
        eprintln!(
            "flat_limit 1e5 clouds: ok {ok}, fallbacks {total_fb} {fallbacks:?}, max |value| {worst:.3e}"
        );
        assert_eq!(ok + total_fb, n_clouds);
        assert!(ok > n_clouds / 2, "too many fallbacks: {fallbacks:?}");
    }
}
