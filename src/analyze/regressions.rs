//! Exact input stays exact: regression inputs where the f64 fallback once
//! read extra factors (1+z) off a mask, and fresh random exact inputs, each
//! checked against the factor count worked out by hand from the scheme's
//! definition (not against this crate's polynomial division):
//! `q = α^m β^n γ_μ` with `α = (1+z)/2`, `β = α·(−1 + 10z − z²)/8` (no
//! factor at −1: −1 − 10 − 1 ≠ 0) and `γ_μ = α³·(8μ + (2 − 16μ)z + 8μz²)`,
//! whose last factor is `(1+z)²/2` at μ = 1/16 and has no root at −1
//! otherwise (it is `32μ − 2` there). So `q` has `m + n + 3` factors, two
//! more at μ = 1/16, and is symmetric of degree `m + 3n + 5`, so
//! `τ = (m + 3n + 5)/2`.

use super::symbol::{binary_mask_exact, ExactMask};
use super::{analyze_mask, table, Limits, MaskAnalysis};
use crate::scheme;
use num_bigint::BigInt;
use num_rational::BigRational;
use rand::{Rng, SeedableRng};

/// The factors (1+z) of P(m, n, μ), from the definition (module docs).
fn factors_by_hand(m: u32, n: u32, mu: &BigRational) -> usize {
    let sixteenth = BigRational::new(1.into(), 16.into());
    (m + n + 3) as usize + if *mu == sixteenth { 2 } else { 0 }
}

fn analyse(m: u32, n: u32, mu: &BigRational) -> MaskAnalysis {
    let limits = Limits {
        max_l: Some(6),
        work: Some(20_000_000),
    };
    let f = super::rational::to_f64(mu);
    let exact = binary_mask_exact(m, n, mu);
    analyze_mask(&scheme::binary_mask(m, n, f), Some(&exact), &limits)
}

/// What every analysis of an exact P(m, n, μ) must get right.
fn check(m: u32, n: u32, mu: &BigRational, what: &str) {
    let a = analyse(m, n, mu);
    let want = factors_by_hand(m, n, mu);
    let f = &a.facts;
    assert!(f.exact, "{what}: facts not exact");
    assert!(
        f.sum_rules,
        "{what}: P(m,n,μ) meets the sum rules for every μ"
    );
    assert_eq!(f.sigma_factors, want, "{what}: factors (1+z)");
    assert_eq!(f.generation_degree, want as i64 - 1, "{what}: generation");
    let tau = BigRational::new(BigInt::from(m + 3 * n + 5), 2.into());
    assert_eq!(f.tau_exact.as_ref(), Some(&tau), "{what}: τ");
    // C^k needs generation of degree k, so k ≤ N − 1, and s ≤ N.
    if let Some(k) = a.continuity.k {
        assert!(k < want, "{what}: C^{k} claimed with {want} factors");
    }
    if let Some(u) = a.holder.upper {
        assert!(
            u <= want as f64 + 1e-9,
            "{what}: s ≤ {u} with {want} factors"
        );
    }
    if let Some(l) = a.holder.lower {
        assert!(
            l <= want as f64 + 1e-9,
            "{what}: s ≥ {l} with {want} factors"
        );
    }
}

fn parse(s: &str) -> BigRational {
    crate::scheme_args::Real::parse(s)
        .and_then(|r| r.exact)
        .unwrap_or_else(|| panic!("{s} parses exactly"))
}

#[test]
fn long_decimals_near_a_special_mu_keep_their_true_factor_count() {
    // Once: 5 factors, C^3 "proved" and s = 4 "exactly" (the truth is 3).
    let mu = "0.0625000000000000000000000000000000000000000001";
    check(0, 0, &parse(mu), mu);
    let a = analyse(0, 0, &parse(mu));
    assert!(
        a.approximate,
        "past the exact-size bound: regularity approximate"
    );
    let t = table::mask_table("t", &a);
    assert!(!t.contains("proved") && !t.contains("exactly"), "{t}");
    assert!(t.contains("degree 2 (3 factors (1+z)), exact"), "{t}");
    // Once: degree 5 and C^5 (the truth is 50 and C^45).
    let mu = "0.1000000000000000000000000000000000000001";
    check(32, 16, &parse(mu), mu);
    // Once: "sum rules NO" and τ = NaN.
    check(1, 0, &parse("1e38"), "1e38");
    check(
        2,
        1,
        &parse("-123456789012345678901234567890123456789e3"),
        "−1.2e41",
    );
}

#[test]
fn exact_masks_within_the_size_bound_are_proved_exactly() {
    for (m, n, mu) in [
        (0, 0, "1/16"),
        (1, 0, "1/10"),
        (0, 1, "3/80"),
        (2, 1, "-1/20"),
    ] {
        check(m, n, &parse(mu), mu);
        let a = analyse(m, n, &parse(mu));
        assert!(!a.approximate, "P({m},{n},{mu})");
    }
}

#[test]
fn fresh_random_exact_mus_keep_their_factor_count() {
    let seed: u64 = rand::random();
    eprintln!("fresh_random_exact_mus_keep_their_factor_count: seed {seed}");
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    for case in 0..24 {
        let (m, n) = (rng.gen_range(0..=6), rng.gen_range(0..=3));
        // μ = 1/16 + p/10^d with p of up to 18 digits and d of 1 to 60:
        // exactly 1/16 a quarter of the time, often far past 127 bits.
        let sixteenth = BigRational::new(1.into(), 16.into());
        let mu = if rng.gen_bool(0.25) {
            sixteenth
        } else {
            let p: i64 = rng.gen_range(-999_999_999_999_999_999..=999_999_999_999_999_999);
            let d: u32 = rng.gen_range(1..=60);
            sixteenth + BigRational::new(p.into(), num_traits::pow(BigInt::from(10), d as usize))
        };
        check(
            m,
            n,
            &mu,
            &format!("seed {seed}, case {case}: P({m},{n},{mu})"),
        );
    }
}

#[test]
fn masks_written_exactly_in_json_are_analysed_exactly() {
    let text = r#"{"arity": 2, "masks": [
        {"lo": 0, "coeffs": ["62500000001/1000000000000", "312500000001/1000000000000",
            "312499999999/500000000000", "312499999999/500000000000",
            "312500000001/1000000000000", "62500000001/1000000000000"]},
        {"lo": -1, "coeffs": [1, "1/2", 0]},
        {"lo": 0, "coeffs": [0.25, 0.75, 0.75, 0.25]}]}"#;
    let exact = crate::custom::exact_curve_coeffs(text);
    assert_eq!(exact.len(), 3);
    let first = exact[0].clone().expect("strings are exact");
    assert_eq!(first[0], parse("62500000001/1000000000000"));
    assert_eq!(
        exact[1].as_deref(),
        Some(&[parse("1"), parse("1/2"), parse("0")][..]),
        "integers are exact"
    );
    assert_eq!(exact[2], None, "JSON doubles are taken as given");
    // μ = 1/16 + 10⁻¹² written as p/q: three factors, not five.
    let e = ExactMask {
        arity: 2,
        lo: 0,
        coeffs: first,
    };
    let mu = parse("1/16") + parse("1/1000000000000");
    assert_eq!(
        e,
        binary_mask_exact(0, 0, &mu),
        "the file is P(0,0,1/16 + 10⁻¹²)"
    );
    let a = analyze_mask(&e.to_mask(), Some(&e), &Limits::default());
    assert_eq!(a.facts.sigma_factors, 3);
    assert!(!a.approximate);
    assert!(
        a.holder.upper.is_some_and(|u| u < 3.5),
        "{:?}",
        a.holder.upper
    );
}

#[test]
fn doubles_without_a_short_rational_reading_are_approximate() {
    let m = crate::mask::Mask1::new(
        2,
        0,
        vec![
            0.062500000001,
            0.312500000001,
            0.624999999998,
            0.624999999998,
            0.312500000001,
            0.062500000001,
        ],
    )
    .expect("mask");
    let a = analyze_mask(&m, None, &Limits::default());
    assert!(a.approximate && !a.facts.exact);
    let t = table::mask_table("t", &a);
    assert!(!t.contains("proved") && !t.contains("exactly"), "{t}");
    assert!(t.contains("approximate"), "{t}");
    let j = super::report::mask_json(&a);
    assert_eq!(j["approximate"], serde_json::json!(true));
}
