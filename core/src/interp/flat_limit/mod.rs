//! Flat-limit (Laurent series) MQ interpolation for N scattered nodes
//! (docs/derivations/rbf-flat-limit.md §3.3 and §6.4).
//!
//! `s(x; eps) = sum_{m >= -s} eps^m P_m(x)` for the MQ interpolant `phi = sqrt(1 + eps r^2)`
//! on arbitrary distinct nodes, computed by the **block-Toeplitz** method ([`laurent`]): with
//! `A(eps) = sum_k eps^k A_k`, `A_k = c_k (r_ij^2)^k`, `c_k = binom(1/2, k)`, and
//! `alpha(eps) = sum_{m >= -s} eps^m alpha_m`, matching powers gives the lower
//! block-triangular Toeplitz system `sum_{m <= n} A_{n-m} y_m = f delta_{n,s}`, `n < L`,
//! `y_m = alpha_{m-s}`; any solution has exact leading blocks, so `L = K + 2s + 1` yields
//! `alpha_{-s}..alpha_K`. Then `P_m(x) = sum_{j=0}^{m+s} c_j sum_i rho_i(x)^{2j} alpha_{m-j,i}`
//! ([`expansion`]).
//!
//! **Units.** eps and the returned `P_m` are in *local* units: `L^2 = max_ij r_ij^2 / 8`, so a
//! square stencil of half-width a has `L = a` and the result matches
//! [`crate::interp::rbf_mq::cell_series`]; `eps_local = eps_phys L^2`. Internally coordinates are
//! scaled to `max r^2 = 1` (D §3.3 "cancellation pitfall").
//!
//! **Use for P2G** (D §6.4): a 4-node stencil, the nearest particle per quadrant around the
//! target grid node ([`stencil`]: [`quadrant_stencil`], [`p2g`]); the solver itself uses the
//! closed form of that 4-node limit ([`four_node`]). Near-lattice stencils with N > 5 have
//! poles of `s(eps)` at tiny `|eps|` (D §3.2): do not feed them here.
//!
//! **Validity / fallback** (every error means: use the kernel scheme and count a fallback):
//! empty quadrant; fewer than 1 node or non-finite input; coincident nodes; pole order not
//! found up to `max_pole_order`; singular parts `max_k |P_-k| > 1e-8 max|f|`;
//! `|eps| > 0.1 R_est`, `R_est = min(|P1/P2|, |P2/P3|)`; a non-finite result. No function
//! here returns a non-finite value in `Ok`.
//!
//! The optimum-eps ring for scattered particles (D §6.4 step 5) is not implemented here;
//! callers pass eps (0 = flat limit). Depends only on faer's dense routines (in [`laurent`]).

pub mod expansion;
pub mod four_node;
pub mod laurent;
pub mod stencil;

pub use expansion::{FlatLimitExpansion, FlatLimitSeries, FlatLimitValue, expand, interpolate};
pub use four_node::four_node_limit;
pub use stencil::{p2g, quadrant_stencil};

/// Parameters of the expansion. See the module docs for the rules.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatLimitParams {
    /// Number K of positive-order terms kept (`P_0..P_K`). Default: 3 (P3 feeds `R_est`).
    pub terms: usize,
    /// Relative SVD rank tolerance for the pole-order rule. Default: 1e-10.
    pub rank_tol: f64,
    /// Relative cut-off `|r_kk| > rcond |r_00|` of the minimum-norm solve (never above the
    /// rank implied by the pole order). Default: 1e-14.
    pub rcond: f64,
    /// Largest pole order searched. Default: 6 (4x4 lattice).
    pub max_pole_order: usize,
    /// Singular parts must satisfy `|P_-k| <= singular_tol * max|f|`. Default: 1e-8.
    pub singular_tol: f64,
    /// Accept `|eps_local| <= radius_safety * R_est`. Default: 0.1.
    pub radius_safety: f64,
}

impl Default for FlatLimitParams {
    fn default() -> Self {
        Self {
            terms: 3,
            rank_tol: 1e-10,
            rcond: 1e-14,
            max_pole_order: 6,
            singular_tol: 1e-8,
            radius_safety: 0.1,
        }
    }
}

/// Why the flat-limit interpolant was not used (the caller falls back to the kernel scheme).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FlatLimitError {
    /// No nodes.
    TooFewNodes,
    /// `nodes` and `values` lengths differ.
    LengthMismatch,
    /// A coordinate, value, target or eps is NaN or infinite.
    NonFiniteInput,
    /// Two nodes coincide (relative distance below 1e-10) or all nodes coincide.
    CoincidentNodes,
    /// No particle in this quadrant (0: x<0,y<0; 1: x>=0,y<0; 2: x>=0,y>=0; 3: x<0,y>=0,
    /// relative to the target) within the search radius.
    EmptyQuadrant {
        /// The empty quadrant.
        quadrant: usize,
    },
    /// The rank-increment rule found no pole order up to the limit (degenerate geometry).
    PoleOrderNotFound {
        /// The limit searched.
        max_pole_order: usize,
    },
    /// Singular parts do not vanish: `max_k |P_-k| / max|f|` is this ratio.
    SingularPart {
        /// The offending ratio.
        ratio: f64,
    },
    /// `|eps|` beyond `radius_safety * R_est`.
    EpsBeyondRadius {
        /// eps asked for (local units).
        eps: f64,
        /// Estimated radius of convergence `R_est` (local units).
        radius: f64,
    },
    /// The computation produced a non-finite number.
    NonFiniteResult,
    /// The 4 nodes of [`four_node_limit`] lie on a line (no unique linear part).
    CollinearNodes,
}

impl FlatLimitError {
    /// Stable snake_case code for diagnostics and JSON.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::TooFewNodes => "too_few_nodes",
            Self::LengthMismatch => "length_mismatch",
            Self::NonFiniteInput => "non_finite_input",
            Self::CoincidentNodes => "coincident_nodes",
            Self::EmptyQuadrant { .. } => "empty_quadrant",
            Self::PoleOrderNotFound { .. } => "pole_order_not_found",
            Self::SingularPart { .. } => "singular_part",
            Self::EpsBeyondRadius { .. } => "eps_beyond_radius",
            Self::NonFiniteResult => "non_finite_result",
            Self::CollinearNodes => "collinear_nodes",
        }
    }
}

/// The unit square in the node order of [`crate::interp::rbf_mq`] (tests).
#[cfg(test)]
const SQUARE: [[f64; 2]; 4] = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]];
