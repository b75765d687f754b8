//! Pure-math interpolation building blocks for the grid <-> particle transfers.
//!
//! This module owns the cell-local formulas of the RBF-MQ transfers of issue 3 and their
//! references, each as a function of stencil values and local coordinates only:
//!
//! * [`rbf_mq`]: the 4-node MQ interpolant `s = P0 + eps P1 + eps^2 P2` (seed closed forms),
//! * [`shape`]: the seed's optimum-eps prediction from the outer ring, the eps policy and the
//!   typed fallbacks,
//! * [`bubble`]: the root-free translation-invariant limit
//!   (docs/derivations/rbf-flat-limit.md §6.2 (C)) and the anisotropic third-order bubble
//!   (§6.2 (D)),
//! * [`bicubic`]: tensor cubic Lagrange on the 4x4 stencil (the higher-order reference),
//! * [`flat_limit`]: the flat-limit (Laurent series) MQ interpolant for N scattered nodes, for P2G,
//! * [`divfree`]: the divergence-free matrix-valued MQ interpolant on the 4-node cell and the
//!   exactly divergence-free MAC baseline,
//! * [`study`]: the seed's interpolation study as a pure function.
//!
//! Reference: `docs/derivations/rbf-flat-limit.md` (sections cited per item as §N) and the seed
//! talk.
//!
//! Must not depend on anything outside `interp` (no grid, particles, scene or I/O types) and on
//! no external crate but the dense solvers of faer (SVD for the flat-limit expansion) and
//! nalgebra (fixed-size 4x4 LU for the direct MQ reference): callers map grid indices to stencil values and local coordinates.
//!
//! Grid glue (the kernel scheme, grid bilinear sampling and the transfer-scheme registry
//! adapters, e.g. `kernel.rs` / `bilinear.rs`) belongs next to these files and is written by
//! the core crate; it may use everything here, never the other way round.

pub mod bicubic;
pub mod bubble;
pub mod catmull_rom;
pub mod divfree;
pub mod flat_limit;
pub mod rbf_mq;
pub mod shape;
pub mod study;

#[cfg(test)]
mod double_double;
#[cfg(test)]
mod test_rng;

// --- grid glue (added by core): `pub mod kernel; pub mod bilinear;` go here. ---
