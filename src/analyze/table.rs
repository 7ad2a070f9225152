//! Readable tables of the analyses (the default output of `subdiv analyze`).
//!
//! Every number is printed with the method and the L that produced it; the
//! same data in machine form is in [`super::report`].

use super::analysis::{Mask2Analysis, MaskAnalysis};
use super::holder::HolderBounds;
use super::report::tensor_summary;
use super::shape::{Check, DataShape, Guarantee, LevelCheck, TernaryShape};
use super::smoothness::Continuity;
use super::sweep::Sweep;
use crate::rational::to_f64;
use std::fmt::Write;

fn opt(x: Option<f64>, prec: usize) -> String {
    match x {
        Some(v) if v.is_finite() => format!("{:.prec$}", v + 0.0),
        Some(v) if v > 0.0 => "+inf".into(),
        Some(_) => "-inf".into(),
        None => "-".into(),
    }
}

/// A bound, as its exact rational when it is one.
fn bound(x: Option<f64>, exact: Option<&super::rigor::Q>, prec: usize) -> String {
    match exact {
        Some(e) if e.is_integer() => e.to_string(),
        Some(e) => format!("{e} = {}", opt(x, prec)),
        None => opt(x, prec),
    }
}

/// A readable multi-line description of one univariate mask's analysis.
pub fn mask_table(title: &str, a: &MaskAnalysis) -> String {
    let f = &a.facts;
    let r = f.arity;
    let sigma = if r == 2 {
        "(1+z)".to_string()
    } else {
        format!("(1+z+…+z^{})", r - 1)
    };
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    let mut shown: Vec<String> = match &a.exact_mask {
        Some(e) => e.coeffs.iter().map(|c| c.to_string()).collect(),
        None => a.mask.coeffs.iter().map(|c| format!("{c}")).collect(),
    };
    if shown.len() > 12 {
        let more = shown.len() - 12;
        shown.truncate(12);
        shown.push(format!("… {more} more (all in --json)"));
    }
    let coeffs = shown.join(", ");
    let _ = writeln!(
        s,
        "  mask          arity {r}, exponents {}..={}, {} ({})",
        a.mask.lo,
        a.mask.hi(),
        if a.exact_mask.is_some() {
            "exact rationals"
        } else {
            "f64"
        },
        coeffs
    );
    let sums = f
        .phase_sums
        .iter()
        .map(|x| format!("{x}"))
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(
        s,
        "  sum rules     {} (phase sums {sums})",
        if f.sum_rules { "yes" } else { "NO" }
    );
    let _ = writeln!(
        s,
        "  generation    degree {} ({} factor{} {sigma}){}",
        f.generation_degree,
        f.sigma_factors,
        if f.sigma_factors == 1 { "" } else { "s" },
        if f.exact {
            ", exact"
        } else {
            ", f64 within 1e-9, approximate"
        }
    );
    let tau = f
        .tau_exact
        .as_ref()
        .map_or(format!("{}", f.tau), |t| t.to_string());
    let _ = writeln!(
        s,
        "  reproduction  degree {}, τ = {tau}",
        f.reproduction_degree
    );
    s.push_str(&continuity_table(&a.continuity, a.approximate));
    s.push_str(&holder_table(&a.holder, r, a.approximate));
    s
}

/// `approximate`: the tests ran on f64 data ([`super::MaskAnalysis::approximate`]),
/// so nothing is called proved.
fn continuity_table(c: &Continuity, approximate: bool) -> String {
    let mut s = String::new();
    let head = match (c.k, c.l, c.proved_by) {
        (Some(k), l, _) if approximate => format!(
            "C^{k} approximately{}   [difference-scheme test and Hölder bound on f64 data: not a proof]",
            l.map_or(String::new(), |l| format!(" (L = {l})"))
        ),
        (None, ..) if approximate => {
            "C^0 not shown   [difference-scheme test, Hölder lower bound, on f64 data]".to_string()
        }
        (Some(k), Some(l), _) => format!("C^{k} proved (L = {l})   [difference-scheme test]"),
        (Some(k), None, _) => format!(
            "C^{k} proved   [Hölder lower bound s > {k}; the difference-scheme test proved {}]",
            c.difference_k
                .map_or("nothing".to_string(), |d| format!("C^{d}"))
        ),
        _ => "C^0 not proved   [difference-scheme test, Hölder lower bound]".to_string(),
    };
    let _ = writeln!(s, "  continuity    {head}");
    for t in &c.tests {
        let how = match (t.exact, approximate) {
            (true, _) => "exact",
            (false, false) => "f64 bound",
            (false, true) => "f64 data, approximate",
        };
        if t.proved && approximate {
            let _ = writeln!(
                s,
                "                C^{}: ‖S_d{}^L‖∞ ≈ {:.6} < 1 at L = {} ({how})",
                t.k,
                t.k,
                t.norm,
                t.l.unwrap_or(0)
            );
        } else if t.proved {
            let _ = writeln!(
                s,
                "                C^{}: ‖S_d{}^L‖∞ = {:.6} < 1 at L = {} ({how})",
                t.k,
                t.k,
                t.norm,
                t.l.unwrap_or(0)
            );
        } else {
            let why = t.hopeless.map_or(String::new(), |rho| {
                format!("; a transition matrix has ρ = {rho:.6} ≥ 1, so no L can prove it")
            });
            let _ = writeln!(
                s,
                "                C^{}: not {}, smallest norm {:.6} at L = {} ({how}), tried L ≤ {}{why}",
                t.k,
                if approximate { "shown" } else { "proved" },
                t.norm,
                t.norm_l,
                t.l_max
            );
        }
    }
    s
}

/// `approximate`: the bounds were computed on f64 data
/// ([`super::MaskAnalysis::approximate`]), so no value is called exact.
fn holder_table(h: &HolderBounds, r: usize, approximate: bool) -> String {
    let mut s = String::new();
    if approximate {
        let _ = writeln!(
            s,
            "  Hölder        {} ≲ s ≲ {}   [approximate: computed on f64 data]",
            bound(h.lower, None, 6),
            bound(h.upper, None, 6)
        );
        return s;
    }
    match (&h.exact, h.closed_form) {
        (Some(e), Some(form)) => {
            let _ = writeln!(s, "  Hölder        s = {e} exactly   [{form}]");
            return s;
        }
        (Some(e), None) => {
            let _ = writeln!(
                s,
                "  Hölder        s = {e} exactly (both bounds below are {e})"
            );
        }
        _ => {
            let _ = writeln!(
                s,
                "  Hölder        {} ≤ s ≤ {}",
                bound(h.lower, h.lower_rational.as_ref(), 6),
                bound(h.upper, h.upper_rational.as_ref(), 6)
            );
        }
    }
    if let Some((v, c)) = h.lower_polygon {
        let _ = writeln!(
            s,
            "                lower: −log_{r} c for c = {c:.9}: every T_i/c keeps a polygon of {v} vertices (exact rational arithmetic), so the joint spectral radius is ≤ c; rounded down"
        );
    }
    if let Some(l) = h.lower_l {
        let _ = writeln!(
            s,
            "                lower: −log_{r} ‖S_b^L‖∞^(1/L) at L = {l} ({}; norms computed to L = {}; rounded down)",
            if h.lower_norm_exact { "exact norm" } else { "f64 norm bound" },
            h.lower_l_max
        );
    }
    if h.matrix_order > super::holder::MAX_MATRIX_ORDER {
        let _ = writeln!(
            s,
            "                upper: not computed (transition matrices {0}×{0} exceed {1}×{1})",
            h.matrix_order,
            super::holder::MAX_MATRIX_ORDER
        );
    }
    if let Some(l) = h.upper_l {
        let w = h
            .upper_word
            .iter()
            .map(|e| e.to_string())
            .collect::<String>();
        let _ = writeln!(
            s,
            "                upper: −log_{r} ρ(T_w)^(1/L) for w = {w} (L = {l}; all products searched to L = {}, matrices {}×{}; ρ certified exactly, rounded up)",
            h.upper_l_max, h.matrix_order, h.matrix_order
        );
    }
    s
}

/// A readable description of a bivariate mask's analysis.
pub fn mask2_table(title: &str, a: &Mask2Analysis) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{title}");
    let _ = writeln!(
        s,
        "  mask          arity {}, {}×{} from exponents ({}, {})",
        a.mask.arity, a.mask.rows, a.mask.cols, a.mask.lo[0], a.mask.lo[1]
    );
    let _ = writeln!(
        s,
        "  sum rules     {} (phase-pair sums within 1e-9 of 1)",
        if a.sum_rules { "yes" } else { "NO" }
    );
    let _ = writeln!(
        s,
        "  separable     {}",
        if a.separable { "yes (rank 1)" } else { "no" }
    );
    match &a.factors {
        Some(fs) => {
            let t = tensor_summary(&fs[0], &fs[1]);
            let _ = writeln!(
                s,
                "  tensor        generation {}, reproduction {}, C^{} (L = {}), Hölder {} ≤ s ≤ {} (L ≤ {})",
                t.generation,
                t.reproduction,
                t.k.map_or("-".into(), |k| k.to_string()),
                t.k_l.map_or("-".into(), |l| l.to_string()),
                opt(t.lower, 6),
                opt(t.upper, 6),
                t.l
            );
            s.push_str(&mask_table("factor along axis 0 (z1)", &fs[0]));
            s.push_str(&mask_table("factor along axis 1 (z2)", &fs[1]));
        }
        None => {
            let _ = writeln!(
                s,
                "  (smoothness of non-separable 2D masks is not analysed)"
            );
        }
    }
    s
}

/// The ternary parameter table.
pub fn ternary_table(sh: &TernaryShape) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "ternary 4-point non-stationary scheme, β0 = {}",
        sh.beta0
    );
    let _ = writeln!(
        s,
        "  n  β_(n+1)     γ_(n+1)      λ_n          ν_n          γ∈(1/90,1/27]  γ∈[3/90,1/27]"
    );
    for lv in &sh.levels {
        let _ = writeln!(
            s,
            "  {:<2} {:<11.6} {:<12.7} {:<12} {:<12} {:<14} {}",
            lv.n,
            lv.beta,
            lv.gamma,
            if lv.positivity_gamma_ok {
                format!("{:.6}", lv.lambda)
            } else {
                "n/a (γ out)".into()
            },
            if lv.convexity_gamma_ok {
                opt(lv.nu, 6)
            } else {
                "n/a (γ out)".into()
            },
            lv.positivity_gamma_ok,
            lv.convexity_gamma_ok
        );
    }
    if sh
        .levels
        .iter()
        .any(|l| !l.positivity_gamma_ok || !l.convexity_gamma_ok)
    {
        let _ = writeln!(
            s,
            "  n/a: γ lies outside the range where paper 002 derives λ_n (γ ∈ (1/90, 1/27]) or ν_n (γ ∈ [3/90, 1/27]); the formulas' values there bound nothing"
        );
    }
    let _ = writeln!(
        s,
        "  limits: λ → {} = {:.6}, ν → {} = {:.6} (exact, at γ = 1/27); monotonicity bound 9/2 at every level",
        sh.lambda_limit,
        to_f64(&sh.lambda_limit),
        sh.nu_limit,
        to_f64(&sh.nu_limit)
    );
    let _ = writeln!(
        s,
        "  β0 ranges of paper 002: positivity/monotonicity [2, {:.5}) — β0 {}; convexity [2, {:.5}] — β0 {}",
        sh.positivity_range.1,
        if sh.in_positivity_range() { "inside" } else { "OUTSIDE" },
        sh.convexity_range.1,
        if sh.in_convexity_range() { "inside" } else { "OUTSIDE" }
    );
    s
}

/// The data, guarantees and empirical tables.
pub fn shape_table(d: &DataShape, g: Option<&[Guarantee]>, e: &[LevelCheck]) -> String {
    let mut s = String::new();
    let dir = |x: i8, w: i8, pos: &str, neg: &str| match (x, w) {
        (1, _) => format!("strictly {pos}"),
        (-1, _) => format!("strictly {neg}"),
        (_, 1) => format!("weakly {pos}"),
        (_, -1) => format!("weakly {neg}"),
        _ => "no".to_string(),
    };
    let _ = writeln!(
        s,
        "data: {} values; positive {} (P = {}); monotone {} (Q = {}); convex {} (R = {})",
        d.len,
        if d.positive { "yes" } else { "no" },
        opt(d.p, 5),
        dir(d.monotone, d.weakly_monotone, "increasing", "decreasing"),
        opt(d.q, 5),
        dir(d.convex, d.weakly_convex, "convex", "concave"),
        opt(d.r, 5)
    );
    if let Some(g) = g {
        let _ = writeln!(
            s,
            "sufficient conditions of paper 002 (step n uses λ_n / ν_n; levels count refinements):"
        );
        for x in g {
            if !x.applies {
                let _ = writeln!(s, "  {:<13} data do not have it", x.property);
                continue;
            }
            let held = match x.condition_levels {
                0 => "condition fails at the first level".to_string(),
                1 => "condition holds for level 1".to_string(),
                k => format!("condition holds for levels 1..={k}"),
            };
            let _ = writeln!(
                s,
                "  {:<13} value {}: {held}; guaranteed for {} level(s){}; limit condition {}, limit {}",
                x.property,
                opt(x.value, 5),
                x.guaranteed_levels,
                if x.in_paper_range { "" } else { " (β0 outside the paper's range: not established)" },
                x.limit_condition,
                if x.limit_guaranteed { "guaranteed" } else { "not guaranteed" }
            );
        }
    }
    let _ = writeln!(
        s,
        "empirical check after refining (trim boundary, f64 reference):"
    );
    let _ = writeln!(s, "  level points  positivity            monotonicity          convexity             x increasing");
    let c = |c: &Option<Check>| match c {
        None => "-".to_string(),
        Some(c) if c.held => if c.strict { "held" } else { "held (≥ 0)" }.to_string(),
        Some(c) => format!("FAILS at {} ({:.3e})", c.worst_index, c.worst_value),
    };
    for l in e {
        let _ = writeln!(
            s,
            "  {:<5} {:<7} {:<21} {:<21} {:<21} {}",
            l.level,
            l.points,
            c(&l.positivity),
            c(&l.monotonicity),
            c(&l.convexity),
            c(&l.x_increasing)
        );
    }
    s
}

/// The sweep table.
pub fn sweep_table(sw: &Sweep) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "μ sweep of binary P({}, {}, μ), μ = {}:{}:{} ({} points)",
        sw.m,
        sw.n,
        sw.range.0,
        sw.range.1,
        sw.range.2,
        sw.points.len()
    );
    let _ = writeln!(
        s,
        "  μ             gen rep  C^k (L)   Hölder lower (L)     upper (L)"
    );
    for p in &sw.points {
        let a = &p.analysis;
        let mu = p.mu_exact.to_string();
        let ck = match (a.continuity.k, a.continuity.l) {
            (Some(k), Some(l)) => format!("C^{k} ({l})"),
            _ => "-".into(),
        };
        let _ = writeln!(
            s,
            "  {:<13} {:<3} {:<4} {:<9} {:<9} ({:<2})         {:<9} ({})",
            mu,
            a.facts.generation_degree,
            a.facts.reproduction_degree,
            ck,
            opt(a.holder.lower, 5),
            match (a.holder.lower_l, a.holder.lower_polygon) {
                (Some(l), _) => l.to_string(),
                (None, Some(_)) => "P".into(),
                (None, None) => "-".into(),
            },
            opt(a.holder.upper, 5),
            a.holder.upper_l.map_or("-".into(), |l| l.to_string())
        );
    }
    let iv = |v: &[(f64, f64)]| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.iter()
                .map(|(a, b)| format!("[{a}, {b}]"))
                .collect::<Vec<_>>()
                .join(" ∪ ")
        }
    };
    let _ = writeln!(s, "intervals of grid points:");
    for k in &sw.by_k {
        let _ = writeln!(
            s,
            "  C^{}: proved on {}; Hölder lower > {} on {}; Hölder upper < {} on {}",
            k.k,
            iv(&k.proved),
            k.k,
            iv(&k.holder_above),
            k.k,
            iv(&k.holder_below)
        );
    }
    s
}
