//! Rendering: a readable table, or JSON with stable keys.
//!
//! ## JSON keys of one univariate mask (top level for `subdiv analyze`)
//!
//! | key | type | meaning |
//! |---|---|---|
//! | `scheme` | string | what was analysed |
//! | `arity` | int | r |
//! | `mask` | `{lo, coeffs, rational}` | exponent of `coeffs[0]`, the f64 coefficients, and the exact rationals as `"p/q"` strings (or `null`) |
//! | `exact` | bool | the algebraic facts were computed in exact rational arithmetic |
//! | `approximate` | bool | `continuity` and `holder` were computed on f64 data (a mask given as doubles without a short rational reading, or an exact mask past the exact-size bound): approximate values, not proofs, whatever their `proved` fields say |
//! | `sum_rules` | bool | every phase sums to 1 |
//! | `phase_sums` | array of floats | the phase sums |
//! | `sigma_factors` | int | N, the number of factors `1 + z + … + z^{r−1}` |
//! | `generation_degree` | int | N − 1 (−1: nothing generated) |
//! | `reproduction_degree` | int | largest d with Π_d reproduced (−1: none) |
//! | `tau` | float | the parameter shift τ = a'(1)/a(1) |
//! | `tau_exact` | string or null | τ as `"p/q"` |
//! | `continuity` | object | `k` (largest k with C^k proved by any test, or null), `L` (the power that proved it, null when the Hölder bound did), `proved_by` (`"difference-scheme test"` or `"Hölder lower bound"`), `difference_k`, `holder_k` (what each test alone proves), `method`, `tests`: per k `{k, proved, L, norm, norm_L, exact, L_max, hopeless_rho}` |
//! | `holder` | object | `lower`, `upper` (null: not computed or, for `upper`, +∞), `L` (largest product length searched), `lower_L` / `upper_L` (the lengths that gave the bounds; `lower_L` is null when `lower_polygon` gave it), `lower_L_max` / `upper_L_max`, `lower_exact` / `upper_exact` (the bound is an exact rational, given as `lower_rational` / `upper_rational`), `lower_norm_exact` (the norm behind `lower` was exact), `exact` (the exponent itself as `"p/q"` when both bounds are that rational), `closed_form` (set for B-splines), `lower_polygon` (`{vertices, c}` when `lower` comes from an invariant polygon of the 2×2 transition matrices: the joint spectral radius is ≤ c), `upper_word`, `matrix_order`, `factors`, `lower_method`, `upper_method`, `history`: `[{L, lower, upper}]` |
//!
//! A bivariate mask has `sum_rules`, `phase_sums`, `separable`, and for
//! separable masks `factors: [axis0, axis1]` (each as above) and, at the top
//! level, the tensor-product summary: `generation_degree`,
//! `reproduction_degree` (minimum of the factors), `tau: [τ1, τ2]`,
//! `continuity: {k, L}` and `holder: {lower, upper, L}` (minima; L maxima).
//!
//! The ternary scheme reports its stationary limit at the top level (key
//! `analysed_mask`) and adds `ternary` (per level `n, beta, gamma, lambda,
//! nu` (null where γ is outside the lemma's range), `lambda_formula, nu_formula, positivity_gamma_ok, convexity_gamma_ok, mask`; the limits
//! `lambda_limit(_exact)`, `nu_limit(_exact)`; the β0 ranges), and with
//! `--input`, `data` (`len, positive, P, monotone, Q, convex, R, weakly_monotone, weakly_convex`),
//! `guarantees` (per property) and `empirical` (per level). A sweep has
//! `sweep: {m, n, range, points: [{mu, mu_exact, …mask keys}], intervals: [{k, proved,
//! holder_above, holder_below}]}`.
//!
//! Non-finite floats are written as `null`.

use super::analysis::{Mask2Analysis, MaskAnalysis, TernaryAnalysis};
use super::holder::HolderBounds;
use super::shape::{Check, DataShape, Guarantee, LevelCheck, TernaryShape};
use super::smoothness::Continuity;
use super::sweep::Sweep;
use crate::rational::to_f64;
use serde_json::{json, Map, Value};

/// Method statement for the continuity test.
pub const CONTINUITY_METHOD: &str =
    "difference-scheme test: C^k when ‖S_{d_k}^L‖∞ < 1 for d_k = r^k a/σ^{k+1} (exact rationals, or f64 with a rigorous rounding bound)";
/// Method statement for the Hölder lower bound.
pub const LOWER_METHOD: &str =
    "−log_r ‖S_b^L‖∞^{1/L}, a = σ^N b: norm of the L-fold product (best over lengths ≤ L), rounded down";
/// Method statement for the Hölder upper bound.
pub const UPPER_METHOD: &str =
    "−log_r max ρ(T_w)^{1/L}: spectral radii of all products of L transition matrices of b (best over lengths ≤ L), the best product's ρ certified in exact arithmetic, rounded up";

fn fnum(x: f64) -> Value {
    if x.is_finite() {
        json!(x)
    } else {
        Value::Null
    }
}

fn onum(x: Option<f64>) -> Value {
    x.map_or(Value::Null, fnum)
}

fn continuity_json(c: &Continuity) -> Value {
    json!({
        "k": c.k,
        "L": c.l,
        "proved_by": c.proved_by.map(|p| p.name()),
        "difference_k": c.difference_k,
        "holder_k": c.holder_k,
        "method": CONTINUITY_METHOD,
        "tests": c.tests.iter().map(|t| json!({
            "k": t.k,
            "proved": t.proved,
            "L": t.l,
            "norm": fnum(t.norm),
            "norm_L": t.norm_l,
            "exact": t.exact,
            "L_max": t.l_max,
            "hopeless_rho": onum(t.hopeless),
        })).collect::<Vec<_>>(),
    })
}

fn holder_json(h: &HolderBounds) -> Value {
    json!({
        "lower": onum(h.lower),
        "upper": onum(h.upper),
        "L": h.lower_l_max.max(h.upper_l_max),
        "lower_L": h.lower_l,
        "lower_L_max": h.lower_l_max,
        "lower_exact": h.lower_exact(),
        "lower_rational": h.lower_rational.as_ref().map(|q| q.to_string()),
        "lower_norm_exact": h.lower_norm_exact,
        "upper_exact": h.upper_rational.is_some(),
        "upper_rational": h.upper_rational.as_ref().map(|q| q.to_string()),
        "exact": h.exact.as_ref().map(|q| q.to_string()),
        "closed_form": h.closed_form,
        "lower_polygon": h.lower_polygon.map(|(v, c)| json!({"vertices": v, "c": c})),
        "upper_L": h.upper_l,
        "upper_L_max": h.upper_l_max,
        "upper_word": h.upper_word,
        "matrix_order": h.matrix_order,
        "factors": h.factors,
        "lower_method": LOWER_METHOD,
        "upper_method": UPPER_METHOD,
        "history": h.history.iter().map(|s| json!({"L": s.l, "lower": onum(s.lower), "upper": onum(s.upper)})).collect::<Vec<_>>(),
    })
}

/// The JSON object of one univariate mask (keys in the module docs).
pub fn mask_json(a: &MaskAnalysis) -> Map<String, Value> {
    let f = &a.facts;
    let rational = a
        .exact_mask
        .as_ref()
        .map(|e| e.coeffs.iter().map(|c| c.to_string()).collect::<Vec<_>>());
    let v = json!({
        "arity": f.arity,
        "mask": {"lo": a.mask.lo, "coeffs": a.mask.coeffs.iter().map(|&c| fnum(c)).collect::<Vec<_>>(), "rational": rational},
        "exact": f.exact,
        "approximate": a.approximate,
        "sum_rules": f.sum_rules,
        "phase_sums": f.phase_sums.iter().map(|&c| fnum(c)).collect::<Vec<_>>(),
        "sigma_factors": f.sigma_factors,
        "generation_degree": f.generation_degree,
        "reproduction_degree": f.reproduction_degree,
        "tau": fnum(f.tau),
        "tau_exact": f.tau_exact.as_ref().map(|t| t.to_string()),
        "continuity": continuity_json(&a.continuity),
        "holder": holder_json(&a.holder),
    });
    match v {
        Value::Object(m) => m,
        _ => unreachable!("json! object"),
    }
}

/// The JSON object of a bivariate mask.
pub fn mask2_json(a: &Mask2Analysis) -> Map<String, Value> {
    let mut m = Map::new();
    m.insert("arity".into(), json!(a.mask.arity));
    m.insert("mask".into(), json!({"lo": a.mask.lo, "rows": a.mask.rows, "cols": a.mask.cols, "coeffs": a.mask.coeffs.iter().map(|&c| fnum(c)).collect::<Vec<_>>()}));
    m.insert("sum_rules".into(), json!(a.sum_rules));
    m.insert(
        "phase_sums".into(),
        json!(a.phase_sums.iter().map(|&c| fnum(c)).collect::<Vec<_>>()),
    );
    m.insert("separable".into(), json!(a.separable));
    if let Some(fs) = &a.factors {
        let [u, v] = &**fs;
        m.insert("factors".into(), json!([mask_json(u), mask_json(v)]));
        let s = tensor_summary(u, v);
        m.insert("generation_degree".into(), json!(s.generation));
        m.insert("reproduction_degree".into(), json!(s.reproduction));
        m.insert("tau".into(), json!([fnum(u.facts.tau), fnum(v.facts.tau)]));
        m.insert("continuity".into(), json!({"k": s.k, "L": s.k_l}));
        m.insert(
            "holder".into(),
            json!({"lower": onum(s.lower), "upper": onum(s.upper), "L": s.l}),
        );
    }
    m
}

pub(crate) struct Tensor {
    pub(crate) generation: i64,
    pub(crate) reproduction: i64,
    pub(crate) k: Option<usize>,
    pub(crate) k_l: Option<usize>,
    pub(crate) lower: Option<f64>,
    pub(crate) upper: Option<f64>,
    pub(crate) l: usize,
}

pub(crate) fn tensor_summary(u: &MaskAnalysis, v: &MaskAnalysis) -> Tensor {
    let both = |x: Option<usize>, y: Option<usize>| x.zip(y);
    let k = both(u.continuity.k, v.continuity.k).map(|(a, b)| a.min(b));
    Tensor {
        generation: u.facts.generation_degree.min(v.facts.generation_degree),
        reproduction: u.facts.reproduction_degree.min(v.facts.reproduction_degree),
        k,
        k_l: k.and_then(|_| both(u.continuity.l, v.continuity.l).map(|(a, b)| a.max(b))),
        lower: u.holder.lower.zip(v.holder.lower).map(|(a, b)| a.min(b)),
        upper: u.holder.upper.zip(v.holder.upper).map(|(a, b)| a.min(b)),
        l: [&u.holder, &v.holder]
            .iter()
            .map(|h| h.lower_l_max.max(h.upper_l_max))
            .max()
            .unwrap_or(0),
    }
}

fn check_json(c: &Option<Check>) -> Value {
    c.map_or(Value::Null, |c| {
        json!({"held": c.held, "strict": c.strict, "worst_index": c.worst_index, "worst_value": fnum(c.worst_value)})
    })
}

/// The JSON object of a data sequence's shape.
pub fn data_json(d: &DataShape) -> Value {
    json!({"len": d.len, "positive": d.positive, "P": onum(d.p), "monotone": d.monotone, "Q": onum(d.q), "convex": d.convex, "R": onum(d.r),
        "weakly_monotone": d.weakly_monotone, "weakly_convex": d.weakly_convex})
}

/// The JSON list of guarantees.
pub fn guarantees_json(g: &[Guarantee]) -> Value {
    Value::Array(
        g.iter()
            .map(|g| {
                json!({"property": g.property, "applies": g.applies, "value": onum(g.value),
                "in_paper_range": g.in_paper_range, "condition_levels": g.condition_levels,
                "guaranteed_levels": g.guaranteed_levels, "limit_condition": g.limit_condition,
                "limit_guaranteed": g.limit_guaranteed})
            })
            .collect(),
    )
}

/// The JSON of an empirical check.
pub fn empirical_json(levels: &[LevelCheck]) -> Value {
    json!({
        "boundary": "trim",
        "levels": levels.iter().map(|l| json!({
            "level": l.level, "points": l.points,
            "positivity": check_json(&l.positivity), "monotonicity": check_json(&l.monotonicity),
            "convexity": check_json(&l.convexity), "x_increasing": check_json(&l.x_increasing),
            "P": onum(l.shape.p), "Q": onum(l.shape.q), "R": onum(l.shape.r),
        })).collect::<Vec<_>>(),
    })
}

/// The `ternary` JSON object: levels (merged with their mask analyses) and limits.
pub fn ternary_json(s: &TernaryShape, t: Option<&TernaryAnalysis>) -> Value {
    let levels: Vec<Value> = s
        .levels
        .iter()
        .enumerate()
        .map(|(i, lv)| {
            let mask = t
                .and_then(|t| t.levels.get(i))
                .map(|(_, _, a)| Value::Object(mask_json(a)));
            // λ_n, ν_n are only derived for γ in the lemmas' ranges; outside
            // them the formulas can go negative and bound nothing: null.
            json!({"n": lv.n, "beta": fnum(lv.beta), "gamma": fnum(lv.gamma),
                "lambda": if lv.positivity_gamma_ok { fnum(lv.lambda) } else { Value::Null },
                "nu": if lv.convexity_gamma_ok { onum(lv.nu) } else { Value::Null },
                "lambda_formula": fnum(lv.lambda), "nu_formula": onum(lv.nu),
                "positivity_gamma_ok": lv.positivity_gamma_ok,
                "convexity_gamma_ok": lv.convexity_gamma_ok, "mask": mask})
        })
        .collect();
    json!({
        "beta0": s.beta0,
        "levels": levels,
        "lambda_limit": to_f64(&s.lambda_limit),
        "lambda_limit_exact": s.lambda_limit.to_string(),
        "nu_limit": to_f64(&s.nu_limit),
        "nu_limit_exact": s.nu_limit.to_string(),
        "monotonicity_bound": super::shape::MONOTONICITY_BOUND,
        "positivity_beta0_range": [s.positivity_range.0, s.positivity_range.1],
        "convexity_beta0_range": [s.convexity_range.0, s.convexity_range.1],
        "beta0_in_positivity_range": s.in_positivity_range(),
        "beta0_in_convexity_range": s.in_convexity_range(),
    })
}

/// The `sweep` JSON object.
pub fn sweep_json(s: &Sweep) -> Value {
    let iv = |v: &[(f64, f64)]| v.iter().map(|(a, b)| json!([a, b])).collect::<Vec<_>>();
    json!({
        "m": s.m, "n": s.n,
        "range": [s.range.0.to_string(), s.range.1.to_string(), s.range.2.to_string()],
        "points": s.points.iter().map(|p| {
            let mut m = mask_json(&p.analysis);
            m.insert("mu".into(), fnum(p.mu));
            m.insert("mu_exact".into(), json!(p.mu_exact.to_string()));
            Value::Object(m)
        }).collect::<Vec<_>>(),
        "intervals": s.by_k.iter().map(|k| json!({"k": k.k, "proved": iv(&k.proved),
            "holder_above": iv(&k.holder_above), "holder_below": iv(&k.holder_below)})).collect::<Vec<_>>(),
    })
}
