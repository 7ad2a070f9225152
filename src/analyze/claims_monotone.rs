//! Monotonicity claims of the binary family (paper 000, Theorems 2.5 and
//! 3.6, Figure 6): the difference rule's signs, a spike counterexample
//! refined by the engine, and the paper's own data.

use super::claims_format::{num, MuSet, Outcome, ShownData, Verdict};
use super::invariance::Rule;
use crate::error::{Error, Result};
use crate::mask::Mask1;
use crate::rational::to_f64;
use crate::scheme;
use serde_json::{json, Value};

/// A counterexample to monotonicity: differences 1 with one spike, refined once.
fn spike_counterexample(mask: &Mask1, rule: &Rule) -> Option<(Vec<f64>, f64)> {
    let (at, _) = rule.min_coeff();
    let len = 16usize;
    let mut d = vec![1.0; len];
    // The spike sits where the negative tap meets it for some output.
    let spike = 6 + at / rule.arity;
    d[spike] = 1e3;
    let f = super::invariance::integrate(&d, 1);
    let curve = crate::data::Curve::new(1, f.clone()).ok()?;
    let sch = crate::scheme::Scheme::Custom(crate::scheme::CustomMasks::Curve(vec![mask.clone()]));
    let out =
        crate::reference::refine_curve(&curve, &sch, 1, crate::boundary::Boundary::Trim).ok()?;
    let worst = super::invariance::differences(&out.data, 1)
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    (worst < 0.0).then_some((f, worst))
}

/// `monotone`: monotonicity preservation by P(m, n, μ).
pub fn monotone(
    grid: bool,
    m: u32,
    n: u32,
    mu: &MuSet,
    bound: Option<&str>,
    data: Option<&ShownData>,
) -> Result<Outcome> {
    let mut notes = Vec::new();
    if bound == Some("-1/mu") {
        notes.push("the hypothesis 1/ξ ≤ R⁰ ≤ ξ with ξ = −1/μ < 0 cannot hold (R⁰ ≥ 1 > 0 > ξ): the theorem is vacuous as stated; checked here is the monotonicity it is used for".to_string());
    }
    let mut fail: Option<Value> = None;
    let mut kept = 0;
    let all = mu.sample(m, n)?;
    for x in &all {
        let masks: Vec<(Mask1, &str)> = if grid {
            let (u, v) = scheme::bivariate_factors(m, n, to_f64(x));
            vec![(u, "axis 0 (z1)"), (v, "axis 1 (z2)")]
        } else {
            vec![(scheme::binary_mask(m, n, to_f64(x)), "curve")]
        };
        let mut ok = true;
        for (mask, axis) in &masks {
            let rule =
                Rule::derived(mask, 1).ok_or_else(|| Error::Shape("no factor (1+z)".into()))?;
            let (_, c) = rule.min_coeff();
            if c < 0.0 {
                ok = false;
                if fail.is_none() {
                    let ce = spike_counterexample(mask, &rule);
                    fail = Some(
                        json!({"mu": x.to_string(), "factor": axis, "min_difference_coeff": c,
                        "data": ce.as_ref().map(|c| c.0.clone()), "refined_min_difference": ce.map(|c| c.1)}),
                    );
                }
            }
        }
        if ok {
            kept += 1;
        }
    }
    let mut shown = None;
    if let Some(d) = data {
        let x = to_f64(&num(&d.mu)?);
        let b: crate::boundary::Boundary = d.boundary.parse()?;
        let sch = scheme::Scheme::binary(m, n, x)?;
        let (rows, cols) = (d.values.len(), d.values.first().map_or(0, |r| r.len()));
        let g = crate::data::Grid::new(rows, cols, 1, d.values.concat())?;
        let out = crate::reference::refine_grid(&g, &sch, d.levels, b)?;
        let at = |i: usize, j: usize| out.data[i * out.cols + j];
        let (mut dec0, mut dec1, mut min0, mut min1) = (0, 0, f64::INFINITY, f64::INFINITY);
        for i in 0..out.rows {
            for j in 0..out.cols {
                if i + 1 < out.rows {
                    let dv = at(i + 1, j) - at(i, j);
                    dec0 += usize::from(dv < 0.0);
                    min0 = min0.min(dv);
                }
                if j + 1 < out.cols {
                    let dv = at(i, j + 1) - at(i, j);
                    dec1 += usize::from(dv < 0.0);
                    min1 = min1.min(dv);
                }
            }
        }
        shown = Some(
            json!({"mu": d.mu, "levels": d.levels, "boundary": d.boundary, "rows": out.rows, "cols": out.cols,
            "decreasing_steps_axis0": dec0, "decreasing_steps_axis1": dec1, "min_step_axis0": min0, "min_step_axis1": min1}),
        );
        notes.push(format!(
            "the paper's data refined ({} levels, {}, μ = {}): {dec0} decreasing steps along axis 0 (min {min0:.4}), {dec1} along axis 1 (min {min1:.4})",
            d.levels, d.boundary, d.mu
        ));
    }
    let shown_bad = shown.as_ref().is_some_and(|s| {
        s["decreasing_steps_axis0"].as_u64().unwrap_or(0)
            + s["decreasing_steps_axis1"].as_u64().unwrap_or(0)
            > 0
    });
    let verdict = if fail.is_some() || shown_bad {
        Verdict::Contradicted
    } else {
        Verdict::Confirmed
    };
    // The figure's own data, said in the headline: a reader of the claim
    // about a figure wants to know what the figure's surface does.
    let shown_note = shown.as_ref().filter(|_| shown_bad).map(|s| {
        format!(
            "; the paper's own data refined as shown are not monotone: {} decreasing steps along axis 0, {} along axis 1 (min Δf = {:.3})",
            s["decreasing_steps_axis0"], s["decreasing_steps_axis1"],
            s["min_step_axis0"].as_f64().unwrap_or(f64::NAN).min(s["min_step_axis1"].as_f64().unwrap_or(f64::NAN))
        )
    });
    let computed = match &fail {
            Some(f) => format!(
                "not monotonicity preserving at μ = {}: the difference rule of the {} mask has a negative coefficient {:.4}",
                f["mu"].as_str().unwrap_or(""), f["factor"].as_str().unwrap_or(""), f["min_difference_coeff"].as_f64().unwrap_or(f64::NAN)
            ),
            None if shown_bad => "the paper's own data lose monotonicity".into(),
            None => format!("the difference rule is non-negative at all {} sampled μ: every monotone input stays monotone", all.len()),
        };
    let computed = match shown_note {
        Some(n) if fail.is_some() => computed + &n,
        _ => computed,
    };
    Ok(Outcome {
        computed,
        verdict,
        method: "invariance: the difference rule a/(1+z) (per factor on grids) keeps every positive difference sequence positive iff its coefficients are ≥ 0; adversarial data: unit differences with one spike of 1000 under the negative tap, refined once by the engine (trim)".into(),
        detail: format!("{} of {} sampled μ keep monotonicity; {}", kept, all.len(), notes.join("; ")),
        witness: json!({"counterexample": fail, "shown_data": shown}),
    })
}
