//! `subdiv analyze`: the empirical shape check against the f64 reference, the
//! sufficient conditions of paper 002 on data that meet them, and the CLI
//! driver (JSON keys, inputs, sweeps, custom masks, typed errors).

use crate::support::common;

use rand::Rng;
use serde_json::json;
use subdiv::analyze::{self, shape};
use subdiv::scheme::Scheme;
use subdiv::{Boundary, Curve};

fn near(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// ------------------------------------------------ shape

#[test]
fn empirical_check_reports_what_the_reference_produces() {
    let mut rng = common::rng("empirical_check_reports_what_the_reference_produces");
    for _ in 0..20 {
        let n = rng.gen_range(8..20);
        let f: Vec<f64> = (0..n)
            .map(|_| rng.gen_range(0.01..1.0f64).powi(3))
            .collect();
        let sch = Scheme::ternary(rng.gen_range(2.0..7.0)).unwrap();
        let c = Curve::scalar(f.clone()).unwrap();
        let e = shape::empirical(&c, &sch, 2).unwrap();
        let levels = subdiv::reference::refine_curve_levels(&c, &sch, 2, Boundary::Trim).unwrap();
        for (lv, data) in e[1..].iter().zip(&levels) {
            let p = lv.positivity.unwrap();
            let (imin, vmin) = data
                .data
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .unwrap();
            assert_eq!(p.held, *vmin > 0.0);
            assert_eq!((p.worst_index, p.worst_value), (imin, *vmin));
            assert_eq!(lv.points, data.data.len());
        }
    }
}

#[test]
fn weakly_monotone_data_are_checked_weakly() {
    // Paper 000 Table 3 (SPEC §5): y has flat steps, so only D ≥ 0 can be asked for.
    let x = [
        0.1, 4.0, 6.5, 10.0, 15.0, 25.0, 40.0, 50.0, 62.0, 65.0, 66.0,
    ];
    let y = [1.0, 1.0, 2.0, 3.5, 5.5, 5.5, 10.0, 10.0, 12.5, 18.0, 20.0];
    let d = shape::data_shape(&y);
    assert_eq!((d.monotone, d.weakly_monotone, d.q), (0, 1, None));
    let xy: Vec<f64> = x.iter().zip(&y).flat_map(|(a, b)| [*a, *b]).collect();
    let c = Curve::new(2, xy).unwrap();
    for mu in [0.1, 0.6] {
        let sch = Scheme::binary(1, 0, mu).unwrap();
        let e = shape::empirical(&c, &sch, 3).unwrap();
        let levels = subdiv::reference::refine_curve_levels(&c, &sch, 3, Boundary::Trim).unwrap();
        for (lv, data) in e[1..].iter().zip(&levels) {
            let m = lv.monotonicity.unwrap();
            let ys: Vec<f64> = data.data.iter().skip(1).step_by(2).copied().collect();
            let dmin = ys
                .windows(2)
                .map(|w| w[1] - w[0])
                .fold(f64::INFINITY, f64::min);
            assert!(!m.strict);
            assert_eq!(m.held, dmin >= 0.0, "μ = {mu}, level {}", lv.level);
            assert_eq!(m.worst_value, dmin);
        }
    }
}

#[test]
fn positivity_fails_where_a_spike_overshoots() {
    // A big jump next to small values: the negative outer weights push an
    // inserted point below zero (P = 1000, far above every λ_n).
    let f = vec![1.0, 1.0, 1.0, 1e-3, 1e-3, 1e-3, 1e-3, 1.0, 1.0, 1.0];
    let c = Curve::scalar(f.clone()).unwrap();
    let e = shape::empirical(&c, &Scheme::ternary(6.0).unwrap(), 1).unwrap();
    let p = e[1].positivity.unwrap();
    assert!(!p.held && p.worst_value < 0.0, "{p:?}");
    let d = shape::data_shape(&f);
    assert!(d.positive && near(d.p.unwrap(), 1000.0, 1e-9));
    let g = shape::guarantees(&shape::ternary_shape(6.0, 4).unwrap(), &d);
    assert_eq!(g[0].guaranteed_levels, 0);
}

#[test]
fn data_meeting_the_sufficient_conditions_keep_their_shape() {
    // Lemmas 3.2, 4.2, 5.2 of paper 002, checked on random data that satisfy them.
    let mut rng = common::rng("data_meeting_the_sufficient_conditions_keep_their_shape");
    let levels = 3;
    for _ in 0..30 {
        let beta0 = rng.gen_range(2.0..2.26);
        let s = shape::ternary_shape(beta0, levels).unwrap();
        let lam = s
            .levels
            .iter()
            .map(|l| l.lambda)
            .fold(f64::INFINITY, f64::min);
        let nu = s
            .levels
            .iter()
            .map(|l| l.nu.unwrap())
            .fold(f64::INFINITY, f64::min);
        let n = rng.gen_range(8..16);
        // Positive data with P < λ, increasing with Q < 9/2, convex with R < ν.
        let walk = |bound: f64, rng: &mut rand::rngs::StdRng| -> Vec<f64> {
            let mut v = vec![1.0];
            for _ in 1..n {
                let q = rng.gen_range(0.0..bound.ln() * 0.999).exp();
                let q = if rng.gen_bool(0.5) { q } else { 1.0 / q };
                v.push(v.last().unwrap() * q);
            }
            v
        };
        let pos = walk(lam, &mut rng);
        let inc: Vec<f64> = walk(4.5, &mut rng)
            .iter()
            .scan(0.0, |a, d| {
                *a += d;
                Some(*a)
            })
            .collect();
        let conv: Vec<f64> = walk(nu, &mut rng)
            .iter()
            .scan((0.0, -5.0), |(f, d), dd| {
                *d += dd;
                *f += *d;
                Some(*f)
            })
            .collect();
        let sch = Scheme::ternary(beta0).unwrap();
        for (f, prop) in [(pos, 0), (inc, 1), (conv, 2)] {
            let d = shape::data_shape(&f);
            let g = &shape::guarantees(&s, &d)[prop];
            assert!(g.applies && g.guaranteed_levels == levels, "{g:?} {d:?}");
            let e = shape::empirical(&Curve::scalar(f.clone()).unwrap(), &sch, levels).unwrap();
            for lv in &e {
                let c = [lv.positivity, lv.monotonicity, lv.convexity][prop].unwrap();
                assert!(
                    c.held,
                    "β0 = {beta0}, property {}, level {}: {c:?}; data {f:?}",
                    g.property, lv.level
                );
            }
        }
    }
}

// ------------------------------------------------ CLI

/// The report of the request `v` (JSON, as the Python keywords pass it).
fn render(v: serde_json::Value) -> subdiv::Result<analyze::Rendered> {
    let req: analyze::AnalyzeRequest = serde_json::from_value(v).expect("the request reads");
    analyze::render(&req)
}

#[test]
fn json_has_the_documented_top_level_keys() {
    let r = render(json!({"scheme": "binary", "m": 0, "n": 0, "mu": "0", "max_l": 4})).unwrap();
    let j = &r.json;
    assert_eq!(j["sum_rules"], true);
    assert_eq!(j["generation_degree"], 2);
    assert_eq!(j["reproduction_degree"], 1);
    assert_eq!(j["tau"], 2.5);
    assert_eq!(j["continuity"]["k"], 1);
    assert_eq!(j["continuity"]["L"], 1);
    assert_eq!(j["holder"]["lower"], 2.0);
    assert_eq!(j["holder"]["upper"], 2.0);
    // Chaikin is the quadratic B-spline: exponent 2 exactly, from L = 1 on.
    assert_eq!(j["holder"]["exact"], "2");
    assert_eq!(j["holder"]["L"], 1);
    assert!(r.table.contains("C^1 proved"));
    // With only a tiny work budget L = 1 is always computed, so Chaikin's C^1 (L = 1) stands.
    let r = render(json!({"m": 0, "n": 0, "mu": "0", "work_budget": "1"})).unwrap();
    assert_eq!(r.json["continuity"]["k"], 1);
    assert!(r.json["holder"]["L"].as_u64().unwrap() >= 1);
    assert!(matches!(
        render(json!({"work_budget": "0"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    let r = render(json!({"scheme": "ternary", "beta0": "6", "levels": 2, "max_l": 2})).unwrap();
    assert_eq!(r.json["ternary"]["levels"].as_array().unwrap().len(), 2);
    assert_eq!(r.json["ternary"]["lambda_limit_exact"], "61/7");
    assert!(r.json["generation_degree"] == 2 && r.json["continuity"]["k"] == 2);
}

#[test]
fn cli_input_sweep_custom_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("d.csv");
    std::fs::write(
        &data,
        "x,y\n0,1\n1,1.2\n2,1.5\n3,1.6\n4,2\n5,2.1\n6,2.6\n7,2.7\n",
    )
    .unwrap();
    let r = render(json!({"scheme": "ternary", "beta0": "6", "input": data.to_str().unwrap(), "levels": 2, "max_l": 1}))
    .unwrap();
    let e = r.json["empirical"]["levels"].as_array().unwrap();
    assert_eq!(e.len(), 3);
    assert_eq!(r.json["guarantees"].as_array().unwrap().len(), 3);
    assert!(r.json["data"]["positive"] == true && r.json["data"]["monotone"] == 1);
    let r = render(json!({"m": 0, "n": 0, "sweep_mu": "0:1/8:1/32", "max_l": 3})).unwrap();
    let pts = r.json["sweep"]["points"].as_array().unwrap();
    assert_eq!(pts.len(), 5);
    assert_eq!(pts[2]["mu_exact"], "1/16");
    assert_eq!(pts[2]["generation_degree"], 4);
    let mask = dir.path().join("m.json");
    std::fs::write(&mask, r#"{"arity": 2, "mask": {"lo": -3, "coeffs": ["-1/16", 0, "9/16", 1, "9/16", 0, "-1/16"]}}"#).unwrap();
    let r = render(json!({"mask": mask.to_str().unwrap(), "max_l": 4})).unwrap();
    assert_eq!(r.json["continuity"]["k"], 1);
    assert_eq!(r.json["reproduction_degree"], 3);
    // Errors are typed, not panics.
    assert!(matches!(
        render(json!({"scheme": "ternary", "sweep_mu": "0:1:0.1"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        render(json!({"sweep_mu": "0:1"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        render(json!({"sweep_mu": "1:0:0.1"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        render(json!({"scheme": "custom"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        render(json!({"scheme": "ternary", "beta0": "-1"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        render(json!({"mu": "abc"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
    std::fs::write(&data, "1\n2\nthree\n").unwrap();
    assert!(matches!(
        render(json!({"input": data.to_str().unwrap(), "max_l": 1})),
        Err(subdiv::Error::Parse { .. })
    ));
    std::fs::write(&data, "1\n2,3\n").unwrap();
    assert!(matches!(
        render(json!({"input": data.to_str().unwrap(), "max_l": 1})),
        Err(subdiv::Error::Ragged { .. })
    ));
}
