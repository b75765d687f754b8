//! Open boundaries for the particles: injection at inflows (removal at outflows and the
//! wall/solid hit rule live in [`crate::step::advect`]).
//!
//! Each inflow side is split into lanes, `k` per cell (the seeding lattice spacing
//! `l0 = h / k`), at the lattice positions along the side inside the inflow span. A lane emits a
//! particle every `l0` of inflow travel: virtual upstream particles at spacing `l0` move in at the
//! lane's profile speed, and each one that has crossed the side during the step is created at the
//! distance it has travelled since, with the profile velocity. The domain is seeded with lattice
//! points at `(m + 1/2) l0` from the side, so every lane starts half a spacing from emitting and the
//! injected stream continues the initial lattice.
//!
//! Owns: lanes and their travel accumulators (part of the checkpoint). Must not depend on the
//! solver.

use crate::grid::{MacGrid, inflow_speed};
use crate::particles::Particles;
use crate::scene::{Boundary, Scene, Side};

/// One emission lane.
#[derive(Debug, Clone, PartialEq)]
struct Lane {
    side: Side,
    /// Position along the side, L.
    s: f64,
    /// Inflow speed (normal, into the domain), L/T.
    speed: f64,
}

/// The inflow particle source of a scene (no lanes without inflows).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Injector {
    lanes: Vec<Lane>,
    /// Travel since each lane's last emission, L.
    pub acc: Vec<f64>,
    /// Lane spacing normal to the side per side kind: (dx / k, dy / k).
    l0: (f64, f64),
}

impl Injector {
    /// The lanes of every inflow side of `scene` on `grid`, `k` per cell.
    pub fn new(scene: &Scene, grid: &MacGrid, k: usize) -> Injector {
        let mut lanes = Vec::new();
        let kf = k as f64;
        for side in Side::ALL {
            let Boundary::Inflow {
                profile,
                velocity,
                from,
                to,
            } = scene.boundaries.get(side)
            else {
                continue;
            };
            let (cells, h, len) = match side {
                Side::Left | Side::Right => (grid.ny, grid.dy, grid.height),
                Side::Bottom | Side::Top => (grid.nx, grid.dx, grid.width),
            };
            let (f, t) = (from.unwrap_or(0.0), to.unwrap_or(len));
            for c in 0..cells {
                let cell = match side {
                    Side::Left => c * grid.nx,
                    Side::Right => c * grid.nx + grid.nx - 1,
                    Side::Bottom => c,
                    Side::Top => (grid.ny - 1) * grid.nx + c,
                };
                if grid.solid[cell] {
                    continue;
                }
                for m in 0..k {
                    let s = (c as f64 + (m as f64 + 0.5) / kf) * h;
                    let speed = inflow_speed(*profile, *velocity, f, t, s);
                    if speed > 0.0 {
                        lanes.push(Lane { side, s, speed });
                    }
                }
            }
        }
        let l0 = (grid.dx / kf, grid.dy / kf);
        let acc = lanes
            .iter()
            .map(|l| 0.5 * Self::spacing(l0, l.side))
            .collect();
        Injector { lanes, acc, l0 }
    }

    fn spacing(l0: (f64, f64), side: Side) -> f64 {
        match side {
            Side::Left | Side::Right => l0.0,
            Side::Bottom | Side::Top => l0.1,
        }
    }

    /// Number of lanes.
    pub fn lanes(&self) -> usize {
        self.lanes.len()
    }

    /// Emit the particles that entered during a step of `dt`; returns how many.
    pub fn inject(&mut self, grid: &MacGrid, parts: &mut Particles, dt: f64) -> usize {
        let mut n = 0;
        for (lane, acc) in self.lanes.iter().zip(self.acc.iter_mut()) {
            let l0 = Self::spacing(self.l0, lane.side);
            let total = *acc + lane.speed * dt;
            let count = (total / l0).floor();
            for m in 1..=count as usize {
                // travelled since crossing the side, kept inside the first cell layer's reach
                let d = (total - m as f64 * l0).max(1e-9 * l0);
                let (x, y, u, v) = match lane.side {
                    Side::Left => (d, lane.s, lane.speed, 0.0),
                    Side::Right => (grid.width - d, lane.s, -lane.speed, 0.0),
                    Side::Bottom => (lane.s, d, 0.0, lane.speed),
                    Side::Top => (lane.s, grid.height - d, 0.0, -lane.speed),
                };
                parts.push(x, y, u, v);
                n += 1;
            }
            *acc = total - count * l0;
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::InflowProfile;

    fn channel(profile: InflowProfile) -> (Scene, MacGrid) {
        let mut s = Scene::default();
        s.domain.width = 2.0;
        s.grid.nx = 20;
        s.grid.ny = 10;
        s.boundaries.left = Boundary::Inflow {
            profile,
            velocity: 1.0,
            from: None,
            to: None,
        };
        s.boundaries.right = Boundary::Outflow;
        let g = MacGrid::from_scene(&s).unwrap();
        (s, g)
    }

    #[test]
    fn injected_volume_matches_the_inflow_flux() {
        // each particle stands for l0^2 of fluid: N l0^2 over a time T must equal Q T
        for profile in [InflowProfile::Uniform, InflowProfile::Parabolic] {
            let (s, g) = channel(profile);
            let k = 2;
            let mut inj = Injector::new(&s, &g, k);
            assert_eq!(inj.lanes(), g.ny * k);
            let mut p = Particles::default();
            let (dt, steps) = (0.013, 400);
            let mut n = 0;
            for _ in 0..steps {
                n += inj.inject(&g, &mut p, dt);
            }
            let l0 = g.dx / k as f64;
            let vol = n as f64 * l0 * (g.dy / k as f64);
            let q = g.inflow_flux();
            assert!((q - 1.0).abs() < 1e-12, "{profile:?} flux {q}");
            let expect = q * dt * steps as f64;
            // at most one particle per lane of rounding
            let tol = inj.lanes() as f64 * l0 * g.dy / k as f64;
            assert!(
                (vol - expect).abs() <= tol,
                "{profile:?}: {vol} vs {expect}"
            );
            // every particle enters inside the domain, moving in with the profile speed
            assert!(p.x.iter().all(|&x| x > 0.0 && x < 0.2));
            assert!(p.u.iter().all(|&u| u > 0.0 && u <= 1.5 + 1e-12));
        }
    }
}
