//! Exactness, rigour and determinism of `subdiv analyze`:
//! B-spline members of P(m, n, μ) give their closed-form exponents exactly,
//! lower ≤ upper on a dense μ grid, sweeps pass through the exact points
//! without overflow, the results do not change under CPU load, and a sweep
//! point equals the single-point run.

use num_rational::BigRational;
use serde_json::json;
use subdiv::analyze::rational::{frac, int};
use subdiv::analyze::symbol::binary_mask_exact;
use subdiv::analyze::{self, Limits};

/// The report of the request `v` (JSON, as the Python keywords pass it).
fn render(v: serde_json::Value) -> subdiv::Result<analyze::Rendered> {
    let req: analyze::AnalyzeRequest = serde_json::from_value(v).expect("the request reads");
    analyze::render(&req)
}

fn q(p: i64, d: i64) -> BigRational {
    frac(p, d)
}

#[test]
fn bspline_members_are_exact() {
    // Closed forms (SPEC §2.1): q_{m,0,0} = z(1+z)^{m+3}/2^{m+2} is the B-spline
    // of degree m+2 and q_{m,0,1/16} = (1+z)^{m+5}/2^{m+4} the one of degree
    // m+4 (8z²/16 + z + 1/2 = (1+z)²/2). A degree-d B-spline has Hölder
    // exponent exactly d and is C^{d−1}, not C^d.
    for m in 0..=3u32 {
        for (mu, d) in [(int(0), m + 2), (q(1, 16), m + 4)] {
            let e = binary_mask_exact(m, 0, &mu);
            let a = analyze::analyze_mask(&e.to_mask(), Some(&e), &Limits::max_l(64));
            let h = &a.holder;
            assert_eq!(
                h.exact.as_ref().map(|x| x.to_string()),
                Some(d.to_string()),
                "m={m} μ={mu}"
            );
            assert_eq!(
                h.lower,
                Some(d as f64),
                "m={m} μ={mu}: no cap turns it into +inf"
            );
            assert_eq!(h.upper, Some(d as f64));
            assert_eq!(a.continuity.k, Some(d as usize - 1), "m={m} μ={mu}");
        }
    }
    // The examples through the CLI: +inf is gone, --max-l 64 included.
    for args in [
        json!({"m": 0, "n": 0, "mu": "1/16"}),
        json!({"m": 1, "n": 0, "mu": "1/16", "max_l": 64}),
        json!({"m": 1, "n": 0, "mu": "0"}),
    ] {
        let r = render(args.clone()).unwrap();
        assert!(!r.table.contains("inf"), "{args:?}: {}", r.table);
        let h = &r.json["holder"];
        assert_eq!(h["lower"], h["upper"], "{args:?}");
        assert!(h["exact"].is_string(), "{args:?}");
    }
    // The linear B-spline {lo −1: 1/2, 1, 1/2}: exponent 1 exactly.
    let hat = subdiv::mask::Mask1::new(2, -1, vec![0.5, 1.0, 0.5]).unwrap();
    let a = analyze::analyze_mask(&hat, None, &Limits::max_l(64));
    assert_eq!(a.holder.exact, Some(int(1)));
}

#[test]
fn lower_never_exceeds_upper_on_a_dense_grid() {
    let lim = Limits {
        max_l: Some(8),
        work: Some(2_000_000),
    };
    for n in 0..=3u32 {
        for m in 0..=1u32 {
            // μ = j/40 for j = −48..=64, i.e. −1.2 ..= 1.6, every exact point 1/16-free
            // and 1/8 = 5/40 on it; plus 1/16 itself.
            let mut mus: Vec<BigRational> = (-48..=64).map(|j| q(j, 40)).collect();
            mus.push(q(1, 16));
            for mu in mus {
                let e = binary_mask_exact(m, n, &mu);
                let a = analyze::analyze_mask(&e.to_mask(), Some(&e), &lim);
                if let (Some(lo), Some(up)) = (a.holder.lower, a.holder.upper) {
                    assert!(lo <= up, "P({m},{n},{mu}): {lo} > {up}");
                }
                // Whatever proves C^k, the upper bound must allow it.
                if let (Some(k), Some(up)) = (a.continuity.k, a.holder.upper) {
                    assert!(k as f64 <= up, "P({m},{n},{mu}): C^{k} but s ≤ {up}");
                }
            }
        }
    }
}

#[test]
fn sweeps_pass_through_exact_points_and_match_single_runs() {
    // The sweep that panicked (capacity overflow at μ = 1/16).
    let r = render(json!({"m": 1, "n": 0, "sweep_mu": "0:0.125:0.0625"})).unwrap();
    let pts = r.json["sweep"]["points"].as_array().unwrap();
    let exact: Vec<_> = pts.iter().map(|p| p["holder"]["exact"].clone()).collect();
    // μ = 0: cubic B-spline (3); μ = 1/16: quintic (5); μ = 1/8: not a B-spline.
    assert_eq!(exact[0], "3");
    assert_eq!(exact[1], "5");
    assert!(exact[2].is_null());
    // "Hölder lower > 3" must not include μ = 0, where s = 3 exactly.
    let iv = &r.json["sweep"]["intervals"][3]["holder_above"];
    assert!(
        iv.as_array()
            .unwrap()
            .iter()
            .all(|v| v[0].as_f64().unwrap() > 0.0),
        "{iv}"
    );
    // A sweep point is the single-point run (same default work budget).
    let sw = render(json!({"m": 0, "n": 1, "sweep_mu": "0.1:0.1:1"})).unwrap();
    let one = render(json!({"m": 0, "n": 1, "mu": "0.1"})).unwrap();
    assert_eq!(sw.json["sweep"]["points"][0]["holder"], one.json["holder"]);
    assert_eq!(
        sw.json["sweep"]["points"][0]["continuity"],
        one.json["continuity"]
    );
    // --mu is no longer silently ignored by a sweep.
    assert!(matches!(
        render(json!({"mu": "0.1", "sweep_mu": "0:0.1:0.05"})),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
}

#[test]
fn results_do_not_depend_on_load() {
    let args = json!({"m": 0, "n": 1, "mu": "-0.2535", "work_budget": "3e7"});
    let quiet = render(args.clone()).unwrap().json;
    // A CPU hog on every core for the duration of the second run.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let hogs: Vec<_> = (0..std::thread::available_parallelism().map_or(2, |n| n.get()))
        .map(|_| {
            let stop = stop.clone();
            std::thread::spawn(move || {
                let mut x = 1u64;
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                }
                x
            })
        })
        .collect();
    let busy = render(args).unwrap().json;
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    for h in hogs {
        h.join().unwrap();
    }
    assert_eq!(quiet, busy);
}

#[test]
fn holder_bound_proves_continuity() {
    // The cases: the difference test stops early, the Hölder lower
    // bound s > k still proves C^k, and the report says which test did.
    for (args, k) in [
        (json!({"m": 0, "n": 2, "mu": "-0.9"}), 0),
        (json!({"m": 0, "n": 1, "mu": "-0.2535"}), 1),
    ] {
        let j = render(args.clone()).unwrap().json;
        let lo = j["holder"]["lower"].as_f64().unwrap();
        assert!(lo > k as f64, "{args:?}");
        assert_eq!(j["continuity"]["k"], k, "{args:?}");
        assert_eq!(
            j["continuity"]["proved_by"], "Hölder lower bound",
            "{args:?}"
        );
    }
}

#[test]
fn ternary_out_of_range_levels_print_no_lambda() {
    // β0 = 7 > 6.62149: γ_1 < 1/90, outside Lemma 3.1's range, where the
    // λ formula goes negative; it must not be reported as a bound.
    let r = render(json!({"scheme": "ternary", "beta0": "7", "levels": 2, "max_l": 2})).unwrap();
    let l0 = &r.json["ternary"]["levels"][0];
    assert!(l0["lambda"].is_null() && l0["lambda_formula"].as_f64().unwrap() < 0.0);
    assert!(r.table.contains("n/a (γ out)"));
}

#[test]
fn huge_rationals_keep_exact_facts_and_approximate_regularity() {
    // A μ with two ~200-bit parts is within the parser's bound, so the header
    // names it exactly, but its mask's coefficients exceed
    // `symbol::MAX_EXACT_BITS`: the factors, sum rules, generation and τ are
    // still exact, while the regularity bounds are computed in f64 (no exact
    // certificates whose cost the work budget ignores) and marked approximate.
    let big = format!("{}/{}", "9".repeat(60), "7".repeat(61));
    let mu = subdiv::analyze::rational::parse(&big).expect("within the parser's bound");
    let mu_f = subdiv::analyze::rational::to_f64(&mu);
    let r = render(json!({"m": 1, "n": 0, "mu": &big, "max_l": 3})).unwrap();
    let j = r.json;
    assert!(j["scheme"].as_str().unwrap().contains(&mu.to_string()));
    assert_eq!(j["exact"], true);
    assert_eq!(j["approximate"], true);
    assert_eq!(j["sigma_factors"], 4);
    assert_eq!(j["tau_exact"], "3");
    assert!(j["mask"]["rational"].is_array());
    let f = analyze::analyze_mask_f64(&subdiv::scheme::binary_mask(1, 0, mu_f), &Limits::max_l(3));
    let near = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).abs() < 1e-9,
        (a, b) => a == b,
    };
    assert!(near(j["holder"]["lower"].as_f64(), f.holder.lower));
    assert!(near(j["holder"]["upper"].as_f64(), f.holder.upper));
    assert!(
        !r.table.contains("proved") && !r.table.contains("exactly"),
        "{}",
        r.table
    );
    // The same mask built exactly is over the bound; 27 decimal digits are not.
    assert!(!binary_mask_exact(1, 0, &mu).within_size_bound());
    let j = render(json!({"m": 1, "n": 0, "mu": "0.123456789012345678901234567", "max_l": 3}))
        .unwrap()
        .json;
    assert_eq!(j["exact"], true);
    assert_eq!(j["approximate"], false);
    assert!(j["mask"]["rational"].is_array());
}
