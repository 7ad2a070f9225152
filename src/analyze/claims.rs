//! The papers' claims as data, checked by the same code that analyses any
//! mask (`subdiv analyze --paper 000|002`, `--claims FILE`).
//!
//! The claims file format is described in [`super::claims_format`].
//!
//! ## Verdicts
//! `confirmed`: every checked case holds, proved by the stated method;
//! `contradicted`: a case fails, and the evidence names it; `unsettled`:
//! neither (a bound not tight enough, a search that found nothing). A claim
//! over a range of μ is checked on the sample, and the evidence says so.
//!
//! JSON: `{"paper", "claims": [{"id", "where", "claimed", "computed",
//! "verdict", "evidence": {"method", "detail", "witness"}}]}`.

use super::budget::Limits;
use super::claims_binary as bin;
use super::claims_bounds as bounds;
use super::claims_monotone as mono;
use super::claims_ternary as ter;
use crate::error::{Error, Result};
use serde_json::{json, Value};
use std::path::Path;

/// The bundled claims of paper 000 (Mustafa & Bashir 2018).
pub const PAPER_000: &str = include_str!("../../assets/claims/paper000.json");
/// The bundled claims of paper 002 (Bibi, Akram & Rehan 2020).
pub const PAPER_002: &str = include_str!("../../assets/claims/paper002.json");

pub use super::claims_format::*;

/// A checked claim.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The claim.
    pub claim: Claim,
    /// Its outcome.
    pub outcome: Outcome,
}

/// Reads a claims file of at most [`bounds::MAX_CLAIMS_BYTES`] (a link to
/// `/dev/zero` ends after a bounded read).
pub fn load(path: &Path) -> Result<ClaimsFile> {
    let text = crate::io::read_text(path, bounds::MAX_CLAIMS_BYTES)?;
    parse(&text).map_err(|e| match e {
        Error::Shape(reason) => Error::Parse {
            path: path.into(),
            reason,
        },
        other => other,
    })
}

/// Parses claims JSON of at most [`bounds::MAX_CLAIMS_BYTES`]; the texts a
/// report repeats are escaped and cut ([`bounds::tidy`]). Sizes and numbers
/// are checked by [`check_all_within`] before anything is computed.
pub fn parse(text: &str) -> Result<ClaimsFile> {
    if text.len() as u64 > bounds::MAX_CLAIMS_BYTES {
        return Err(Error::Shape(format!(
            "a claims file of {} bytes; at most {}",
            text.len(),
            bounds::MAX_CLAIMS_BYTES
        )));
    }
    let f: ClaimsFile = serde_json::from_str(text).map_err(|e| {
        Error::Shape(format!(
            "not a claims file ({}); see assets/claims/paper000.json for the format",
            crate::error::excerpt_within(&e.to_string(), 200)
        ))
    })?;
    if f.claims.len() > bounds::MAX_CLAIMS {
        return Err(Error::Shape(format!(
            "claims file: {} claims; at most {}",
            f.claims.len(),
            bounds::MAX_CLAIMS
        )));
    }
    Ok(bounds::tidy(f))
}

/// The bundled claims of a paper.
pub fn bundled(paper: &str) -> Result<ClaimsFile> {
    match paper {
        "000" | "0" => parse(PAPER_000),
        "002" | "2" => parse(PAPER_002),
        _ => Err(Error::param(
            "paper",
            paper,
            "bundled claims exist for 000 and 002; use --claims FILE for others",
        )),
    }
}

/// Checks every claim with the limits of a plain analysis
/// ([`bin::claim_limits`]).
pub fn check_all(f: &ClaimsFile) -> Result<Vec<Checked>> {
    check_all_within(f, &bin::claim_limits())
}

/// Checks every claim, each mask analysis within `limits` (a missing work
/// budget is [`super::DEFAULT_WORK`], so that the total stays bounded).
/// The file's bounds and total work ([`bounds::validate`]) are checked
/// first, before any claim is computed.
pub fn check_all_within(f: &ClaimsFile, limits: &Limits) -> Result<Vec<Checked>> {
    let limits = Limits {
        max_l: limits.max_l,
        work: Some(limits.work.unwrap_or(super::budget::DEFAULT_WORK)),
    };
    bounds::validate(f, limits.work.unwrap_or(0))?;
    f.claims
        .iter()
        .map(|c| {
            Ok(Checked {
                claim: c.clone(),
                outcome: check(&c.check, &limits)?,
            })
        })
        .collect()
}

/// Checks one claim, each mask analysis within `limits`.
pub fn check(c: &Check, limits: &Limits) -> Result<Outcome> {
    match c {
        Check::All { checks } => {
            let parts = checks
                .iter()
                .map(|c| check(c, limits))
                .collect::<Result<Vec<_>>>()?;
            let verdict = if parts.iter().any(|p| p.verdict == Verdict::Contradicted) {
                Verdict::Contradicted
            } else if parts.iter().all(|p| p.verdict == Verdict::Confirmed) {
                Verdict::Confirmed
            } else {
                Verdict::Unsettled
            };
            let join = |f: &dyn Fn(&Outcome) -> String| {
                parts.iter().map(f).collect::<Vec<_>>().join(" | ")
            };
            Ok(Outcome {
                computed: join(&|p| p.computed.clone()),
                verdict,
                method: join(&|p| p.method.clone()),
                detail: join(&|p| p.detail.clone()),
                witness: Value::Array(parts.iter().map(|p| p.witness.clone()).collect()),
            })
        }
        Check::HolderIncreases { m, n, mu } => bin::holder_increases(m, n, mu, limits),
        Check::Continuity { grid, m, n, mu, k } => bin::continuity(*grid, m, n, mu, k, limits),
        Check::ContinuityAtMost { m, n, mu, k } => bin::continuity_at_most(m, n, mu, k, limits),
        Check::Interpolating { m, n } => bin::interpolating(m, n),
        Check::Holder {
            m,
            n,
            mu,
            k,
            lower,
            upper,
        } => bin::holder(m, n, mu, k.as_ref(), lower.as_ref(), upper.as_ref(), limits),
        Check::Generation {
            grid,
            m,
            n,
            mu,
            degree,
        } => bin::generation(*grid, m, n, mu, degree),
        Check::Reproduction {
            grid,
            m,
            n,
            mu,
            degree,
            tau,
        } => bin::reproduction(*grid, m, n, mu, *degree, tau),
        Check::MaskProduct { m, n, mu } => bin::mask_product(m, n, mu),
        Check::MaskPrinted { m, n, rows } => bin::mask_printed(*m, *n, rows),
        Check::Separable { m, n, mu, claimed } => bin::separable(m, n, mu, *claimed),
        Check::Monotone {
            grid,
            m,
            n,
            mu,
            bound,
            data,
        } => mono::monotone(*grid, *m, *n, mu, bound.as_deref(), data.as_ref()),
        Check::TernaryTable {
            beta0,
            beta,
            gamma,
            lambda,
            nu,
        } => ter::table(beta0, beta, gamma, lambda, nu),
        Check::TernaryLimits { lambda, nu } => ter::limits(lambda, nu),
        Check::Beta0Ranges {
            positivity,
            convexity,
        } => ter::beta0_ranges(positivity, convexity),
        Check::WeightsSum {} => ter::weights_sum(),
        Check::Hids { mu, weights } => ter::hids(mu, weights),
        Check::TernaryHolder { value, k } => ter::holder(value, *k, limits),
        Check::Inequalities { bound, items } => ter::inequalities(bound, items),
        Check::TernaryShape { shape, beta0, n } => ter::shape(shape, beta0, n),
    }
}

/// The report's JSON.
pub fn report_json(paper: &str, checked: &[Checked]) -> Value {
    json!({
        "paper": paper,
        "claims": checked.iter().map(|c| json!({
            "id": c.claim.id,
            "where": c.claim.at,
            "claimed": c.claim.claimed,
            "computed": c.outcome.computed,
            "verdict": c.outcome.verdict.name(),
            "evidence": {"method": c.outcome.method, "detail": c.outcome.detail, "witness": c.outcome.witness},
        })).collect::<Vec<_>>(),
    })
}

/// The report as a table.
pub fn report_table(f: &ClaimsFile, checked: &[Checked]) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "claims of paper {}{}",
        f.paper,
        if f.title.is_empty() {
            String::new()
        } else {
            format!(" ({})", f.title)
        }
    );
    for v in [
        Verdict::Contradicted,
        Verdict::Unsettled,
        Verdict::Confirmed,
    ] {
        let n = checked.iter().filter(|c| c.outcome.verdict == v).count();
        let _ = write!(s, "  {} {}", n, v.name());
    }
    s.push('\n');
    for c in checked {
        let _ = writeln!(
            s,
            "\n{:<13} {:<12} [{}]\n  claimed:  {}\n  computed: {}\n  method:   {}",
            c.outcome.verdict.name().to_uppercase(),
            c.claim.id,
            c.claim.at,
            c.claim.claimed,
            c.outcome.computed,
            c.outcome.method
        );
        if !c.outcome.detail.is_empty() {
            let _ = writeln!(s, "  detail:   {}", c.outcome.detail);
        }
    }
    s
}
