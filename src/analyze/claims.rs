//! The papers' claims as data, checked by the same code that analyses any
//! mask (`subdiv analyze --paper 000|002`, `--claims FILE`).
//!
//! ## Claims file
//! ```json
//! {"paper": "000", "title": "…", "claims": [
//!   {"id": "thm-2.1", "where": "Theorem 2.1", "claimed": "P(m,0,μ) is C^{m+2} for μ ∈ (0, 0.125)",
//!    "check": {"property": "continuity", "m": [0, 1], "n": [0], "mu": {"open": ["0", "0.125"]},
//!              "k": {"const": "2", "m": 1}}}]}
//! ```
//! `check.property` names what is asserted; its other keys are the
//! parameters ([`Check`]). Numbers are strings read exactly (decimals or
//! `p/q`). A μ set is `{"values": [..]}`, `{"open": [lo, hi]}`,
//! `{"closed": [lo, hi]}` (sampled: 15 inner points, 2 next to the ends and
//! the closed ends), `{"any": true}` (a fixed sample of μ) or
//! `{"formula": Lin}` (μ depending on m, n). A [`Lin`] is
//! `const + m·m + n·n`.
//!
//! ## Verdicts
//! `confirmed`: every checked case holds, proved by the stated method;
//! `contradicted`: a case fails, and the evidence names it; `unsettled`:
//! neither (a bound not tight enough, a search that found nothing). A claim
//! over a range of μ is checked on the sample, and the evidence says so.
//!
//! JSON: `{"paper", "claims": [{"id", "where", "claimed", "computed",
//! "verdict", "evidence": {"method", "detail", "witness"}}]}`.

use super::claims_binary as bin;
use super::claims_monotone as mono;
use super::claims_ternary as ter;
use super::rational::Ratio;
use crate::error::{Error, Result};
use serde::Deserialize;
use serde_json::{json, Value};
use std::path::Path;

/// The bundled claims of paper 000 (Mustafa & Bashir 2018).
pub const PAPER_000: &str = include_str!("../../assets/claims/paper000.json");
/// The bundled claims of paper 002 (Bibi, Akram & Rehan 2020).
pub const PAPER_002: &str = include_str!("../../assets/claims/paper002.json");

/// A claims file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClaimsFile {
    /// The paper's id ("000", "002", or the user's).
    pub paper: String,
    /// The paper's citation.
    #[serde(default)]
    pub title: String,
    /// The claims.
    pub claims: Vec<Claim>,
}

/// One claim.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Claim {
    /// A stable id.
    pub id: String,
    /// Where in the paper.
    #[serde(rename = "where")]
    pub at: String,
    /// What the paper says, in words.
    pub claimed: String,
    /// The property asserted and its parameters.
    pub check: Check,
}

/// `const + m·m + n·n`.
#[derive(Debug, Clone, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Lin {
    /// The constant (a decimal or `p/q`).
    #[serde(rename = "const", default = "zero")]
    pub c: String,
    /// Coefficient of m (a decimal or `p/q`).
    #[serde(default = "zero")]
    pub m: String,
    /// Coefficient of n.
    #[serde(default = "zero")]
    pub n: String,
}

fn zero() -> String {
    "0".into()
}

impl Lin {
    /// The value at (m, n), exactly.
    pub fn at(&self, m: u32, n: u32) -> Result<Ratio> {
        let over = || Error::Shape(format!("\"{}\" overflows", self.c));
        let cm = num(&self.m)?
            .checked_mul(Ratio::int(m as i128))
            .ok_or_else(over)?;
        let cn = num(&self.n)?
            .checked_mul(Ratio::int(n as i128))
            .ok_or_else(over)?;
        num(&self.c)?
            .checked_add(cm)
            .and_then(|x| x.checked_add(cn))
            .ok_or_else(over)
    }

    /// Half a unit of the constant's last printed digit (0 for `p/q` and integers).
    pub fn tolerance(&self) -> f64 {
        match self.c.split_once('.') {
            Some((_, frac)) => 0.5 * 10f64.powi(-(frac.len() as i32)),
            None => 0.0,
        }
    }
}

/// A set of μ (module docs).
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum MuSet {
    /// Listed values.
    Values(Vec<String>),
    /// The open interval.
    Open([String; 2]),
    /// The closed interval.
    Closed([String; 2]),
    /// All real μ (a fixed sample).
    Any(bool),
    /// μ as a function of m and n.
    Formula(Lin),
}

/// Reads a decimal or `p/q` exactly.
pub fn num(s: &str) -> Result<Ratio> {
    Ratio::parse(s).ok_or_else(|| {
        Error::Shape(format!(
            "claims file: \"{s}\" is not a decimal or p/q (numbers are strings, e.g. \"0.125\")"
        ))
    })
}

/// The fixed sample of "all μ".
pub const ANY_MU: [&str; 8] = ["-1/2", "-1/8", "0", "1/16", "1/10", "1/4", "1/2", "1"];

impl MuSet {
    /// The sampled μ at (m, n), exactly.
    pub fn sample(&self, m: u32, n: u32) -> Result<Vec<Ratio>> {
        let between = |lo: &str, hi: &str, closed: bool| -> Result<Vec<Ratio>> {
            let (a, b) = (num(lo)?, num(hi)?);
            let w = b
                .checked_sub(a)
                .ok_or_else(|| Error::Shape("range overflows".into()))?;
            let at = |p: i128, q: i128| {
                Ratio::new(p, q)
                    .and_then(|t| t.checked_mul(w))
                    .and_then(|x| x.checked_add(a))
                    .ok_or_else(|| Error::Shape("range overflows".into()))
            };
            let mut v = vec![at(1, 256)?];
            for j in 1..16 {
                v.push(at(j, 16)?);
            }
            v.push(at(255, 256)?);
            if closed {
                v.insert(0, a);
                v.push(b);
            }
            Ok(v)
        };
        match self {
            MuSet::Values(v) => v.iter().map(|s| num(s)).collect(),
            MuSet::Open([a, b]) => between(a, b, false),
            MuSet::Closed([a, b]) => between(a, b, true),
            MuSet::Any(_) => ANY_MU.iter().map(|s| num(s)).collect(),
            MuSet::Formula(l) => Ok(vec![l.at(m, n)?]),
        }
    }

    /// Whether this is a range (for "outside the range" notes).
    pub fn range(&self) -> Option<(Ratio, Ratio)> {
        match self {
            MuSet::Open([a, b]) | MuSet::Closed([a, b]) => Some((num(a).ok()?, num(b).ok()?)),
            _ => None,
        }
    }
}

/// The property a claim asserts.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "property", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Check {
    /// Several checks, all asserted.
    All {
        /// The parts.
        checks: Vec<Check>,
    },
    /// The Hölder exponent increases with n at each μ (`lower(n+1) > upper(n)`).
    HolderIncreases {
        /// m values.
        m: Vec<u32>,
        /// The n, in increasing order.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
    },
    /// P(m, n, μ) (or its bivariate mask, `grid`) is C^k at every μ.
    Continuity {
        /// The bivariate scheme (checked through its factors).
        #[serde(default)]
        grid: bool,
        /// m values checked.
        m: Vec<u32>,
        /// n values checked.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
        /// k.
        k: Lin,
    },
    /// Bounds on the Hölder exponent of P(m, n, μ).
    Holder {
        /// m values.
        m: Vec<u32>,
        /// n values.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
        /// Claimed continuity C^k at the same μ.
        #[serde(default)]
        k: Option<Lin>,
        /// Claimed lower bound.
        #[serde(default)]
        lower: Option<Lin>,
        /// Claimed upper bound.
        #[serde(default)]
        upper: Option<Lin>,
    },
    /// Degree of polynomial generation.
    Generation {
        /// Bivariate.
        #[serde(default)]
        grid: bool,
        /// m values.
        m: Vec<u32>,
        /// n values.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
        /// The claimed degree.
        degree: Lin,
    },
    /// Polynomial reproduction of degree `degree` with shifts `tau` (one per axis).
    Reproduction {
        /// Bivariate.
        #[serde(default)]
        grid: bool,
        /// m values.
        m: Vec<u32>,
        /// n values.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
        /// The claimed degree.
        degree: u32,
        /// The claimed shifts.
        #[serde(default)]
        tau: Vec<Lin>,
    },
    /// Eq. (5): the expanded symbol equals the product (1)^m (2)^n (3).
    MaskProduct {
        /// m values.
        m: Vec<u32>,
        /// n values.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
    },
    /// A printed bivariate mask, entries as `[c0, c1, c2]` = `c0 + c1 μ + c2 μ²`.
    MaskPrinted {
        /// m.
        m: u32,
        /// n.
        n: u32,
        /// Rows (z1 exponent), columns (z2 exponent).
        rows: Vec<Vec<[String; 3]>>,
    },
    /// The bivariate mask is (not) a tensor product.
    Separable {
        /// m values.
        m: Vec<u32>,
        /// n values.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
        /// What the paper says.
        claimed: bool,
    },
    /// Monotonicity preservation by P(m, n, μ) (curves or, `grid`, surfaces).
    Monotone {
        /// Bivariate.
        #[serde(default)]
        grid: bool,
        /// m.
        m: u32,
        /// n.
        n: u32,
        /// μ.
        mu: MuSet,
        /// The theorem's ratio bound as a function of μ, e.g. `"-1/mu"`.
        #[serde(default)]
        bound: Option<String>,
        /// Data the paper shows, with the μ and levels it uses.
        #[serde(default)]
        data: Option<ShownData>,
    },
    /// A table of β, γ and λ or ν of the ternary scheme.
    TernaryTable {
        /// β0.
        beta0: String,
        /// Printed β_{n+1}.
        beta: Vec<String>,
        /// Printed γ_{n+1}.
        gamma: Vec<String>,
        /// Printed λ_n.
        #[serde(default)]
        lambda: Vec<String>,
        /// Printed ν_n.
        #[serde(default)]
        nu: Vec<String>,
    },
    /// lim λ_n and lim ν_n.
    TernaryLimits {
        /// Claimed lim λ.
        lambda: String,
        /// Claimed lim ν.
        nu: String,
    },
    /// The β0 ranges `[2, b)` with γ in the lemmas' ranges.
    Beta0Ranges {
        /// Claimed positivity/monotonicity end.
        positivity: String,
        /// Claimed convexity end.
        convexity: String,
    },
    /// The four weights sum to 1 for every γ.
    WeightsSum {},
    /// The stationary limit is the scheme of Hassan, Ivrissimtzis, Dodgson and Sabin with this μ.
    Hids {
        /// μ of the HIDS scheme.
        mu: String,
        /// The HIDS weights a0..a3 as `[c0, c1]` = `c0 + c1·μ`.
        weights: Vec<(String, String)>,
    },
    /// Hölder exponent and C^k of the stationary limit.
    TernaryHolder {
        /// The claimed exponent.
        value: String,
        /// The claimed C^k.
        k: usize,
    },
    /// Inequalities in γ and a bound B (λ(γ), ν(γ) or a constant).
    Inequalities {
        /// `"lambda"`, `"nu"` or a number.
        bound: String,
        /// The items.
        items: Vec<ter::Inequality>,
    },
    /// A shape condition of the ternary scheme.
    TernaryShape {
        /// `"positivity"`, `"monotonicity"` or `"convexity"`.
        shape: String,
        /// β0.
        beta0: String,
        /// The n of "up to n iterations" checked.
        n: Vec<usize>,
    },
}

/// Data shown in a paper's figure.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShownData {
    /// μ of the figure.
    pub mu: String,
    /// Levels refined.
    pub levels: usize,
    /// Boundary mode (as `--boundary`).
    pub boundary: String,
    /// Rows of values (a curve: one row).
    pub values: Vec<Vec<f64>>,
}

/// A verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Every checked case holds.
    Confirmed,
    /// Some case fails.
    Contradicted,
    /// Neither could be shown.
    Unsettled,
}

impl Verdict {
    /// The JSON word.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Confirmed => "confirmed",
            Verdict::Contradicted => "contradicted",
            Verdict::Unsettled => "unsettled",
        }
    }
}

/// The outcome of one claim.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// What was computed, in words.
    pub computed: String,
    /// The verdict.
    pub verdict: Verdict,
    /// How it was computed.
    pub method: String,
    /// Details (the failing case, the sample).
    pub detail: String,
    /// Machine-readable witness (a μ, data, a vertex), or null.
    pub witness: Value,
}

/// A checked claim.
#[derive(Debug, Clone)]
pub struct Checked {
    /// The claim.
    pub claim: Claim,
    /// Its outcome.
    pub outcome: Outcome,
}

/// Reads a claims file.
pub fn load(path: &Path) -> Result<ClaimsFile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("read", path, e))?;
    parse(&text).map_err(|e| match e {
        Error::Shape(reason) => Error::Parse {
            path: path.into(),
            reason,
        },
        other => other,
    })
}

/// Parses claims JSON.
pub fn parse(text: &str) -> Result<ClaimsFile> {
    serde_json::from_str(text).map_err(|e| {
        Error::Shape(format!(
            "not a claims file ({e}); see assets/claims/paper000.json for the format"
        ))
    })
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

/// Checks every claim.
pub fn check_all(f: &ClaimsFile) -> Result<Vec<Checked>> {
    f.claims
        .iter()
        .map(|c| {
            Ok(Checked {
                claim: c.clone(),
                outcome: check(&c.check)?,
            })
        })
        .collect()
}

/// Checks one claim.
pub fn check(c: &Check) -> Result<Outcome> {
    match c {
        Check::All { checks } => {
            let parts = checks.iter().map(check).collect::<Result<Vec<_>>>()?;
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
        Check::HolderIncreases { m, n, mu } => bin::holder_increases(m, n, mu),
        Check::Continuity { grid, m, n, mu, k } => bin::continuity(*grid, m, n, mu, k),
        Check::Holder {
            m,
            n,
            mu,
            k,
            lower,
            upper,
        } => bin::holder(m, n, mu, k.as_ref(), lower.as_ref(), upper.as_ref()),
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
        Check::TernaryHolder { value, k } => ter::holder(value, *k),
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
