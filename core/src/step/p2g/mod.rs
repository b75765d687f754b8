//! P2G: particle velocities to the MAC faces, one file per scheme of [`P2gScheme`], each a
//! [`P2g`]; the scene's scheme is resolved once at setup through the registry [`ALL`].
//! Faces no particle reaches keep their previous value (the caller copies the old field in).

pub mod kernel;
pub mod rbf_mq;
pub mod semi_lagrangian;

use crate::grid::MacGrid;
use crate::particles::Particles;
use crate::scene::{P2gScheme, Schemes, TransferScheme};

/// Stencil and fallback counts of the schemes with a fallback rule (`rbf_mq`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct P2gInfo {
    /// Faces whose RBF stencil was attempted.
    pub stencils: u64,
    /// Of those, faces that used the kernel value or stayed empty.
    pub fallbacks: u64,
}

/// A particle-to-grid transfer scheme (owns its reused buffers).
pub trait P2g: std::fmt::Debug + Send {
    /// The scene name of the scheme.
    fn scheme(&self) -> P2gScheme;
    /// Transfer `parts` to the faces: `u`, `v` (L/T) hold the previous field on entry (kept on
    /// empty faces) and the transferred field on exit. `None` for schemes without a fallback
    /// rule. `carried`: the half impulse the particles carry (`midpoint` split), which the
    /// `kernel` scheme's surface images (`cut` mode) reflect as an even part.
    fn p2g(
        &mut self,
        grid: &MacGrid,
        parts: &Particles,
        carried: Option<crate::step::g2p::FacePair<'_>>,
        u: &mut [f64],
        v: &mut [f64],
    ) -> Option<P2gInfo>;
}

/// A registry entry: the scheme and its constructor from the scene's schemes.
#[derive(Clone, Copy)]
pub struct Entry {
    /// The scheme's name in a scene (`schemes.p2g`).
    pub name: &'static str,
    /// The scheme.
    pub scheme: P2gScheme,
    /// Build it for the scene's schemes (`kernel` reads `transfer`).
    pub make: fn(&Schemes) -> Box<dyn P2g>,
}

/// Every P2G scheme.
pub const ALL: [Entry; 2] = [
    Entry {
        name: "kernel",
        scheme: P2gScheme::Kernel,
        make: |s| {
            Box::new(kernel::Kernel::new(
                s.transfer == TransferScheme::Apic,
                s.surface_p2g,
            ))
        },
    },
    Entry {
        name: "rbf_mq",
        scheme: P2gScheme::RbfMq,
        make: |_| Box::new(rbf_mq::RbfMq),
    },
];

/// The scene's P2G scheme, from [`ALL`].
pub fn resolve(schemes: &Schemes) -> Box<dyn P2g> {
    let entry = ALL
        .iter()
        .find(|e| e.scheme == schemes.p2g)
        .expect("every P2gScheme has an entry in ALL (test p2g registry)");
    (entry.make)(schemes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    /// Every registered scheme transfers a uniform particle field to a cavity's interior faces
    /// exactly (kernel: normalised weights; rbf_mq: reproduces constants).
    #[test]
    fn every_scheme_transfers_a_uniform_field() {
        for e in ALL {
            let parsed: P2gScheme =
                serde_json::from_value(serde_json::json!(e.name)).expect("name");
            assert_eq!(parsed, e.scheme);
            let mut s = Scene::default();
            s.grid.nx = 8;
            s.grid.ny = 8;
            s.schemes.p2g = e.scheme;
            s.schemes.transfer = TransferScheme::Flip;
            let g = MacGrid::from_scene(&s).expect("grid");
            let mut r = crate::particles::SplitMix64(3);
            let mut p = Particles::seed_lattice(&g, 2, 0.3, None, [0.4, -0.3], &mut r);
            p.sort_by_cell(&g);
            let mut scheme = resolve(&s.schemes);
            assert_eq!(scheme.scheme(), e.scheme);
            let (mut u, mut v) = (vec![9.0; g.n_u()], vec![9.0; g.n_v()]);
            scheme.p2g(&g, &p, None, &mut u, &mut v);
            for j in 2..g.ny - 2 {
                for i in 2..g.nux - 2 {
                    let x = u[j * g.nux + i];
                    assert!((x - 0.4).abs() < 1e-12, "{} u({i},{j}) = {x}", e.name);
                }
            }
            for j in 2..g.nvy - 2 {
                for i in 2..g.nx - 2 {
                    let x = v[j * g.nx + i];
                    assert!((x + 0.3).abs() < 1e-12, "{} v({i},{j}) = {x}", e.name);
                }
            }
        }
    }
}
