//! `subdiv analyze` against independently known values: B-splines, the
//! Dyn–Levin–Gregory 4-point scheme, the stationary ternary scheme (paper 002
//! §2.1), paper 002's Tables 1–2, and polynomial generation and reproduction
//! checked by refining polynomial data with the f64 reference. Shape checks
//! and the CLI driver are in `analyze_shape.rs`.

use crate::support::common;

use rand::Rng;
use subdiv::analyze::rational::{frac, int, to_f64};
use subdiv::analyze::{self, shape, symbol, Limits, MaskAnalysis};
use subdiv::mask::{Mask1, Mask2};
use subdiv::scheme::{self, CustomMasks, Scheme};
use subdiv::{Boundary, Curve};

fn binom(n: u64, k: u64) -> f64 {
    (0..k).fold(1.0, |acc, j| acc * (n - j) as f64 / (j + 1) as f64)
}

/// The degree-d B-spline mask (1+z)^{d+1}/2^d.
fn bspline(d: u32) -> Mask1 {
    let c = (0..=d as u64 + 1)
        .map(|j| binom(d as u64 + 1, j) / 2f64.powi(d as i32))
        .collect();
    Mask1::new(2, 0, c).unwrap()
}

fn dlg(w: f64) -> Mask1 {
    Mask1::new(2, -3, vec![-w, 0.0, 0.5 + w, 1.0, 0.5 + w, 0.0, -w]).unwrap()
}

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn printed(x: f64, p: &str) -> bool {
    let digits = p.split('.').nth(1).map_or(0, str::len) as i32;
    let v: f64 = p.parse().unwrap();
    (x - v).abs() <= 0.5 * 10f64.powi(-digits) * (1.0 + 1e-9)
}

// ------------------------------------------------ generation / reproduction by refinement

/// One trimmed step of `f` (SPEC §3: fine indices `hi − r + 1 ..`) with the
/// reference; returns `(fine index, value)` pairs.
fn one_step(mask: &Mask1, f: &[f64]) -> Vec<(i64, f64)> {
    let sch = Scheme::Custom(CustomMasks::Curve(vec![mask.clone()]));
    let out = subdiv::reference::refine_curve(
        &Curve::scalar(f.to_vec()).unwrap(),
        &sch,
        1,
        Boundary::Trim,
    )
    .unwrap();
    let first = mask.hi() - mask.arity as i64 + 1;
    out.data
        .iter()
        .enumerate()
        .map(|(k, &v)| (first + k as i64, v))
        .collect()
}

const N: usize = 16;
const C: f64 = 8.0;

fn monomial(e: i32) -> Vec<f64> {
    (0..N).map(|j| (j as f64 - C).powi(e)).collect()
}

/// Largest e ≤ 14 such that monomial data of every degree ≤ e refine to samples
/// of one polynomial of that degree: the (e+1)-th differences vanish next to
/// the e-th (a structural failure is of their order; rounding is ~1e-11 of it).
fn generation_by_data(mask: &Mask1) -> i64 {
    let mut deg = -1;
    for e in 0..=14 {
        let mut d: Vec<f64> = one_step(mask, &monomial(e)).iter().map(|p| p.1).collect();
        for _ in 0..e {
            d = d.windows(2).map(|w| w[1] - w[0]).collect();
        }
        let scale = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let next = d
            .windows(2)
            .map(|w| (w[1] - w[0]).abs())
            .fold(0.0, f64::max);
        if next.is_nan() || next > 1e-6 * scale {
            break;
        }
        deg = e as i64;
    }
    deg
}

/// Largest e ≤ 14 such that monomial data of every degree ≤ e refine to the
/// same polynomial sampled at `(i − τ)/r`.
fn reproduction_by_data(mask: &Mask1, tau: f64) -> i64 {
    let mut deg = -1;
    let r = mask.arity as f64;
    for e in 0..=14 {
        let g = one_step(mask, &monomial(e));
        let scale = g.iter().fold(1.0f64, |m, p| m.max(p.1.abs()));
        let worst = g
            .iter()
            .map(|&(i, v)| (v - ((i as f64 - tau) / r - C).powi(e)).abs())
            .fold(0.0, f64::max);
        if worst > 1e-9 * scale {
            break;
        }
        deg = e as i64;
    }
    deg
}

fn check_degrees_by_data(a: &MaskAnalysis, what: &str) {
    assert_eq!(
        a.facts.generation_degree,
        generation_by_data(&a.mask),
        "{what}: generation"
    );
    assert_eq!(
        a.facts.reproduction_degree,
        reproduction_by_data(&a.mask, a.facts.tau),
        "{what}: reproduction (τ = {})",
        a.facts.tau
    );
}

// ------------------------------------------------ B-splines

fn assert_bspline(a: &MaskAnalysis, d: u32, what: &str) {
    assert!(a.facts.sum_rules, "{what}");
    assert_eq!(a.facts.generation_degree, d as i64, "{what}: generation");
    assert_eq!(
        a.facts.reproduction_degree,
        d.min(1) as i64,
        "{what}: reproduction"
    );
    // C^{d−1} proved, and the test for C^d fails.
    assert_eq!(
        a.continuity.k,
        d.checked_sub(1).map(|k| k as usize),
        "{what}: {:?}",
        a.continuity
    );
    let last = a.continuity.tests.last().unwrap();
    assert_eq!(last.k, d as usize, "{what}");
    assert!(!last.proved, "{what}");
    // Hölder exponent exactly d: both bounds meet.
    let (lo, hi) = (a.holder.lower.unwrap(), a.holder.upper.unwrap());
    assert!(
        near(lo, d as f64, 1e-9) && near(hi, d as f64, 1e-9),
        "{what}: {lo} ≤ s ≤ {hi}"
    );
}

#[test]
fn bspline_masks_are_c_d_minus_1_with_holder_exactly_d() {
    for d in 0..=8 {
        let m = bspline(d);
        let a = analyze::analyze_mask(&m, None, &Limits::max_l(5));
        assert!(a.facts.exact, "B-spline masks are dyadic rationals");
        assert_bspline(&a, d, &format!("B-spline degree {d} (exact)"));
        assert_eq!(a.facts.tau_exact, Some(frac(d as i64 + 1, 2)));
        if d >= 1 {
            assert_eq!(a.continuity.l, Some(1), "(1+z)/2 contracts at once");
        }
        check_degrees_by_data(&a, &format!("B-spline {d}"));
        let f = analyze::analyze_mask_f64(&m, &Limits::max_l(5));
        assert!(!f.facts.exact);
        assert_bspline(&f, d, &format!("B-spline degree {d} (f64)"));
    }
}

#[test]
fn binary_family_contains_the_bsplines() {
    for m in 0..=6u32 {
        // q_{m,0,0} = z(1+z)^{m+3}/2^{m+2}: the B-spline of degree m+2, shifted by one.
        let q = scheme::binary_mask(m, 0, 0.0);
        let b = bspline(m + 2);
        assert_eq!(q.coeffs[0], 0.0);
        assert_eq!(*q.coeffs.last().unwrap(), 0.0);
        for (x, y) in q.coeffs[1..q.len() - 1].iter().zip(&b.coeffs) {
            assert!(near(*x, *y, 1e-15), "m={m}");
        }
        let ex = symbol::binary_mask_exact(m, 0, &int(0));
        let a = analyze::analyze_mask(&q, Some(&ex), &Limits::max_l(4));
        assert_bspline(&a, m + 2, &format!("q_({m},0,0)"));
        // At μ = 1/16 the quadratic factor is (1+z)²/2: the B-spline of degree m+4.
        let ex = symbol::binary_mask_exact(m, 0, &frac(1, 16));
        let q = scheme::binary_mask(m, 0, 1.0 / 16.0);
        for (x, y) in q.coeffs.iter().zip(&bspline(m + 4).coeffs) {
            assert!(near(*x, *y, 1e-15), "m={m}");
        }
        let a = analyze::analyze_mask(&q, Some(&ex), &Limits::max_l(4));
        assert_bspline(&a, m + 4, &format!("q_({m},0,1/16)"));
    }
    // Which members are B-splines: exactly n = 0 with μ ∈ {0, 1/16}.
    let is_bspline = |q: &Mask1| {
        let c: Vec<f64> = q.coeffs.iter().copied().skip_while(|&x| x == 0.0).collect();
        let c: Vec<f64> = c.iter().rev().copied().skip_while(|&x| x == 0.0).collect();
        let d = c.len() as u32 - 2;
        c.iter()
            .zip(&bspline(d).coeffs)
            .all(|(x, y)| near(*x, *y, 1e-14))
    };
    for m in 0..=4u32 {
        for n in 0..=3u32 {
            for mu in [0.0, 1.0 / 16.0, 0.1, -0.05] {
                let q = scheme::binary_mask(m, n, mu);
                let want = n == 0 && (mu == 0.0 || mu == 1.0 / 16.0);
                assert_eq!(is_bspline(&q), want, "P({m},{n},{mu})");
            }
        }
    }
}

// ------------------------------------------------ DLG 4-point

#[test]
fn dlg_four_point_at_one_sixteenth_is_c1_and_not_proved_c2() {
    let m = dlg(1.0 / 16.0);
    let a = analyze::analyze_mask(&m, None, &Limits::max_l(10));
    assert!(a.facts.exact);
    assert_eq!(a.facts.generation_degree, 3);
    assert_eq!(
        a.facts.reproduction_degree, 3,
        "the 4-point scheme reproduces cubics"
    );
    assert_eq!(a.facts.tau, 0.0);
    assert_eq!(a.continuity.k, Some(1), "{:?}", a.continuity);
    let c2 = &a.continuity.tests[2];
    assert!(!c2.proved && c2.k == 2);
    // Its critical Hölder exponent is 2 (C^1, derivative Hölder of every order < 1).
    let (lo, hi) = (a.holder.lower.unwrap(), a.holder.upper.unwrap());
    assert!(
        lo <= 2.0 + 1e-12 && hi >= 2.0 - 1e-8 && lo > 1.9 && hi < 2.0 + 1e-8,
        "{lo} ≤ s ≤ {hi}"
    );
    check_degrees_by_data(&a, "DLG 1/16");
    // w = 0 is linear interpolation: C^0, Hölder 1.
    let a = analyze::analyze_mask(&dlg(0.0), None, &Limits::max_l(6));
    assert_eq!(a.continuity.k, Some(0));
    assert!(near(a.holder.lower.unwrap(), 1.0, 1e-12) && near(a.holder.upper.unwrap(), 1.0, 1e-12));
}

// ------------------------------------------------ ternary

#[test]
fn stationary_ternary_limit_has_holder_exponent_2_0959() {
    // Zheng et al.'s R(μ) = 2 − log_3(9μ) for 1/11 ≤ μ < 1/9, at μ = 1/10 (paper 002 §2.1).
    let r = 2.0 - (9.0f64 / 10.0).ln() / 3f64.ln();
    let t = analyze::analyze_ternary(2.0, 1, &Limits::max_l(8)).unwrap();
    let a = &t.limit;
    assert!(a.facts.exact);
    assert_eq!(a.facts.generation_degree, 2);
    assert_eq!(a.facts.reproduction_degree, 2);
    assert_eq!(
        a.continuity.k,
        Some(2),
        "paper 002: C^2; {:?}",
        a.continuity
    );
    let (lo, hi) = (a.holder.lower.unwrap(), a.holder.upper.unwrap());
    assert!(lo <= hi + 1e-12, "{lo} ≤ {hi}");
    assert!(near(hi, r, 1e-9), "upper {hi} vs {r}");
    assert!(lo > r - 1e-3, "lower {lo} vs {r}");
    assert_eq!(format!("{hi:.4}"), "2.0959");
    check_degrees_by_data(a, "ternary limit");
    // β0 = 2 is stationary: its level mask is the limit mask.
    let lv = &t.levels[0].2;
    assert_eq!(lv.facts.generation_degree, 2);
    assert!(near(lv.holder.upper.unwrap(), r, 1e-9));
}

#[test]
fn ternary_level_masks_generate_what_the_data_say() {
    let t = analyze::analyze_ternary(6.0, 3, &Limits::max_l(2)).unwrap();
    for (k, (_, g, a)) in t.levels.iter().enumerate() {
        assert!(a.facts.sum_rules);
        assert!(a.facts.reproduction_degree >= 1);
        check_degrees_by_data(a, &format!("ternary level {k}, γ = {g}"));
    }
}

#[test]
fn lambda_and_nu_match_paper_002_tables() {
    let t1 = [
        ("2.82843", "0.012438", "19.76015"),
        ("2.19737", "0.02723", "11.75066"),
        ("2.04875", "0.03420", "9.66399"),
        ("2.01215", "0.03630", "8.94069"),
    ];
    let s = shape::ternary_shape(6.0, 4).unwrap();
    for (lv, (b, g, l)) in s.levels.iter().zip(t1) {
        assert!(
            printed(lv.beta, b) && printed(lv.gamma, g),
            "β0 = 6, n = {}",
            lv.n
        );
        assert!(printed(lv.lambda, l), "λ_{} = {} vs {l}", lv.n, lv.lambda);
    }
    let t2 = [
        ("2.06398", "0.03337", "2.35647"),
        ("2.01593", "0.036072", "1.67743"),
        ("2.00398", "0.03679", "1.45642"),
        ("2.00099", "0.03698", "1.38477"),
    ];
    let s = shape::ternary_shape(2.26, 4).unwrap();
    for (lv, (b, g, v)) in s.levels.iter().zip(t2) {
        assert!(
            printed(lv.beta, b) && printed(lv.gamma, g),
            "β0 = 2.26, n = {}",
            lv.n
        );
        assert!(
            printed(lv.nu.unwrap(), v),
            "ν_{} = {:?} vs {v}",
            lv.n,
            lv.nu
        );
        assert!(lv.convexity_gamma_ok);
    }
    // Limits (SPEC §4), computed exactly at γ = 1/27.
    assert_eq!(s.lambda_limit, frac(61, 7));
    assert_eq!(s.nu_limit, frac(19, 14));
    let far = shape::ternary_shape(6.0, 40).unwrap();
    assert!(near(far.levels[39].lambda, 61.0 / 7.0, 1e-9));
    assert!(near(far.levels[39].nu.unwrap(), 19.0 / 14.0, 1e-9));
    // The β0 ranges the paper states follow from γ_1 = 1/90 and γ_1 = 3/90.
    assert!(
        printed(s.positivity_range.1, "6.62149"),
        "{:?}",
        s.positivity_range
    );
    assert!(
        printed(s.convexity_range.1, "2.26297"),
        "{:?}",
        s.convexity_range
    );
    assert!(s.in_convexity_range() && s.in_positivity_range());
    assert!(!far.in_convexity_range() && far.in_positivity_range());
}

// ------------------------------------------------ P(m, n, μ)

#[test]
fn generation_and_reproduction_of_the_binary_family() {
    for m in 0..=3u32 {
        for n in 0..=2u32 {
            let special = frac(-(3 + m as i64), 32);
            for mu in [
                int(0),
                frac(1, 10),
                frac(-1, 20),
                frac(1, 16),
                frac(3, 10),
                special.clone(),
            ] {
                let what = format!("P({m},{n},{mu})");
                let ex = symbol::binary_mask_exact(m, n, &mu);
                let a = analyze::analyze_mask(
                    &scheme::binary_mask(m, n, to_f64(&mu)),
                    Some(&ex),
                    &Limits::max_l(1),
                );
                assert!(a.facts.exact && a.facts.sum_rules, "{what}");
                // Paper 000 Theorem 2.3: Π_{m+n+2}, and Π_{m+n+4} at μ = 1/16.
                let extra = if mu == frac(1, 16) { 2 } else { 0 };
                assert_eq!(
                    a.facts.generation_degree,
                    (m + n + 2 + extra) as i64,
                    "{what}"
                );
                // Theorem 2.4: linears with τ = (5+m+3n)/2; cubics at μ = −(3+m)/32.
                assert_eq!(
                    a.facts.tau_exact,
                    Some(frac(5 + m as i64 + 3 * n as i64, 2)),
                    "{what}"
                );
                assert!(a.facts.reproduction_degree >= 1, "{what}");
                if mu == special {
                    // Paper 000 says Π_3 for all m, n; but reproduction never exceeds
                    // generation, which is m+n+2 = 2 for m = n = 0 (where Π_2 is reproduced).
                    let want = if m + n == 0 { 2 } else { 3 };
                    assert_eq!(a.facts.reproduction_degree, want, "{what}");
                }
                check_degrees_by_data(&a, &what);
            }
        }
    }
}

#[test]
fn exact_and_f64_paths_agree() {
    let mut rng = common::rng("exact_and_f64_paths_agree");
    for _ in 0..12 {
        let (m, n) = (rng.gen_range(0..3), rng.gen_range(0..3));
        let mu = frac(rng.gen_range(-8..24), 128);
        let mask = scheme::binary_mask(m, n, to_f64(&mu));
        let ex = symbol::binary_mask_exact(m, n, &mu);
        let e = analyze::analyze_mask(&mask, Some(&ex), &Limits::max_l(5));
        let f = analyze::analyze_mask_f64(&mask, &Limits::max_l(5));
        let what = format!("P({m},{n},{mu})");
        assert_eq!(
            e.facts.generation_degree, f.facts.generation_degree,
            "{what}"
        );
        assert_eq!(
            e.facts.reproduction_degree, f.facts.reproduction_degree,
            "{what}"
        );
        assert!(near(e.facts.tau, f.facts.tau, 1e-12), "{what}");
        assert_eq!(e.continuity.k, f.continuity.k, "{what}");
        assert!(
            near(e.holder.lower.unwrap(), f.holder.lower.unwrap(), 1e-9),
            "{what}"
        );
        assert!(
            near(e.holder.upper.unwrap(), f.holder.upper.unwrap(), 1e-9),
            "{what}"
        );
    }
}

// ------------------------------------------------ properties

/// A random sum-rule mask `σ^k c` of arity 2 or 3, scaled so `a(1) = r`.
fn random_mask(rng: &mut rand::rngs::StdRng) -> Mask1 {
    let r = rng.gen_range(2..=3usize);
    let k = rng.gen_range(1..=4u32);
    let len = rng.gen_range(1..=4);
    let mut c: Vec<f64> = (0..len).map(|_| rng.gen_range(-0.5..1.5)).collect();
    let s: f64 = c.iter().sum();
    if s.abs() < 0.2 {
        c[0] += 1.0;
    }
    let s: f64 = c.iter().sum();
    let target = (r as f64).powi(1 - k as i32);
    let c = Mask1::new(
        r,
        rng.gen_range(-3..3),
        c.iter().map(|x| x * target / s).collect(),
    )
    .unwrap();
    let sigma = Mask1::new(r, 0, vec![1.0; r]).unwrap();
    c.mul(&sigma.pow(k))
}

#[test]
fn holder_upper_bound_never_below_lower_and_bounds_tighten() {
    let mut rng = common::rng("holder_upper_bound_never_below_lower_and_bounds_tighten");
    for t in 0..40 {
        let m = random_mask(&mut rng);
        assert!(m.check_sum_rules().is_ok());
        let a = analyze::analyze_mask(&m, None, &Limits::max_l(6));
        let h = &a.holder;
        let what = format!("case {t}: {m:?}");
        let (lo, hi) = (h.lower.unwrap(), h.upper.unwrap());
        assert!(hi >= lo - 1e-9, "{what}: upper {hi} < lower {lo}");
        for w in h.history.windows(2) {
            if let (Some(a), Some(b)) = (w[0].lower, w[1].lower) {
                assert!(b >= a, "{what}: lower bound loosened");
            }
            if let (Some(a), Some(b)) = (w[0].upper, w[1].upper) {
                assert!(b <= a, "{what}: upper bound loosened");
            }
        }
        for s in &h.history {
            if let (Some(l), Some(u)) = (s.lower, s.upper) {
                assert!(u >= l - 1e-9, "{what}: at L = {}", s.l);
            }
        }
        let short = analyze::analyze_mask(&m, None, &Limits::max_l(2));
        assert!(
            lo >= short.holder.lower.unwrap() && hi <= short.holder.upper.unwrap(),
            "{what}"
        );
        // C^k proved implies the Hölder exponent is at least k.
        if let Some(k) = a.continuity.k {
            assert!(hi >= k as f64 - 1e-9, "{what}: C^{k} but upper {hi}");
        }
    }
}

#[test]
fn masks_without_sum_rules_are_flagged() {
    let m = Mask1::new(2, 0, vec![0.45, 0.45]).unwrap();
    let a = analyze::analyze_mask(&m, None, &Limits::max_l(3));
    assert!(!a.facts.sum_rules);
    assert_eq!(a.facts.generation_degree, -1);
    assert_eq!(a.facts.reproduction_degree, -1);
    assert_eq!(a.continuity.k, None);
    assert_eq!(a.holder.lower, None);
}

// ------------------------------------------------ 2D

#[test]
fn bivariate_masks_sum_rules_separability_and_factors() {
    let mu = frac(1, 10);
    let q = scheme::bivariate_mask(1, 0, 0.1);
    let a = analyze::analyze_mask2(&q, None, &Limits::max_l(3));
    assert!(a.sum_rules && a.separable);
    let f = a.factors.as_ref().unwrap();
    let (u, v) = scheme::bivariate_factors(1, 0, 0.1);
    for (got, want) in [(&f[0], u), (&f[1], v)] {
        assert!(got
            .mask
            .coeffs
            .iter()
            .zip(&want.coeffs)
            .all(|(x, y)| near(*x, *y, 1e-12)));
    }
    let direct = analyze::analyze_mask(
        &scheme::binary_mask(1, 0, 0.1),
        Some(&symbol::binary_mask_exact(1, 0, &mu)),
        &Limits::max_l(3),
    );
    assert_eq!(f[0].facts.generation_degree, direct.facts.generation_degree);
    assert_eq!(f[0].continuity.k, direct.continuity.k);
    // A sum of two outer products is not rank 1.
    let h = Mask1::new(2, 0, vec![0.5, 1.0, 0.5]).unwrap();
    let b = bspline(2);
    let (x, y) = (Mask2::outer(&h, &b), Mask2::outer(&b, &h));
    let mixed = Mask2::new(2, [0, 0], 4, 4, {
        let mut c = vec![0.0; 16];
        for i in 0..3 {
            for j in 0..4 {
                c[i * 4 + j] += 0.5 * x.coeffs[i * 4 + j];
                c[j * 4 + i] += 0.5 * y.coeffs[j * 3 + i];
            }
        }
        c
    })
    .unwrap();
    let a = analyze::analyze_mask2(&mixed, None, &Limits::max_l(2));
    assert!(a.sum_rules && !a.separable && a.factors.is_none());
    let bad = Mask2::outer(&h, &Mask1::new(2, 0, vec![0.5, 0.4]).unwrap());
    assert!(!analyze::analyze_mask2(&bad, None, &Limits::max_l(2)).sum_rules);
}
