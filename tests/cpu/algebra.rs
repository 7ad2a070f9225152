//! Mask algebra and scheme builders against the SPEC and the papers' formulas.

use crate::support::common;

use subdiv::mask::{Mask1, Mask2};
use subdiv::scheme::{self, Scheme};

fn families() -> Vec<(u32, u32, f64)> {
    let mut v = Vec::new();
    for m in 0..=4 {
        for n in 0..=3 {
            for &mu in &[0.0, 1.0 / 16.0, 0.1, 0.15, -0.3, 2.5] {
                v.push((m, n, mu));
            }
        }
    }
    v
}

#[test]
fn binary_family_symbol_facts() {
    let mut rng = common::rng("binary_family_symbol_facts");
    let mut cases = families();
    for _ in 0..20 {
        use rand::Rng;
        cases.push((
            rng.gen_range(0..8),
            rng.gen_range(0..5),
            rng.gen_range(-2.0..2.0),
        ));
    }
    for (m, n, mu) in cases {
        let q = scheme::binary_mask(m, n, mu);
        assert_eq!(
            q.len(),
            (m + 3 * n + 6) as usize,
            "length of q_{{{m},{n},{mu}}}"
        );
        assert_eq!(q.lo, 0);
        assert_eq!(q.arity, 2);
        let scale = q.max_abs().max(1.0);
        assert!(
            (q.eval(1.0) - 2.0).abs() < 1e-12 * scale,
            "q(1) for ({m},{n},{mu})"
        );
        assert!(
            q.eval(-1.0).abs() < 1e-12 * scale,
            "q(-1) for ({m},{n},{mu})"
        );
        for (p, s) in q.phase_sums().iter().enumerate() {
            assert!(
                (s - 1.0).abs() < 1e-12 * scale,
                "phase {p} sum {s} ({m},{n},{mu})"
            );
        }
        q.check_sum_rules().unwrap();
    }
}

#[test]
fn zero_end_coefficients_are_kept() {
    let q = scheme::binary_mask(0, 0, 0.0);
    assert_eq!(q.len(), 6);
    assert_eq!(q.coeffs[0], 0.0);
    assert_eq!(q.coeffs[5], 0.0);
    // Chaikin: z(1+z)^3/4.
    assert_eq!(&q.coeffs[1..5], &[0.25, 0.75, 0.75, 0.25]);
}

#[test]
fn quartic_bspline_at_mu_one_sixteenth() {
    let q = scheme::binary_mask(0, 0, 1.0 / 16.0);
    let want = [1.0, 5.0, 10.0, 10.0, 5.0, 1.0].map(|x| x / 16.0);
    for (a, b) in q.coeffs.iter().zip(want) {
        assert!((a - b).abs() < 1e-15);
    }
}

/// Paper 000 eq. 12, transcribed by hand, with the printed sign error of entry
/// (z1^1, z2^2) corrected as SPEC §2.2 says.
fn eq12(mu: f64) -> Vec<Vec<f64>> {
    let m2 = mu * mu;
    let r0 = [0.5 * m2, 0.5 * m2 + mu / 8.0, -m2 + 3.0 * mu / 8.0];
    let r1 = [
        m2 + mu / 8.0,
        m2 + 3.0 * mu / 8.0 + 1.0 / 32.0,
        -2.0 * m2 + mu / 2.0 + 3.0 / 32.0,
    ];
    let r2 = [
        -0.5 * m2 + mu / 2.0,
        -0.5 * m2 + 3.0 * mu / 8.0 + 1.0 / 8.0,
        m2 - 11.0 * mu / 8.0 + 3.0 / 8.0,
    ];
    let r3 = [
        -2.0 * m2 + 3.0 * mu / 4.0,
        -2.0 * m2 + mu / 4.0 + 3.0 / 16.0,
        4.0 * m2 - 3.0 * mu + 9.0 / 16.0,
    ];
    let mirror = |h: [f64; 3]| vec![h[0], h[1], h[2], h[2], h[1], h[0]];
    vec![
        mirror(r0),
        mirror(r1),
        mirror(r2),
        mirror(r3),
        mirror(r2),
        mirror(r1),
        mirror(r0),
    ]
}

#[test]
fn bivariate_mask_matches_eq12() {
    for mu in [0.1, 0.15, 1.0 / 16.0, -0.7] {
        let q = scheme::bivariate_mask(1, 0, mu);
        assert_eq!((q.rows, q.cols), (7, 6));
        assert_eq!(q.lo, [0, 0]);
        let want = eq12(mu);
        for (k1, row) in want.iter().enumerate() {
            for (k2, w) in row.iter().enumerate() {
                let got = q.coeff(k1 as i64, k2 as i64);
                assert!(
                    (got - w).abs() < 1e-14,
                    "mu={mu} entry ({k1},{k2}): {got} vs {w}"
                );
            }
        }
        let total: f64 = q.coeffs.iter().sum();
        assert!((total - 4.0).abs() < 1e-13);
        q.check_sum_rules().unwrap();
        assert!(q.rank1_factors().is_some(), "q_{{1,0,mu}} is separable");
    }
}

#[test]
fn bivariate_family_is_rank_one_with_sum_rule_factors() {
    for (m, n, mu) in families() {
        let q = scheme::bivariate_mask(m, n, mu);
        assert_eq!(q.rows, (m + 6) as usize);
        assert_eq!(q.cols, (3 * n + 6) as usize);
        q.check_sum_rules().unwrap();
        let (u, v) = q.rank1_factors().expect("rank 1");
        u.check_sum_rules().unwrap();
        v.check_sum_rules().unwrap();
        let back = Mask2::outer(&u, &v);
        let err = back
            .coeffs
            .iter()
            .zip(&q.coeffs)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-13,
            "outer(u, v) rebuilds the mask ({m},{n},{mu}): {err}"
        );
    }
}

#[test]
fn a_non_separable_mask_is_not_rank_one() {
    let u = scheme::binary_mask(1, 0, 0.1);
    let v = scheme::binary_mask(0, 1, 0.0);
    let a = Mask2::outer(&u, &u);
    let b = Mask2::outer(&v, &v);
    // (a + b)/2 on a common box: both sum-rule masks, so the mix is one too.
    let mut mix = Mask2::new(2, [0, 0], 9, 9, vec![0.0; 81]).unwrap();
    for k1 in 0..9 {
        for k2 in 0..9 {
            mix.coeffs[k1 * 9 + k2] =
                0.5 * (a.coeff(k1 as i64, k2 as i64) + b.coeff(k1 as i64, k2 as i64));
        }
    }
    mix.check_sum_rules().unwrap();
    assert!(mix.rank1_factors().is_none());
}

#[test]
fn product_power_and_phase_extraction() {
    let a = Mask1::new(2, -1, vec![0.5, 1.0, 0.5]).unwrap();
    let b = a.pow(3);
    assert_eq!(b.lo, -3);
    assert_eq!(b.coeffs, vec![0.125, 0.75, 1.875, 2.5, 1.875, 0.75, 0.125]);
    let c = a.mul(&a).mul(&a);
    assert_eq!(b, c);
    // Phase p of arity r: taps a_{p + r t}.
    let m = Mask1::new(3, -5, (0..11).map(|k| k as f64).collect()).unwrap();
    for p in 0..3 {
        let ph = m.phase(p);
        for (k, &tap) in ph.taps.iter().enumerate() {
            let l = p as i64 + 3 * (ph.t_lo + k as i64);
            assert_eq!(tap, m.coeff(l));
            assert!(l >= m.lo && l <= m.hi());
        }
        // Every coefficient of this phase is covered.
        let count = (m.lo..=m.hi())
            .filter(|l| l.rem_euclid(3) == p as i64)
            .count();
        assert_eq!(ph.taps.len(), count);
    }
}

fn periodic_step(f: &[f64], m: &Mask1) -> Vec<f64> {
    let n = f.len() as i64;
    let r = m.arity as i64;
    (0..r * n)
        .map(|i| {
            (m.lo..=m.hi())
                .filter(|l| (i - l).rem_euclid(r) == 0)
                .map(|l| m.coeff(l) * f[((i - l).div_euclid(r)).rem_euclid(n) as usize])
                .sum()
        })
        .collect()
}

#[test]
fn composition_equals_two_steps_1d() {
    let mut rng = common::rng("composition_equals_two_steps_1d");
    let schemes = [
        Scheme::binary(1, 0, 0.1).unwrap(),
        Scheme::binary(2, 1, 0.04).unwrap(),
        Scheme::ternary(6.0).unwrap(),
        Scheme::ternary(-2.0).unwrap(),
    ];
    for s in &schemes {
        let masks = s.curve_masks(3).unwrap();
        let f = common::random_vec(&mut rng, 13);
        let two = periodic_step(&periodic_step(&f, &masks[0]), &masks[1]);
        let fused = masks[0].then(&masks[1]);
        assert_eq!(fused.arity, s.arity() * s.arity());
        assert_eq!(fused, masks[1].compose(&masks[0]));
        let one = periodic_step(&f, &fused);
        assert!(common::rel_err(&one, &two) < 1e-14, "{}", s.describe());
        // Three levels, non-stationary for the ternary scheme.
        let three = periodic_step(&two, &masks[2]);
        let fused3 = fused.then(&masks[2]);
        assert!(common::rel_err(&periodic_step(&f, &fused3), &three) < 1e-14);
    }
}

#[test]
fn composition_equals_two_steps_2d() {
    let mut rng = common::rng("composition_equals_two_steps_2d");
    use subdiv::boundary::{axis_steps, Boundary};
    use subdiv::reference::step_grid;
    for s in [
        Scheme::binary(1, 0, 0.1).unwrap(),
        Scheme::ternary(0.5).unwrap(),
    ] {
        let masks = s.grid_masks(2).unwrap();
        let (rows, cols) = (5, 7);
        let f = common::random_vec(&mut rng, rows * cols);
        let st = |m: &Mask2, r: usize, c: usize| {
            let [a, b] = m.axis_masks();
            [
                axis_steps(Boundary::Periodic, r, &[a], "rows").unwrap()[0],
                axis_steps(Boundary::Periodic, c, &[b], "cols").unwrap()[0],
            ]
        };
        let r = s.arity();
        let g1 = step_grid(&f, cols, 1, &masks[0], &st(&masks[0], rows, cols));
        let g2 = step_grid(
            &g1,
            cols * r,
            1,
            &masks[1],
            &st(&masks[1], rows * r, cols * r),
        );
        let fused = masks[0].then(&masks[1]);
        let one = step_grid(&f, cols, 1, &fused, &st(&fused, rows, cols));
        assert!(common::rel_err(&one, &g2) < 1e-14, "{}", s.describe());
    }
}

fn within_printed(x: f64, printed: &str) -> bool {
    let digits = printed.split('.').nth(1).map_or(0, str::len) as i32;
    let p: f64 = printed.parse().unwrap();
    (x - p).abs() <= 0.5 * 10f64.powi(-digits) * (1.0 + 1e-9)
}

#[test]
fn ternary_parameters_match_paper_002_tables() {
    // Table 1 (β0 = 6) and Table 2 (β0 = 2.26): β_{n+1}, γ_{n+1} as printed.
    let t1 = [
        ("2.82843", "0.012438"),
        ("2.19737", "0.02723"),
        ("2.04875", "0.03420"),
        ("2.01215", "0.03630"),
    ];
    let t2 = [
        ("2.06398", "0.03337"),
        ("2.01593", "0.036072"),
        ("2.00398", "0.03679"),
        ("2.00099", "0.03698"),
    ];
    for (beta0, table) in [(6.0, t1), (2.26, t2)] {
        let p = scheme::ternary_levels(beta0, 4);
        for (k, (b, g)) in table.iter().enumerate() {
            assert!(
                within_printed(p[k].beta, b),
                "β{} at β0={beta0}: {}",
                k + 1,
                p[k].beta
            );
            assert!(
                within_printed(p[k].gamma, g),
                "γ{} at β0={beta0}: {}",
                k + 1,
                p[k].gamma
            );
        }
    }
}

#[test]
fn ternary_gamma_tends_to_one_over_27() {
    for beta0 in [-2.0, 0.0, 0.5, 2.26, 6.0, 100.0] {
        let p = scheme::ternary_levels(beta0, 40);
        assert!((p[39].gamma - 1.0 / 27.0).abs() < 1e-12, "β0={beta0}");
        assert!((p[39].beta - 2.0).abs() < 1e-12);
    }
}

#[test]
fn ternary_beta0_two_is_stationary_hids() {
    let p = scheme::ternary_levels(2.0, 3);
    let want = [-13.0, 139.0, 61.0, -7.0].map(|x| x / 180.0);
    for lv in p {
        assert!((lv.gamma - 1.0 / 27.0).abs() < 1e-15);
        for (a, b) in lv.weights.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
    }
    let m = scheme::ternary_mask(1.0 / 27.0);
    assert_eq!((m.lo, m.hi(), m.arity), (-5, 5, 3));
    m.check_sum_rules().unwrap();
}

#[test]
fn ternary_mask_layout_matches_spec() {
    let g = 0.02;
    let [a0, a1, a2, a3] = scheme::ternary_weights(g);
    let m = scheme::ternary_mask(g);
    let want = [(5, a3), (4, a0), (3, 0.0), (2, a2), (1, a1), (0, 1.0)];
    for (l, w) in want {
        assert_eq!(m.coeff(l), w);
        assert_eq!(m.coeff(-l), w);
    }
}

#[test]
fn invalid_parameters_are_typed_errors() {
    use subdiv::Error;
    assert!(matches!(
        Scheme::ternary(-1.0),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Scheme::ternary(-2.5),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(Scheme::ternary(-2.0).is_ok());
    assert!(matches!(
        Scheme::binary(1, 0, f64::NAN),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Scheme::binary(1, 0, f64::INFINITY),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Scheme::binary(scheme::MAX_M + 1, 0, 0.1),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        Scheme::binary(0, scheme::MAX_N + 1, 0.1),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(Scheme::binary(scheme::MAX_M, scheme::MAX_N, 0.1).is_ok());
}

#[test]
fn custom_masks_parse_and_check_sum_rules() {
    use std::path::Path;
    use subdiv::custom::parse_custom;
    let p = Path::new("t.json");
    let s = parse_custom(
        r#"{"arity":2,"mask":{"lo":-1,"coeffs":["1/4","3/4","3/4","1/4"]}}"#,
        p,
        false,
    )
    .unwrap();
    assert_eq!(s.arity(), 2);
    assert_eq!(
        s.curve_mask(5).unwrap().coeffs,
        vec![0.25, 0.75, 0.75, 0.25]
    );
    let bad = r#"{"arity":2,"mask":{"lo":0,"coeffs":[0.5,0.75,0.75,0.25]}}"#;
    assert!(matches!(
        parse_custom(bad, p, false),
        Err(subdiv::Error::SumRules { .. })
    ));
    assert!(parse_custom(bad, p, true).is_ok());
    let two = r#"{"arity":2,"masks":[{"lo":[0,0],"coeffs":[[0.25,0.5,0.25],[0.5,1,0.5],[0.25,0.5,0.25]]},{"lo":[0,0],"coeffs":[[0.25,0.5,0.25],[0.5,1,0.5],[0.25,0.5,0.25]]}]}"#;
    let s = parse_custom(two, p, false).unwrap();
    assert!(!s.supports_curves());
    assert_eq!(s.grid_mask(7).unwrap().rows, 3);
    for text in [
        "{",
        r#"{"arity":1,"mask":{"lo":0,"coeffs":[1]}}"#,
        r#"{"arity":2}"#,
        r#"{"arity":2,"mask":{"lo":0,"coeffs":["x"]}}"#,
    ] {
        assert!(
            matches!(
                parse_custom(text, p, false),
                Err(subdiv::Error::Parse { .. })
            ),
            "{text}"
        );
    }
}
