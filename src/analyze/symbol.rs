//! Algebraic facts read off a univariate symbol `a(z)` of arity `r`.
//!
//! - **Sum rules**: every phase sums to 1, i.e. `σ_r(z) = 1 + z + … + z^{r−1}`
//!   divides `a(z)` and `a(1) = r`.
//! - **Polynomial generation**: the degree is the number `N` of factors `σ_r`
//!   in `a` minus one (`(1+z)` for binary, `(1+z+z²)` for ternary masks).
//! - **Polynomial reproduction** (Conti & Hormann 2011): with the shift
//!   `τ = a'(1)/a(1)` (`= a'(1)/r`), the scheme reproduces `Π_d` when it
//!   generates `Π_d` and `D^j a(1) = r·τ(τ−1)…(τ−j+1)` for `j = 0..=d`; fine
//!   index `i` then sits at coarse parameter `(i − τ)/r`.
//!
//! Everything is computed exactly in [`BigRational`] arithmetic when the mask has an
//! exact rational form ([`ExactMask`]), whatever the size of its numbers, else
//! in f64 with the relative tolerance [`crate::mask::SUM_RULE_TOL`]
//! (documented in each result's `exact` flag). On the f64 path a factor σ_r
//! is accepted when the division leaves a remainder within that tolerance,
//! so the facts (and the smoothness results built on the quotients) are
//! those of the mask with exactly those factors, within `1e-9` of the one
//! given: approximate, and reported so.

use crate::mask::{Mask1, SUM_RULE_TOL};
use crate::rational::{self, frac, int, to_f64};
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Zero};

/// A univariate mask with exact rational coefficients.
#[derive(Debug, Clone, PartialEq)]
pub struct ExactMask {
    /// The refinement factor r ≥ 2.
    pub arity: usize,
    /// Exponent of `coeffs[0]`.
    pub lo: i64,
    /// Coefficients `a_lo ..= a_hi`.
    pub coeffs: Vec<BigRational>,
}

/// Largest denominator accepted when reading a double as a rational
/// ([`rational::from_f64_simple`]).
pub const MAX_RECOVERED_DEN: i128 = 1 << 20;

/// The most bits of a numerator or denominator of an [`ExactMask`]
/// coefficient that the analysis works with exactly (the size of the `i128`
/// parts it was limited to before it used arbitrary precision).
///
/// The exact certificates of the Hölder bounds multiply products of L
/// transition matrices built from these coefficients; their cost grows with
/// the coefficients' size, and the work budget ([`super::Limits`]) does not
/// count it. Past this bound the mask's factors, sum rules, generation and
/// reproduction are still exact, but its regularity bounds are computed on
/// the exact quotients rounded to f64, and reported as approximate. Measured
/// (opt-level 2, a shared machine): `--m 32 --n 16` with a μ of two 124-bit
/// parts took 88 s exactly and takes 0.1 s this way; `--mu 1/10`, within the
/// bound, takes the 3–7 s it took with `i128`.
pub const MAX_EXACT_BITS: u64 = 127;

impl ExactMask {
    /// Whether every coefficient's numerator and denominator (in lowest
    /// terms) has at most [`MAX_EXACT_BITS`] bits.
    pub fn within_size_bound(&self) -> bool {
        self.coeffs
            .iter()
            .all(|c| c.numer().bits() <= MAX_EXACT_BITS && c.denom().bits() <= MAX_EXACT_BITS)
    }

    /// The f64 mask with the nearest doubles.
    pub fn to_mask(&self) -> Mask1 {
        Mask1 {
            arity: self.arity,
            lo: self.lo,
            coeffs: self.coeffs.iter().map(to_f64).collect(),
        }
    }

    /// Reads each coefficient of `m` as the simplest rational that rounds to it
    /// (denominator ≤ [`MAX_RECOVERED_DEN`]). `None` when some coefficient has
    /// no such form, or when the rational mask breaks sum rules that the f64
    /// mask meets (the reading would then change the analysis).
    pub fn recover(m: &Mask1) -> Option<ExactMask> {
        let coeffs = m
            .coeffs
            .iter()
            .map(|&c| rational::from_f64_simple(c, MAX_RECOVERED_DEN))
            .collect::<Option<Vec<_>>>()?;
        let e = ExactMask {
            arity: m.arity,
            lo: m.lo,
            coeffs,
        };
        if m.check_sum_rules().is_ok() && e.phase_sums().iter().any(|s| !s.is_one()) {
            return None;
        }
        Some(e)
    }

    /// The product of two exact masks (arity of `self`).
    pub fn mul(&self, o: &ExactMask) -> ExactMask {
        ExactMask {
            arity: self.arity,
            lo: self.lo + o.lo,
            coeffs: poly_mul_exact(&self.coeffs, &o.coeffs),
        }
    }

    /// `self^k`.
    pub fn pow(&self, k: u32) -> ExactMask {
        let mut out = ExactMask {
            arity: self.arity,
            lo: 0,
            coeffs: vec![BigRational::one()],
        };
        for _ in 0..k {
            out = out.mul(self);
        }
        out
    }

    /// Phase sums `Σ_t a_{p + r t}`.
    pub fn phase_sums(&self) -> Vec<BigRational> {
        let r = self.arity as i64;
        let mut s = vec![BigRational::zero(); self.arity];
        for (k, c) in self.coeffs.iter().enumerate() {
            let p = (self.lo + k as i64).rem_euclid(r) as usize;
            s[p] += c;
        }
        s
    }
}

/// The exact binary mask q_{m,n,μ}(z) = α^m β^n γ_μ of SPEC §2.1.
pub fn binary_mask_exact(m: u32, n: u32, mu: &BigRational) -> ExactMask {
    let q = |v: &[(i64, i64)]| ExactMask {
        arity: 2,
        lo: 0,
        coeffs: v.iter().map(|&(p, d)| frac(p, d)).collect(),
    };
    let alpha = q(&[(1, 2), (1, 2)]);
    let beta = alpha.mul(&q(&[(-1, 8), (10, 8), (-1, 8)]));
    let eight_mu = int(8) * mu;
    let mid = int(2) - int(16) * mu;
    let tail = ExactMask {
        arity: 2,
        lo: 0,
        coeffs: vec![eight_mu.clone(), mid, eight_mu],
    };
    let gamma = alpha.pow(3).mul(&tail);
    alpha.pow(m).mul(&beta.pow(n)).mul(&gamma)
}

/// The exact ternary mask of SPEC §2.3 for a rational γ.
pub fn ternary_mask_exact(gamma: &BigRational) -> ExactMask {
    let w = |c: i64, s: i64| (int(c) * gamma + int(s)) / int(60);
    let (a0, a1, a2, a3) = (w(-90, -1), w(90, 43), w(90, 17), w(-90, 1));
    let z = BigRational::zero();
    ExactMask {
        arity: 3,
        lo: -5,
        coeffs: vec![
            a3.clone(),
            a0.clone(),
            z.clone(),
            a2.clone(),
            a1.clone(),
            BigRational::one(),
            a1,
            a2,
            z,
            a0,
            a3,
        ],
    }
}

pub(crate) fn poly_mul_exact(a: &[BigRational], b: &[BigRational]) -> Vec<BigRational> {
    let mut c = vec![BigRational::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        if x.is_zero() {
            continue;
        }
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

/// `p/σ_r` by `p(z)(1 − z) = (1 − z^r) q(z)`; `None` if σ_r does not divide `p`.
fn divide_sigma_exact(p: &[BigRational], r: usize) -> Option<Vec<BigRational>> {
    if p.len() < r {
        return None;
    }
    let n = p.len() - 1;
    let deg_q = n + 1 - r;
    let zero = BigRational::zero();
    let mut q = vec![BigRational::zero(); n + 2];
    for k in 0..=n + 1 {
        let ck = p.get(k).unwrap_or(&zero);
        let ck1 = k.checked_sub(1).map_or(&zero, |j| &p[j]);
        let prev = k.checked_sub(r).map_or(&zero, |j| &q[j]);
        q[k] = ck - ck1 + prev;
    }
    if q[deg_q + 1..].iter().any(|x| !x.is_zero()) {
        return None;
    }
    q.truncate(deg_q + 1);
    Some(q)
}

/// `p/σ_r` in f64; `None` when the remainder exceeds `SUM_RULE_TOL·Σ|p|`.
fn divide_sigma_f64(p: &[f64], r: usize) -> Option<Vec<f64>> {
    if p.len() < r {
        return None;
    }
    let n = p.len() - 1;
    let deg_q = n + 1 - r;
    let scale: f64 = p
        .iter()
        .map(|x| x.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let mut q = vec![0.0; n + 2];
    for k in 0..=n + 1 {
        let ck = if k <= n { p[k] } else { 0.0 };
        let ck1 = if k >= 1 { p[k - 1] } else { 0.0 };
        let prev = if k >= r { q[k - r] } else { 0.0 };
        q[k] = ck - ck1 + prev;
    }
    if q[deg_q + 1..]
        .iter()
        .any(|x| x.abs() > SUM_RULE_TOL * scale)
    {
        return None;
    }
    q.truncate(deg_q + 1);
    Some(q)
}

/// A symbol with its factors σ_r divided out: `quotients[j] = a/σ_r^j`,
/// `j = 0..=N`, each with `lo` of `a` (the division keeps the lowest exponent).
#[derive(Debug, Clone)]
pub struct Factored {
    /// The refinement factor r.
    pub arity: usize,
    /// Lowest exponent of `a` (and of every quotient).
    pub lo: i64,
    /// `a/σ^j` in f64 for `j = 0..=N`.
    pub quotients: Vec<Vec<f64>>,
    /// The same exactly, when the mask is rational.
    pub exact: Option<Vec<Vec<BigRational>>>,
}

impl Factored {
    /// Divides out every factor σ_r of `mask` (exactly when `exact` is given).
    pub fn new(mask: &Mask1, exact: Option<&ExactMask>) -> Factored {
        let r = mask.arity;
        if let Some(e) = exact {
            let mut qs = vec![e.coeffs.clone()];
            while let Some(q) = divide_sigma_exact(qs.last().expect("nonempty"), r) {
                qs.push(q);
            }
            return Factored {
                arity: r,
                lo: e.lo,
                quotients: qs.iter().map(|q| q.iter().map(to_f64).collect()).collect(),
                exact: Some(qs),
            };
        }
        let mut qs = vec![mask.coeffs.clone()];
        while let Some(q) = divide_sigma_f64(qs.last().expect("nonempty"), r) {
            if q.iter().all(|&x| x == 0.0) {
                break;
            }
            qs.push(q);
        }
        Factored {
            arity: r,
            lo: mask.lo,
            quotients: qs,
            exact: None,
        }
    }

    /// The same quotients in f64 only (the exact ones dropped), for the
    /// regularity bounds of masks past [`MAX_EXACT_BITS`].
    pub fn rounded(&self) -> Factored {
        Factored {
            arity: self.arity,
            lo: self.lo,
            quotients: self.quotients.clone(),
            exact: None,
        }
    }

    /// The number N of factors σ_r.
    pub fn factors(&self) -> usize {
        self.quotients.len() - 1
    }
}

/// The algebraic facts of one univariate mask.
#[derive(Debug, Clone, PartialEq)]
pub struct SymbolFacts {
    /// The refinement factor r.
    pub arity: usize,
    /// True when every fact below was computed in exact rational arithmetic.
    pub exact: bool,
    /// `Σ_t a_{p + r t}` for each phase p.
    pub phase_sums: Vec<f64>,
    /// Every phase sums to 1 (exactly, or within `SUM_RULE_TOL` when inexact).
    pub sum_rules: bool,
    /// N, the number of factors σ_r(z) = 1 + z + … + z^{r−1} of the symbol.
    pub sigma_factors: usize,
    /// N − 1: the largest degree of polynomials the scheme generates (−1: none).
    pub generation_degree: i64,
    /// The largest degree of polynomials the scheme reproduces (−1: none).
    pub reproduction_degree: i64,
    /// The parameter shift τ = a'(1)/a(1).
    pub tau: f64,
    /// τ as an exact rational, when exact.
    pub tau_exact: Option<BigRational>,
}

/// Computes [`SymbolFacts`] of `mask`, given its factorisation.
pub fn symbol_facts(mask: &Mask1, exact: Option<&ExactMask>, f: &Factored) -> SymbolFacts {
    let r = mask.arity;
    let exact_sums = exact.map(|e| e.phase_sums());
    let (phase_sums, sum_rules) = match &exact_sums {
        Some(s) => (s.iter().map(to_f64).collect(), s.iter().all(One::is_one)),
        None => (mask.phase_sums(), mask.check_sum_rules().is_ok()),
    };
    let n = f.factors();
    // Sum rules are "σ divides a and a(1) = r"; a mask can have factors σ and
    // still be scaled wrongly, and then it generates nothing.
    let generation_degree = if sum_rules { n as i64 - 1 } else { -1 };
    let tau = mask.centre();
    let exact_rep = exact.and_then(|e| {
        let t = exact_tau(e)?;
        let d = exact_reproduction(e, &t, generation_degree);
        Some((t, d))
    });
    let (tau_exact, reproduction_degree) = match exact_rep {
        Some((t, d)) => (Some(t), d),
        None => (None, f64_reproduction(mask, tau, generation_degree)),
    };
    SymbolFacts {
        arity: r,
        exact: exact_sums.is_some() && f.exact.is_some() && tau_exact.is_some(),
        phase_sums,
        sum_rules,
        sigma_factors: n,
        generation_degree,
        reproduction_degree,
        tau: tau_exact.as_ref().map_or(tau, to_f64),
        tau_exact,
    }
}

/// `a'(1)/a(1)`; `None` when `a(1) = 0`.
fn exact_tau(e: &ExactMask) -> Option<BigRational> {
    let mut s0 = BigRational::zero();
    let mut s1 = BigRational::zero();
    for (k, c) in e.coeffs.iter().enumerate() {
        s0 += c;
        s1 += c * int(e.lo + k as i64);
    }
    (!s0.is_zero()).then(|| s1 / s0)
}

/// Largest `d ≤ gen` with `D^j a(1) = r (τ)_j` for `j ≤ d`, exponents shifted
/// by ⌊τ⌋ to keep the falling factorials small (the conditions are shift-invariant).
fn exact_reproduction(e: &ExactMask, tau: &BigRational, gen: i64) -> i64 {
    if gen < 0 {
        return -1;
    }
    let shift = BigRational::from_integer(tau.numer().div_floor(tau.denom()));
    let t = tau - &shift;
    let r = int(e.arity as i64);
    let mut d = -1;
    for j in 0..=gen as u32 {
        let mut lhs = BigRational::zero();
        for (k, c) in e.coeffs.iter().enumerate() {
            let l = int(e.lo + k as i64) - &shift;
            lhs += c * falling_exact(&l, j);
        }
        let rhs = &r * falling_exact(&t, j);
        if lhs != rhs {
            break;
        }
        d = j as i64;
    }
    d
}

fn falling_exact(x: &BigRational, j: u32) -> BigRational {
    (0..j).fold(BigRational::one(), |p, h| p * (x - int(h as i64)))
}

fn falling(x: f64, j: u32) -> f64 {
    (0..j).fold(1.0, |p, h| p * (x - h as f64))
}

fn f64_reproduction(mask: &Mask1, tau: f64, gen: i64) -> i64 {
    if gen < 0 {
        return -1;
    }
    let shift = tau.floor();
    let t = tau - shift;
    let r = mask.arity as f64;
    let mut d = -1;
    for j in 0..=gen as u32 {
        let (mut lhs, mut scale) = (0.0, 0.0);
        for (k, &c) in mask.coeffs.iter().enumerate() {
            let l = (mask.lo + k as i64) as f64 - shift;
            let v = c * falling(l, j);
            lhs += v;
            scale += v.abs();
        }
        let rhs = r * falling(t, j);
        if (lhs - rhs).abs() > SUM_RULE_TOL * (scale + rhs.abs()).max(1.0) {
            break;
        }
        d = j as i64;
    }
    d
}
