//! ∞-norms of powers of a subdivision operator, exactly or with a rigorous
//! f64 error bound.
//!
//! For a symbol `d(z)` of arity r, `S_d^L` has the symbol
//! `d(z)·d(z^r)·…·d(z^{r^{L−1}})` of arity `r^L`, and
//! `‖S_d^L‖_∞ = max_p Σ_t |c_{p + r^L t}|` (the largest absolute phase sum),
//! which is also the largest row sum of the L-fold products of the transition
//! matrices. [`PowerNorms`] yields these for `L = 1, 2, …`.
//!
//! While the symbol has an exact rational form and nothing overflows `i128`,
//! the norm is exact. The exact products stay in `i128` on purpose, not in
//! [`num_bigint::BigInt`]: they run over up to 2^18 coefficients per power,
//! and the work budget ([`super::Limits`]) counts multiply-adds as if each
//! cost the same, which holds for `i128` but not for numbers that grow with
//! L. Past `i128` the rigorous f64 bound below takes over, as before. Otherwise it is computed in f64 together with the
//! product of `|d|`, and the bound
//! `‖·‖ ≤ N̂(1+γ_k) + θ(1+θ)·Â`, `θ = (1+γ_ℓ)^L(1+γ_k) − 1`, `γ_n = nu/(1−nu)`
//! (`ℓ` terms per convolution, `k` per phase sum, `u = 2^−53`) covers every
//! rounding error of the computation.

use crate::rational::to_f64;
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::ToPrimitive;

/// Largest number of coefficients a power's symbol may have (memory cap).
pub const MAX_POWER_COEFFS: usize = 1 << 21;

/// Largest number of coefficients for which exact products are attempted.
const MAX_EXACT_COEFFS: usize = 1 << 18;

const U: f64 = 1.1102230246251565e-16; // 2^-53

fn gamma_n(n: f64) -> f64 {
    n * U / (1.0 - n * U)
}

/// Integer numerators over one positive denominator.
#[derive(Debug, Clone)]
struct IPoly {
    num: Vec<i128>,
    den: i128,
}

impl IPoly {
    /// `None` when the common denominator or a numerator leaves `i128`.
    fn from_ratios(c: &[BigRational]) -> Option<IPoly> {
        let parts = c
            .iter()
            .map(|x| Some((x.numer().to_i128()?, x.denom().to_i128()?)))
            .collect::<Option<Vec<_>>>()?;
        let mut den: i128 = 1;
        for &(_, d) in &parts {
            den = (den / den.gcd(&d)).checked_mul(d)?;
        }
        let num = parts
            .iter()
            .map(|&(n, d)| n.checked_mul(den / d))
            .collect::<Option<Vec<_>>>()?;
        Some(IPoly { num, den })
    }

    fn reduce(&mut self) {
        let g = self.num.iter().fold(self.den, |g, x| g.gcd(x));
        if g > 1 {
            self.num.iter_mut().for_each(|x| *x /= g);
            self.den /= g;
        }
    }
}

/// One computed norm `‖S_d^L‖_∞`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PowerNorm {
    /// The power L.
    pub l: usize,
    /// The norm (exact value rounded to f64, or the f64 computation).
    pub value: f64,
    /// A rigorous upper bound on the norm (= `value` when exact, up to its rounding).
    pub upper: f64,
    /// Whether the norm was computed exactly.
    pub exact: bool,
    /// Exactly decided: the norm is < 1 (only meaningful when `exact`).
    pub exact_below_one: bool,
    /// The exact norm as `(numerator, denominator)` when `exact`.
    pub fraction: Option<(i128, i128)>,
    /// Multiply-adds spent on this power (the work unit of [`super::Limits`]).
    pub work: u64,
}

impl PowerNorm {
    /// Whether the norm is proved < 1 (exactly, or by the rigorous f64 bound).
    pub fn below_one(&self) -> bool {
        if self.exact {
            self.exact_below_one
        } else {
            self.upper < 1.0
        }
    }
}

/// The norms of `S_d^L` for `L = 1, 2, …` (see the module docs).
#[derive(Debug, Clone)]
pub struct PowerNorms {
    arity: usize,
    d: Vec<f64>,
    d_abs: Vec<f64>,
    d_exact: Option<IPoly>,
    cur: Vec<f64>,
    cur_abs: Vec<f64>,
    cur_exact: Option<IPoly>,
    l: usize,
    stride: usize,
}

impl PowerNorms {
    /// For the symbol `d` (coefficients from the lowest exponent; the offset
    /// does not change norms) of arity `arity`, with its exact form if known.
    pub fn new(arity: usize, d: &[f64], exact: Option<&[BigRational]>) -> PowerNorms {
        let d_exact = exact.and_then(IPoly::from_ratios);
        PowerNorms {
            arity,
            d: d.to_vec(),
            d_abs: d.iter().map(|x| x.abs()).collect(),
            d_exact,
            cur: vec![1.0],
            cur_abs: vec![1.0],
            cur_exact: Some(IPoly {
                num: vec![1],
                den: 1,
            }),
            l: 0,
            stride: 1,
        }
    }

    /// The number of coefficients the next power's symbol will have.
    pub fn next_len(&self) -> usize {
        self.cur.len() + (self.d.len() - 1) * self.stride
    }

    /// The last L computed (0 before the first call to [`PowerNorms::next_norm`]).
    pub fn l(&self) -> usize {
        self.l
    }

    /// The work (multiply-adds) the next power will take.
    pub fn next_work(&self) -> u64 {
        let nz = self.d.iter().filter(|&&x| x != 0.0).count() as u64;
        let exact = if self.cur_exact.is_some() && self.d_exact.is_some() {
            4
        } else {
            2
        };
        nz * self.cur.len() as u64 * exact + self.next_len() as u64
    }

    /// Computes the next power's norm; `None` when it would exceed
    /// [`MAX_POWER_COEFFS`] or `r^L` would overflow.
    pub fn next_norm(&mut self) -> Option<PowerNorm> {
        let len = self.next_len();
        if len > MAX_POWER_COEFFS {
            return None;
        }
        let next_stride = self.stride.checked_mul(self.arity)?;
        let work = self.next_work();
        let s = self.stride;
        let mut out = vec![0.0; len];
        let mut out_abs = vec![0.0; len];
        for (j, (&dj, &aj)) in self.d.iter().zip(&self.d_abs).enumerate() {
            if dj == 0.0 {
                continue;
            }
            let off = j * s;
            for (i, (&c, &ca)) in self.cur.iter().zip(&self.cur_abs).enumerate() {
                out[off + i] += dj * c;
                out_abs[off + i] += aj * ca;
            }
        }
        self.cur_exact = match (&self.cur_exact, &self.d_exact) {
            (Some(c), Some(d)) if len <= MAX_EXACT_COEFFS => exact_step(c, d, s, len),
            _ => None,
        };
        self.cur = out;
        self.cur_abs = out_abs;
        self.l += 1;
        self.stride = next_stride;
        Some(self.norm(work))
    }

    fn norm(&self, work: u64) -> PowerNorm {
        let rl = self.stride; // r^L after the update
        let mut best = 0.0f64;
        let mut best_abs = 0.0f64;
        let mut per_phase = 0usize;
        for p in 0..rl.min(self.cur.len()) {
            let (mut s, mut sa, mut k) = (0.0, 0.0, 0usize);
            let mut i = p;
            while i < self.cur.len() {
                s += self.cur[i].abs();
                sa += self.cur_abs[i];
                k += 1;
                i += rl;
            }
            best = best.max(s);
            best_abs = best_abs.max(sa);
            per_phase = per_phase.max(k);
        }
        let gk = gamma_n(per_phase as f64);
        let gl = gamma_n(self.d.len() as f64);
        let theta = (1.0 + gl).powi(self.l as i32) * (1.0 + gk) - 1.0;
        let upper = (best * (1.0 + gk) + theta * (1.0 + theta) * best_abs) * (1.0 + 4.0 * U);
        if let Some(e) = &self.cur_exact {
            if let Some((num_max, den)) = exact_norm(e, rl) {
                let v = to_f64(&BigRational::new(num_max.into(), den.into()));
                return PowerNorm {
                    l: self.l,
                    value: v,
                    upper: v,
                    exact: true,
                    exact_below_one: num_max < den,
                    fraction: Some((num_max, den)),
                    work,
                };
            }
        }
        PowerNorm {
            l: self.l,
            value: best,
            upper,
            exact: false,
            exact_below_one: false,
            fraction: None,
            work,
        }
    }
}

fn exact_step(c: &IPoly, d: &IPoly, stride: usize, len: usize) -> Option<IPoly> {
    let mut num = vec![0i128; len];
    for (j, &dj) in d.num.iter().enumerate() {
        if dj == 0 {
            continue;
        }
        let off = j * stride;
        for (i, &ci) in c.num.iter().enumerate() {
            num[off + i] = num[off + i].checked_add(dj.checked_mul(ci)?)?;
        }
    }
    let mut p = IPoly {
        num,
        den: c.den.checked_mul(d.den)?,
    };
    p.reduce();
    Some(p)
}

/// `(max_p Σ|num|, den)` over the phases modulo `rl`.
fn exact_norm(e: &IPoly, rl: usize) -> Option<(i128, i128)> {
    let mut best: i128 = 0;
    for p in 0..rl.min(e.num.len()) {
        let mut s: i128 = 0;
        let mut i = p;
        while i < e.num.len() {
            s = s.checked_add(e.num[i].checked_abs()?)?;
            i += rl;
        }
        best = best.max(s);
    }
    Some((best, e.den))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn half_hat_norms_are_powers_of_one_half() {
        // d(z) = (1+z)/2: S_d^L has one coefficient 2^-L per phase.
        let h = crate::rational::frac(1, 2);
        let mut pn = PowerNorms::new(2, &[0.5, 0.5], Some(&[h.clone(), h]));
        for l in 1..=10 {
            let n = pn.next_norm().unwrap();
            assert_eq!(n.l, l);
            assert!(n.exact);
            assert_eq!(n.value, 0.5f64.powi(l as i32));
        }
        let mut pf = PowerNorms::new(2, &[0.5, 0.5], None);
        for l in 1..=10i32 {
            let n = pf.next_norm().unwrap();
            assert!(!n.exact);
            assert!(n.upper >= 0.5f64.powi(l) && n.upper < 0.5f64.powi(l) * (1.0 + 1e-12));
        }
    }
}
