//! Streamlines of a cell-centred velocity field for plots: midpoint (RK2) integration of the
//! unit direction field `u / |u|` through the bilinear-sampled velocity
//! ([`CentreGrid::sample`]), from seeds on a regular lattice, in both directions from each seed.
//!
//! Spacing follows the idea of Jobard & Lefer (1997, "Creating evenly-spaced streamlines of
//! arbitrary density"), simplified to an occupancy lattice finer than the seed lattice: a seed
//! near an occupied lattice cell is skipped (d_sep), and a line stops when it enters a cell
//! another line occupies (d_test, a fraction of d_sep) or a cell it occupied itself a while ago
//! (a closed orbit), leaves the domain, meets a solid (NaN) cell or a stagnation point.
//!
//! Owns: the tracing. Must not depend on plotting.

use super::centre_field::CentreGrid;

/// Tracing parameters.
#[derive(Debug, Clone, Copy)]
pub struct Params {
    /// Seeds along the longer side of the domain (the other side in proportion). Default: 18.
    pub seeds: usize,
    /// Integration step as a fraction of min(dx, dy) (arc length). Default: 0.3.
    pub step: f64,
    /// Largest number of steps per direction. Default: 4000.
    pub max_steps: usize,
    /// A line stops where |u| < `stagnation` x max |u|. Default: 1e-6.
    pub stagnation: f64,
    /// Occupancy cells per seed spacing (per direction): a line stops within about
    /// 1/density of the seed spacing of another line, and a seed within about half the spacing
    /// of a line is skipped. Default: 4.
    pub density: usize,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            seeds: 18,
            step: 0.3,
            max_steps: 4000,
            stagnation: 1e-6,
            density: 4,
        }
    }
}

/// The lines, each a polyline of points (L) with at least two points.
pub fn trace(g: &CentreGrid, u: &[f64], v: &[f64], p: &Params) -> Vec<Vec<(f64, f64)>> {
    let (w, h) = g.size();
    let umax = u
        .iter()
        .zip(v)
        .map(|(a, b)| a.hypot(*b))
        .filter(|s| s.is_finite())
        .fold(0.0f64, f64::max);
    if umax <= 0.0 || !(w > 0.0 && h > 0.0) || g.nx < 1 || g.ny < 1 {
        return Vec::new();
    }
    let long = w.max(h);
    let spacing = long / p.seeds.max(1) as f64;
    let (sx, sy) = (
        ((w / spacing).round() as usize).max(1),
        ((h / spacing).round() as usize).max(1),
    );
    let d = p.density.max(1);
    let (ox, oy) = (sx * d, sy * d);
    let (ocx, ocy) = (w / ox as f64, h / oy as f64);
    // occupancy: (line id, step index at marking) per cell
    let mut occ: Vec<Option<(usize, usize)>> = vec![None; ox * oy];
    let cell = |x: f64, y: f64| -> Option<usize> {
        let i = ((x - g.x0) / ocx).floor();
        let j = ((y - g.y0) / ocy).floor();
        (i >= 0.0 && j >= 0.0 && (i as usize) < ox && (j as usize) < oy)
            .then(|| j as usize * ox + i as usize)
    };
    let ds = p.step * g.dx.min(g.dy);
    // steps after which re-entering one's own cell means the orbit closed
    let loop_gap = (3.0 * ocx.max(ocy) / ds).ceil() as usize;
    let dir = |x: f64, y: f64| -> Option<(f64, f64)> {
        let a = g.sample(u, x, y)?;
        let b = g.sample(v, x, y)?;
        let s = a.hypot(b);
        (s > p.stagnation * umax).then(|| (a / s, b / s))
    };
    let mut lines = Vec::new();
    for jy in 0..sy {
        for ix in 0..sx {
            let seed = (
                g.x0 + (ix as f64 + 0.5) * w / sx as f64,
                g.y0 + (jy as f64 + 0.5) * h / sy as f64,
            );
            let Some(c0) = cell(seed.0, seed.1) else {
                continue;
            };
            // a seed closer than about half the seed spacing to a line is skipped
            let (ci, cj) = (c0 % ox, c0 / ox);
            let r = (d / 2).max(1);
            let crowded = (cj.saturating_sub(r)..(cj + r + 1).min(oy)).any(|j| {
                (ci.saturating_sub(r)..(ci + r + 1).min(ox)).any(|i| occ[j * ox + i].is_some())
            });
            if crowded || dir(seed.0, seed.1).is_none() {
                continue;
            }
            let id = lines.len();
            let mut halves: [Vec<(f64, f64)>; 2] = [vec![seed], vec![seed]];
            let mut step_no = 0usize;
            // step number at which the backward half starts (marks below it are the forward half's)
            let mut back_start = usize::MAX;
            occ[c0] = Some((id, 0));
            for (half, sign) in [(0usize, 1.0f64), (1, -1.0)] {
                if half == 1 {
                    back_start = step_no + 1;
                    step_no = back_start;
                }
                let (mut x, mut y) = seed;
                for _ in 0..p.max_steps {
                    let Some((a, b)) = dir(x, y) else { break };
                    let (mx, my) = (x + 0.5 * sign * ds * a, y + 0.5 * sign * ds * b);
                    let Some((a2, b2)) = dir(mx, my) else { break };
                    let (nx, ny) = (x + sign * ds * a2, y + sign * ds * b2);
                    let Some(c) = cell(nx, ny) else { break };
                    step_no += 1;
                    match occ[c] {
                        None => occ[c] = Some((id, step_no)),
                        Some((other, _)) if other != id => {
                            // end inside the other line's cell, so consecutive lines along one
                            // orbit join up instead of leaving a cell-wide gap
                            halves[half].push((nx, ny));
                            break;
                        }
                        Some((_, at)) => {
                            let closed = if half == 1 && at < back_start {
                                // the backward half meets the forward half away from the seed
                                at > loop_gap
                            } else {
                                step_no - at > loop_gap
                            };
                            if closed {
                                if half == 0 {
                                    // a closed orbit: finish the loop and stop
                                    halves[0].push((nx, ny));
                                }
                                break;
                            }
                        }
                    }
                    (x, y) = (nx, ny);
                    halves[half].push((x, y));
                }
            }
            let [fwd, mut back] = halves;
            back.reverse();
            back.pop();
            back.extend(fwd);
            if back.len() >= 3 {
                lines.push(back);
            } else {
                // too short to draw: release the seed's cell
                if occ[c0].is_some_and(|(o, _)| o == id) {
                    occ[c0] = None;
                }
                lines.push(Vec::new());
            }
        }
    }
    lines.retain(|l| !l.is_empty());
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> CentreGrid {
        CentreGrid {
            nx: n,
            ny: n,
            x0: 0.0,
            y0: 0.0,
            dx: 1.0 / n as f64,
            dy: 1.0 / n as f64,
        }
    }

    fn rotation(g: &CentreGrid) -> (Vec<f64>, Vec<f64>) {
        let mut u = Vec::new();
        let mut v = Vec::new();
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (x, y) = g.centre(i, j);
                u.push(-(y - 0.5));
                v.push(x - 0.5);
            }
        }
        (u, v)
    }

    #[test]
    fn solid_body_rotation_streamlines_are_circles() {
        let g = grid(32);
        let (u, v) = rotation(&g);
        let lines = trace(&g, &u, &v, &Params::default());
        assert!(lines.len() >= 4, "{} lines", lines.len());
        let mut full_loops = 0;
        for l in &lines {
            let r0 = (l[0].0 - 0.5).hypot(l[0].1 - 0.5);
            // inside the centre-lattice the field is sampled exactly; RK2 keeps the radius
            if r0 > 0.45 {
                continue;
            }
            // midpoint RK2 on a circle grows the radius by sqrt(1 + h^4 / 4) per step of angle
            // h = ds / r: about (pi / 4) h^3 relative per orbit
            let h = Params::default().step * g.dx / r0;
            let tol = 2.0 * std::f64::consts::FRAC_PI_4 * h.powi(3) * r0 + 1e-12;
            for &(x, y) in l {
                let r = (x - 0.5).hypot(y - 0.5);
                assert!((r - r0).abs() < tol, "r {r} vs {r0} (tolerance {tol:.2e})");
            }
            // the angle swept by the line (a full orbit where nothing stopped it)
            let mut swept = 0.0;
            for p in l.windows(2) {
                let a0 = (p[0].1 - 0.5).atan2(p[0].0 - 0.5);
                let a1 = (p[1].1 - 0.5).atan2(p[1].0 - 0.5);
                let mut d = a1 - a0;
                if d > std::f64::consts::PI {
                    d -= 2.0 * std::f64::consts::PI;
                } else if d < -std::f64::consts::PI {
                    d += 2.0 * std::f64::consts::PI;
                }
                swept += d;
            }
            if swept > 1.8 * std::f64::consts::PI {
                full_loops += 1;
            }
        }
        assert!(full_loops >= 2, "{full_loops} closed orbits");
    }

    #[test]
    fn uniform_flow_lines_are_straight_and_cross_the_domain() {
        let g = grid(16);
        let n = g.nx * g.ny;
        let (u, v) = (vec![1.0; n], vec![0.0; n]);
        let lines = trace(&g, &u, &v, &Params::default());
        assert!(!lines.is_empty());
        for l in &lines {
            let y0 = l[0].1;
            assert!(l.iter().all(|p| (p.1 - y0).abs() < 1e-12));
            let (xa, xb) = (l[0].0, l[l.len() - 1].0);
            assert!(xa < 0.05 && xb > 0.95, "{xa} .. {xb}");
        }
    }

    #[test]
    fn a_field_at_rest_has_no_lines() {
        let g = grid(8);
        let z = vec![0.0; 64];
        assert!(trace(&g, &z, &z, &Params::default()).is_empty());
    }
}
