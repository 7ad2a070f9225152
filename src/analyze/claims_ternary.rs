//! Checks of the ternary scheme's claims (paper 002): the parameter tables
//! and limits, the weights, the stationary limit (Hassan, Ivrissimtzis,
//! Dodgson & Sabin 2002) and its smoothness, the lemmas' inequalities, and
//! the shape conditions ([`super::invariance`] plus seeded adversarial data).

use super::budget::Limits;
use super::claims_format::{num, Inequality, Outcome, Verdict};
use super::invariance::{self, Rule};
use super::shape;
use super::symbol::ternary_mask_exact;
use crate::error::{Error, Result};
use crate::rational::{int, to_f64};
use crate::scheme;
use num_rational::BigRational;
use num_traits::One;
use serde_json::{json, Value};

fn digits_tol(s: &str) -> f64 {
    match s.split_once('.') {
        Some((_, f)) => 0.5 * 10f64.powi(-(f.trim_start_matches('-').len() as i32)),
        None => 0.0,
    }
}

fn beta0_of(s: &str) -> Result<f64> {
    let b = to_f64(&num(s)?);
    scheme::check_beta0(b)?;
    Ok(b)
}

/// `ternary-table`: β_{n+1}, γ_{n+1}, λ_n or ν_n against the printed digits.
pub fn table(
    beta0: &str,
    beta: &[String],
    gamma: &[String],
    lambda: &[String],
    nu: &[String],
) -> Result<Outcome> {
    let b0 = beta0_of(beta0)?;
    let levels = scheme::ternary_levels(
        b0,
        beta.len().max(gamma.len()).max(lambda.len()).max(nu.len()),
    );
    let mut bad = Vec::new();
    let mut rows = Vec::new();
    let mut cmp = |name: &str, printed: &[String], f: &dyn Fn(usize) -> f64| -> Result<()> {
        for (i, p) in printed.iter().enumerate() {
            let v = f(i);
            let want = to_f64(&num(p)?);
            // Half a unit of the last digit, and a little for the paper's own rounding.
            if (v - want).abs() > digits_tol(p) * 1.01 {
                bad.push(json!({"quantity": name, "n": i, "printed": p, "computed": v}));
            }
        }
        rows.push(format!(
            "{name}: {}",
            (0..printed.len())
                .map(|i| format!("{:.6}", f(i)))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        Ok(())
    };
    cmp("β_(n+1)", beta, &|i| levels[i].beta)?;
    cmp("γ_(n+1)", gamma, &|i| levels[i].gamma)?;
    cmp("λ_n", lambda, &|i| shape::lambda(levels[i].gamma))?;
    cmp("ν_n", nu, &|i| {
        shape::nu(levels[i].gamma).unwrap_or(f64::NAN)
    })?;
    Ok(Outcome {
        computed: rows.join("; "),
        verdict: if bad.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "β_{k+1} = sqrt(2 + β_k), γ_{k+1} = −1/(3(1 − β²)(1 + β)), λ and ν from their formulas, in f64; a printed value matches within half a unit of its last digit".into(),
        detail: if bad.is_empty() { String::new() } else { format!("{} entries differ", bad.len()) },
        witness: if bad.is_empty() { Value::Null } else { Value::Array(bad) },
    })
}

/// `ternary-limits`: lim λ_n and lim ν_n, exactly at γ = 1/27.
pub fn limits(lambda: &str, nu: &str) -> Result<Outcome> {
    let g = super::analysis::ternary_limit_gamma();
    let l =
        shape::lambda_exact(&g).ok_or_else(|| Error::Shape("λ has a zero denominator".into()))?;
    let n = shape::nu_exact(&g).ok_or_else(|| Error::Shape("ν is irrational".into()))?;
    let ok = l == num(lambda)? && n == num(nu)?;
    Ok(Outcome {
        computed: format!("λ → {l}, ν → {n}"),
        verdict: if ok { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "β_k → 2, so γ_k → γ(2) = 1/27 exactly; λ(1/27) and ν(1/27) in exact rationals (the square root is rational there)".into(),
        detail: String::new(),
        witness: Value::Null,
    })
}

/// `beta0-ranges`: the β0 ends where γ_1 reaches 1/90 and 3/90.
pub fn beta0_ranges(positivity: &str, convexity: &str) -> Result<Outcome> {
    let p = shape::beta0_range(1.0 / 90.0).1;
    let c = shape::beta0_range(3.0 / 90.0).1;
    let pv = to_f64(&num(positivity)?);
    let cv = to_f64(&num(convexity)?);
    let ok = (p - pv).abs() <= digits_tol(positivity) * 1.01
        && (c - cv).abs() <= digits_tol(convexity) * 1.01;
    Ok(Outcome {
        computed: format!("positivity/monotonicity β0 ∈ [2, {p:.6}), convexity β0 ∈ [2, {c:.6}]"),
        verdict: if ok { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "bisection on the decreasing map β1 ↦ γ1 for β1 > 2, β0 = β1² − 2 (γ_k increases to 1/27 from there)".into(),
        detail: String::new(),
        witness: json!({"positivity_end": p, "convexity_end": c}),
    })
}

/// `weights-sum`: α0 + α1 + α2 + α3 = 1 for every γ.
pub fn weights_sum() -> Result<Outcome> {
    // Each phase sum is affine in γ: equal to 1 at two values means always.
    let mut ok = true;
    for g in [int(0), int(1)] {
        ok &= ternary_mask_exact(&g).phase_sums().iter().all(One::is_one);
    }
    Ok(Outcome {
        computed: if ok {
            "every phase sums to 1 at γ = 0 and γ = 1, hence for all γ (the sums are affine in γ)"
                .into()
        } else {
            "a phase sum differs from 1".into()
        },
        verdict: if ok {
            Verdict::Confirmed
        } else {
            Verdict::Contradicted
        },
        method: "exact phase sums of the mask of SPEC §2.3".into(),
        detail: String::new(),
        witness: Value::Null,
    })
}

/// `hids`: the limit mask against the HIDS weights `c0 + c1·μ` at the given μ.
pub fn hids(mu: &str, weights: &[(String, String)]) -> Result<Outcome> {
    let m = num(mu)?;
    let g = super::analysis::ternary_limit_gamma();
    let e = ternary_mask_exact(&g);
    // α0..α3 sit at exponents 4, 1, −2, −5 (SPEC §2.3: g_{3i+1} reads f_{i−1} … f_{i+2}).
    let coeff = |l: i64| e.coeffs[(l - e.lo) as usize].clone();
    let ours = [coeff(4), coeff(1), coeff(-2), coeff(-5)];
    let mut theirs = Vec::new();
    for (c0, c1) in weights {
        theirs.push(num(c0)? + num(c1)? * &m);
    }
    let ok = theirs.len() == 4 && theirs.iter().zip(&ours).all(|(a, b)| a == b);
    let show = |v: &[BigRational]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    Ok(Outcome {
        computed: format!("limit weights α0..α3 = {}; HIDS weights at μ = {m}: {}", show(&ours), show(&theirs)),
        verdict: if ok { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "exact weights at γ = 1/27 against the weights of Hassan, Ivrissimtzis, Dodgson & Sabin (CAGD 19, 2002)".into(),
        detail: String::new(),
        witness: Value::Null,
    })
}

/// `ternary-holder`: the stationary limit's Hölder exponent and C^k.
pub fn holder(value: &str, k: usize, limits: &Limits) -> Result<Outcome> {
    let g = super::analysis::ternary_limit_gamma();
    let e = ternary_mask_exact(&g);
    let a = super::analysis::analyze_mask(&e.to_mask(), Some(&e), limits);
    let v = to_f64(&num(value)?);
    let t = digits_tol(value);
    let (lo, up) = (
        a.holder.lower.unwrap_or(f64::NEG_INFINITY),
        a.holder.upper.unwrap_or(f64::INFINITY),
    );
    let ck = a.continuity.k.is_some_and(|c| c >= k);
    let verdict = if v + t < lo || v - t > up || a.holder.upper.is_some_and(|u| u < k as f64) {
        Verdict::Contradicted
    } else if ck && lo >= v - t && up <= v + t {
        Verdict::Confirmed
    } else {
        Verdict::Unsettled
    };
    Ok(Outcome {
        computed: format!(
            "stationary limit (γ = 1/27): {lo:.6} ≤ s ≤ {up:.6}; {}",
            a.continuity.k.map_or("no C^0 proof".into(), |c| format!("C^{c} ({})", a.continuity.proved_by.map_or("", |p| p.name())))
        ),
        verdict,
        method: "rigorous Hölder bounds of the γ = 1/27 mask; the non-stationary scheme inherits them by asymptotic equivalence (Beccari, Casciola & Romani 2007), which is not re-proved here".into(),
        detail: format!("claimed {value} (± {t}); closed form of Zheng et al. at μ = 1/10: 2 − log_3(9/10) = {:.6}", 2.0 - (0.9f64).ln() / 3f64.ln()),
        witness: Value::Null,
    })
}

fn interval(s: &str) -> Result<(f64, f64, bool, bool)> {
    let bad = || {
        Error::Shape(format!(
            "\"{s}\" is not an interval such as \"(1/90, 1/27]\""
        ))
    };
    let t = s.trim();
    let lo_closed = t.starts_with('[');
    let hi_closed = t.ends_with(']');
    let inner = t.get(1..t.len().saturating_sub(1)).ok_or_else(bad)?;
    let (a, b) = inner.split_once(',').ok_or_else(bad)?;
    Ok((
        to_f64(&num(a.trim())?),
        to_f64(&num(b.trim())?),
        lo_closed,
        hi_closed,
    ))
}

/// `inequalities`: each item on 64 inner points of its γ interval and its closed ends.
pub fn inequalities(bound: &str, items: &[Inequality]) -> Result<Outcome> {
    let b_of = |g: f64| -> Result<f64> {
        Ok(match bound {
            "lambda" => shape::lambda(g),
            "nu" => shape::nu(g).unwrap_or(f64::NAN),
            other => to_f64(&num(other)?),
        })
    };
    let mut bad = Vec::new();
    let mut checked = 0;
    for it in items {
        let (lo, hi, lc, hc) = interval(&it.gamma)?;
        let mut pts: Vec<f64> = (1..=64).map(|j| lo + (hi - lo) * j as f64 / 65.0).collect();
        if lc {
            pts.insert(0, lo);
        }
        if hc {
            pts.push(hi);
        }
        let terms = it
            .terms
            .iter()
            .map(|(c, a, b)| Ok((to_f64(&num(c)?), *a, *b)))
            .collect::<Result<Vec<_>>>()?;
        for g in pts {
            let b = b_of(g)?;
            let (mut v, mut scale) = (0.0, 0.0);
            for &(c, pa, pb) in &terms {
                let x = c * g.powi(pa as i32) * b.powi(pb as i32);
                v += x;
                scale += x.abs();
            }
            let tol = 1e-12 * scale.max(1.0);
            let ok = match it.rel.as_str() {
                ">" => v > tol,
                ">=" => v >= -tol,
                "<" => v < -tol,
                "<=" => v <= tol,
                r => {
                    return Err(Error::Shape(format!(
                        "relation \"{r}\": use >, >=, < or <="
                    )))
                }
            };
            checked += 1;
            if !ok {
                bad.push(
                    json!({"item": crate::error::excerpt_within(&it.label, super::claims_bounds::MAX_ID_CHARS), "gamma": g, "bound": b, "value": v, "rel": it.rel}),
                );
                break;
            }
        }
    }
    let failed: Vec<String> = bad
        .iter()
        .map(|b| {
            format!(
                "{} fails at γ = {:.6} (value {:.4e})",
                b["item"].as_str().unwrap_or(""),
                b["gamma"].as_f64().unwrap_or(f64::NAN),
                b["value"].as_f64().unwrap_or(f64::NAN)
            )
        })
        .collect();
    Ok(Outcome {
        computed: if bad.is_empty() { format!("all {} items hold at every sampled γ", items.len()) } else { failed.join("; ") },
        verdict: if bad.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: format!("each inequality evaluated in f64 (tolerance 1e-12 relative) with B = {bound}(γ) at 64 inner points of its γ interval and its closed ends"),
        detail: format!("{checked} evaluations"),
        witness: if bad.is_empty() { Value::Null } else { Value::Array(bad) },
    })
}

/// `ternary-shape`: a shape condition, by invariance and adversarial search.
pub fn shape(what: &str, beta0: &str, ns: &[usize]) -> Result<Outcome> {
    let b0 = beta0_of(beta0)?;
    let s = match what {
        "positivity" => 0,
        "monotonicity" => 1,
        "convexity" => 2,
        o => {
            return Err(Error::Shape(format!(
                "shape \"{o}\": use positivity, monotonicity or convexity"
            )))
        }
    };
    let top = ns.iter().copied().max().unwrap_or(0) + 1;
    let lv = scheme::ternary_levels(b0, top);
    let sch = scheme::Scheme::ternary(b0)?;
    let mut lines = Vec::new();
    let mut verdict = Verdict::Confirmed;
    let mut witness = Value::Null;
    for &n in ns {
        let g = lv[n].gamma;
        let bound = match s {
            0 => shape::lambda(g),
            1 => shape::MONOTONICITY_BOUND,
            _ => shape::nu(g).unwrap_or(f64::NAN),
        };
        if bound.is_nan() || bound <= 1.0 {
            lines.push(format!("n = {n}: bound {bound:.5} ≤ 1, no data satisfy it"));
            verdict = Verdict::Unsettled.min_with(verdict);
            continue;
        }
        // Invariance: propagate the ratio box through steps 0..=n.
        let mut bx = bound;
        let mut failed_at = None;
        let mut first_pattern = None;
        for (k, l) in lv.iter().enumerate().take(n + 1) {
            let rule = Rule::derived(&scheme::ternary_mask(l.gamma), s)
                .ok_or_else(|| Error::Shape("no factor σ".into()))?;
            let st = invariance::step(&rule, bx);
            if st.min_value <= 0.0 {
                failed_at = Some(k);
                if k == 0 {
                    first_pattern = Some(st.min_at.0);
                }
                break;
            }
            bx = st.sup_ratio;
        }
        let Some(k) = failed_at else {
            lines.push(format!("n = {n}: bound {bound:.5}; invariance proves it for steps 0..={n} (ratio box after them ≤ {bx:.4})"));
            continue;
        };
        // Adversarial data: the failing vertex (exact counterexample) or seeded data.
        let pats: Vec<u64> = first_pattern.into_iter().collect();
        let mut found = None;
        for u in invariance::candidates(16, bound, 256, &pats) {
            let f = invariance::integrate(&u, s);
            let curve = crate::data::Curve::new(1, f.clone())?;
            let out = crate::reference::refine_curve_levels(
                &curve,
                &sch,
                n + 1,
                crate::boundary::Boundary::Trim,
            )?;
            if let Some((lvl, c)) = out.iter().enumerate().find(|(_, c)| {
                invariance::differences(&c.data, s)
                    .iter()
                    .any(|&d| d <= 0.0)
            }) {
                let worst = invariance::differences(&c.data, s)
                    .into_iter()
                    .fold(f64::INFINITY, f64::min);
                found = Some(json!({"n": n, "data": f, "level": lvl + 1, "worst": worst}));
                break;
            }
        }
        match found {
            Some(w) => {
                lines.push(format!("n = {n}: bound {bound:.5}; data within it lose {what} at level {} (min {:.3e})", w["level"], w["worst"].as_f64().unwrap_or(f64::NAN)));
                verdict = Verdict::Contradicted;
                if witness.is_null() {
                    witness = w;
                }
            }
            None => {
                lines.push(format!("n = {n}: bound {bound:.5}; the invariance box fails at step {k} and 256 seeded data sets found no violation"));
                verdict = Verdict::Unsettled.min_with(verdict);
            }
        }
    }
    Ok(Outcome {
        computed: lines.join("; "),
        verdict,
        method: format!("invariance: every vertex of the ratio box of the {}-th differences through each step's rule a/σ^{s} (extremes of multilinear ratios sit at vertices); adversarial: the failing vertex and 256 seeded data sets refined by the engine (trim)", s),
        detail: format!("β0 = {beta0}"),
        witness,
    })
}

impl Verdict {
    /// The weaker of two verdicts when combining cases (contradicted wins, then unsettled).
    fn min_with(self, other: Verdict) -> Verdict {
        match (self, other) {
            (Verdict::Contradicted, _) | (_, Verdict::Contradicted) => Verdict::Contradicted,
            (Verdict::Unsettled, _) | (_, Verdict::Unsettled) => Verdict::Unsettled,
            _ => Verdict::Confirmed,
        }
    }
}
