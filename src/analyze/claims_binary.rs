//! Checks of the binary family's claims (paper 000): smoothness, Hölder
//! bounds, generation, reproduction, the masks, and monotonicity.
//!
//! Every case is analysed by [`super::analyze_mask`] with the exact rational
//! mask and the limits of the run (those of a plain analysis, `--work-budget`
//! included; [`claim_limits`] when none are given), counted in work units so
//! that the verdicts repeat exactly. Generation and reproduction need only
//! the exact symbol facts, and are computed without the regularity searches.

use super::analysis::{analyze_mask, MaskAnalysis};
use super::budget::Limits;
use super::claims_format::{num, Lin, MuSet, Outcome, Verdict};
use super::symbol::{self, binary_mask_exact, ExactMask, Factored, SymbolFacts};
use crate::error::{Error, Result};
use crate::rational::{frac, int, to_f64};
use crate::scheme;
use num_rational::BigRational;
use num_traits::ToPrimitive;
use serde_json::{json, Value};

/// The limits of every analysis behind a claim when the run gives none: a
/// plain analysis' ([`super::DEFAULT_WORK`] per mask, work-counted, so
/// deterministic).
pub fn claim_limits() -> Limits {
    Limits {
        max_l: None,
        work: Some(super::budget::DEFAULT_WORK),
    }
}

/// The analysis of q_{m,n,μ}.
pub fn analyse(m: u32, n: u32, mu: &BigRational, limits: &Limits) -> Result<MaskAnalysis> {
    scheme::check_binary(m, n, to_f64(mu))?;
    let e = binary_mask_exact(m, n, mu);
    Ok(analyze_mask(&e.to_mask(), Some(&e), limits))
}

/// The exact symbol facts of q_{m,n,μ} (sum rules, generation, reproduction,
/// τ), without the regularity searches.
pub fn facts(m: u32, n: u32, mu: &BigRational) -> Result<SymbolFacts> {
    scheme::check_binary(m, n, to_f64(mu))?;
    let e = binary_mask_exact(m, n, mu);
    let mask = e.to_mask();
    let f = Factored::new(&mask, Some(&e));
    Ok(symbol::symbol_facts(&mask, Some(&e), &f))
}

/// Whether the difference-scheme test proves q_{m,n,μ} C^k within the
/// budget a plain analysis gives it (the same tests, stopped at k: a proof
/// here is the proof the full analysis reports).
pub fn difference_proves(
    m: u32,
    n: u32,
    mu: &BigRational,
    k: usize,
    limits: &Limits,
) -> Result<bool> {
    scheme::check_binary(m, n, to_f64(mu))?;
    let e = binary_mask_exact(m, n, mu);
    if !e.within_size_bound() {
        return Ok(false);
    }
    let mask = e.to_mask();
    let f = Factored::new(&mask, Some(&e));
    let sum_rules = e.phase_sums().iter().all(num_traits::One::is_one);
    let c = super::smoothness::continuity_to(&f, sum_rules, &limits.clock(0.4), k);
    Ok(c.k.is_some_and(|c| c >= k))
}

/// Whether C^k is proved for the grid case's factors or the curve by the
/// difference-scheme test alone (each factor with half the budget).
fn difference_proves_case(
    grid: bool,
    m: u32,
    n: u32,
    mu: &BigRational,
    k: usize,
    limits: &Limits,
) -> Result<bool> {
    if grid {
        let half = limits.share(0.5);
        Ok(difference_proves(m, 0, mu, k, &half)? && difference_proves(0, n, mu, k, &half)?)
    } else {
        difference_proves(m, n, mu, k, limits)
    }
}

/// The analyses of the bivariate mask's factors q_{m,0,μ}(z1), q_{0,n,μ}(z2),
/// each with half the budget (as a plain `--grid` analysis).
fn analyse_grid(m: u32, n: u32, mu: &BigRational, limits: &Limits) -> Result<[MaskAnalysis; 2]> {
    let half = limits.share(0.5);
    Ok([analyse(m, 0, mu, &half)?, analyse(0, n, mu, &half)?])
}

/// The analyses a C^k case needs: P(m,n,μ), or for the bivariate scheme its
/// two factors ([`analyse_grid`]).
fn analyses(
    grid: bool,
    m: u32,
    n: u32,
    mu: &BigRational,
    limits: &Limits,
) -> Result<Vec<MaskAnalysis>> {
    if grid {
        Ok(analyse_grid(m, n, mu, limits)?.to_vec())
    } else {
        Ok(vec![analyse(m, n, mu, limits)?])
    }
}

fn int_of(r: BigRational, what: &str) -> Result<usize> {
    match r.numer().to_usize() {
        Some(k) if r.is_integer() => Ok(k),
        _ => Err(Error::Shape(format!(
            "{what} must be a non-negative integer, got {r}"
        ))),
    }
}

fn cases(m: &[u32], n: &[u32], mu: &MuSet) -> Result<Vec<(u32, u32, BigRational)>> {
    let mut v = Vec::new();
    for &mm in m {
        for &nn in n {
            for x in mu.sample(mm, nn)? {
                v.push((mm, nn, x));
            }
        }
    }
    Ok(v)
}

fn fmt_cases(m: &[u32], n: &[u32]) -> String {
    let j = |v: &[u32]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!("m ∈ {{{}}}, n ∈ {{{}}}", j(m), j(n))
}

/// C^k proved, disproved (Hölder upper < k), or neither; with the proof's name.
fn smooth(a: &[&MaskAnalysis], k: usize) -> (Option<bool>, &'static str, f64) {
    let proved = a.iter().all(|x| x.continuity.k.is_some_and(|c| c >= k));
    let upper = a
        .iter()
        .filter_map(|x| x.holder.upper)
        .fold(f64::INFINITY, f64::min);
    if proved {
        let by = a
            .iter()
            .find_map(|x| x.continuity.proved_by.filter(|_| x.continuity.k == Some(k)))
            .or(a[0].continuity.proved_by)
            .map_or("", |p| p.name());
        (Some(true), by, upper)
    } else if upper < k as f64 {
        (Some(false), "Hölder upper bound", upper)
    } else {
        (None, "", upper)
    }
}

/// `continuity`: C^k at every sampled μ.
pub fn continuity(
    grid: bool,
    m: &[u32],
    n: &[u32],
    mu: &MuSet,
    k: &Lin,
    limits: &Limits,
) -> Result<Outcome> {
    let mut proved = 0;
    let mut by_holder = 0;
    let mut fail: Option<Value> = None;
    let mut open = Vec::new();
    let all = cases(m, n, mu)?;
    for &(mm, nn, ref x) in &all {
        let kk = int_of(k.at(mm, nn)?, "k")?;
        if difference_proves_case(grid, mm, nn, x, kk, limits)? {
            proved += 1;
            continue;
        }
        let an = analyses(grid, mm, nn, x, limits)?;
        let refs: Vec<&MaskAnalysis> = an.iter().collect();
        match smooth(&refs, kk) {
            (Some(true), by, _) => {
                proved += 1;
                if by == "Hölder lower bound" {
                    by_holder += 1;
                }
            }
            (Some(false), _, up) if fail.is_none() => {
                fail = Some(
                    json!({"m": mm, "n": nn, "mu": x.to_string(), "k": kk, "holder_upper": up}),
                );
            }
            (Some(false), ..) => {}
            (None, _, _) => open.push(format!("m = {mm}, μ = {x}")),
        }
    }
    // Outside a stated range: is C^k proved there too (the range understated)?
    let mut beyond = Vec::new();
    if let (Some((lo, hi)), Some(&mm), Some(&nn)) = (mu.range(), m.first(), n.first()) {
        let eighth = (&hi - &lo) * frac(1, 8);
        let kk = int_of(k.at(mm, nn)?, "k")?;
        for x in [&lo - &eighth, &hi + &eighth].iter() {
            if difference_proves_case(grid, mm, nn, x, kk, limits)? {
                beyond.push(format!("μ = {x} (m = {mm})"));
                continue;
            }
            let an = analyses(grid, mm, nn, x, limits)?;
            let refs: Vec<&MaskAnalysis> = an.iter().collect();
            if smooth(&refs, kk).0 == Some(true) {
                beyond.push(format!("μ = {x} (m = {mm})"));
            }
        }
    }
    let what = if grid {
        "bivariate P(m,n,μ) (through its factors)"
    } else {
        "P(m,n,μ)"
    };
    let method = "difference-scheme test or rigorous Hölder lower bound s > k proves C^k; a certified Hölder upper bound s < k disproves it (stable schemes)".to_string();
    let mut detail = format!(
        "{} sampled cases ({}); {} proved, {} of them only by the Hölder lower bound (the difference-scheme test fell short)",
        all.len(),
        fmt_cases(m, n),
        proved,
        by_holder
    );
    if !beyond.is_empty() {
        detail.push_str(&format!(
            "; C^k is also proved outside the stated range, at {} (the range is understated)",
            beyond.join(", ")
        ));
    }
    Ok(match fail {
        Some(w) => Outcome {
            computed: format!(
                "not C^{} at m = {}, μ = {}: Hölder exponent ≤ {:.6}",
                w["k"],
                w["m"],
                w["mu"].as_str().unwrap_or(""),
                w["holder_upper"].as_f64().unwrap_or(f64::NAN)
            ),
            verdict: Verdict::Contradicted,
            method,
            detail,
            witness: w,
        },
        None if open.is_empty() => Outcome {
            computed: format!("{what} is C^k at every sampled μ"),
            verdict: Verdict::Confirmed,
            method,
            detail,
            witness: Value::Null,
        },
        None => Outcome {
            computed: format!("C^k neither proved nor disproved at {}", open.join("; ")),
            verdict: Verdict::Unsettled,
            method,
            detail,
            witness: json!(open),
        },
    })
}

fn holder_text(a: &MaskAnalysis) -> String {
    let h = &a.holder;
    match &h.exact {
        Some(e) => format!("s = {e} exactly"),
        None => format!(
            "{:.6} ≤ s ≤ {:.6}",
            h.lower.unwrap_or(f64::NAN),
            h.upper.unwrap_or(f64::INFINITY)
        ),
    }
}

/// `holder`: claimed C^k and Hölder bounds at the listed μ.
pub fn holder(
    m: &[u32],
    n: &[u32],
    mu: &MuSet,
    k: Option<&Lin>,
    lower: Option<&Lin>,
    upper: Option<&Lin>,
    limits: &Limits,
) -> Result<Outcome> {
    let mut bad = Vec::new();
    let mut open = Vec::new();
    let mut computed = Vec::new();
    for (mm, nn, x) in cases(m, n, mu)? {
        let a = analyse(mm, nn, &x, limits)?;
        let (lo, up) = (
            a.holder.lower.unwrap_or(f64::NEG_INFINITY),
            a.holder.upper.unwrap_or(f64::INFINITY),
        );
        let ck = a
            .continuity
            .k
            .map_or("no C^0 proof".to_string(), |c| format!("C^{c}"));
        computed.push(format!(
            "m = {mm}, n = {nn}, μ = {x}: {ck}, {}",
            holder_text(&a)
        ));
        if let Some(k) = k {
            let kk = int_of(k.at(mm, nn)?, "k")?;
            match smooth(&[&a], kk).0 {
                Some(false) => bad.push(format!("m = {mm}: not C^{kk} (s ≤ {up:.6})")),
                None => open.push(format!("m = {mm}: C^{kk} not settled")),
                Some(true) => {}
            }
        }
        if let Some(l) = lower {
            let v = to_f64(&l.at(mm, nn)?);
            let t = l.tolerance();
            if up < v - t {
                bad.push(format!(
                    "m = {mm}: claimed lower bound {v} exceeds the exponent (s ≤ {up:.6})"
                ));
            } else if lo < v - t {
                open.push(format!(
                    "m = {mm}: lower bound {v} not reached (s ≥ {lo:.6})"
                ));
            }
        }
        if let Some(u) = upper {
            let v = to_f64(&u.at(mm, nn)?);
            let t = u.tolerance();
            if lo > v + t {
                bad.push(format!(
                    "m = {mm}: claimed upper bound {v} is below the exponent (s ≥ {lo:.6})"
                ));
            } else if up > v + t {
                open.push(format!(
                    "m = {mm}: upper bound {v} not reached (s ≤ {up:.6})"
                ));
            }
        }
    }
    let verdict = if !bad.is_empty() {
        Verdict::Contradicted
    } else if open.is_empty() {
        Verdict::Confirmed
    } else {
        Verdict::Unsettled
    };
    Ok(Outcome {
        computed: computed.join("; "),
        verdict,
        method: "rigorous Hölder bounds (norms of L-fold products, rounded down; certified spectral radii, rounded up; exact for B-splines); printed values get half a unit of their last digit".into(),
        detail: bad.iter().chain(&open).cloned().collect::<Vec<_>>().join("; "),
        witness: if bad.is_empty() { Value::Null } else { json!(bad) },
    })
}

/// `generation`: the degree of polynomial generation.
pub fn generation(grid: bool, m: &[u32], n: &[u32], mu: &MuSet, degree: &Lin) -> Result<Outcome> {
    let mut bad = Vec::new();
    let mut more = Vec::new();
    let all = cases(m, n, mu)?;
    for &(mm, nn, ref x) in &all {
        let d = to_f64(&degree.at(mm, nn)?) as i64;
        let got = if grid {
            let (u, v) = (facts(mm, 0, x)?, facts(0, nn, x)?);
            u.generation_degree.min(v.generation_degree)
        } else {
            facts(mm, nn, x)?.generation_degree
        };
        if got < d {
            bad.push(json!({"m": mm, "n": nn, "mu": x.to_string(), "claimed": d, "computed": got}));
        } else if got > d {
            more.push(format!("m = {mm}, n = {nn}, μ = {x}: π_{got}"));
        }
    }
    let mut detail = format!("{} cases ({})", all.len(), fmt_cases(m, n));
    if !more.is_empty() {
        detail.push_str(&format!("; more than claimed at {}", more.join(", ")));
    }
    Ok(Outcome {
        computed: if bad.is_empty() {
            "the generation degree is at least the claimed one in every case".into()
        } else {
            format!("generation degree below the claim: {}", Value::Array(bad.clone()))
        },
        verdict: if bad.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "number of exact factors (1+z) of the symbol, minus one (min over the two factors on grids)".into(),
        detail,
        witness: if bad.is_empty() { Value::Null } else { Value::Array(bad) },
    })
}

/// `reproduction`: degree and shifts.
pub fn reproduction(
    grid: bool,
    m: &[u32],
    n: &[u32],
    mu: &MuSet,
    degree: u32,
    tau: &[Lin],
) -> Result<Outcome> {
    let mut bad = Vec::new();
    let all = cases(m, n, mu)?;
    for &(mm, nn, ref x) in &all {
        let an = if grid {
            vec![facts(mm, 0, x)?, facts(0, nn, x)?]
        } else {
            vec![facts(mm, nn, x)?]
        };
        for (axis, a) in an.iter().enumerate() {
            let d = a.reproduction_degree;
            let t = a
                .tau_exact
                .as_ref()
                .map_or(a.tau.to_string(), |t| t.to_string());
            if d < degree as i64 {
                bad.push(json!({"m": mm, "n": nn, "mu": x.to_string(), "axis": axis, "reproduction_degree": d, "tau": t}));
                continue;
            }
            if let Some(l) = tau.get(axis) {
                let want = l.at(mm, nn)?;
                if a.tau_exact.as_ref().is_some_and(|t| *t != want) {
                    bad.push(json!({"m": mm, "n": nn, "mu": x.to_string(), "axis": axis, "claimed_tau": want.to_string(), "tau": t}));
                }
            }
        }
    }
    Ok(Outcome {
        computed: if bad.is_empty() {
            format!("π_{degree} reproduced with the claimed shift in every case")
        } else {
            format!("fails: {}", Value::Array(bad.clone()))
        },
        verdict: if bad.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "exact conditions D^j a(1) = r·τ(τ−1)…(τ−j+1), j ≤ d, with τ = a'(1)/a(1) (Conti & Hormann 2011)".into(),
        detail: format!("{} cases ({})", all.len(), fmt_cases(m, n)),
        witness: if bad.is_empty() { Value::Null } else { Value::Array(bad) },
    })
}

fn exact(lo: i64, c: &[(i64, i64)]) -> ExactMask {
    ExactMask {
        arity: 2,
        lo,
        coeffs: c.iter().map(|&(p, q)| frac(p, q)).collect(),
    }
}

/// `mask-product`: eq. (5) expanded equals the product of eqs. (1)–(3).
pub fn mask_product(m: &[u32], n: &[u32], mu: &MuSet) -> Result<Outcome> {
    let mut bad = Vec::new();
    let all = cases(m, n, mu)?;
    for &(mm, nn, ref x) in &all {
        let half = exact(0, &[(1, 2), (1, 2)]);
        let quad = exact(0, &[(-1, 8), (10, 8), (-1, 8)]);
        let e8 = int(8) * x;
        let mid = int(2) - int(16) * x;
        let tail = ExactMask {
            arity: 2,
            lo: 0,
            coeffs: vec![e8.clone(), mid, e8],
        };
        let eq5 = half.pow(mm + nn + 3).mul(&quad.pow(nn)).mul(&tail);
        let prod = binary_mask_exact(mm, nn, x);
        if eq5 != prod {
            bad.push(json!({"m": mm, "n": nn, "mu": x.to_string()}));
        }
    }
    Ok(Outcome {
        computed: if bad.is_empty() { "identical coefficients in every case".into() } else { "coefficients differ".into() },
        verdict: if bad.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "both forms expanded in exact rational arithmetic and compared coefficient by coefficient".into(),
        detail: format!("{} cases ({})", all.len(), fmt_cases(m, n)),
        witness: if bad.is_empty() { Value::Null } else { Value::Array(bad) },
    })
}

/// `mask-printed`: a printed bivariate mask against the construction.
// Entry (i, j) pairs the printed table with two factor lists: indices read clearest.
#[allow(clippy::needless_range_loop)]
pub fn mask_printed(m: u32, n: u32, rows: &[Vec<[String; 3]>]) -> Result<Outcome> {
    // Entries are quadratics in μ: recover them from μ = 0, 1, 2.
    let at = |x: i64| {
        let u = binary_mask_exact(m, 0, &int(x));
        let v = binary_mask_exact(0, n, &int(x));
        (u.coeffs, v.coeffs)
    };
    let (s0, s1, s2) = (at(0), at(1), at(2));
    let (nr, nc) = (s0.0.len(), s0.1.len());
    if rows.len() != nr || rows.iter().any(|r| r.len() != nc) {
        return Ok(Outcome {
            computed: format!("the construction has {nr}×{nc} entries"),
            verdict: Verdict::Contradicted,
            method: "size of the printed mask".into(),
            detail: String::new(),
            witness: Value::Null,
        });
    }
    let show = |c: &[BigRational; 3]| format!("{}μ² + {}μ + {}", c[2], c[1], c[0]);
    let mut bad = Vec::new();
    for i in 0..nr {
        for j in 0..nc {
            let y = |s: &(Vec<BigRational>, Vec<BigRational>)| &s.0[i] * &s.1[j];
            let (y0, y1, y2) = (y(&s0), y(&s1), y(&s2));
            let c2 = (&y2 - &y1 * int(2) + &y0) / int(2);
            let c1 = &y1 - &y0 - &c2;
            let got = [y0, c1, c2];
            let printed = [
                num(&rows[i][j][0])?,
                num(&rows[i][j][1])?,
                num(&rows[i][j][2])?,
            ];
            if got != printed {
                bad.push(
                    json!({"row": i, "col": j, "printed": show(&printed), "computed": show(&got)}),
                );
            }
        }
    }
    Ok(Outcome {
        computed: if bad.is_empty() {
            format!("all {} entries match", nr * nc)
        } else {
            bad.iter()
                .map(|b| format!("entry z1^{} z2^{}: {} (printed {})", b["row"], b["col"], b["computed"].as_str().unwrap_or(""), b["printed"].as_str().unwrap_or("")))
                .collect::<Vec<_>>()
                .join("; ")
        },
        verdict: if bad.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "each entry of α(z1)^m γ_μ(z1) β(z2)^n γ_μ(z2) as a quadratic in μ, recovered exactly from μ = 0, 1, 2".into(),
        detail: format!("{nr}×{nc} entries compared"),
        witness: if bad.is_empty() { Value::Null } else { Value::Array(bad) },
    })
}

/// `separable`: whether the bivariate mask is a tensor product.
pub fn separable(m: &[u32], n: &[u32], mu: &MuSet, claimed: bool) -> Result<Outcome> {
    let mut rank1 = 0;
    let all = cases(m, n, mu)?;
    for &(mm, nn, ref x) in &all {
        if scheme::bivariate_mask(mm, nn, to_f64(x))
            .rank1_factors()
            .is_some()
        {
            rank1 += 1;
        }
    }
    let sep = rank1 == all.len();
    Ok(Outcome {
        computed: if sep {
            "rank 1 in every case: q_{m,n,μ}(z1, z2) = q_{m,0,μ}(z1) · q_{0,n,μ}(z2), a tensor product".into()
        } else {
            format!("rank 1 in {rank1} of {} cases", all.len())
        },
        verdict: if sep == claimed {
            Verdict::Confirmed
        } else {
            Verdict::Contradicted
        },
        method: "rank-1 test of the engine's bivariate mask (Mask2::rank1_factors, relative 1e-12)"
            .into(),
        detail: format!("{} cases ({})", all.len(), fmt_cases(m, n)),
        witness: Value::Null,
    })
}

/// `holder-increases`: the exponent grows with n at each sampled μ.
pub fn holder_increases(m: &[u32], n: &[u32], mu: &MuSet, limits: &Limits) -> Result<Outcome> {
    let mut bad = Vec::new();
    let mut open = Vec::new();
    let mut rows = Vec::new();
    for &mm in m {
        for x in mu.sample(mm, 0)? {
            let an = n
                .iter()
                .map(|&nn| analyse(mm, nn, &x, limits))
                .collect::<Result<Vec<_>>>()?;
            rows.push(format!(
                "m = {mm}, μ = {x}: {}",
                n.iter()
                    .zip(&an)
                    .map(|(nn, a)| format!("n = {nn}: {}", holder_text(a)))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
            for w in 0..an.len().saturating_sub(1) {
                let (a, b) = (&an[w].holder, &an[w + 1].holder);
                let (al, au) = (
                    a.lower.unwrap_or(f64::NEG_INFINITY),
                    a.upper.unwrap_or(f64::INFINITY),
                );
                let (bl, bu) = (
                    b.lower.unwrap_or(f64::NEG_INFINITY),
                    b.upper.unwrap_or(f64::INFINITY),
                );
                if bu < al {
                    bad.push(format!(
                        "m = {mm}, μ = {x}: n = {} has s ≤ {bu:.6} < {al:.6} ≤ s at n = {}",
                        n[w + 1],
                        n[w]
                    ));
                } else if bl <= au {
                    open.push(format!(
                        "m = {mm}, μ = {x}: n = {} vs {} not separated",
                        n[w],
                        n[w + 1]
                    ));
                }
            }
        }
    }
    Ok(Outcome {
        computed: rows.join("; "),
        verdict: if !bad.is_empty() { Verdict::Contradicted } else if open.is_empty() { Verdict::Confirmed } else { Verdict::Unsettled },
        method: "rigorous Hölder bounds at consecutive n: an increase is proved when lower(n+1) > upper(n), a decrease when upper(n+1) < lower(n)".into(),
        detail: bad.iter().chain(&open).cloned().collect::<Vec<_>>().join("; "),
        witness: if bad.is_empty() { Value::Null } else { json!(bad) },
    })
}

/// `continuity-at-most`: P(m, n, μ) is never C^{k+1} at the sampled μ.
///
/// C^{k+1} needs `k + 2` factors (1+z) of the symbol, so an exact factor
/// count of at most `k + 1` settles a case without a search; otherwise a
/// proof of C^{k+1} contradicts the claim and a certified Hölder upper bound
/// below `k + 1` confirms it.
pub fn continuity_at_most(
    m: &[u32],
    n: &[u32],
    mu: &MuSet,
    k: &Lin,
    limits: &Limits,
) -> Result<Outcome> {
    let mut fail: Option<Value> = None;
    let mut open = Vec::new();
    let (mut by_factors, mut by_bound) = (0, 0);
    let all = cases(m, n, mu)?;
    for &(mm, nn, ref x) in &all {
        let kk = int_of(k.at(mm, nn)?, "k")?;
        let factors = facts(mm, nn, x)?.generation_degree + 1;
        if factors <= kk as i64 + 1 {
            by_factors += 1;
            continue;
        }
        let a = analyse(mm, nn, x, limits)?;
        match smooth(&[&a], kk + 1) {
            (Some(true), by, _) => {
                if fail.is_none() {
                    fail = Some(json!({"m": mm, "n": nn, "mu": x.to_string(), "k": kk + 1,
                        "proved_by": by, "factors": factors, "holder": holder_text(&a)}));
                }
            }
            (Some(false), ..) => by_bound += 1,
            (None, ..) => open.push(format!("m = {mm}, n = {nn}, μ = {x}")),
        }
    }
    let method = "C^{k+1} needs k+2 exact factors (1+z) of the symbol; past that count, the difference-scheme test or a Hölder lower bound s > k+1 proves C^{k+1} (contradiction), a certified Hölder upper bound s < k+1 disproves it".to_string();
    let detail = format!(
        "{} sampled cases ({}); {by_factors} settled by the factor count, {by_bound} by the Hölder upper bound",
        all.len(),
        fmt_cases(m, n)
    );
    Ok(match fail {
        Some(w) => Outcome {
            computed: format!(
                "C^{} at m = {}, n = {}, μ = {} ({}, {} factors (1+z), {})",
                w["k"],
                w["m"],
                w["n"],
                w["mu"].as_str().unwrap_or(""),
                w["proved_by"].as_str().unwrap_or(""),
                w["factors"],
                w["holder"].as_str().unwrap_or("")
            ),
            verdict: Verdict::Contradicted,
            method,
            detail,
            witness: w,
        },
        None if open.is_empty() => Outcome {
            computed: "never C^{k+1} at the sampled μ".into(),
            verdict: Verdict::Confirmed,
            method,
            detail,
            witness: Value::Null,
        },
        None => Outcome {
            computed: format!(
                "C^{{k+1}} neither proved nor disproved at {}",
                open.join("; ")
            ),
            verdict: Verdict::Unsettled,
            method,
            detail,
            witness: json!(open),
        },
    })
}

/// The μ (exact) at which phase `p` of q_{m,n,μ} is a unit vector, with the
/// exponent of its one nonzero coefficient. The coefficients are affine in
/// μ (q is linear in γ_μ), so they are recovered exactly from μ = 0 and 1.
pub fn interpolating_mu(m: u32, n: u32) -> Result<Vec<(BigRational, i64)>> {
    scheme::check_binary(m, n, 0.0)?;
    let (a0, a1) = (
        binary_mask_exact(m, n, &int(0)),
        binary_mask_exact(m, n, &int(1)),
    );
    let zero = int(0);
    // c_i(μ) = p_i + q_i μ.
    let coef: Vec<(i64, BigRational, BigRational)> = a0
        .coeffs
        .iter()
        .zip(&a1.coeffs)
        .enumerate()
        .map(|(i, (p, one))| (a0.lo + i as i64, p.clone(), one - p))
        .collect();
    let mut found = Vec::new();
    for phase in 0..2i64 {
        let ph: Vec<_> = coef
            .iter()
            .filter(|c| (c.0 - phase).rem_euclid(2) == 0)
            .collect();
        for (j, centre) in ph.iter().enumerate() {
            // Every other coefficient of the phase must vanish at one μ.
            let mut at: Option<BigRational> = None;
            let mut ok = true;
            for (i, c) in ph.iter().enumerate() {
                if i == j || (c.1 == zero && c.2 == zero) {
                    continue;
                }
                if c.2 == zero {
                    ok = false; // a nonzero constant
                    break;
                }
                let root = -&c.1 / &c.2;
                match &at {
                    Some(r) if *r != root => {
                        ok = false;
                        break;
                    }
                    _ => at = Some(root),
                }
            }
            if !ok {
                continue;
            }
            let Some(x) = at else { continue };
            if &centre.1 + &centre.2 * &x == int(1) {
                found.push((x, centre.0));
            }
        }
    }
    Ok(found)
}

/// `interpolating`: P(m, n, μ) is interpolating for some μ.
pub fn interpolating(m: &[u32], n: &[u32]) -> Result<Outcome> {
    let mut rows = Vec::new();
    let mut none = Vec::new();
    let mut witness = Vec::new();
    for &mm in m {
        for &nn in n {
            let f = interpolating_mu(mm, nn)?;
            if f.is_empty() {
                none.push(format!("P({mm},{nn},μ)"));
                rows.push(format!("P({mm},{nn},μ): no μ"));
            } else {
                rows.push(format!(
                    "P({mm},{nn},μ): μ = {}",
                    f.iter()
                        .map(|(x, e)| format!("{x} (a_{e} = 1, the other a_{{{e}+2j}} = 0)"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
            }
            witness.push(json!({"m": mm, "n": nn,
                "mu": f.iter().map(|(x, _)| x.to_string()).collect::<Vec<_>>(),
                "unit_exponent": f.iter().map(|(_, e)| *e).collect::<Vec<_>>()}));
        }
    }
    Ok(Outcome {
        computed: if none.is_empty() {
            format!("interpolating at: {}", rows.join("; "))
        } else {
            format!("no μ makes {} interpolating: {}", none.join(", "), rows.join("; "))
        },
        verdict: if none.is_empty() { Verdict::Confirmed } else { Verdict::Contradicted },
        method: "a scheme is interpolating iff one phase of its mask is a unit vector (a_{2j+p} = δ_{j,c}); the coefficients are affine in μ, recovered exactly from μ = 0 and 1, and every μ at which all but one coefficient of a phase vanish is found exactly".into(),
        detail: format!("{} cases ({})", m.len() * n.len(), fmt_cases(m, n)),
        witness: Value::Array(witness),
    })
}
