//! What exact computation settles: the claims path computes with the
//! budgets of a plain run (Table 2's row n = 1), an invariant polygon gives
//! the exact exponent of P(0,0,159/256) (worked by hand below), C^k follows
//! the proven Hölder lower bound, and the claims added for paper 000
//! (§1.1's "up to C^{m+n+2}", §2.4's interpolating members, Table 2's row
//! n = 2 against its own bounds) get the verdicts derived by hand here.

use num_rational::BigRational;
use subdiv::analyze::{self, claims, claims_binary, AnalyzeRequest, Limits};

fn q(p: i64, d: i64) -> BigRational {
    BigRational::new(p.into(), d.into())
}

fn plain(m: u32, n: u32, mu: &str) -> serde_json::Value {
    let r = analyze::render(&AnalyzeRequest {
        m,
        n,
        mu: Some(mu.into()),
        ..AnalyzeRequest::default()
    })
    .unwrap();
    r.json
}

fn claim(paper: &str, id: &str) -> serde_json::Value {
    let f = claims::bundled(paper).unwrap();
    let one = claims::ClaimsFile {
        claims: f.claims.into_iter().filter(|c| c.id == id).collect(),
        ..f
    };
    assert_eq!(one.claims.len(), 1, "{id}");
    let checked = claims::check_all(&one).unwrap();
    claims::report_json(&one.paper, &checked)["claims"][0].clone()
}

/// Table 2 prints s ≤ 3.2603 for P(0,1,3/80); the plain run's lower bound
/// is above 3.2603 + half a unit of the last digit, and the claims path,
/// which now has the same budgets, reports that same bound and settles it.
#[test]
fn table2_row_1_is_settled_with_the_plain_runs_bound() {
    let lo = plain(0, 1, "3/80")["holder"]["lower"].as_f64().unwrap();
    assert!(lo > 3.2603 + 0.00005, "plain lower bound {lo}");
    let c = claim("000", "table2-n1");
    assert_eq!(c["verdict"], "contradicted", "{c}");
    let computed = c["computed"].as_str().unwrap();
    assert!(
        computed.contains(&format!("{lo:.6} ≤ s")),
        "{computed} lacks the plain run's {lo:.6}"
    );
}

/// P(0,0,159/256) = (159, 223, −126, −126, 223, 159)/256 = (1+z)^3 b(z)
/// with b = (159, −254, 159)/256 (by hand: 3·159 + β1 = 223). Its
/// transition matrices are T0 = [[b0, b2], [0, b1]] and T1 = [[b1, 0],
/// [b0, b2]], triangular, with eigenvalues b0, b1, b2; the largest modulus
/// is |b1| = 127/128, so s ≤ log2(128/127), and the invariant polygon proves
/// the joint spectral radius is no larger: s = log2(128/127) > 0, C^0.
#[test]
fn the_c0_end_of_table1_row_0_is_exact() {
    let want = (128.0f64 / 127.0).log2();
    for m in [0, 1] {
        let j = plain(m, 0, "159/256");
        let (lo, up) = (
            j["holder"]["lower"].as_f64().unwrap(),
            j["holder"]["upper"].as_f64().unwrap(),
        );
        let want = want + m as f64;
        assert!(lo <= want && want <= up, "m = {m}: {lo} ≤ {want} ≤ {up}");
        assert!(up - lo < 1e-8, "m = {m}: {lo} .. {up}");
        assert!(j["holder"]["lower_polygon"].is_object(), "{}", j["holder"]);
        assert_eq!(j["continuity"]["k"], m, "{}", j["continuity"]);
    }
    assert_eq!(claim("000", "table1-n0-C0")["verdict"], "confirmed");
}

/// No claim of either paper is left unsettled.
#[test]
fn nothing_is_left_unsettled() {
    for paper in ["000", "002"] {
        let f = claims::bundled(paper).unwrap();
        let checked = claims::check_all(&f).unwrap();
        let open: Vec<&str> = checked
            .iter()
            .filter(|c| c.outcome.verdict == claims::Verdict::Unsettled)
            .map(|c| c.claim.id.as_str())
            .collect();
        assert!(open.is_empty(), "paper {paper}: {open:?}");
    }
}

/// C^k follows the proven Hölder bound: k is the largest integer below the
/// lower bound (or the difference-scheme test's, if larger), never above the
/// upper bound. P(4,3,−1/10) has s ≈ 7.008; C^7 needs s_lo > 7.
#[test]
fn continuity_follows_the_proven_lower_bound() {
    for (m, n, mu) in [
        (4, 3, "-1/10"),
        (0, 0, "159/256"),
        (1, 0, "1/10"),
        (0, 2, "0.0676"),
    ] {
        let j = plain(m, n, mu);
        let lo = j["holder"]["lower"].as_f64().unwrap();
        let up = j["holder"]["upper"].as_f64().unwrap();
        let k = j["continuity"]["k"].as_u64().unwrap() as f64;
        assert!(k < up, "P({m},{n},{mu}): C^{k} with s ≤ {up}");
        assert!(k >= lo.ceil() - 1.0, "P({m},{n},{mu}): C^{k} with s ≥ {lo}");
    }
    let j = plain(4, 3, "-1/10");
    assert!(j["continuity"]["k"].as_u64().unwrap() >= 6);
}

/// P(1,0,μ) = (1+z)^4/16 · (8μ + (2−16μ)z + 8μz²): by hand its odd phase is
/// (16μ+2, 12−32μ, 16μ+2)/16, a unit vector at μ = −1/8 only (the
/// Dyn–Levin–Gregory 4-point scheme), and its even phase (8μ, 8−8μ, 8−8μ,
/// 8μ)/16 never is. P(2,0,μ) = (1+z)^5/32 · (…): each phase is (8μ, 8μ+10,
/// 20−40μ, 24μ+2)/32 up to order, whose zeros 0, −5/4, 1/2, −1/12 are
/// distinct, so no μ leaves one nonzero coefficient.
#[test]
fn interpolating_members_by_hand() {
    assert_eq!(
        claims_binary::interpolating_mu(1, 0).unwrap(),
        vec![(q(-1, 8), 3)]
    );
    assert!(claims_binary::interpolating_mu(2, 0).unwrap().is_empty());
    let c = claim("000", "sec-2.4-interpolating");
    assert_eq!(c["verdict"], "contradicted", "{c}");
}

/// §1.1: "continuous up to C^{m+n+2}". At μ = 1/16, P(m,0,μ) is the
/// B-spline of degree m+4 (z-shifted (1+z)^{m+5}/2^{m+4}), which is
/// C^{m+3}: smoother than C^{m+n+2}. Table 2's row n = 2 prints C^{m+3}
/// beside a Hölder exponent above m+4.478, which makes it C^{m+4}.
#[test]
fn added_claims_of_paper_000() {
    let c = claim("000", "sec-1.1-up-to");
    assert_eq!(c["verdict"], "contradicted", "{c}");
    assert_eq!(c["evidence"]["witness"]["mu"], "1/16", "{c}");
    assert_eq!(c["evidence"]["witness"]["n"], 0, "{c}");
    let w = &c["evidence"]["witness"];
    assert_eq!(w["k"].as_u64().unwrap(), w["m"].as_u64().unwrap() + 3);
    let c = claim("000", "table2-n2-class");
    assert_eq!(c["verdict"], "contradicted", "{c}");
    // The budget passed reaches the analyses: a tiny one proves less.
    let f = claims::bundled("000").unwrap();
    let one = claims::ClaimsFile {
        claims: f
            .claims
            .into_iter()
            .filter(|c| c.id == "table2-n1")
            .collect(),
        ..f
    };
    let tiny = claims::check_all_within(&one, &Limits::work(1000)).unwrap();
    assert_ne!(tiny[0].outcome.verdict, claims::Verdict::Contradicted);
}
