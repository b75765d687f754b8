//! The step size: fixed, or adaptive `min(cfl h / |u|max, 0.5 x the viscous scheme's limit)`
//! (rounded by the scheme, e.g. onto the implicit ladder), never past t_end.

use super::Stepper;
use crate::model::Model;
use crate::scene::Side;
use rayon::prelude::*;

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
        // never past t_end (steps requested beyond it keep the regular size)
        if left > 1e-12 * pr.t_end {
            dt.min(left)
        } else {
            dt
        }
    }

    /// Largest stable step of the viscous scheme in use, T.
    pub fn viscous_limit(&self, m: &Model) -> f64 {
        self.viscous.stable_dt(&m.grid, self.params.nu)
    }
}
