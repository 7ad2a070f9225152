//! Custom masks from JSON (SPEC §2.4).
//!
//! ```json
//! { "arity": 2,
//!   "masks": [ { "lo": 0, "coeffs": [0.125, 0.375, 0.375, 0.125] } ] }
//! ```
//!
//! - `arity` (integer ≥ 2) applies to every mask.
//! - `masks` is a list of level masks (level 0 first; the last one repeats for
//!   deeper levels); a single `"mask": {…}` may stand instead.
//! - A 1D mask has `"lo": integer` (the exponent of the first coefficient) and
//!   `"coeffs": [a_lo, …, a_hi]`.
//! - A 2D mask has `"lo": [lo1, lo2]` and `"coeffs": [[…], …]`, one inner list
//!   per exponent of `z1` (array axis 0, rows), all of one length.
//! - A coefficient is a JSON number or a string holding a decimal or a
//!   rational `"p/q"` (e.g. `"-1/16"`), so masks can be written exactly.
//! - All masks must be of one dimension. Every mask must satisfy the sum rules
//!   unless the caller opts out (`--allow-nonconvergent`).

use crate::error::{Error, Result};
use crate::mask::{Mask1, Mask2};
use crate::scheme::{CustomMasks, Scheme};
use num_rational::BigRational;
use serde_json::Value;
use std::path::Path;

fn number(v: &Value, what: &str) -> std::result::Result<f64, String> {
    let x = match v {
        Value::Number(n) => n.as_f64().ok_or_else(|| format!("{what}: not a number"))?,
        Value::String(s) => parse_rational(s).ok_or_else(|| {
            format!(
                "{what}: {} is neither a number nor a rational p/q",
                crate::error::quote(s)
            )
        })?,
        _ => {
            return Err(format!(
                "{what}: expected a number or a string like \"1/16\""
            ))
        }
    };
    if !x.is_finite() {
        return Err(format!("{what}: {x} is not finite"));
    }
    Ok(x)
}

/// Parses `"3.5"`, `"-1/16"` or `"1e-3"` ([`crate::scheme_args::Real::parse_value`]).
pub fn parse_rational(s: &str) -> Option<f64> {
    crate::scheme_args::Real::parse_value(s)
}

fn int(v: &Value, what: &str) -> std::result::Result<i64, String> {
    v.as_i64()
        .ok_or_else(|| format!("{what}: expected an integer"))
}

enum Parsed {
    One(Mask1),
    Two(Mask2),
}

fn parse_mask(v: &Value, arity: usize, k: usize) -> std::result::Result<Parsed, String> {
    let lo = v.get("lo").ok_or(format!("mask {k}: missing \"lo\""))?;
    let coeffs = v
        .get("coeffs")
        .and_then(Value::as_array)
        .ok_or(format!("mask {k}: missing \"coeffs\" list"))?;
    if coeffs.is_empty() {
        return Err(format!("mask {k}: \"coeffs\" is empty"));
    }
    match lo {
        Value::Array(l) => {
            if l.len() != 2 {
                return Err(format!("mask {k}: a 2D \"lo\" is [lo1, lo2]"));
            }
            let lo = [int(&l[0], "lo[0]")?, int(&l[1], "lo[1]")?];
            let mut rows = Vec::with_capacity(coeffs.len());
            for (i, row) in coeffs.iter().enumerate() {
                let row = row
                    .as_array()
                    .ok_or(format!("mask {k}: row {i} of a 2D mask must be a list"))?;
                rows.push(
                    row.iter()
                        .enumerate()
                        .map(|(j, x)| number(x, &format!("mask {k}, coeffs[{i}][{j}]")))
                        .collect::<std::result::Result<Vec<_>, _>>()?,
                );
            }
            Mask2::from_rows(arity, lo, &rows)
                .map(Parsed::Two)
                .map_err(|e| format!("mask {k}: {e}"))
        }
        _ => {
            let lo = int(lo, &format!("mask {k}: \"lo\""))?;
            let c = coeffs
                .iter()
                .enumerate()
                .map(|(j, x)| number(x, &format!("mask {k}, coeffs[{j}]")))
                .collect::<std::result::Result<Vec<_>, _>>()?;
            Mask1::new(arity, lo, c)
                .map(Parsed::One)
                .map_err(|e| format!("mask {k}: {e}"))
        }
    }
}

/// Parses the JSON text (at most [`MAX_MASK_BYTES`]) of a custom scheme;
/// `origin` names it in errors.
pub fn parse_custom(text: &str, origin: &Path, allow_nonconvergent: bool) -> Result<Scheme> {
    let err = |reason: String| Error::Parse {
        path: origin.to_path_buf(),
        reason,
    };
    if text.len() as u64 > MAX_MASK_BYTES {
        return Err(err(format!(
            "the mask is {} bytes, over the limit of {MAX_MASK_BYTES}",
            text.len()
        )));
    }
    let v: Value = serde_json::from_str(text).map_err(|e| err(format!("invalid JSON: {e}")))?;
    let arity = v
        .get("arity")
        .and_then(Value::as_u64)
        .ok_or_else(|| err("missing integer \"arity\" (2 for binary, 3 for ternary, …)".into()))?;
    if !(2..=16).contains(&arity) {
        return Err(err(format!("arity must be 2..=16, got {arity}")));
    }
    let list: Vec<&Value> = match (v.get("masks"), v.get("mask")) {
        (Some(Value::Array(a)), _) => a.iter().collect(),
        (None, Some(m)) => vec![m],
        _ => return Err(err("expected \"masks\": [ … ] or \"mask\": { … }".into())),
    };
    if list.is_empty() {
        return Err(err("\"masks\" is empty".into()));
    }
    let parsed = list
        .iter()
        .enumerate()
        .map(|(k, m)| parse_mask(m, arity as usize, k))
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(err)?;
    let masks = if parsed.iter().all(|p| matches!(p, Parsed::One(_))) {
        CustomMasks::Curve(
            parsed
                .into_iter()
                .map(|p| match p {
                    Parsed::One(m) => m,
                    Parsed::Two(_) => unreachable!(),
                })
                .collect(),
        )
    } else if parsed.iter().all(|p| matches!(p, Parsed::Two(_))) {
        CustomMasks::Grid(
            parsed
                .into_iter()
                .map(|p| match p {
                    Parsed::Two(m) => m,
                    Parsed::One(_) => unreachable!(),
                })
                .collect(),
        )
    } else {
        return Err(err("masks mix 1D and 2D; use one kind".into()));
    };
    if !allow_nonconvergent {
        match &masks {
            CustomMasks::Curve(v) => v.iter().try_for_each(Mask1::check_sum_rules)?,
            CustomMasks::Grid(v) => v.iter().try_for_each(Mask2::check_sum_rules)?,
        }
    }
    Ok(Scheme::Custom(masks))
}

/// The largest mask file read, in bytes (64 MiB: a 1000×1000 mask written
/// with 17 significant digits takes about 20 MB). JSON nesting is bounded by
/// `serde_json`'s recursion limit of 128 (a mask nests 4 deep).
pub const MAX_MASK_BYTES: u64 = 64 << 20;

/// Reads and parses a custom scheme file of at most [`MAX_MASK_BYTES`].
pub fn load_custom(path: &Path, allow_nonconvergent: bool) -> Result<Scheme> {
    let text = crate::io::read_text(path, MAX_MASK_BYTES)?;
    parse_custom(&text, path, allow_nonconvergent)
}

/// [`load_custom`], with the exact coefficients of each 1D mask written
/// exactly ([`exact_curve_coeffs`]), for the analysis.
pub fn load_custom_exact(
    path: &Path,
    allow_nonconvergent: bool,
) -> Result<(Scheme, Vec<Option<Vec<BigRational>>>)> {
    let text = crate::io::read_text(path, MAX_MASK_BYTES)?;
    let scheme = parse_custom(&text, path, allow_nonconvergent)?;
    Ok((scheme, exact_curve_coeffs(&text)))
}

/// The exact coefficients of each 1D mask of a custom scheme's JSON `text`
/// (one entry per mask, in order), where every coefficient of that mask is
/// written exactly: as a string (a decimal or `"p/q"`, read by
/// [`crate::scheme_args::Real::parse`]) or as a JSON integer. `None` for a
/// mask with any other JSON number (a double, taken as given) or a
/// coefficient too long to hold exactly, and for 2D masks. Call it on text
/// that [`parse_custom`] accepted.
pub fn exact_curve_coeffs(text: &str) -> Vec<Option<Vec<BigRational>>> {
    let Ok(v) = serde_json::from_str::<Value>(text) else {
        return Vec::new();
    };
    let list: Vec<&Value> = match (v.get("masks"), v.get("mask")) {
        (Some(Value::Array(a)), _) => a.iter().collect(),
        (None, Some(m)) => vec![m],
        _ => Vec::new(),
    };
    let exact = |c: &Value| match c {
        Value::String(s) => crate::scheme_args::Real::parse(s)?.exact,
        Value::Number(n) => n.as_i64().map(|i| BigRational::from_integer(i.into())),
        _ => None,
    };
    list.iter()
        .map(|m| {
            if m.get("lo").is_some_and(Value::is_array) {
                return None;
            }
            m.get("coeffs")?.as_array()?.iter().map(exact).collect()
        })
        .collect()
}
