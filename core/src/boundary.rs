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
//! A time-dependent amplitude `U(t)` moves the virtual stream rigidly: over a step
//! `[t, t + dt]` every lane travels `speed(mean U) dt` (the exact integral of the profile speed,
//! linear in U, [`Amplitude::mean_over`]), and its new particles get the speed of `U(t + dt)`.
//!
//! Owns: lanes and their travel accumulators (part of the checkpoint). Must not depend on the
//! solver.

use crate::grid::{MacGrid, inflow_speed};
use crate::particles::Particles;
use crate::scene::{Amplitude, Boundary, InflowProfile, Scene, Side};

/// One inflow side's profile: the lane speed at amplitude U is
/// `inflow_speed(profile, U, from, to, s)`.
#[derive(Debug, Clone, PartialEq)]
struct Source {
    side: Side,
    amplitude: Amplitude,
    profile: InflowProfile,
    /// The inflow span `[from, to]`, L.
    span: (f64, f64),
}

/// One emission lane.
#[derive(Debug, Clone, PartialEq)]
struct Lane {
    /// Index of its side's [`Source`].
    source: usize,
    /// Position along the side, L.
    s: f64,
}

/// The inflow particle source of a scene (no lanes without inflows).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Injector {
    sources: Vec<Source>,
    lanes: Vec<Lane>,
    /// Travel since each lane's last emission, L.
    pub acc: Vec<f64>,
    /// Lane spacing normal to the side per side kind: (dx / k, dy / k).
    l0: (f64, f64),
}

impl Injector {
    /// The lanes of every inflow side of `scene` on `grid`, `k` per cell.
    ///
    /// A lane sits at each lattice position where the profile shape is positive; a constant
    /// amplitude that is not positive has none (validation refuses it anyway).
    pub fn new(scene: &Scene, grid: &MacGrid, k: usize) -> Injector {
        let mut lanes = Vec::new();
        let mut sources = Vec::new();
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
            // the lanes are where the shape is positive (at a constant U: where U's speed is)
            let scale = match velocity {
                Amplitude::Constant(u) => *u,
                _ => 1.0,
            };
            let source = sources.len();
            sources.push(Source {
                side,
                amplitude: velocity.clone(),
                profile: *profile,
                span: (f, t),
            });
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
                    if inflow_speed(*profile, scale, f, t, s) > 0.0 {
                        lanes.push(Lane { source, s });
                    }
                }
            }
        }
        let l0 = (grid.dx / kf, grid.dy / kf);
        let acc = lanes
            .iter()
            .map(|l| 0.5 * Self::spacing(l0, sources[l.source].side))
            .collect();
        Injector {
            sources,
            lanes,
            acc,
            l0,
        }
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

    /// Emit the particles that entered during the step `[t, t + dt]` (T); returns how many.
    /// Each lane travels `speed(U_mean) dt` with `U_mean` the amplitude's mean over the step;
    /// its new particles move at `speed(U(t + dt))`.
    pub fn inject(&mut self, grid: &MacGrid, parts: &mut Particles, t: f64, dt: f64) -> usize {
        let mut n = 0;
        // per side: (mean amplitude over the step, amplitude at its end); 4 sides at most
        let mut amp = [(0.0, 0.0); 4];
        for (a, src) in amp.iter_mut().zip(&self.sources) {
            *a = (src.amplitude.mean_over(t, t + dt), src.amplitude.at(t + dt));
        }
        for (lane, acc) in self.lanes.iter().zip(self.acc.iter_mut()) {
            let src = &self.sources[lane.source];
            let (f, to) = src.span;
            let (mean, end) = amp[lane.source];
            let l0 = Self::spacing(self.l0, src.side);
            let total = *acc + inflow_speed(src.profile, mean, f, to, lane.s) * dt;
            let count = (total / l0).floor();
            let speed = inflow_speed(src.profile, end, f, to, lane.s);
            for m in 1..=count as usize {
                // travelled since crossing the side, kept inside the first cell layer's reach
                let d = (total - m as f64 * l0).max(1e-9 * l0);
                let (x, y, u, v) = match src.side {
                    Side::Left => (d, lane.s, speed, 0.0),
                    Side::Right => (grid.width - d, lane.s, -speed, 0.0),
                    Side::Bottom => (lane.s, d, 0.0, speed),
                    Side::Top => (lane.s, grid.height - d, 0.0, -speed),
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
        channel_with(profile, Amplitude::Constant(1.0))
    }

    fn channel_with(profile: InflowProfile, velocity: Amplitude) -> (Scene, MacGrid) {
        let mut s = Scene::default();
        s.domain.width = 2.0;
        s.grid.nx = 20;
        s.grid.ny = 10;
        s.boundaries.left = Boundary::Inflow {
            profile,
            velocity,
            from: None,
            to: None,
        };
        s.boundaries.right = Boundary::Outflow;
        let g = MacGrid::from_scene(&s).unwrap();
        (s, g)
    }

    #[test]
    fn injected_volume_tracks_the_integral_of_a_ramped_flux() {
        // U(t) = 1.2 min(1, t / 2): the volume entered by t is 1.2 (t^2 / 4) for t <= 2, then
        // 1.2 (t - 1); N l0^2 must track it within one particle per lane at every step
        use crate::geometry::inflow::Ramp;
        let ramp = Amplitude::Ramp(Ramp { to: 1.2, over: 2.0 });
        let integral = |t: f64| 1.2 * if t <= 2.0 { t * t / 4.0 } else { t - 1.0 };
        for profile in [InflowProfile::Uniform, InflowProfile::Parabolic] {
            let (s, g) = channel_with(profile, ramp.clone());
            let k = 2;
            let mut inj = Injector::new(&s, &g, k);
            let mut p = Particles::default();
            let (dt, steps) = (0.013, 400);
            let (l0, span) = (g.dx / k as f64, g.height);
            let cell = l0 * (g.dy / k as f64);
            let (mut n, mut worst) = (0, 0.0f64);
            for step in 0..steps {
                let t = step as f64 * dt;
                let before = p.len();
                n += inj.inject(&g, &mut p, t, dt);
                let expect = integral(t + dt) * span;
                worst = worst.max((n as f64 * cell - expect).abs() / cell);
                // the new particles move at the profile speed of U(t + dt)
                let u_end = ramp.at(t + dt);
                assert!(
                    p.u[before..]
                        .iter()
                        .all(|&u| u > 0.0 && u <= 1.5 * u_end + 1e-12),
                    "{profile:?} step {step}"
                );
            }
            // each lane emits within half a spacing of its travel (it starts half a spacing
            // from emitting): at most lanes / 2 = 10 particles. Measured 9.991 (uniform: the
            // 20 lanes in step) and 8.080 (parabolic)
            println!("{profile:?}: worst |N l0^2 - int Q dt| = {worst:.3} particles");
            assert!(
                worst <= 0.5 * inj.lanes() as f64 + 1e-6,
                "{profile:?}: {worst}"
            );
            assert!(n as f64 * cell > 0.99 * integral(steps as f64 * dt) * span - 20.0 * cell);
        }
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
                n += inj.inject(&g, &mut p, 0.0, dt);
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
