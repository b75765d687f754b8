//! The step size: fixed, or adaptive `min(cfl h / |u|max, 0.5 x the viscous scheme's limit)`
//! (rounded by the scheme, e.g. onto the implicit ladder), never past t_end: the run lands on
//! t_end without a sliver of a last step ([`land_on`]).

use super::Stepper;
use crate::model::Model;
use crate::scene::Side;
use rayon::prelude::*;

/// The step that lands on t_end, `left` (T) before it, given the regular step `dt`: `dt` while
/// `left >= 2 dt`, then the remainder in two equal steps (each in `[dt / 2, dt)`), or the
/// remainder itself when `left <= dt`. So the last step is never a sliver: the projection's
/// pressure carries the transfers' divergence over dt, and a step cut to 1e-5 of the regular one
/// made the forces of its record spike (cd 197 at the end of a DFG 2D-2 run).
pub fn land_on(dt: f64, left: f64) -> f64 {
    if left <= dt {
        left
    } else if left < 2.0 * dt {
        0.5 * left
    } else {
        dt
    }
}

/// Largest particle speed |u_p|, L/T.
pub fn max_particle_speed(m: &Model) -> f64 {
    m.parts
        .u
        .par_iter()
        .zip(m.parts.v.par_iter())
        .map(|(u, v)| u * u + v * v)
        .reduce(|| 0.0, f64::max)
        .sqrt()
}

/// Largest wall speed of the grid, L/T.
fn wall_speed_max(m: &Model) -> f64 {
    Side::ALL
        .iter()
        .map(|&s| m.grid.wall_speed(s).abs())
        .fold(0.0, f64::max)
}

impl Stepper {
    /// The step size for the next step of `m`, T.
    pub fn next_dt(&self, m: &Model) -> f64 {
        let pr = &self.params;
        let left = pr.t_end - m.clock.time;
        let dt = match pr.time.dt {
            Some(dt) => dt,
            None => {
                let umax = max_particle_speed(m).max(pr.u_ref.min(wall_speed_max(m)));
                let umax = if umax > 0.0 { umax } else { pr.u_ref };
                let cfl_dt = pr.time.cfl * m.grid.h() / umax;
                let dt = cfl_dt.min(0.5 * self.viscous_limit(m));
                self.viscous
                    .round_dt(dt, pr.time.cfl * m.grid.h() / pr.u_ref)
            }
        };
        // steps requested beyond t_end keep the regular size
        if left > 1e-12 * pr.t_end {
            land_on(dt, left)
        } else {
            dt
        }
    }

    /// Largest stable step of the viscous scheme in use, T.
    pub fn viscous_limit(&self, m: &Model) -> f64 {
        self.viscous.stable_dt(&m.grid, self.params.nu)
    }
}

#[cfg(test)]
mod tests {
    use super::land_on;

    /// The steps of a run of length `t_end` (T) at the regular step `dt`, and where it ends.
    fn steps(dt: f64, t_end: f64) -> (Vec<f64>, f64) {
        let (mut t, mut out) = (0.0, Vec::new());
        while t_end - t > 1e-12 * t_end {
            let s = land_on(dt, t_end - t);
            out.push(s);
            t += s;
        }
        (out, t)
    }

    /// Regular steps, then the remainder halved; never a step below dt / 2 unless the whole
    /// run is shorter.
    #[test]
    fn the_last_steps_split_a_remainder_instead_of_leaving_a_sliver() {
        let dt = 0.1;
        // 1.000001 regular steps left: two steps of about dt / 2, not dt and 1e-6 dt
        let (s, t) = steps(dt, 1.000001 * dt);
        assert_eq!(s.len(), 2, "{s:?}");
        assert!(s.iter().all(|&s| s > 0.49 * dt && s < dt), "{s:?}");
        assert!((t - 1.000001 * dt).abs() <= 1e-15, "t {t}");
        // a longer run: regular steps, then the split pair
        let (s, _) = steps(dt, 10.3 * dt);
        assert_eq!(s.len(), 11, "{s:?}");
        assert!(s[..9].iter().all(|&s| s == dt), "{s:?}");
        assert!((s[9] - 0.65 * dt).abs() < 1e-12 && (s[10] - 0.65 * dt).abs() < 1e-12);
        // a whole run shorter than one step: one step of its length
        assert_eq!(land_on(dt, 0.3 * dt), 0.3 * dt);
        // exactly two steps left: two regular steps
        assert_eq!(land_on(dt, 2.0 * dt), dt);
    }
}
