//! A small exact rational type on `i128`, with checked arithmetic.
//!
//! The analysis uses it where it is cheap: sum rules, factor counting and
//! derivatives of symbols with modest denominators, and norms of short
//! products. Every operation returns `None` on overflow, and the caller falls
//! back to f64 with an explicit tolerance or error bound.

use std::cmp::Ordering;
use std::fmt;

/// `num/den` in lowest terms with `den > 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Ratio {
    num: i128,
    den: i128,
}

/// Greatest common divisor of `|a|` and `|b|` (0 only when both are 0).
pub fn gcd(a: i128, b: i128) -> i128 {
    let (mut a, mut b) = (a.unsigned_abs(), b.unsigned_abs());
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a as i128
}

impl Ratio {
    /// Zero.
    pub const ZERO: Ratio = Ratio { num: 0, den: 1 };
    /// One.
    pub const ONE: Ratio = Ratio { num: 1, den: 1 };

    /// `num/den` reduced; `None` when `den == 0` or on overflow.
    pub fn new(num: i128, den: i128) -> Option<Ratio> {
        if den == 0 {
            return None;
        }
        let g = gcd(num, den).max(1);
        let (mut n, mut d) = (num / g, den / g);
        if d < 0 {
            n = n.checked_neg()?;
            d = d.checked_neg()?;
        }
        Some(Ratio { num: n, den: d })
    }

    /// The integer `n`.
    pub fn int(n: i128) -> Ratio {
        Ratio { num: n, den: 1 }
    }

    /// The numerator (sign carrier).
    pub fn num(self) -> i128 {
        self.num
    }

    /// The denominator (positive).
    pub fn den(self) -> i128 {
        self.den
    }

    /// Whether the value is 0.
    pub fn is_zero(self) -> bool {
        self.num == 0
    }

    /// `self + o`.
    pub fn checked_add(self, o: Ratio) -> Option<Ratio> {
        let g = gcd(self.den, o.den);
        let (bd, dd) = (self.den / g, o.den / g);
        let n = self
            .num
            .checked_mul(dd)?
            .checked_add(o.num.checked_mul(bd)?)?;
        Ratio::new(n, self.den.checked_mul(dd)?)
    }

    /// `self − o`.
    pub fn checked_sub(self, o: Ratio) -> Option<Ratio> {
        self.checked_add(o.checked_neg()?)
    }

    /// `self · o`.
    pub fn checked_mul(self, o: Ratio) -> Option<Ratio> {
        let g1 = gcd(self.num, o.den).max(1);
        let g2 = gcd(o.num, self.den).max(1);
        let n = (self.num / g1).checked_mul(o.num / g2)?;
        let d = (self.den / g2).checked_mul(o.den / g1)?;
        Ratio::new(n, d)
    }

    /// `self / o`; `None` when `o` is 0.
    pub fn checked_div(self, o: Ratio) -> Option<Ratio> {
        if o.num == 0 {
            return None;
        }
        self.checked_mul(Ratio::new(o.den, o.num)?)
    }

    /// `−self`.
    pub fn checked_neg(self) -> Option<Ratio> {
        Some(Ratio {
            num: self.num.checked_neg()?,
            den: self.den,
        })
    }

    /// `|self|`.
    pub fn checked_abs(self) -> Option<Ratio> {
        Some(Ratio {
            num: self.num.checked_abs()?,
            den: self.den,
        })
    }

    /// The nearest f64 (two roundings at most when the parts exceed 2^53).
    pub fn to_f64(self) -> f64 {
        self.num as f64 / self.den as f64
    }

    /// The exact square root when `self` is the square of a rational.
    pub fn sqrt_exact(self) -> Option<Ratio> {
        if self.num < 0 {
            return None;
        }
        let n = isqrt(self.num as u128)?;
        let d = isqrt(self.den as u128)?;
        Ratio::new(n as i128, d as i128)
    }

    /// Parses `"p/q"`, an integer, or a decimal such as `"-0.125"` or
    /// `"1.5e-3"`, exactly (no detour through f64).
    pub fn parse(s: &str) -> Option<Ratio> {
        let s = s.trim();
        if let Some((p, q)) = s.split_once('/') {
            let p = Ratio::parse(p)?;
            let q = Ratio::parse(q)?;
            return p.checked_div(q);
        }
        let (mant, exp) = match s.find(['e', 'E']) {
            Some(k) => (&s[..k], s[k + 1..].parse::<i32>().ok()?),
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
        let mut num: i128 = 0;
        for c in digits.chars() {
            num = num.checked_mul(10)?.checked_add((c as u8 - b'0') as i128)?;
        }
        let scale = exp - fp.len() as i32;
        let p10 = 10i128.checked_pow(scale.unsigned_abs())?;
        let mut r = if scale >= 0 {
            Ratio::int(num.checked_mul(p10)?)
        } else {
            Ratio::new(num, p10)?
        };
        if neg {
            r = r.checked_neg()?;
        }
        Some(r)
    }

    /// The simplest rational `p/q` with `q ≤ max_den` that rounds to exactly `x`
    /// (found among the continued-fraction convergents of `x`), if any.
    ///
    /// This is how the analysis reads a double such as `0.1` or `-0.0625` as
    /// the rational the user meant; a double with no such short form stays
    /// inexact.
    pub fn from_f64_simple(x: f64, max_den: i128) -> Option<Ratio> {
        if !x.is_finite() || x.abs() > 1e15 {
            return None;
        }
        if x == x.trunc() {
            return Some(Ratio::int(x as i128));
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
                return Ratio::new(h2, k2);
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
}

fn isqrt(n: u128) -> Option<u128> {
    let mut r = (n as f64).sqrt() as u128;
    while r.checked_mul(r)? > n {
        r -= 1;
    }
    while (r + 1).checked_mul(r + 1).is_some_and(|s| s <= n) {
        r += 1;
    }
    (r * r == n).then_some(r)
}

impl PartialOrd for Ratio {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ratio {
    fn cmp(&self, o: &Self) -> Ordering {
        // Cross-multiplication in i128 could overflow; compare by the sign of the difference
        // when possible, else fall back to f64 (only reached for huge parts).
        match (self.num.checked_mul(o.den), o.num.checked_mul(self.den)) {
            (Some(a), Some(b)) => a.cmp(&b),
            _ => self.to_f64().total_cmp(&o.to_f64()),
        }
    }
}

impl fmt::Display for Ratio {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.den == 1 {
            write!(f, "{}", self.num)
        } else {
            write!(f, "{}/{}", self.num, self.den)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_arith() {
        let a = Ratio::parse("0.1").unwrap();
        assert_eq!(a, Ratio::new(1, 10).unwrap());
        assert_eq!(Ratio::parse("-1/16").unwrap(), Ratio::new(-1, 16).unwrap());
        assert_eq!(
            Ratio::parse("1.5e-3").unwrap(),
            Ratio::new(3, 2000).unwrap()
        );
        assert_eq!(Ratio::parse("2e2").unwrap(), Ratio::int(200));
        assert!(Ratio::parse("abc").is_none());
        assert!(Ratio::parse("1/0").is_none());
        let s = a.checked_add(Ratio::new(1, 15).unwrap()).unwrap();
        assert_eq!(s, Ratio::new(1, 6).unwrap());
        assert_eq!(Ratio::new(25, 9).unwrap().sqrt_exact(), Ratio::new(5, 3));
        assert_eq!(Ratio::new(2, 1).unwrap().sqrt_exact(), None);
    }

    #[test]
    fn recovers_simple_rationals_from_doubles() {
        assert_eq!(Ratio::from_f64_simple(0.1, 1 << 20), Ratio::new(1, 10));
        assert_eq!(
            Ratio::from_f64_simple(-13.0 / 180.0, 1 << 20),
            Ratio::new(-13, 180)
        );
        assert_eq!(Ratio::from_f64_simple(3.0, 1 << 20), Some(Ratio::int(3)));
        assert_eq!(Ratio::from_f64_simple(std::f64::consts::PI, 1 << 20), None);
    }
}
