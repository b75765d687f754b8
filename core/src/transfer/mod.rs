//! Transfers between the particles and the MAC grid (P2G, G2P), one file per scheme.
//!
//! The pure stencil mathematics (RBF-MQ series, optimum eps, bubbles, bicubic, divergence-free
//! kernel) lives in [`crate::interp`]; this module applies it to particles and faces.

pub mod g2p_bilinear;
pub mod g2p_interp;
pub mod p2g_kernel;
pub mod p2g_rbf;
