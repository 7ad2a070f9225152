//! The claims file: what each claim asserts, as data (re-exported by
//! [`super::claims`]).
//!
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

use crate::error::{Error, Result};
use crate::rational::{self, frac, int};
use num_rational::BigRational;
use serde::Deserialize;
use serde_json::Value;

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
    pub fn at(&self, m: u32, n: u32) -> Result<BigRational> {
        Ok(num(&self.c)? + num(&self.m)? * int(m.into()) + num(&self.n)? * int(n.into()))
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
pub fn num(s: &str) -> Result<BigRational> {
    rational::parse(s).ok_or_else(|| {
        Error::Shape(format!(
            "claims file: \"{s}\" is not a decimal or p/q of at most {} bits (numbers are strings, e.g. \"0.125\")",
            rational::MAX_PARSED_BITS
        ))
    })
}

/// The fixed sample of "all μ".
pub const ANY_MU: [&str; 8] = ["-1/2", "-1/8", "0", "1/16", "1/10", "1/4", "1/2", "1"];

impl MuSet {
    /// The sampled μ at (m, n), exactly.
    pub fn sample(&self, m: u32, n: u32) -> Result<Vec<BigRational>> {
        let between = |lo: &str, hi: &str, closed: bool| -> Result<Vec<BigRational>> {
            let (a, b) = (num(lo)?, num(hi)?);
            let w = &b - &a;
            let at = |p: i64, q: i64| frac(p, q) * &w + &a;
            let mut v = vec![at(1, 256)];
            for j in 1..16 {
                v.push(at(j, 16));
            }
            v.push(at(255, 256));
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
    pub fn range(&self) -> Option<(BigRational, BigRational)> {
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
    /// P(m, n, μ) is at most C^k at every μ: never C^{k+1} (the family is
    /// "continuous up to C^k").
    ContinuityAtMost {
        /// m values checked.
        m: Vec<u32>,
        /// n values checked.
        n: Vec<u32>,
        /// μ.
        mu: MuSet,
        /// k.
        k: Lin,
    },
    /// P(m, n, μ) is interpolating for some μ: one phase of its mask is a
    /// unit vector (`a_{2j+p} = δ_{j,c}`).
    Interpolating {
        /// m values checked.
        m: Vec<u32>,
        /// n values checked.
        n: Vec<u32>,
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
        items: Vec<Inequality>,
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

/// One inequality `Σ coef·γ^a·B^b REL 0` on a γ interval.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inequality {
    /// The paper's label, e.g. "(v)".
    pub label: String,
    /// Terms `[coef, a, b]`.
    pub terms: Vec<(String, u32, u32)>,
    /// `">"`, `"<"`, `">="` or `"<="` (against 0).
    pub rel: String,
    /// The γ interval, e.g. `"(1/90, 1/27]"`.
    pub gamma: String,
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
