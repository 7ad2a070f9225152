//! The shape conditions of paper 002 (SPEC §4) for the ternary scheme, and
//! checks of the refined data itself.
//!
//! For positive data `P = max_i max(p_i, 1/p_i)` with `p_i = f_{i+1}/f_i`;
//! for increasing data `Q` likewise over `q_i = D_{i+1}/D_i`,
//! `D_i = f_{i+1} − f_i`; for strictly convex data `R` over `r_i = d_{i+1}/d_i`,
//! `d_i = f_{i−1} − 2f_i + f_{i+1}`. With `γ = γ_{n+1}`, the step from level
//! `n` to `n + 1` keeps positivity if `P < λ_n`, monotonicity if `Q < 9/2`, and
//! convexity if `R < ν_n` (sufficient conditions, in the paper's β0 ranges).

use crate::scheme::ternary_levels;

/// The monotonicity bound `Q < 9/2` (any number of steps).
pub const MONOTONE_BOUND: f64 = crate::analyze::shape::MONOTONICITY_BOUND;

fn max_ratio(v: &[f64]) -> Option<f64> {
    v.windows(2)
        .map(|w| w[1] / w[0])
        .map(|p| p.max(1.0 / p))
        .reduce(f64::max)
}

/// `P` of positive data, or `None` unless every value is > 0 (and there are two).
pub fn positivity_ratio(f: &[f64]) -> Option<f64> {
    if f.iter().all(|&v| v > 0.0) {
        max_ratio(f)
    } else {
        None
    }
}

/// First differences `D_i = f_{i+1} − f_i`.
pub fn differences(f: &[f64]) -> Vec<f64> {
    f.windows(2).map(|w| w[1] - w[0]).collect()
}

/// Second differences `d_i = f_{i−1} − 2f_i + f_{i+1}` for `i = 1..N−1`.
pub fn second_differences(f: &[f64]) -> Vec<f64> {
    f.windows(3).map(|w| w[0] - 2.0 * w[1] + w[2]).collect()
}

/// `Q` of strictly increasing data, or `None` unless every `D_i > 0`.
pub fn monotonicity_ratio(f: &[f64]) -> Option<f64> {
    positivity_ratio(&differences(f))
}

/// `R` of strictly convex data, or `None` unless every `d_i > 0`.
pub fn convexity_ratio(f: &[f64]) -> Option<f64> {
    positivity_ratio(&second_differences(f))
}

/// `γ_{n+1}` from β0 (the γ that the step from level `n` uses).
pub fn gamma_for_level(beta0: f64, n: usize) -> f64 {
    ternary_levels(beta0, n + 1)[n].gamma
}

/// `λ_n` at `γ = γ_{n+1}` ([`crate::analyze::shape::lambda`]).
pub fn lambda(beta0: f64, n: usize) -> f64 {
    crate::analyze::shape::lambda(gamma_for_level(beta0, n))
}

/// `ν_n` at `γ = γ_{n+1}` ([`crate::analyze::shape::nu`]); NaN where it is undefined.
pub fn nu(beta0: f64, n: usize) -> f64 {
    crate::analyze::shape::nu(gamma_for_level(beta0, n)).unwrap_or(f64::NAN)
}

/// Indices `i` with `f_i ≤ 0`.
pub fn nonpositive(f: &[f64]) -> Vec<usize> {
    (0..f.len()).filter(|&i| f[i] <= 0.0).collect()
}

/// Indices `i` where the data fails to increase (`f_{i+1} ≤ f_i`); both ends
/// of each failing difference are reported.
pub fn nonincreasing(f: &[f64]) -> Vec<usize> {
    let mut out = Vec::new();
    for (i, d) in differences(f).iter().enumerate() {
        if *d <= 0.0 {
            out.extend([i, i + 1]);
        }
    }
    out.dedup();
    out
}

/// Indices of the three points of each second difference that is ≤ 0 (an
/// inflection or a flat stretch).
pub fn nonconvex(f: &[f64]) -> Vec<usize> {
    let mut out = Vec::new();
    for (k, d) in second_differences(f).iter().enumerate() {
        if *d <= 0.0 {
            out.extend([k, k + 1, k + 2]);
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}
