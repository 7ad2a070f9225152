//! The bounds of a claims file, checked before any claim is computed: the
//! file's size, the number of claims, every list and number in them, every
//! size a check allocates from (n, levels, exponents), the order of every
//! interval, and the total work the file asks for ([`validate`]). The text a
//! report repeats from the file (paper, title, id, where, claimed) is escaped
//! and cut ([`tidy`]).

use super::claims_format::{num, Check, ClaimsFile, Lin, MuSet};
use crate::error::{excerpt, excerpt_within, Error, Result};
use crate::scheme::{MAX_M, MAX_N};

/// The largest claims file read, in bytes (the bundled ones are under 20 KB).
pub const MAX_CLAIMS_BYTES: u64 = 1 << 20;

/// The most claims in one file.
pub const MAX_CLAIMS: usize = 1000;

/// The most entries of any list in a claim (m, n, μ values, table rows,
/// inequalities, terms, the parts of an `all`).
pub const MAX_LIST: usize = 256;

/// The longest number text, in characters (longer ones are refused, not
/// read as doubles).
pub const MAX_NUMBER_CHARS: usize = 100;

/// The largest `n` of a ternary shape claim: the adversarial search refines
/// 16 points `n + 1` times, 16·3^(n+1) points.
pub const MAX_TERNARY_SHAPE_N: usize = 8;

/// The largest level count of a paper's shown data, and the most values in it.
pub const MAX_SHOWN_LEVELS: usize = 6;
/// The most values of a paper's shown data.
pub const MAX_SHOWN_VALUES: usize = 4096;

/// The largest exponent of γ or B in an inequality term.
pub const MAX_EXPONENT: u32 = 64;

/// The most work one claims run may ask for, in work units: the number of
/// mask analyses a file asks for times the work budget of each (the
/// per-mask budget of a plain analysis, `--work-budget`), plus its other
/// computations ([`cost`]). The bundled papers ask for a few percent of it.
pub const MAX_TOTAL_WORK: u64 = 200_000_000_000;

/// Work units charged for a computation that is not a mask analysis (a
/// table entry, an inequality evaluation, a separability test).
const SMALL: u64 = 10_000;

/// Cut lengths, in characters as shown, of the texts a report repeats.
pub const MAX_ID_CHARS: usize = 64;
/// Cut length of `where` and of `paper`.
pub const MAX_WHERE_CHARS: usize = 120;
/// Cut length of `claimed` and of `title`.
pub const MAX_CLAIMED_CHARS: usize = 300;

fn refuse(what: impl std::fmt::Display) -> Error {
    Error::Shape(format!("claims file: {what}"))
}

fn list<T>(v: &[T], what: &str) -> Result<()> {
    if v.len() > MAX_LIST {
        return Err(refuse(format!(
            "{what} has {} entries; at most {MAX_LIST}",
            v.len()
        )));
    }
    Ok(())
}

/// Reads a number after checking its length (the message shows an excerpt).
pub fn number(s: &str) -> Result<num_rational::BigRational> {
    if s.chars().count() > MAX_NUMBER_CHARS {
        return Err(refuse(format!(
            "the number \"{}\" is longer than {MAX_NUMBER_CHARS} characters",
            excerpt(s)
        )));
    }
    num(s)
}

fn lin(l: &Lin) -> Result<()> {
    number(&l.c)?;
    number(&l.m)?;
    number(&l.n)?;
    Ok(())
}

fn mn(m: &[u32], n: &[u32]) -> Result<u64> {
    list(m, "m")?;
    list(n, "n")?;
    if let Some(x) = m.iter().find(|&&x| x > MAX_M) {
        return Err(refuse(format!("m = {x}; at most {MAX_M}")));
    }
    if let Some(x) = n.iter().find(|&&x| x > MAX_N) {
        return Err(refuse(format!("n = {x}; at most {MAX_N}")));
    }
    Ok(m.len() as u64 * n.len() as u64)
}

/// The number of μ a set yields, after checking its numbers and order.
fn mu_set(mu: &MuSet) -> Result<u64> {
    let interval = |a: &str, b: &str, open: bool| -> Result<u64> {
        let (lo, hi) = (number(a)?, number(b)?);
        if lo >= hi {
            let kind = if lo == hi { "empty" } else { "reversed" };
            return Err(refuse(format!(
                "the μ interval {}{}, {}{} is {kind}: give lo < hi (a single μ is {{\"values\": [..]}})",
                if open { '(' } else { '[' },
                excerpt(a),
                excerpt(b),
                if open { ')' } else { ']' }
            )));
        }
        Ok(if open { 17 } else { 19 })
    };
    match mu {
        MuSet::Values(v) => {
            list(v, "mu values")?;
            if v.is_empty() {
                return Err(refuse("an empty list of μ values"));
            }
            for s in v {
                number(s)?;
            }
            Ok(v.len() as u64)
        }
        MuSet::Open([a, b]) => interval(a, b, true),
        MuSet::Closed([a, b]) => interval(a, b, false),
        MuSet::Any(true) => Ok(super::claims_format::ANY_MU.len() as u64),
        MuSet::Any(false) => Err(refuse("\"any\": false names no μ; use \"values\"")),
        MuSet::Formula(l) => lin(l).map(|_| 1),
    }
}

fn numbers(v: &[String], what: &str) -> Result<()> {
    list(v, what)?;
    v.iter().try_for_each(|s| number(s).map(|_| ()))
}

/// The γ interval of an inequality, `"(a, b]"` and the like, with a < b.
fn gamma_interval(s: &str) -> Result<()> {
    let t = s.trim();
    let bad = || {
        refuse(format!(
            "\"{}\" is not an interval such as \"(1/90, 1/27]\"",
            excerpt(s)
        ))
    };
    if !(t.starts_with('(') || t.starts_with('[')) || !(t.ends_with(')') || t.ends_with(']')) {
        return Err(bad());
    }
    let inner = t.get(1..t.len() - 1).ok_or_else(bad)?;
    let (a, b) = inner.split_once(',').ok_or_else(bad)?;
    if number(a.trim())? >= number(b.trim())? {
        return Err(refuse(format!(
            "the γ interval \"{}\" is empty or reversed",
            excerpt(s)
        )));
    }
    Ok(())
}

/// Checks one claim's check against the bounds and returns the work it
/// asks for, with `per_mask` units for each mask analysis.
pub fn cost(c: &Check, per_mask: u64) -> Result<u64> {
    let w = per_mask.max(SMALL);
    Ok(match c {
        Check::All { checks } => {
            list(checks, "all")?;
            let mut t = 0u64;
            for part in checks {
                t = t.saturating_add(cost(part, per_mask)?);
            }
            t
        }
        Check::HolderIncreases { m, n, mu } => mn(m, n)? * mu_set(mu)? * w,
        Check::Continuity { grid, m, n, mu, k } => {
            lin(k)?;
            let cases = mn(m, n)? * mu_set(mu)? + 2;
            cases * if *grid { 2 } else { 1 } * w
        }
        Check::Holder {
            m,
            n,
            mu,
            k,
            lower,
            upper,
        } => {
            for l in [k, lower, upper].into_iter().flatten() {
                lin(l)?;
            }
            mn(m, n)? * mu_set(mu)? * w
        }
        Check::Generation {
            m, n, mu, degree, ..
        } => {
            lin(degree)?;
            mn(m, n)? * mu_set(mu)? * SMALL
        }
        Check::Reproduction { m, n, mu, tau, .. } => {
            list(tau, "tau")?;
            tau.iter().try_for_each(lin)?;
            mn(m, n)? * mu_set(mu)? * SMALL
        }
        Check::MaskProduct { m, n, mu } | Check::Separable { m, n, mu, .. } => {
            mn(m, n)? * mu_set(mu)? * SMALL
        }
        Check::Interpolating { m, n } => mn(m, n)? * SMALL,
        Check::ContinuityAtMost { m, n, mu, k } => {
            lin(k)?;
            mn(m, n)? * mu_set(mu)? * w
        }
        Check::MaskPrinted { m, n, rows } => {
            mn(&[*m], &[*n])?;
            list(rows, "rows")?;
            for r in rows {
                list(r, "a row")?;
                for e in r {
                    numbers(e, "an entry")?;
                }
            }
            SMALL * rows.len() as u64
        }
        Check::Monotone {
            m,
            n,
            mu,
            bound,
            data,
            ..
        } => {
            mn(&[*m], &[*n])?;
            if let Some(b) = bound {
                if b != "-1/mu" {
                    return Err(refuse(format!(
                        "monotone: bound \"{}\" is not understood (the one known bound is \"-1/mu\")",
                        excerpt(b)
                    )));
                }
            }
            let mut t = mu_set(mu)? * SMALL;
            if let Some(d) = data {
                number(&d.mu)?;
                let values: usize = d.values.iter().map(Vec::len).sum();
                if d.levels > MAX_SHOWN_LEVELS || values > MAX_SHOWN_VALUES {
                    return Err(refuse(format!(
                        "shown data: {} levels and {values} values; at most {MAX_SHOWN_LEVELS} levels and {MAX_SHOWN_VALUES} values",
                        d.levels
                    )));
                }
                d.boundary.parse::<crate::boundary::Boundary>()?;
                // Refined size grows by 4 per level.
                t = t.saturating_add(values as u64 * 4u64.pow(d.levels as u32) * 100);
            }
            t
        }
        Check::TernaryTable {
            beta0,
            beta,
            gamma,
            lambda,
            nu,
        } => {
            number(beta0)?;
            for (v, what) in [
                (beta, "beta"),
                (gamma, "gamma"),
                (lambda, "lambda"),
                (nu, "nu"),
            ] {
                numbers(v, what)?;
            }
            SMALL
        }
        Check::TernaryLimits { lambda, nu } => {
            number(lambda)?;
            number(nu)?;
            SMALL
        }
        Check::Beta0Ranges {
            positivity,
            convexity,
        } => {
            number(positivity)?;
            number(convexity)?;
            SMALL
        }
        Check::WeightsSum {} => SMALL,
        Check::Hids { mu, weights } => {
            number(mu)?;
            list(weights, "weights")?;
            for (a, b) in weights {
                number(a)?;
                number(b)?;
            }
            SMALL
        }
        Check::TernaryHolder { value, .. } => {
            number(value)?;
            w
        }
        Check::Inequalities { bound, items } => {
            if !matches!(bound.as_str(), "lambda" | "nu") {
                number(bound)?;
            }
            list(items, "items")?;
            for it in items {
                list(&it.terms, "terms")?;
                for (c, a, b) in &it.terms {
                    number(c)?;
                    if *a > MAX_EXPONENT || *b > MAX_EXPONENT {
                        return Err(refuse(format!(
                            "inequality {}: exponent past {MAX_EXPONENT}",
                            excerpt(&it.label)
                        )));
                    }
                }
                if !matches!(it.rel.as_str(), ">" | "<" | ">=" | "<=") {
                    return Err(refuse(format!(
                        "relation \"{}\": use >, >=, < or <=",
                        excerpt(&it.rel)
                    )));
                }
                gamma_interval(&it.gamma)?;
            }
            SMALL * items.len() as u64
        }
        Check::TernaryShape { shape, beta0, n } => {
            number(beta0)?;
            if !matches!(shape.as_str(), "positivity" | "monotonicity" | "convexity") {
                return Err(refuse(format!(
                    "shape \"{}\": use positivity, monotonicity or convexity",
                    excerpt(shape)
                )));
            }
            list(n, "n")?;
            if let Some(x) = n.iter().find(|&&x| x > MAX_TERNARY_SHAPE_N) {
                return Err(refuse(format!(
                    "ternary shape n = {x}; at most {MAX_TERNARY_SHAPE_N}"
                )));
            }
            // 256 data sets of 16 points refined n + 1 times, four taps a point.
            n.iter()
                .map(|&x| 256 * 16 * 4 * 3u64.pow(x as u32 + 1))
                .sum::<u64>()
        }
    })
}

/// Checks every bound of a parsed claims file and returns the total work it
/// asks for with `per_mask` work units per mask analysis; refuses a file
/// past [`MAX_TOTAL_WORK`].
pub fn validate(f: &ClaimsFile, per_mask: u64) -> Result<u64> {
    if f.claims.len() > MAX_CLAIMS {
        return Err(refuse(format!(
            "{} claims; at most {MAX_CLAIMS}",
            f.claims.len()
        )));
    }
    let mut total = 0u64;
    for c in &f.claims {
        let w = cost(&c.check, per_mask).map_err(|e| match e {
            Error::Shape(r) => Error::Shape(format!(
                "{r} (claim {})",
                excerpt_within(&c.id, MAX_ID_CHARS)
            )),
            other => other,
        })?;
        total = total.saturating_add(w);
    }
    if total > MAX_TOTAL_WORK {
        return Err(refuse(format!(
            "the claims ask for about {total:.2e} work units ({} mask analyses of up to {per_mask} units each, and the rest); the total is capped at {MAX_TOTAL_WORK:.0e}: split the file or lower --work-budget",
            total / per_mask.max(SMALL),
            total = total as f64,
            MAX_TOTAL_WORK = MAX_TOTAL_WORK as f64
        )));
    }
    Ok(total)
}

/// The texts a report repeats from the file, escaped ([`crate::error::is_unsafe`])
/// and cut to [`MAX_ID_CHARS`], [`MAX_WHERE_CHARS`] and [`MAX_CLAIMED_CHARS`].
pub fn tidy(mut f: ClaimsFile) -> ClaimsFile {
    f.paper = excerpt_within(&f.paper, MAX_WHERE_CHARS);
    f.title = excerpt_within(&f.title, MAX_CLAIMED_CHARS);
    for c in &mut f.claims {
        c.id = excerpt_within(&c.id, MAX_ID_CHARS);
        c.at = excerpt_within(&c.at, MAX_WHERE_CHARS);
        c.claimed = excerpt_within(&c.claimed, MAX_CLAIMED_CHARS);
    }
    f
}
