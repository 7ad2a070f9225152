//! What the analysis computes for one mask: a univariate mask
//! ([`MaskAnalysis`]), a 2D mask ([`Mask2Analysis`]) and the ternary
//! non-stationary scheme ([`TernaryAnalysis`]), each from the searches of
//! the sibling modules (see [`super`]).

use super::budget::Limits;
use super::holder::{self, HolderBounds};
use super::smoothness::{self, Continuity};
use super::symbol::{self, ExactMask, Factored, SymbolFacts};
use crate::mask::{Mask1, Mask2};
use crate::rational;
use crate::scheme;
use num_rational::BigRational;

/// Everything computed for one univariate mask.
#[derive(Debug, Clone)]
pub struct MaskAnalysis {
    /// The mask as analysed (f64).
    pub mask: Mask1,
    /// Its exact rational form, when known.
    pub exact_mask: Option<ExactMask>,
    /// Sum rules, generation, reproduction, τ.
    pub facts: SymbolFacts,
    /// C^k by the difference-scheme test.
    pub continuity: Continuity,
    /// Hölder exponent bounds.
    pub holder: HolderBounds,
    /// True when the regularity results ([`MaskAnalysis::continuity`],
    /// [`MaskAnalysis::holder`]) were computed on f64 data: a mask given as
    /// doubles without a short rational reading (its factors σ_r then found
    /// within `1e-9`), or an exact mask past [`symbol::MAX_EXACT_BITS`]
    /// (rounded to f64 after its factors were divided out exactly). Such
    /// results are approximate, never proofs; the reports say so.
    pub approximate: bool,
}

/// Analyses one univariate mask. `exact` is its rational form if the caller
/// knows it; otherwise the coefficients are read as short rationals where
/// possible ([`ExactMask::recover`]).
pub fn analyze_mask(mask: &Mask1, exact: Option<&ExactMask>, limits: &Limits) -> MaskAnalysis {
    let recovered = match exact {
        Some(_) => None,
        None => ExactMask::recover(mask),
    };
    analyze_with(mask, exact.or(recovered.as_ref()), limits)
}

/// Analyses one univariate mask in f64 only, never reading its coefficients
/// as rationals (for cross-checks of the exact path, and for masks whose
/// doubles are meant literally).
pub fn analyze_mask_f64(mask: &Mask1, limits: &Limits) -> MaskAnalysis {
    analyze_with(mask, None, limits)
}

fn analyze_with(mask: &Mask1, exact: Option<&ExactMask>, limits: &Limits) -> MaskAnalysis {
    // An exact mask is factored and its sum rules, generation, reproduction
    // and τ are decided exactly whatever its size: polynomial division is
    // cheap, and a factor count read in f64 (within 1e-9) can be wrong (a μ
    // of 46 digits near 1/16 has three factors (1+z), not five). Only the
    // regularity certificates, whose cost grows with the coefficients' size
    // (`symbol::MAX_EXACT_BITS`), run on the exact quotients rounded to f64
    // past that size, and are then reported as approximate.
    let f = Factored::new(mask, exact);
    let facts = symbol::symbol_facts(mask, exact, &f);
    let rounded;
    let numeric = match exact {
        Some(e) if !e.within_size_bound() => {
            rounded = f.rounded();
            &rounded
        }
        _ => &f,
    };
    let continuity = smoothness::continuity(numeric, facts.sum_rules, &limits.clock(0.4));
    let holder = holder::holder_bounds(numeric, facts.sum_rules, limits);
    let continuity = continuity.with_holder(holder.lower, holder.lower_rational.as_ref());
    MaskAnalysis {
        mask: mask.clone(),
        exact_mask: exact.cloned(),
        facts,
        continuity,
        holder,
        approximate: numeric.exact.is_none(),
    }
}

/// What is computed for a bivariate mask.
#[derive(Debug, Clone)]
pub struct Mask2Analysis {
    /// The mask.
    pub mask: Mask2,
    /// Sums of each phase pair, indexed `p1·r + p2`.
    pub phase_sums: Vec<f64>,
    /// Every phase pair sums to 1 (within [`crate::mask::SUM_RULE_TOL`]).
    pub sum_rules: bool,
    /// Whether the mask is an outer product `u(z1)·v(z2)` ([`Mask2::rank1_factors`]).
    pub separable: bool,
    /// For separable masks, the analyses of `u` (axis 0, `z1`) and `v` (axis 1, `z2`).
    pub factors: Option<Box<[MaskAnalysis; 2]>>,
}

/// Analyses a bivariate mask. `known` gives its factors (with exact forms) when
/// the caller built it as an outer product; otherwise rank 1 is detected.
pub fn analyze_mask2(
    mask: &Mask2,
    known: Option<[(Mask1, Option<ExactMask>); 2]>,
    limits: &Limits,
) -> Mask2Analysis {
    let phase_sums = mask.phase_sums();
    let sum_rules = mask.check_sum_rules().is_ok();
    let factors = known.or_else(|| mask.rank1_factors().map(|(u, v)| [(u, None), (v, None)]));
    let separable = factors.is_some();
    let factors = factors.map(|[(u, ue), (v, ve)]| {
        let half = limits.share(0.5);
        Box::new([
            analyze_mask(&u, ue.as_ref(), &half),
            analyze_mask(&v, ve.as_ref(), &half),
        ])
    });
    Mask2Analysis {
        mask: mask.clone(),
        phase_sums,
        sum_rules,
        separable,
        factors,
    }
}

/// The exact γ of the ternary scheme's stationary limit, 1/27 (β = 2).
pub fn ternary_limit_gamma() -> BigRational {
    // γ(β) = −1/(3(1 − β²)(1 + β)) at β = 2, in exact arithmetic.
    let b = rational::int(2);
    let one = rational::int(1);
    rational::int(-1) / (rational::int(3) * (&one - &b * &b) * (one + b))
}

/// The ternary scheme from β0: the stationary limit (γ = 1/27, exact) and each
/// of the first `levels` level masks (f64: γ_k is irrational in general).
#[derive(Debug, Clone)]
pub struct TernaryAnalysis {
    /// β0.
    pub beta0: f64,
    /// The stationary limit mask, which the level masks approach.
    pub limit: MaskAnalysis,
    /// `(β_{k+1}, γ_{k+1}, analysis of the step-k mask)` for `k = 0..levels`.
    pub levels: Vec<(f64, f64, MaskAnalysis)>,
}

/// Analyses the ternary scheme's limit and level masks; the work budget is
/// split evenly between the `levels + 1` masks.
pub fn analyze_ternary(
    beta0: f64,
    levels: usize,
    limits: &Limits,
) -> crate::error::Result<TernaryAnalysis> {
    scheme::check_beta0(beta0)?;
    let each = limits.share(1.0 / (levels + 1) as f64);
    let g = ternary_limit_gamma();
    let exact = symbol::ternary_mask_exact(&g);
    let limit = analyze_mask(
        &scheme::ternary_mask(rational::to_f64(&g)),
        Some(&exact),
        &each,
    );
    let lv = scheme::ternary_levels(beta0, levels)
        .into_iter()
        .map(|p| {
            let m = scheme::ternary_mask(p.gamma);
            (p.beta, p.gamma, analyze_mask(&m, None, &each))
        })
        .collect();
    Ok(TernaryAnalysis {
        beta0,
        limit,
        levels: lv,
    })
}
