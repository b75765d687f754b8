//! The MAC baseline of the divergence-free G2P: each velocity component linear between its own
//! two faces, so its divergence is the cell's discrete divergence.

use super::VelocitySample;

/// Face velocities of one MAC cell (velocity units).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct MacFaces {
    /// u on the west face (X = -1).
    pub u_w: f64,
    /// u on the east face (X = +1).
    pub u_e: f64,
    /// v on the south face (Y = -1).
    pub v_s: f64,
    /// v on the north face (Y = +1).
    pub v_n: f64,
}

/// MAC baseline: `u = u_w (1 - X)/2 + u_e (1 + X)/2`, `v = v_s (1 - Y)/2 + v_n (1 + Y)/2`
/// at local `(xi, eta)` of a `dx x dy` cell with face velocities west/east (u) and
/// south/north (v). Physical derivatives; `div = (u_e - u_w)/dx + (v_n - v_s)/dy`.
pub fn mac_linear(faces: MacFaces, xi: f64, eta: f64, dx: f64, dy: f64) -> VelocitySample {
    let MacFaces { u_w, u_e, v_s, v_n } = faces;
    VelocitySample {
        u: 0.5 * (u_w * (1.0 - xi) + u_e * (1.0 + xi)),
        v: 0.5 * (v_s * (1.0 - eta) + v_n * (1.0 + eta)),
        du_dx: (u_e - u_w) / dx,
        du_dy: 0.0,
        dv_dx: 0.0,
        dv_dy: (v_n - v_s) / dy,
    }
}

#[cfg(test)]
mod tests {
    use super::super::super::test_rng::Rng;
    use super::*;

    #[test]
    fn mac_linear_divergence() {
        // discrete divergence zero -> interpolated divergence zero everywhere in the cell
        let (dx, dy) = (0.1, 0.05);
        let (u_w, u_e, v_s) = (0.3, 0.8, -0.2);
        let v_n = v_s - (u_e - u_w) / dx * dy;
        let mut rng = Rng(7);
        for _ in 0..1000 {
            let (x, y) = (2.0 * rng.next() - 1.0, 2.0 * rng.next() - 1.0);
            let s = mac_linear(MacFaces { u_w, u_e, v_s, v_n }, x, y, dx, dy);
            assert!(s.div().abs() < 1e-13, "{}", s.div());
        }
        let s = mac_linear(
            MacFaces {
                u_w,
                u_e,
                v_s,
                v_n: 1.0,
            },
            -1.0,
            1.0,
            dx,
            dy,
        );
        assert_eq!((s.u, s.v), (u_w, 1.0));
        assert!((s.div() - ((u_e - u_w) / dx + (1.0 - v_s) / dy)).abs() < 1e-12);
    }
}
