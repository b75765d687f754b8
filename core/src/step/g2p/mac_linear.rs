//! G2P `mac_linear`: [`divfree::mac_linear`] on the particle's pressure cell's own four faces
//! (no ghosts): u linear in x, v linear in y, divergence = the cell's discrete divergence
//! (exactly divergence-free after the projection). Continuous in the normal component only;
//! constant along each component's tangential direction within a cell. No fallback.

use super::G2pInfo;
use super::nodes::{Comp, Loc, pressure_cell};
use super::pointwise::{Faces, PointScheme};
use crate::interp::divfree::{self, MacFaces};
use crate::scene::G2pScheme;

/// The `mac_linear` scheme.
#[derive(Debug, Clone, Copy, Default)]
pub struct MacLinear;

/// The four faces of pressure cell `l`.
#[inline]
fn faces(u: &Comp, v: &Comp, l: &Loc) -> MacFaces {
    MacFaces {
        u_w: u.at(l.ci, l.cj),
        u_e: u.at(l.ci + 1, l.cj),
        v_s: v.at(l.ci, l.cj),
        v_n: v.at(l.ci, l.cj + 1),
    }
}

impl PointScheme for MacLinear {
    type Memo = ();

    #[inline]
    fn sample(
        &self,
        f: &Faces,
        x: f64,
        y: f64,
        with_delta: bool,
        _memo: &mut (),
    ) -> ([f64; 2], [f64; 2], G2pInfo) {
        let g = f.grid;
        let l = pressure_cell(g, x, y);
        let s = divfree::mac_linear(faces(&f.un, &f.vn, &l), l.xi, l.eta, g.dx, g.dy);
        let d = if with_delta {
            let s = divfree::mac_linear(faces(&f.ud, &f.vd, &l), l.xi, l.eta, g.dx, g.dy);
            [s.u, s.v]
        } else {
            [0.0; 2]
        };
        ([s.u, s.v], d, G2pInfo::default())
    }

    fn divergence(&self, f: &Faces, x: f64, y: f64) -> f64 {
        let g = f.grid;
        let l = pressure_cell(g, x, y);
        divfree::mac_linear(faces(&f.un, &f.vn, &l), l.xi, l.eta, g.dx, g.dy).div()
    }
}

super::point_g2p!(MacLinear, G2pScheme::MacLinear);
