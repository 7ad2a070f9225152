//! Exact rationals are [`num_rational::BigRational`]; this module holds only
//! what that crate does not do.
//!
//! - [`parse`]: decimals (`"-0.125"`, `"1.5e-3"`) and `"p/q"` of two decimals,
//!   read exactly (the crate's `FromStr` takes integers `p/q` only), with a
//!   size bound ([`MAX_PARSED_BITS`]) that keeps parsing cheap on hostile
//!   input (the analysis bounds the masks it works on exactly separately:
//!   [`crate::analyze::symbol::MAX_EXACT_BITS`]);
//! - [`from_f64_simple`]: the simplest rational with a bounded denominator
//!   that rounds to a given double (the crate's `approximate_float` stops at
//!   an error tolerance instead, and may return a rational that does not round
//!   back to the double);
//! - [`to_f64`]: the nearest double (the crate's `ToPrimitive::to_f64` rounds
//!   correctly and never fails for `BigRational`; this only unwraps it);
//! - [`sqrt_exact`]: the rational square root when there is one;
//! - [`int`] and [`frac`]: short constructors for small constants.
//!
//! These are plain functions, not a wrapper type: `BigRational` already has
//! exact arithmetic, ordering, hashing and the `p/q` display that the CLI
//! prints (an integer prints without `/1`), so a newtype would only forward.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{Pow, Signed, ToPrimitive, Zero};

/// The largest numerator and denominator, in bits, that [`parse`] returns.
///
/// 1023 bits keep the value and its reciprocal finite as f64, so an exact
/// value and the double read from the same text never disagree by an
/// overflow, and keep every parsed number about the size of a double's exact
/// value ([`crate::analyze::rigor::q_of`]). Longer texts parse as doubles only (`None`
/// here), as texts too long for `i128` did before the analysis used arbitrary
/// precision.
pub const MAX_PARSED_BITS: u64 = 1023;

/// The most digits (after leading zeros) and the largest power of ten that
/// [`parse`] reads from one decimal as written, checked before any big number
/// is built (`1e999999999` would take long to build only to be refused).
/// Texts past these are refused even where they would reduce to a small
/// value (a 1 with 2000 zeros, then `e-2000`).
const MAX_PARSED_DIGITS: usize = 1100;

/// The integer `n`.
pub fn int(n: i64) -> BigRational {
    BigRational::from_integer(n.into())
}

/// `num/den` in lowest terms; panics when `den == 0` (for constants).
pub fn frac(num: i64, den: i64) -> BigRational {
    BigRational::new(num.into(), den.into())
}

/// The nearest double to `q` (ties to even; ±∞ beyond the f64 range).
pub fn to_f64(q: &BigRational) -> f64 {
    q.to_f64().expect("a BigRational always converts to f64")
}

/// The exact square root when `q` is the square of a rational.
pub fn sqrt_exact(q: &BigRational) -> Option<BigRational> {
    if q.is_negative() {
        return None;
    }
    // In lowest terms, q is a square iff its numerator and denominator are.
    let root = |n: &BigInt| Some(n.sqrt()).filter(|s| s * s == *n);
    Some(BigRational::new(root(q.numer())?, root(q.denom())?))
}

/// Parses `"p/q"`, an integer, or a decimal such as `"-0.125"` or `"1.5e-3"`,
/// exactly (no detour through f64). `None` for anything else, for `q = 0`,
/// and for values whose numerator or denominator in lowest terms exceeds
/// [`MAX_PARSED_BITS`].
pub fn parse(s: &str) -> Option<BigRational> {
    let r = match s.trim().split_once('/') {
        Some((p, q)) => {
            let q = parse_decimal(q)?;
            if q.is_zero() {
                return None;
            }
            parse_decimal(p)? / q
        }
        None => parse_decimal(s)?,
    };
    (r.numer().bits() <= MAX_PARSED_BITS && r.denom().bits() <= MAX_PARSED_BITS).then_some(r)
}

fn parse_decimal(s: &str) -> Option<BigRational> {
    let s = s.trim();
    let (mant, exp) = match s.find(['e', 'E']) {
        Some(k) => (&s[..k], s[k + 1..].parse::<i64>().ok()?),
        None => (s, 0),
    };
    let (neg, mant) = match mant.strip_prefix('-') {
        Some(m) => (true, m),
        None => (false, mant.strip_prefix('+').unwrap_or(mant)),
    };
    let (ip, fp) = mant.split_once('.').unwrap_or((mant, ""));
    if ip.is_empty() && fp.is_empty() {
        return None;
    }
    if !ip.chars().chain(fp.chars()).all(|c| c.is_ascii_digit()) {
        return None;
    }
    let digits = format!("{ip}{fp}");
    let digits = digits.trim_start_matches('0');
    let scale = exp.checked_sub(fp.len() as i64)?;
    if digits.len() > MAX_PARSED_DIGITS || scale.unsigned_abs() > MAX_PARSED_DIGITS as u64 {
        return None;
    }
    let mut num: BigInt = if digits.is_empty() {
        BigInt::zero()
    } else {
        digits.parse().ok()?
    };
    if neg {
        num = -num;
    }
    let p10: BigInt = Pow::pow(BigInt::from(10), scale.unsigned_abs());
    Some(if scale >= 0 {
        BigRational::from_integer(num * p10)
    } else {
        BigRational::new(num, p10)
    })
}

/// The simplest rational `p/q` with `q ≤ max_den` that rounds to exactly `x`
/// (found among the continued-fraction convergents of `x`), if any.
///
/// This is how the analysis reads a double such as `0.1` or `-0.0625` as
/// the rational the user meant; a double with no such short form stays
/// inexact. The convergents are computed in `i128`, which `max_den` and the
/// 2^53 bound on `|p|` keep far from overflow (checked all the same).
pub fn from_f64_simple(x: f64, max_den: i128) -> Option<BigRational> {
    if !x.is_finite() || x.abs() > 1e15 {
        return None;
    }
    if x == x.trunc() {
        return Some(BigRational::from_integer((x as i64).into()));
    }
    let (mut h0, mut h1): (i128, i128) = (0, 1);
    let (mut k0, mut k1): (i128, i128) = (1, 0);
    let mut y = x;
    for _ in 0..64 {
        let a = y.floor();
        if a.abs() > 1e18 {
            return None;
        }
        let ai = a as i128;
        let h2 = ai.checked_mul(h1)?.checked_add(h0)?;
        let k2 = ai.checked_mul(k1)?.checked_add(k0)?;
        if k2 > max_den {
            return None;
        }
        if (h2 as f64) / (k2 as f64) == x && h2.unsigned_abs() < (1 << 53) {
            return Some(BigRational::new(h2.into(), k2.into()));
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = y - a;
        if frac == 0.0 {
            return None;
        }
        y = 1.0 / frac;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_exactly() {
        assert_eq!(parse("0.1"), Some(frac(1, 10)));
        assert_eq!(parse("-1/16"), Some(frac(-1, 16)));
        assert_eq!(parse(" 1.5e-3 "), Some(frac(3, 2000)));
        assert_eq!(parse("2e2"), Some(int(200)));
        assert_eq!(parse("0.5/0.25"), Some(int(2)));
        assert_eq!(parse("-0"), Some(int(0)));
        assert_eq!(parse("000.000"), Some(int(0)));
        for bad in [
            "abc", "1/0", "", ".", "-", "1e", "e5", "1.2.3", "0x10", "1/2/3",
        ] {
            assert!(parse(bad).is_none(), "{bad:?}");
        }
    }

    #[test]
    fn parse_is_bounded() {
        // beyond i128 but within the bound: exact now
        let big = parse("1e300").unwrap();
        assert_eq!(
            big,
            BigRational::from_integer(Pow::pow(BigInt::from(10), 300u32))
        );
        assert_eq!(to_f64(&big), 1e300);
        let small = parse("-1.25e-300").unwrap();
        assert_eq!(to_f64(&small), -1.25e-300);
        // 2^1023 has 1024 bits; 2^1023 − 1 has 1023
        let p: BigInt = Pow::pow(BigInt::from(2), 1023u32);
        assert!(parse(&p.to_string()).is_none());
        assert!(parse(&(&p - BigInt::from(1)).to_string()).is_some());
        assert!(parse(&format!("1/{p}")).is_none());
        // huge exponents are refused before any big number is built
        for s in [
            "1e999999999",
            "1e-999999999",
            "1e99999999999999999999",
            "1e400",
        ] {
            assert!(parse(s).is_none(), "{s}");
        }
        // leading zeros and cancelling exponents do not count as size
        let zeros = format!("{}1e-5", "0".repeat(2000));
        assert_eq!(parse(&zeros), Some(frac(1, 100_000)));
    }

    #[test]
    fn arithmetic_helpers() {
        assert_eq!(sqrt_exact(&frac(25, 9)), Some(frac(5, 3)));
        assert_eq!(sqrt_exact(&int(2)), None);
        assert_eq!(sqrt_exact(&frac(-1, 4)), None);
        assert_eq!(sqrt_exact(&int(0)), Some(int(0)));
        // correct rounding, checked against Rust's own decimal parser (which
        // rounds correctly) on decimals whose parts are far beyond 2^53
        for s in [
            "0.1234567890123456789012345678901",
            "-9.999999999999999999999999999e-20",
            "3.1415926535897932384626433832795028841971",
            "1.00000000000000011102230246251565404236316680908203125",
            "1.602176634e-290",
            "-6.02214076e23",
        ] {
            assert_eq!(to_f64(&parse(s).unwrap()), s.parse::<f64>().unwrap(), "{s}");
        }
        assert_eq!(frac(6, -4).to_string(), "-3/2");
        assert_eq!(int(-7).to_string(), "-7");
    }

    #[test]
    fn recovers_simple_rationals_from_doubles() {
        assert_eq!(from_f64_simple(0.1, 1 << 20), Some(frac(1, 10)));
        assert_eq!(
            from_f64_simple(-13.0 / 180.0, 1 << 20),
            Some(frac(-13, 180))
        );
        assert_eq!(from_f64_simple(3.0, 1 << 20), Some(int(3)));
        assert_eq!(from_f64_simple(std::f64::consts::PI, 1 << 20), None);
        assert_eq!(from_f64_simple(f64::NAN, 1 << 20), None);
    }
}
