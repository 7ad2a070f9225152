//! `subdiv analyze --paper 000|002`: every bundled claim is checked, and the
//! verdicts that follow from facts known independently of this code are
//! asserted (each with its reason). The other verdicts depend on how tight
//! the computed bounds are; for them the test asserts that they are present
//! and well-formed.

use std::collections::HashMap;
use std::sync::OnceLock;
use subdiv::analyze::claims;

fn verdicts(paper: &str) -> &'static HashMap<String, (String, serde_json::Value)> {
    static P000: OnceLock<HashMap<String, (String, serde_json::Value)>> = OnceLock::new();
    static P002: OnceLock<HashMap<String, (String, serde_json::Value)>> = OnceLock::new();
    let cell = if paper == "000" { &P000 } else { &P002 };
    cell.get_or_init(|| {
        let f = claims::bundled(paper).unwrap();
        let checked = claims::check_all(&f).unwrap();
        let j = claims::report_json(&f.paper, &checked);
        assert_eq!(j["paper"], paper);
        j["claims"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                for k in ["id", "where", "claimed", "computed", "verdict", "evidence"] {
                    assert!(!c[k].is_null(), "{k} missing in {c}");
                }
                assert!(c["evidence"]["method"].is_string());
                (
                    c["id"].as_str().unwrap().to_string(),
                    (c["verdict"].as_str().unwrap().to_string(), c.clone()),
                )
            })
            .collect()
    })
}

fn assert_verdict(paper: &str, id: &str, want: &str) {
    let v = verdicts(paper);
    let (got, c) = v.get(id).unwrap_or_else(|| panic!("claim {id} missing"));
    assert_eq!(got, want, "{id}: {c}");
}

#[test]
fn paper000_has_every_listed_claim() {
    let v = verdicts("000");
    let mut ids: Vec<String> = [
        "mask-5",
        "thm-2.1",
        "thm-2.2",
        "thm-2.3",
        "thm-2.4-linear",
        "thm-2.4-cubic",
        "thm-2.5",
        "mask-12",
        "non-tensor",
        "thm-3.1-C0",
        "thm-3.1-C1",
        "thm-3.1-C2",
        "thm-3.2",
        "thm-3.3",
        "thm-3.4",
        "thm-3.5",
        "thm-3.6",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for (n, rows) in [(0, 3), (1, 4), (2, 5), (3, 6)] {
        for k in 0..rows {
            ids.push(format!("table1-n{n}-C{k}"));
        }
        ids.push(format!("table2-n{n}"));
    }
    assert_eq!(ids.len(), 17 + 18 + 4);
    for id in &ids {
        let (verdict, _) = v.get(id).unwrap_or_else(|| panic!("{id} missing"));
        assert!(["confirmed", "contradicted", "unsettled"].contains(&verdict.as_str()));
    }
}

#[test]
fn paper000_verdicts_known_independently() {
    // Eq. (4) with (1)–(3) multiplies out to eq. (5): an identity.
    assert_verdict("000", "mask-5", "confirmed");
    // Thm 2.1: d_2 = 4a/(1+z)³ = b/2 with b = 8μz² + (2−16μ)z + 8μ has
    // ‖S_{b/2}‖∞ = max(8|μ|, |1 − 8μ|) < 1 exactly for 0 < μ < 1/8 (Dyn 1992).
    assert_verdict("000", "thm-2.1", "confirmed");
    assert_verdict("000", "table1-n0-C2", "confirmed");
    // At μ = 1/16, q_{m,0,μ} = (1+z)^{m+5}/2^{m+4}: the degree-(m+4) B-spline,
    // Hölder exponent exactly m+4, not the m+3 of Table 2 row 0 and Thm 2.2.
    assert_verdict("000", "table2-n0", "contradicted");
    assert_verdict("000", "thm-2.2", "contradicted");
    // Thm 2.3: (1+z)^{m+n+3} divides the symbol, plus (1+z)² at μ = 1/16
    // (8μz² + (2−16μ)z + 8μ = (1+z)²/2), and the 4-point quadratic
    // −z² + 10z − 1 has roots 5 ± 2√6 ≠ −1: generation m+n+2 (m+n+4).
    assert_verdict("000", "thm-2.3", "confirmed");
    // τ = a'(1)/a(1) adds over factors: 1/2 per α, 3/2 per β, 5/2 for γ_μ,
    // and π_1 is reproduced with the scheme's own τ (Conti & Hormann 2011).
    assert_verdict("000", "thm-2.4-linear", "confirmed");
    // m = n = 0: generation degree 2 < 3 (Thm 2.3 itself), so no π_3.
    assert_verdict("000", "thm-2.4-cubic", "contradicted");
    // Thm 2.5: the difference mask of q_{1,0,μ} is (1+z)³(8μz² + (2−16μ)z + 8μ)/16,
    // whose z² coefficient (6 − 16μ)/16 is negative for μ > 3/8.
    assert_verdict("000", "thm-2.5", "contradicted");
    // SPEC §2.2: eq. (12) prints +2μ² at z1¹z2² where the product has −2μ².
    assert_verdict("000", "mask-12", "contradicted");
    // Eq. (10) is α(z1)^m γ_μ(z1) · β(z2)^n γ_μ(z2): a tensor product.
    assert_verdict("000", "non-tensor", "contradicted");
    // Thm 3.1 C²: the z2 factor q_{0,0,μ} has b/8 = [μ, 1/4 − 2μ, μ] with
    // T_0 = [[μ, μ], [0, 1/4 − 2μ]], ρ ≥ 1/4 − 2μ > 1/4 for μ < 0: s < 2.
    assert_verdict("000", "thm-3.1-C2", "contradicted");
    // Tensor products: generation = min over factors (3 and 2; 5 and 4 at 1/16),
    // τ = (3, 5/2) for P(1,0) and (3, 4) for P(1,1).
    assert_verdict("000", "thm-3.2", "confirmed");
    assert_verdict("000", "thm-3.3", "confirmed");
    assert_verdict("000", "thm-3.4", "confirmed");
    assert_verdict("000", "thm-3.5", "confirmed");
    // The z2 factor's difference mask (1+z)²(8μz² + (2−16μ)z + 8μ)/8 has the
    // coefficient (4 − 16μ)/8 < 0 for μ > 1/4: at μ = 0.5 (Fig. 6) it is −1/2.
    assert_verdict("000", "thm-3.6", "contradicted");
    assert_verdict("000", "fig-6", "contradicted");
    let fig6 = &verdicts("000")["fig-6"].1["evidence"]["witness"]["shown_data"];
    assert!(
        fig6["decreasing_steps_axis1"].as_u64().unwrap() > 0,
        "{fig6}"
    );
    // The headline says so too, not only the witness.
    let computed = verdicts("000")["fig-6"].1["computed"].as_str().unwrap();
    assert!(
        computed.contains("own data") && computed.contains("not monotone"),
        "{computed}"
    );
}

#[test]
fn paper002_verdicts_known_independently() {
    let v = verdicts("002");
    for id in [
        "table1",
        "table2",
        "limits",
        "beta0-intervals",
        "weights-sum",
        "hids",
        "holder",
        "lemma-3.1",
        "lemma-3.2",
        "lemma-4.2",
        "lemma-5.2",
    ] {
        assert!(v.contains_key(id), "{id} missing");
    }
    // Tables 1–2 follow from β_{k+1} = sqrt(2 + β_k) and γ(β) by hand
    // (β1 = sqrt(8) = 2.82843 for β0 = 6; SPEC §2.3).
    assert_verdict("002", "table1", "confirmed");
    assert_verdict("002", "table2", "confirmed");
    // λ(1/27) = min(119/13, 61/7) = 61/7; ν(1/27) = (11 + 5/3)/(28/3) = 19/14.
    assert_verdict("002", "limits", "confirmed");
    // (β1² − 1)(β1 + 1) = 30 and = 10 give β1 ≈ 2.93623, 2.06466, so
    // β0 = β1² − 2 ≈ 6.62149, 2.26297.
    assert_verdict("002", "beta0-intervals", "confirmed");
    // (−90γ − 1 + 90γ + 43 + 90γ + 17 − 90γ + 1)/60 = 1.
    assert_verdict("002", "weights-sum", "confirmed");
    // At γ = 1/27 the weights are −13/180, 139/180, 61/180, −7/180: HIDS
    // (Hassan et al. 2002) with μ = 1/10: −1/18 − μ/6, 13/18 + μ/2, 7/18 − μ/2, −1/18 + μ/6.
    assert_verdict("002", "hids", "confirmed");
    // Zheng et al.: R(μ) = 2 − log_3(9μ) on [1/11, 1/9): R(1/10) = 2.095903.
    assert_verdict("002", "holder", "confirmed");
    // Lemma 3.1 (v): as γ → 1/90+, λ → 21 and (90γ − 1)λ − (90γ + 1) → −2 < 0.
    assert_verdict("002", "lemma-3.1", "contradicted");
}
