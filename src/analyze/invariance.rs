//! Shape claims checked by computation: does one refinement step keep a
//! sequence positive with bounded ratios of neighbours, and what data break it?
//!
//! Positivity of values, of first differences (monotonicity) and of second
//! differences (convexity) are one question for three linear rules: a step
//! maps `u^{k+1}_i = Σ_j c_{i − r j} u^k_j`, with `c` the mask for values,
//! `a/σ_r` for first differences and `a/σ_r²` for second differences
//! (`(1 − z)^s a(z) = (a/σ_r^s)(z)·(1 − z^r)^s`). Papers bound the ratios of
//! neighbours, `max(u_{i+1}/u_i, u_i/u_{i+1}) < B`.
//!
//! **Invariance computation.** Every new value divided by the first input of
//! its window, and every ratio of two neighbouring new values, is a
//! multilinear function (or a ratio of two) of the input ratios
//! `ρ_j = u_{j+1}/u_j ∈ [1/B, B]`; such a function is monotone in each `ρ_j`
//! separately, so its extremes over the box are at its vertices. [`step`]
//! evaluates all vertices: the least new value (> 0: positivity kept for
//! every admissible input) and the largest new ratio B' (the box the next
//! step starts from). Iterating gives a proof for several steps; a negative
//! least value at the first step is a counterexample (the vertex data,
//! moved into the open box).
//!
//! **Adversarial search.** [`candidates`] builds seeded pseudo-random data
//! (a fixed xorshift generator, so runs repeat exactly) and vertex data; the
//! claim checks refine them with the engine's own reference refinement and
//! report the first violation.

/// A linear rule of arity r: `u'_i = Σ_j c[i − r j − lo] u_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// The arity r.
    pub arity: usize,
    /// Exponent of `c[0]`.
    pub lo: i64,
    /// The coefficients.
    pub c: Vec<f64>,
}

impl Rule {
    /// `p / σ_r^s` (exact division in f64; `None` if a remainder is left).
    pub fn derived(mask: &crate::mask::Mask1, s: usize) -> Option<Rule> {
        let r = mask.arity;
        let mut p = mask.coeffs.clone();
        for _ in 0..s {
            // p = σ q: q_k = p_k − (q_{k−1} + … + q_{k−r+1}).
            let n = p.len().checked_sub(r - 1)?;
            let mut q = vec![0.0; n];
            for k in 0..n {
                let tail: f64 = (1..r).filter(|&t| t <= k).map(|t| q[k - t]).sum();
                q[k] = p[k] - tail;
            }
            let scale: f64 = p.iter().map(|x| x.abs()).sum::<f64>().max(1.0);
            for (k, &pk) in p.iter().enumerate().skip(n) {
                let tail: f64 = (k + 1 - r..k).filter(|&t| t < n).map(|t| q[t]).sum();
                if (pk - tail).abs() > 1e-12 * scale {
                    return None;
                }
            }
            p = q;
        }
        Some(Rule {
            arity: r,
            lo: mask.lo,
            c: p,
        })
    }

    /// Inputs `j` read by output `i` (the mask's whole range counts).
    fn window(&self, i: i64) -> std::ops::RangeInclusive<i64> {
        let r = self.arity as i64;
        let hi = self.lo + self.c.len() as i64 - 1;
        let jmin = (i - hi).div_euclid(r) + i64::from((i - hi).rem_euclid(r) != 0);
        let jmax = (i - self.lo).div_euclid(r);
        jmin..=jmax
    }

    fn apply(&self, i: i64, u: impl Fn(i64) -> f64) -> f64 {
        let r = self.arity as i64;
        self.window(i)
            .map(|j| self.c[(i - r * j - self.lo) as usize] * u(j))
            .sum()
    }

    /// The smallest coefficient (all ≥ 0 ⇔ the rule keeps every positive input positive).
    pub fn min_coeff(&self) -> (usize, f64) {
        self.c
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap_or((0, 0.0))
    }
}

/// What one step does to the box `max(ρ, 1/ρ) ≤ B`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The least new value over the box, relative to the first input of its window.
    pub min_value: f64,
    /// The vertex (bit j set: ρ_j = B, else 1/B) and output phase of `min_value`.
    pub min_at: (u64, usize),
    /// The largest ratio of neighbouring new values (∞ when some new value can be ≤ 0).
    pub sup_ratio: f64,
}

/// Evaluates one step on every vertex of the ratio box (module docs).
pub fn step(rule: &Rule, bound: f64) -> Step {
    let r = rule.arity as i64;
    // Outputs i = base + p for p = 0..r (and p + 1 for the pairs); base far
    // from 0 keeps the windows in positive indices.
    let base = 8 * r;
    let mut out = Step {
        min_value: f64::INFINITY,
        min_at: (0, 0),
        sup_ratio: 0.0,
    };
    for p in 0..r {
        let (i0, i1) = (base + p, base + p + 1);
        let (w0, w1) = (rule.window(i0), rule.window(i1));
        let lo = *w0.start().min(w1.start());
        let hi = *w0.end().max(w1.end());
        let nr = (hi - lo) as u32;
        for v in 0..(1u64 << nr) {
            let u = |j: i64| -> f64 {
                (0..(j - lo) as u32)
                    .map(|t| if v >> t & 1 == 1 { bound } else { 1.0 / bound })
                    .product()
            };
            let a = rule.apply(i0, u);
            let b = rule.apply(i1, u);
            let rel = a / u(*w0.start());
            if rel < out.min_value {
                out.min_value = rel;
                out.min_at = (v, p as usize);
            }
            let ratio = if a > 0.0 && b > 0.0 {
                (b / a).max(a / b)
            } else {
                f64::INFINITY
            };
            out.sup_ratio = out.sup_ratio.max(ratio);
        }
    }
    out
}

/// A deterministic xorshift64* generator (fixed seeds, no dependency).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed (0 is replaced by a constant).
    pub fn new(seed: u64) -> Rng {
        Rng(if seed == 0 {
            0x9E37_79B9_7F4A_7C15
        } else {
            seed
        })
    }

    /// A uniform double in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Where [`candidates`] places a vertex pattern: its first ratio is `u_3/u_2`.
pub const PATTERN_AT: usize = 2;

/// Sequences `u` of length `len` with `max(ρ, 1/ρ) < bound`: the vertex
/// patterns `patterns` (bits as in [`Step::min_at`], from index
/// [`PATTERN_AT`] on, ratios 1 elsewhere) moved into the open box by the
/// factor `1 − 1e-9`, then pseudo-random ones from `seeds` seeds.
pub fn candidates(len: usize, bound: f64, seeds: u64, patterns: &[u64]) -> Vec<Vec<f64>> {
    let lb = bound.ln() * (1.0 - 1e-9);
    let mut out = Vec::new();
    for v in patterns {
        let mut u = vec![1.0; len];
        for j in 1..len {
            let t = (j - 1).wrapping_sub(PATTERN_AT);
            let e = if t < 63 {
                if (v >> t) & 1 == 1 {
                    lb
                } else {
                    -lb
                }
            } else {
                0.0
            };
            u[j] = u[j - 1] * e.exp();
        }
        out.push(u);
    }
    for s in 1..=seeds {
        let mut g = Rng::new(s);
        let mut u = vec![1.0; len];
        for j in 1..len {
            // Extremes are where violations live: half the ratios at the bound.
            let x = g.unit();
            let e = if x < 0.25 {
                -lb
            } else if x > 0.75 {
                lb
            } else {
                (2.0 * g.unit() - 1.0) * lb
            };
            u[j] = u[j - 1] * e.exp();
        }
        out.push(u);
    }
    out
}

/// `f` with `s`-th differences `u` (`s = 0`: `u` itself; 1: partial sums; 2: twice).
pub fn integrate(u: &[f64], s: usize) -> Vec<f64> {
    let mut f = u.to_vec();
    for _ in 0..s {
        let mut acc = 0.0;
        let mut g = vec![0.0];
        for x in &f {
            acc += x;
            g.push(acc);
        }
        f = g;
    }
    f
}

/// The `s`-th differences of `f`.
pub fn differences(f: &[f64], s: usize) -> Vec<f64> {
    let mut d = f.to_vec();
    for _ in 0..s {
        d = d.windows(2).map(|w| w[1] - w[0]).collect();
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mask::Mask1;

    #[test]
    fn derived_rules_and_vertices() {
        // Cubic B-spline (1+z)^4/8: differences (1+z)^3/8, all ≥ 0: the box
        // B = 2 stays positive, ratios bounded.
        let m = Mask1::new(2, 0, vec![0.125, 0.5, 0.75, 0.5, 0.125]).unwrap();
        let d = Rule::derived(&m, 1).unwrap();
        assert_eq!(d.c, vec![0.125, 0.375, 0.375, 0.125]);
        let s = step(&d, 2.0);
        assert!(s.min_value > 0.0 && s.sup_ratio.is_finite());
        // Values themselves: u'_{2i} = (u_{i−2}+6u_{i−1}+u_i)/8-type averages.
        assert!(step(&Rule::derived(&m, 0).unwrap(), 3.0).min_value > 0.0);
        assert_eq!(integrate(&[1.0, 2.0], 1), vec![0.0, 1.0, 3.0]);
        assert_eq!(differences(&[0.0, 1.0, 3.0], 1), vec![1.0, 2.0]);
    }
}
