//! The one parser for scheme arguments, shared by `subdiv refine`, `subdiv
//! render` (`--overlay`, `--overlay-mu`), `subdiv analyze` and the library.
//!
//! | argument | grammar | example |
//! |---|---|---|
//! | a real (μ, β0) | a decimal (`0.1`, `-1e-3`) or a rational `p/q` of two decimals | `1/10`, `-1/16` |
//! | a μ list | reals separated by commas | `0,1/20,0.2` |
//! | a scheme | `P(m,n,mu)` or `binary(m,n,mu)`; `T(beta0)` or `ternary(beta0)` | `P(1,0,1/10)`, `T(6)` |
//!
//! A real keeps both its f64 value and its exact value ([`Real::exact`], a
//! [`BigRational`] read by [`crate::analyze::rational::parse`], absent past
//! its size bound of [`crate::analyze::rational::MAX_PARSED_BITS`] bits),
//! which the analysis uses for exact sum rules. The f64 value is the decimal's
//! correctly rounded value, and for `p/q` the f64 quotient of the two (so
//! `1/10` is the same f64 as `0.1`). Non-finite values (`nan`, `inf`) parse,
//! so that the scheme's own check ([`crate::scheme::check_binary`],
//! [`crate::scheme::check_beta0`]) names the parameter and its domain.
//!
//! Arguments are at most [`MAX_ARG_LEN`] bytes; longer ones are refused
//! before they are looked at, and every message quotes the argument through
//! [`crate::error::quote`] (a short excerpt, control characters escaped).

use crate::error::{quote, Error, Result};
use crate::rational;
use crate::scheme::Scheme;
use num_rational::BigRational;
use std::str::FromStr;

/// How a front end spells the keywords [`check_custom_only`] names.
#[derive(Debug, Clone, Copy)]
pub struct Spelling {
    /// The mask keyword (`--mask`, `mask=`).
    pub mask: &'static str,
    /// The keyword accepting masks that break the sum rules
    /// (`--allow-nonconvergent`, `allow_nonconvergent=`).
    pub allow_nonconvergent: &'static str,
    /// The custom scheme (`--scheme custom`, `scheme="custom"`).
    pub custom: &'static str,
}

impl Spelling {
    /// The command line's flags.
    pub const CLI: Spelling = Spelling {
        mask: "--mask",
        allow_nonconvergent: "--allow-nonconvergent",
        custom: "--scheme custom",
    };
    /// The Python package's keywords.
    pub const PYTHON: Spelling = Spelling {
        mask: "mask=",
        allow_nonconvergent: "allow_nonconvergent=",
        custom: "scheme=\"custom\"",
    };
}

/// Refuses a mask (or the acceptance of non-convergent masks) given with a
/// scheme other than `custom`, which would silently ignore it: one rule for
/// every front end, named as `names` spells it.
pub fn check_custom_only(
    custom: bool,
    mask: bool,
    allow_nonconvergent: bool,
    names: Spelling,
) -> Result<()> {
    let stray = if custom {
        None
    } else if mask {
        Some(names.mask)
    } else if allow_nonconvergent {
        Some(names.allow_nonconvergent)
    } else {
        None
    };
    match stray {
        Some(flag) => Err(Error::Usage(format!(
            "{flag} applies only to {}",
            names.custom
        ))),
        None => Ok(()),
    }
}

/// The longest scheme argument read, in bytes (a μ list of a few hundred
/// values fits; nothing legitimate comes close).
pub const MAX_ARG_LEN: usize = 4096;

/// A real number from the command line or a mask file.
///
/// Not `Copy`: the exact value is a heap-allocated big rational.
#[derive(Debug, Clone, PartialEq)]
pub struct Real {
    /// Its value as f64.
    pub value: f64,
    /// Its exact value, unless the numerator or denominator in lowest terms
    /// has more than [`rational::MAX_PARSED_BITS`] bits.
    pub exact: Option<BigRational>,
}

impl Real {
    /// Parses `"3.5"`, `"-1/16"`, `"1e-3"` (surrounding spaces allowed), or
    /// `None` when the text is neither a decimal nor `p/q` with `q ≠ 0`.
    pub fn parse(s: &str) -> Option<Real> {
        Some(Real {
            value: Real::parse_value(s)?,
            exact: rational::parse(s),
        })
    }

    /// The f64 value that [`Real::parse`] reads, without building the exact
    /// value: for callers that keep only the double (each coefficient of a
    /// mask file, `subdiv refine`'s parameters).
    pub fn parse_value(s: &str) -> Option<f64> {
        let s = s.trim();
        if s.len() > MAX_ARG_LEN {
            return None;
        }
        Some(match s.split_once('/') {
            Some((p, q)) => {
                let p: f64 = p.trim().parse().ok()?;
                let q: f64 = q.trim().parse().ok()?;
                if q == 0.0 {
                    return None;
                }
                p / q
            }
            None => s.parse().ok()?,
        })
    }
}

impl std::fmt::Display for Real {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.exact {
            Some(r) => write!(f, "{r}"),
            None => write!(f, "{}", self.value),
        }
    }
}

fn too_long(name: &str, s: &str) -> Option<Error> {
    (s.len() > MAX_ARG_LEN).then(|| {
        Error::param(
            name,
            s,
            format!(
                "the argument is {} bytes long, over the limit of {MAX_ARG_LEN}",
                s.len()
            ),
        )
    })
}

/// Parses the real `s` given for parameter `name` (e.g. `"mu"`), with an
/// [`Error::InvalidParameter`] that says what is accepted.
pub fn parse_real(name: &str, s: &str) -> Result<Real> {
    if let Some(e) = too_long(name, s) {
        return Err(e);
    }
    Real::parse(s).ok_or_else(|| {
        Error::param(
            name,
            s,
            "expected a decimal or a rational p/q, e.g. 0.1 or 1/16",
        )
    })
}

/// Parses a comma-separated list of reals given for `name`.
pub fn parse_real_list(name: &str, s: &str) -> Result<Vec<Real>> {
    if let Some(e) = too_long(name, s) {
        return Err(e);
    }
    s.split(',')
        .enumerate()
        .map(|(k, t)| {
            Real::parse(t).ok_or_else(|| {
                Error::param(
                    name,
                    s,
                    format!(
                        "entry {} ({}) is not a decimal or p/q; write numbers separated by commas, e.g. 0,1/20,0.2",
                        k + 1,
                        quote(t.trim())
                    ),
                )
            })
        })
        .collect()
}

/// A scheme written as in the papers: `P(m,n,mu)` (also `binary(m,n,mu)`)
/// or `T(beta0)` (also `ternary(beta0)`); names are case-insensitive.
#[derive(Debug, Clone, PartialEq)]
pub enum SchemeArg {
    /// The binary family P(m, n, μ).
    Binary {
        /// Power of α.
        m: u32,
        /// Power of β.
        n: u32,
        /// Tension μ.
        mu: Real,
    },
    /// The ternary 4-point scheme from β0.
    Ternary {
        /// Initial tension β0.
        beta0: Real,
    },
}

impl SchemeArg {
    /// Parses `s`; `flag` names the argument in errors (e.g. `"overlay"`).
    /// Only the syntax is checked here; [`SchemeArg::scheme`] checks the domain.
    pub fn parse(flag: &str, s: &str) -> Result<SchemeArg> {
        if let Some(e) = too_long(flag, s) {
            return Err(e);
        }
        let bad = |why: &str| {
            Error::param(
                flag,
                s,
                format!("{why}; write P(m,n,mu) for the binary family or T(beta0) for the ternary scheme, e.g. P(1,0,1/10) or T(6)"),
            )
        };
        let t = s.trim();
        let open = t.find('(').ok_or_else(|| bad("no '('"))?;
        let inner = t[open + 1..]
            .strip_suffix(')')
            .ok_or_else(|| bad("it must end with ')'"))?;
        let args: Vec<&str> = inner.split(',').map(str::trim).collect();
        let int = |what: &str, x: &str| -> Result<u32> {
            x.parse::<u32>()
                .map_err(|_| bad(&format!("{what} = {} is not a whole number ≥ 0", quote(x))))
        };
        let real = |what: &str, x: &str| -> Result<Real> {
            Real::parse(x)
                .ok_or_else(|| bad(&format!("{what} = {} is not a decimal or p/q", quote(x))))
        };
        match (
            t[..open].trim().to_ascii_lowercase().as_str(),
            args.as_slice(),
        ) {
            ("p" | "binary", [m, n, mu]) => Ok(SchemeArg::Binary {
                m: int("m", m)?,
                n: int("n", n)?,
                mu: real("mu", mu)?,
            }),
            ("t" | "ternary", [b]) => Ok(SchemeArg::Ternary {
                beta0: real("beta0", b)?,
            }),
            ("p" | "binary", _) => Err(bad("P takes three arguments (m, n, mu)")),
            ("t" | "ternary", _) => Err(bad("T takes one argument (beta0)")),
            _ => Err(bad("unknown scheme name")),
        }
    }

    /// The scheme, validated ([`Scheme::binary`], [`Scheme::ternary`]).
    pub fn scheme(&self) -> Result<Scheme> {
        match self {
            SchemeArg::Binary { m, n, mu } => Scheme::binary(*m, *n, mu.value),
            SchemeArg::Ternary { beta0 } => Scheme::ternary(beta0.value),
        }
    }
}

/// Parses and validates a scheme written as `P(m,n,mu)` or `T(beta0)`.
pub fn parse_scheme(flag: &str, s: &str) -> Result<Scheme> {
    SchemeArg::parse(flag, s)?.scheme()
}

impl FromStr for Real {
    type Err = Error;
    fn from_str(s: &str) -> Result<Real> {
        parse_real("value", s)
    }
}

impl FromStr for SchemeArg {
    type Err = Error;
    fn from_str(s: &str) -> Result<SchemeArg> {
        SchemeArg::parse("scheme", s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_decimal_and_rational() {
        let r = Real::parse("1/10").unwrap();
        assert_eq!(r.value, 0.1);
        assert_eq!(r.exact, Some(rational::frac(1, 10)));
        let r = Real::parse(" -1/16 ").unwrap();
        assert_eq!(r.value, -0.0625);
        assert_eq!(r.exact, Some(rational::frac(-1, 16)));
        let r = Real::parse("0.1").unwrap();
        assert_eq!(r.value, 0.1);
        assert_eq!(r.exact, Some(rational::frac(1, 10)));
        // far beyond i128, still exact
        let r = Real::parse("-1e300").unwrap();
        assert_eq!(r.value, -1e300);
        assert_eq!(r.exact.as_ref().map(rational::to_f64), Some(-1e300));
        assert_eq!(r.to_string(), format!("-1{}", "0".repeat(300)));
        // past the size bound: the f64 stays, the exact value is absent
        let r = Real::parse("1e400").unwrap();
        assert_eq!((r.value, r.exact), (f64::INFINITY, None));
        let r = Real::parse("1e-400").unwrap();
        assert_eq!((r.value, r.exact), (0.0, None));
        assert!(Real::parse("nan").unwrap().value.is_nan());
        for bad in ["", "abc", "1/0", "1/", "/2", "1/2/3", "0x10", "1,2"] {
            assert!(Real::parse(bad).is_none(), "{bad:?}");
        }
    }

    #[test]
    fn schemes() {
        let s = parse_scheme("overlay", "P(1,0,1/10)").unwrap();
        assert_eq!(s, Scheme::binary(1, 0, 0.1).unwrap());
        let s = parse_scheme("overlay", " binary( 2 , 1 , -1/16 ) ").unwrap();
        assert_eq!(s, Scheme::binary(2, 1, -0.0625).unwrap());
        assert_eq!(
            parse_scheme("overlay", "T(6)").unwrap(),
            Scheme::ternary(6.0).unwrap()
        );
        assert_eq!(
            parse_scheme("overlay", "ternary(9/4)").unwrap(),
            Scheme::ternary(2.25).unwrap()
        );
        for bad in [
            "P(1,0)",
            "T()",
            "Q(1)",
            "P(1,0,0.1",
            "P(-1,0,0.1)",
            "T(-1)",
            "P(1,0,nan)",
        ] {
            let e = parse_scheme("overlay", bad).unwrap_err().to_string();
            assert!(
                e.contains("overlay") || e.contains("beta0") || e.contains("mu"),
                "{bad}: {e}"
            );
        }
    }

    #[test]
    fn lists_and_lengths() {
        let v = parse_real_list("overlay-mu", "0, 1/20,0.2").unwrap();
        let vals: Vec<f64> = v.iter().map(|r| r.value).collect();
        assert_eq!(vals, [0.0, 0.05, 0.2]);
        let e = parse_real_list("overlay-mu", "0,x,1")
            .unwrap_err()
            .to_string();
        assert!(e.contains("entry 2"), "{e}");
        let long = "1".repeat(MAX_ARG_LEN + 1);
        let e = parse_real("mu", &long).unwrap_err().to_string();
        assert!(e.contains("over the limit") && e.len() < 300, "{e}");
    }
}
