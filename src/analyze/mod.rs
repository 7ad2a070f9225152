//! `subdiv analyze`: what a mask guarantees, computed rather than copied from
//! papers.
//!
//! For a univariate mask of any arity r ≥ 2 (binary family, ternary level
//! masks and their stationary limit, custom masks):
//!
//! - [`symbol`]: sum rules, the degree of polynomial generation (number of
//!   factors `σ_r(z) = 1 + z + … + z^{r−1}` minus one) and of polynomial
//!   reproduction, and the parameter shift τ — exactly, in arbitrary-precision
//!   rational arithmetic ([`num_rational::BigRational`]), whenever the mask
//!   has a rational form of at most [`symbol::MAX_EXACT_BITS`]-bit parts;
//! - [`smoothness`]: C^k by the difference-scheme test, with the L that proved it;
//! - [`holder`]: lower and upper bounds on the Hölder exponent, from norms of
//!   L-fold products and from spectral radii of products of transition matrices.
//!
//! For 2D masks: sum rules, separability and, for separable masks, the
//! analysis of each factor ([`analyze_mask2`]). For the ternary
//! non-stationary scheme: the shape-preservation conditions of paper 002 and
//! an empirical check of refined data ([`shape`]). For the binary family: μ
//! sweeps ([`sweep`]). [`report`] renders everything as a table or as JSON
//! with stable keys; [`request`] is what `subdiv analyze` asks
//! ([`AnalyzeRequest`]) and the report it gets ([`render`]).
//!
//! How far the searches go is set by [`Limits`]: a largest L, a work budget,
//! or both (whichever stops first; L = 1 is always computed). Budgets count
//! work, never time, so results do not depend on the machine or its load.
//! Every bound is rounded outward ([`rigor`]) and is exact where the truth is
//! a rational the computation reaches (B-splines, powers of r).

pub mod analysis;
pub mod budget;
pub mod claims;
pub mod claims_binary;
pub mod claims_bounds;
pub mod claims_format;
pub mod claims_monotone;
pub mod claims_ternary;
pub mod holder;
pub mod invariance;
pub mod linalg;
pub mod norms;
pub mod polygon;
#[cfg(test)]
mod regressions;
pub mod report;
pub mod request;
pub mod rigor;
pub mod shape;
pub mod smoothness;
pub mod sweep;
pub mod symbol;
pub mod table;
// Exact rationals live in the crate's ground layer; `analyze::rational`
// stays a path to them.
pub use crate::rational;

pub use request::{render, AnalyzeRequest, Rendered, SchemeKind};

pub use analysis::{
    analyze_mask, analyze_mask2, analyze_mask_f64, analyze_ternary, ternary_limit_gamma,
    Mask2Analysis, MaskAnalysis, TernaryAnalysis,
};
pub use budget::{Clock, Limits, DEFAULT_MAX_L, DEFAULT_WORK, HARD_MAX_L};
