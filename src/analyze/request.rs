//! What `subdiv analyze` analyses, as a plain struct ([`AnalyzeRequest`],
//! which the binary fills from its flags and the Python package from
//! keywords), and [`render`], which computes the report. The flags:
//!
//! - `--scheme binary --m M --n N --mu MU`: the mask q_{m,n,μ} (μ read exactly
//!   as a decimal or `p/q`); with `--sweep-mu LO:HI:STEP` a μ sweep instead.
//! - `--scheme ternary --beta0 B`: the stationary limit (γ = 1/27) at the top
//!   level, the first `--levels` level masks, and β, γ, λ_n, ν_n per level.
//! - `--scheme custom --mask FILE` (the JSON of [`crate::custom`]): the last
//!   (repeating) mask at the top level and every level mask; 2D masks get
//!   sum rules, separability and the analysis of each factor.
//! - `--grid`: analyse the scheme's bivariate mask instead (binary, ternary).
//! - `--input FILE`: data (one value per line, or `x,y` per line; `#` comments
//!   and one header line are skipped) for the empirical shape check after
//!   `--levels` refinements, plus for the ternary scheme the sufficient
//!   conditions of paper 002.
//! - `--max-l L`, `--work-budget UNITS`: how far the L searches go (both:
//!   whichever stops first; neither: [`super::DEFAULT_WORK`] per mask and per
//!   sweep point alike, so a sweep point equals the single-point run).
//! - `--paper 000|002`, `--claims FILE`: check a paper's claims ([`super::claims`]).
//! - `--json`: JSON with the keys documented in [`super::report`].

use super::analysis::{analyze_mask, analyze_mask2, analyze_ternary, MaskAnalysis};
use super::budget::Limits;
use super::shape::{self, DataShape};
use super::symbol::{binary_mask_exact, ternary_mask_exact, ExactMask};
use super::{report, sweep, table};
use crate::data::Curve;
use crate::error::{Error, Result};
use crate::progress::ProgressFn;
use crate::rational;
use crate::scheme::{self, CustomMasks, Scheme};
use crate::serde_text;
use num_rational::BigRational;
use serde::Deserialize;
use serde_json::{json, Map, Value};
use std::path::{Path, PathBuf};

/// Which scheme to analyse (deserialized from `binary`, `ternary`, `custom`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SchemeKind {
    /// The binary family P(m, n, μ).
    Binary,
    /// The ternary 4-point non-stationary scheme.
    Ternary,
    /// Masks from a JSON file (`mask`).
    Custom,
}

/// What `subdiv analyze` analyses: the flags of `subdiv analyze` but
/// `--json` (the field names are the flags' with `_` for `-`, and the
/// Python keywords).
///
/// Deserialized (e.g. from JSON) every field is optional, defaults to
/// [`AnalyzeRequest::default`], and takes the text its flag takes (numbers
/// also as numbers); an unknown field is an error that names it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalyzeRequest {
    /// Scheme to analyse (`None`: custom when `mask` is given, else binary).
    pub scheme: Option<SchemeKind>,
    /// m of P(m, n, μ).
    #[serde(deserialize_with = "serde_text::number")]
    pub m: u32,
    /// n of P(m, n, μ).
    #[serde(deserialize_with = "serde_text::number")]
    pub n: u32,
    /// μ of P(m, n, μ): a decimal or p/q, read exactly (`None`: 1/10).
    #[serde(deserialize_with = "serde_text::text_opt")]
    pub mu: Option<String>,
    /// β0 of the ternary scheme, in [−2, ∞) \ {−1} (as text: a decimal or
    /// p/q, read by [`crate::scheme_args::parse_real`]).
    #[serde(deserialize_with = "beta0")]
    pub beta0: f64,
    /// Custom mask JSON file.
    pub mask: Option<PathBuf>,
    /// Analyse masks that violate the sum rules instead of rejecting them.
    pub allow_nonconvergent: bool,
    /// Sweep μ over `LO:HI:STEP` (binary only).
    #[serde(deserialize_with = "serde_text::text_opt")]
    pub sweep_mu: Option<String>,
    /// Data for the shape check: one value per line, or x,y per line ([`read_values`]).
    pub input: Option<PathBuf>,
    /// Levels: refinements for the shape check, and ternary levels listed
    /// (at most [`MAX_LEVELS`]).
    #[serde(deserialize_with = "serde_text::number")]
    pub levels: usize,
    /// Largest product length L for the smoothness and Hölder searches.
    #[serde(deserialize_with = "serde_text::number_opt")]
    pub max_l: Option<usize>,
    /// Work budget per mask (per point in a sweep), in multiply-adds
    /// (`None`: [`super::DEFAULT_WORK`] when `max_l` is `None` too).
    #[serde(deserialize_with = "serde_text::number_opt")]
    pub work_budget: Option<f64>,
    /// Check the bundled claims of paper `000` or `002`.
    #[serde(deserialize_with = "serde_text::text_opt")]
    pub paper: Option<String>,
    /// Check the claims in a JSON file (the format of assets/claims/*.json).
    pub claims: Option<PathBuf>,
    /// Analyse the scheme's bivariate (grid) mask.
    pub grid: bool,
    /// Where a μ sweep reports its points ([`crate::progress`]; not deserialized).
    #[serde(skip)]
    pub progress: ProgressFn,
}

impl Default for AnalyzeRequest {
    /// The defaults of `subdiv analyze`'s flags (the binary's flags take
    /// theirs from here).
    fn default() -> Self {
        AnalyzeRequest {
            scheme: None,
            m: 1,
            n: 0,
            mu: None,
            beta0: 6.0,
            mask: None,
            allow_nonconvergent: false,
            sweep_mu: None,
            input: None,
            levels: 4,
            max_l: None,
            work_budget: None,
            paper: None,
            claims: None,
            grid: false,
            progress: ProgressFn::none(),
        }
    }
}

fn beta0<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<f64, D::Error> {
    serde_text::with(d, parse_beta0)
}

/// Reads `--beta0`: a decimal or p/q ([`crate::scheme_args::parse_real`]).
pub fn parse_beta0(s: &str) -> Result<f64> {
    crate::scheme_args::parse_real("beta0", s).map(|r| r.value)
}

/// Largest number of levels accepted by `--levels`.
pub const MAX_LEVELS: usize = 32;

fn limits(args: &AnalyzeRequest) -> Result<Limits> {
    if let Some(l) = args.max_l {
        if l == 0 {
            return Err(Error::param("max-l", l, "L must be at least 1"));
        }
    }
    let work = match args.work_budget {
        Some(w) if !(w.is_finite() && (1.0..=1e15).contains(&w)) => {
            return Err(Error::param(
                "work-budget",
                w,
                "give a number of work units between 1 and 1e15, e.g. 2e8",
            ))
        }
        Some(w) => Some(w as u64),
        None if args.max_l.is_none() => Some(super::budget::DEFAULT_WORK),
        None => None,
    };
    Ok(Limits {
        max_l: args.max_l,
        work,
    })
}

/// Reads μ exactly; a value past the parser's size bound
/// ([`rational::MAX_PARSED_BITS`]) is used as f64, read back as a short
/// rational where it has one.
fn parse_mu(s: &str) -> Result<(f64, Option<BigRational>)> {
    let crate::scheme_args::Real { value: x, exact } = crate::scheme_args::parse_real("mu", s)?;
    if let Some(r) = exact {
        return Ok((rational::to_f64(&r), Some(r)));
    }
    Ok((
        x,
        rational::from_f64_simple(x, super::symbol::MAX_RECOVERED_DEN),
    ))
}

/// Reads `--input`: a `.csv` or `.npy` curve as `subdiv refine` reads it
/// ([`crate::io::read`]), or any other text file with one value or `x,y` per
/// line (commas, semicolons or white space between fields, `#` comments, one
/// header line). The shape check takes 1 or 2 components.
pub fn read_values(path: &Path) -> Result<Curve> {
    let curve = match crate::io::Format::from_path(path) {
        Ok(_) => match crate::io::read(path, false)? {
            crate::data::Data::Curve(c) => c,
            crate::data::Data::Grid(_) => {
                return Err(Error::Shape("the shape check needs a curve".into()))
            }
        },
        Err(_) => read_text_values(path)?,
    };
    if curve.dim > 2 {
        return Err(Error::Shape(format!(
            "{} has {} components per point; the shape check takes one value (f) or two (x, y) per line",
            crate::error::echo_path(path),
            curve.dim
        )));
    }
    Ok(curve)
}

fn read_text_values(path: &Path) -> Result<Curve> {
    let text = crate::io::read_text(path, crate::io::MAX_TEXT_BYTES)?;
    let mut data = Vec::new();
    let mut dim = 0usize;
    let mut first = true;
    for (ln, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|f| !f.is_empty())
            .collect();
        let vals: std::result::Result<Vec<f64>, _> =
            fields.iter().map(|f| f.parse::<f64>()).collect();
        let vals = match vals {
            Ok(v) => v,
            Err(_) if first => {
                first = false;
                continue; // a header line
            }
            Err(_) => {
                return Err(Error::Parse {
                    path: path.into(),
                    reason: format!(
                        "line {}: {} is not one or two numbers",
                        ln + 1,
                        crate::error::quote(line)
                    ),
                })
            }
        };
        first = false;
        if !(1..=2).contains(&vals.len()) {
            return Err(Error::Parse {
                path: path.into(),
                reason: format!(
                    "line {}: expected one value or x,y, found {} fields",
                    ln + 1,
                    vals.len()
                ),
            });
        }
        if dim == 0 {
            dim = vals.len();
        } else if vals.len() != dim {
            return Err(Error::Ragged {
                path: path.into(),
                reason: format!(
                    "line {} has {} fields, earlier lines {dim}",
                    ln + 1,
                    vals.len()
                ),
            });
        }
        if let Some((k, v)) = vals.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFinite {
                location: format!("line {}, column {}", ln + 1, k + 1),
                value: v.to_string(),
            });
        }
        data.extend(vals);
    }
    if dim == 0 {
        return Err(Error::Empty(format!(
            "{} holds no values",
            crate::error::echo_path(path)
        )));
    }
    Curve::new(dim, data)
}

/// A rendered report: the JSON object and the readable table.
#[derive(Debug, Clone)]
pub struct Rendered {
    /// The JSON report (keys in [`super::report`]).
    pub json: Value,
    /// The readable table.
    pub table: String,
}

fn done(obj: Map<String, Value>, table: String) -> Result<Rendered> {
    Ok(Rendered {
        json: Value::Object(obj),
        table,
    })
}

fn with_scheme(name: &str, mut m: Map<String, Value>) -> Map<String, Value> {
    m.insert("scheme".into(), json!(name));
    m
}

/// Computes the report of `subdiv analyze` (the JSON of `--json` and the
/// table) without printing it.
pub fn render(args: &AnalyzeRequest) -> Result<Rendered> {
    if args.paper.is_some() || args.claims.is_some() {
        return run_claims(args);
    }
    let kind = match (args.scheme, &args.mask) {
        (None, Some(_)) | (Some(SchemeKind::Custom), Some(_)) => SchemeKind::Custom,
        (None, None) => SchemeKind::Binary,
        (Some(SchemeKind::Custom), None) => {
            return Err(Error::param(
                "scheme",
                "custom",
                "--scheme custom needs --mask FILE",
            ))
        }
        (Some(k), Some(_)) => {
            return Err(Error::param(
                "mask",
                format!("{k:?}").to_lowercase(),
                "--mask goes with --scheme custom",
            ))
        }
        (Some(k), None) => k,
    };
    if args.levels > MAX_LEVELS {
        return Err(Error::param(
            "levels",
            args.levels,
            format!("at most {MAX_LEVELS}"),
        ));
    }
    if args.sweep_mu.is_some() && kind != SchemeKind::Binary {
        return Err(Error::param(
            "sweep-mu",
            args.sweep_mu.as_deref().unwrap_or(""),
            "μ sweeps are for --scheme binary",
        ));
    }
    match kind {
        SchemeKind::Binary => run_binary(args),
        SchemeKind::Ternary => run_ternary(args),
        SchemeKind::Custom => run_custom(args),
    }
}

fn empirical_part(
    args: &AnalyzeRequest,
    scheme: &Scheme,
    obj: &mut Map<String, Value>,
    table: &mut String,
    ternary: Option<&shape::TernaryShape>,
) -> Result<()> {
    let Some(path) = &args.input else {
        return Ok(());
    };
    let curve = read_values(path)?;
    let f: Vec<f64> = curve
        .data
        .iter()
        .skip(curve.dim - 1)
        .step_by(curve.dim)
        .copied()
        .collect();
    let d: DataShape = shape::data_shape(&f);
    let g = ternary.map(|s| shape::guarantees(s, &d));
    let e = shape::empirical(&curve, scheme, args.levels)?;
    obj.insert("data".into(), report::data_json(&d));
    if let Some(g) = &g {
        obj.insert("guarantees".into(), report::guarantees_json(g));
    }
    obj.insert("empirical".into(), report::empirical_json(&e));
    table.push_str(&table::shape_table(&d, g.as_deref(), &e));
    Ok(())
}

fn run_claims(args: &AnalyzeRequest) -> Result<Rendered> {
    use super::claims;
    let file = match (&args.paper, &args.claims) {
        (Some(p), None) => claims::bundled(p)?,
        (None, Some(path)) => claims::load(path)?,
        _ => {
            return Err(Error::param(
                "claims",
                "--paper and --claims",
                "give one of --paper 000|002 and --claims FILE",
            ))
        }
    };
    let checked = claims::check_all_within(&file, &limits(args)?)?;
    let json = claims::report_json(&file.paper, &checked);
    let table = claims::report_table(&file, &checked);
    Ok(Rendered { json, table })
}

fn run_binary(args: &AnalyzeRequest) -> Result<Rendered> {
    let (m, n) = (args.m, args.n);
    if let Some(range) = &args.sweep_mu {
        let range = sweep::parse_range(range)?;
        if let Some(mu) = &args.mu {
            return Err(Error::param(
                "mu",
                mu,
                "--mu and --sweep-mu exclude each other: drop --mu, or drop --sweep-mu to analyse one μ",
            ));
        }
        let lim = limits(args)?;
        let sw = sweep::sweep_mu(m, n, range, &lim, &args.progress)?;
        let mut obj = Map::new();
        obj.insert("scheme".into(), json!(format!("binary P({m},{n},μ) sweep")));
        obj.insert("sweep".into(), report::sweep_json(&sw));
        return done(obj, table::sweep_table(&sw));
    }
    let (mu, mu_exact) = parse_mu(args.mu.as_deref().unwrap_or("1/10"))?;
    let sch = Scheme::binary(m, n, mu)?;
    let name = format!(
        "binary P({m},{n},{})",
        mu_exact.as_ref().map_or(mu.to_string(), |r| r.to_string())
    );
    let lim = limits(args)?;
    let (mut obj, mut table) = if args.grid {
        let (u, v) = scheme::bivariate_factors(m, n, mu);
        let ex = |a: u32, b: u32| -> Option<ExactMask> {
            // α^a β^b γ_μ exactly: q_{a,b,μ}.
            Some(binary_mask_exact(a, b, mu_exact.as_ref()?))
        };
        let known = [(u, ex(m, 0)), (v, ex(0, n))];
        let a = analyze_mask2(&scheme::bivariate_mask(m, n, mu), Some(known), &lim);
        let title = format!("{name}, bivariate mask α(z1)^m γ_μ(z1) · β(z2)^n γ_μ(z2)");
        (
            with_scheme(&title, report::mask2_json(&a)),
            table::mask2_table(&title, &a),
        )
    } else {
        let exact = mu_exact.as_ref().map(|r| binary_mask_exact(m, n, r));
        let a = analyze_mask(&scheme::binary_mask(m, n, mu), exact.as_ref(), &lim);
        (
            with_scheme(&name, report::mask_json(&a)),
            table::mask_table(&name, &a),
        )
    };
    empirical_part(args, &sch, &mut obj, &mut table, None)?;
    done(obj, table)
}

fn run_ternary(args: &AnalyzeRequest) -> Result<Rendered> {
    let sch = Scheme::ternary(args.beta0)?;
    let lim = limits(args)?;
    let sh = shape::ternary_shape(args.beta0, args.levels)?;
    let name = sch.describe();
    let (mut obj, mut table) = if args.grid {
        let g = super::analysis::ternary_limit_gamma();
        let u = scheme::ternary_mask(rational::to_f64(&g));
        let e = Some(ternary_mask_exact(&g));
        let a = analyze_mask2(
            &crate::mask::Mask2::outer(&u, &u),
            Some([(u.clone(), e.clone()), (u, e)]),
            &lim,
        );
        let title = format!("{name}: tensor-product mask of the stationary limit (γ = 1/27)");
        let mut o = with_scheme(&name, report::mask2_json(&a));
        o.insert(
            "analysed_mask".into(),
            json!("tensor product of the stationary limit, γ = 1/27"),
        );
        let mut t = table::mask2_table(&title, &a);
        t.push_str(&table::ternary_table(&sh));
        o.insert("ternary".into(), report::ternary_json(&sh, None));
        (o, t)
    } else {
        let ta = analyze_ternary(args.beta0, args.levels, &lim)?;
        let mut o = with_scheme(&name, report::mask_json(&ta.limit));
        o.insert("analysed_mask".into(), json!("stationary limit, γ = 1/27"));
        o.insert("notes".into(), json!(TERNARY_NOTES));
        o.insert("ternary".into(), report::ternary_json(&sh, Some(&ta)));
        let mut t = table::mask_table(
            &format!("{name}: stationary limit (γ = 1/27), which every level approaches"),
            &ta.limit,
        );
        for n in TERNARY_NOTES {
            t.push_str(&format!("  note: {n}\n"));
        }
        t.push_str(&table::ternary_table(&sh));
        for (k, (b, g, a)) in ta.levels.iter().enumerate() {
            t.push_str(&level_line(k, *b, *g, a));
        }
        (o, t)
    };
    empirical_part(args, &sch, &mut obj, &mut table, Some(&sh))?;
    done(obj, table)
}

/// What the ternary report's numbers refer to.
pub const TERNARY_NOTES: [&str; 2] = [
    "the top-level analysis is of the stationary limit γ = 1/27 (Hassan et al.'s scheme, μ = 1/10); the non-stationary scheme inherits its smoothness by asymptotic equivalence (Beccari, Casciola, Romani 2007), which is not re-proved here",
    "each level mask is also analysed as if it were a stationary scheme (ternary.levels[].mask); those numbers bound no property of the non-stationary scheme",
];

fn level_line(k: usize, b: f64, g: f64, a: &MaskAnalysis) -> String {
    let ck = match (a.continuity.k, a.continuity.l) {
        (Some(c), Some(l)) => format!("C^{c} (L = {l})"),
        _ => "no C^0 proof".into(),
    };
    format!(
        "  level mask {k} (β = {b:.6}, γ = {g:.7}) as a stationary scheme: generation {}, reproduction {}, {ck}, Hölder {} ≤ s ≤ {}\n",
        a.facts.generation_degree,
        a.facts.reproduction_degree,
        a.holder.lower.map_or("-".into(), |x| format!("{x:.5}")),
        a.holder.upper.map_or("-".into(), |x| format!("{x:.5}"))
    )
}

fn run_custom(args: &AnalyzeRequest) -> Result<Rendered> {
    let path = args.mask.as_ref().expect("checked by run");
    let (sch, exact) = crate::custom::load_custom_exact(path, args.allow_nonconvergent)?;
    let name = format!("{} from {}", sch.describe(), crate::error::echo_path(path));
    let Scheme::Custom(masks) = &sch else {
        unreachable!("load_custom returns Scheme::Custom")
    };
    let (mut obj, mut table) = match masks {
        CustomMasks::Curve(v) => {
            let lim = limits(args)?.share(1.0 / v.len() as f64);
            // Masks written exactly (strings, integers) are analysed exactly.
            let all: Vec<MaskAnalysis> = v
                .iter()
                .enumerate()
                .map(|(k, m)| {
                    let e = exact.get(k).cloned().flatten().map(|coeffs| ExactMask {
                        arity: m.arity,
                        lo: m.lo,
                        coeffs,
                    });
                    analyze_mask(m, e.as_ref(), &lim)
                })
                .collect();
            let last = all.last().expect("at least one mask");
            let mut o = with_scheme(&name, report::mask_json(last));
            let mut t = table::mask_table(&format!("{name}: the last (repeating) mask"), last);
            if all.len() > 1 {
                o.insert(
                    "level_masks".into(),
                    Value::Array(
                        all.iter()
                            .map(|a| Value::Object(report::mask_json(a)))
                            .collect(),
                    ),
                );
                for (k, a) in all.iter().enumerate().take(all.len() - 1) {
                    t.push_str(&table::mask_table(&format!("level mask {k}"), a));
                }
            }
            (o, t)
        }
        CustomMasks::Grid(v) => {
            let lim = limits(args)?.share(1.0 / v.len() as f64);
            let all: Vec<_> = v.iter().map(|m| analyze_mask2(m, None, &lim)).collect();
            let last = all.last().expect("at least one mask");
            let mut o = with_scheme(&name, report::mask2_json(last));
            let mut t = table::mask2_table(&format!("{name}: the last (repeating) mask"), last);
            if all.len() > 1 {
                o.insert(
                    "level_masks".into(),
                    Value::Array(
                        all.iter()
                            .map(|a| Value::Object(report::mask2_json(a)))
                            .collect(),
                    ),
                );
                for (k, a) in all.iter().enumerate().take(all.len() - 1) {
                    t.push_str(&table::mask2_table(&format!("level mask {k}"), a));
                }
            }
            (o, t)
        }
    };
    if args.input.is_some() && !sch.supports_curves() {
        return Err(Error::Shape(
            "--input holds curve data, but this custom mask is 2D".into(),
        ));
    }
    empirical_part(args, &sch, &mut obj, &mut table, None)?;
    done(obj, table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_read_the_flags_text_and_name_unknown_fields() {
        let r: AnalyzeRequest = serde_json::from_str(
            r#"{"scheme": "ternary", "beta0": "13/2", "levels": "3", "max_l": 2, "work_budget": "2e8"}"#,
        )
        .unwrap();
        assert_eq!(r.scheme, Some(SchemeKind::Ternary));
        assert_eq!((r.beta0, r.levels, r.max_l), (6.5, 3, Some(2)));
        assert_eq!(r.work_budget, Some(2e8));
        let r: AnalyzeRequest = serde_json::from_str(r#"{"mu": 0.1, "m": 2}"#).unwrap();
        assert_eq!((r.mu.as_deref(), r.m), (Some("0.1"), 2));
        let e = serde_json::from_str::<AnalyzeRequest>(r#"{"max-l": 2}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `max-l`"), "{e}");
        let e = serde_json::from_str::<AnalyzeRequest>(r#"{"beta0": "x"}"#).unwrap_err();
        assert!(e.to_string().contains("beta0"), "{e}");
        let e = serde_json::from_str::<AnalyzeRequest>(r#"{"scheme": "quaternary"}"#).unwrap_err();
        assert!(e.to_string().contains("`binary`"), "{e}");
    }
}
