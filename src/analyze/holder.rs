//! Bounds on the Hölder exponent of the limit functions (Rioul 1992;
//! Daubechies & Lagarias 1992).
//!
//! Write `a(z) = σ_r(z)^N b(z)` with N maximal. Let `T_0 … T_{r−1}` be the
//! transition matrices of `b` (`(T_ε)_{ij} = b_{ε + r j − i}`, of the smallest
//! order M that keeps the window closed, `M = ⌊(ℓ−2)/(r−1)⌋ + 1` for ℓ
//! coefficients) and `ρ*` their joint spectral radius. The Hölder exponent is
//! `s = −log_r ρ*` (for stable schemes: exactly, by Rioul's theorem), and
//! for every L
//!
//! ```text
//! max_{|w| = L} ρ(T_w)^{1/L}  ≤  ρ*  ≤  ‖S_b^L‖_∞^{1/L}
//! ```
//!
//! so `lower = −log_r ‖S_b^L‖^{1/L}` (norm of the L-fold product; a rigorous
//! bound, see [`super::norms`]) and `upper = −log_r max_w ρ(T_w)^{1/L}`
//! (spectral radii of all products of length L, one per necklace: cyclic
//! shifts have the same spectrum, and only aperiodic words are formed). Both
//! are kept as the best over all lengths up to L, so they tighten as L grows.
//! The upper bound is an f64 eigenvalue computation (accurate to about 1e-12,
//! or about 1e-8 for a defective dominant eigenvalue) and is exactly an upper
//! bound for stable schemes.

use super::linalg::Mat;
use super::norms::PowerNorms;
use super::symbol::Factored;
use super::{Clock, Limits};
use std::time::{Duration, Instant};

/// Largest `r^L` for which all products of length L are searched.
pub const MAX_WORDS: usize = 1 << 18;

/// Largest order of transition matrices whose spectra are computed; longer
/// symbols get no upper bound (and no early stop in the C^k test).
pub const MAX_MATRIX_ORDER: usize = 128;

/// The transition matrices' order for `len` coefficients at arity `r`.
pub fn matrix_order(len: usize, r: usize) -> usize {
    if len < 2 {
        1
    } else {
        (len - 2) / (r - 1) + 1
    }
}

/// The transition matrices `T_0 … T_{r−1}` of the coefficients `b` (lowest exponent first).
pub fn transition_matrices(b: &[f64], r: usize) -> Vec<Mat> {
    let l = b.len();
    let m = matrix_order(l, r);
    (0..r)
        .map(|e| {
            let mut t = Mat::zeros(m);
            for i in 0..m {
                for j in 0..m {
                    let idx = (e + r * j) as i64 - i as i64;
                    if idx >= 0 && (idx as usize) < l {
                        t.a[i * m + j] = b[idx as usize];
                    }
                }
            }
            t
        })
        .collect()
}

/// The bounds after products of length ≤ L.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HolderStep {
    /// The length L.
    pub l: usize,
    /// Best lower bound from norms of powers up to L (`None` if L was not reached).
    pub lower: Option<f64>,
    /// Best upper bound from spectral radii of products up to L (`None` if not reached;
    /// `+∞` when every product so far is nilpotent).
    pub upper: Option<f64>,
}

/// Lower and upper bounds on the Hölder exponent.
#[derive(Debug, Clone, PartialEq)]
pub struct HolderBounds {
    /// N, the number of factors σ_r divided out.
    pub factors: usize,
    /// The best lower bound (`None` without sum rules).
    pub lower: Option<f64>,
    /// The L whose norm gave `lower`.
    pub lower_l: Option<usize>,
    /// Whether that norm was exact.
    pub lower_exact: bool,
    /// The largest L whose norm was computed.
    pub lower_l_max: usize,
    /// The best upper bound (`None` without sum rules; `+∞` if all products are nilpotent).
    pub upper: Option<f64>,
    /// The length of the product that gave `upper`.
    pub upper_l: Option<usize>,
    /// That product's word `ε_1 … ε_L` (`T_{ε_1} ⋯ T_{ε_L}`).
    pub upper_word: Vec<usize>,
    /// The largest L whose products were all searched.
    pub upper_l_max: usize,
    /// The order M of the transition matrices.
    pub matrix_order: usize,
    /// The bounds after each L.
    pub history: Vec<HolderStep>,
}

/// Computes the bounds for a factored symbol. Each of the two searches gets
/// 30% of the time budget of `limits`, from when it starts.
pub fn holder_bounds(f: &Factored, sum_rules: bool, limits: &Limits) -> HolderBounds {
    let r = f.arity;
    let n = f.factors();
    let b = &f.quotients[n];
    let order = matrix_order(b.len(), r);
    let mats = if order <= MAX_MATRIX_ORDER {
        transition_matrices(b, r)
    } else {
        vec![]
    };
    let mut out = HolderBounds {
        factors: n,
        lower: None,
        lower_l: None,
        lower_exact: false,
        lower_l_max: 0,
        upper: None,
        upper_l: None,
        upper_word: vec![],
        upper_l_max: 0,
        matrix_order: order,
        history: vec![],
    };
    if !sum_rules || n == 0 {
        return out;
    }
    let ln_r = (r as f64).ln();
    let mut lowers: Vec<Option<f64>> = vec![];
    let be = f.exact.as_ref().map(|v| v[n].as_slice());
    let mut pn = PowerNorms::new(r, b, be);
    let lower_clock = limits.clock(0.3);
    let mut last = Duration::ZERO;
    loop {
        let l = pn.l() + 1;
        if !lower_clock.allows(l, last * r as u32) {
            break;
        }
        let t0 = Instant::now();
        let Some(norm) = pn.next_norm() else { break };
        last = t0.elapsed();
        let v = if norm.exact { norm.value } else { norm.upper };
        let s = -v.ln() / (l as f64 * ln_r);
        if out.lower.is_none_or(|best| s > best) {
            out.lower = Some(s);
            out.lower_l = Some(l);
            out.lower_exact = norm.exact;
        }
        out.lower_l_max = l;
        lowers.push(out.lower);
    }
    let mut uppers: Vec<Option<f64>> = vec![];
    let mut best: Option<(f64, usize, Vec<usize>)> = None;
    let upper_clock = limits.clock(0.3);
    let mut last = Duration::ZERO;
    let mut l = 1;
    while !mats.is_empty()
        && r.checked_pow(l as u32).is_some_and(|w| w <= MAX_WORDS)
        && upper_clock.allows(l, last * r as u32)
    {
        let t0 = Instant::now();
        let mut cand: Option<(f64, Vec<usize>)> = None;
        let complete = search_words(&mats, l, &upper_clock, |rho, w| {
            let g = rho.powf(1.0 / l as f64);
            if cand.as_ref().is_none_or(|c| g > c.0) {
                cand = Some((g, w.to_vec()));
            }
        });
        last = t0.elapsed();
        // A partial search would still give a valid (weaker) bound, but only
        // complete lengths are reported, so that "up to L" means what it says.
        if !complete {
            break;
        }
        if let Some((g, w)) = cand {
            if best.as_ref().is_none_or(|b| g > b.0) {
                best = Some((g, l, w));
            }
        }
        out.upper_l_max = l;
        out.upper = best.as_ref().map(|b| {
            if b.0 > 0.0 {
                -b.0.ln() / ln_r
            } else {
                f64::INFINITY
            }
        });
        uppers.push(out.upper);
        l += 1;
    }
    if let Some((_, bl, w)) = best {
        out.upper_l = Some(bl);
        out.upper_word = w;
    }
    let top = lowers.len().max(uppers.len());
    out.history = (0..top)
        .map(|i| HolderStep {
            l: i + 1,
            lower: lowers.get(i).copied().flatten(),
            upper: uppers.get(i).copied().flatten(),
        })
        .collect();
    out
}

/// Calls `visit(ρ(T_w), w)` for one aperiodic word `w` of length `l` per
/// necklace (the Lyndon words, generated by Duval's algorithm), with prefix
/// products cached. Returns false if the clock ran out first.
fn search_words(
    mats: &[Mat],
    l: usize,
    clock: &Clock,
    mut visit: impl FnMut(f64, &[usize]),
) -> bool {
    let k = mats.len();
    let mut w: Vec<i64> = vec![-1];
    let mut cached: Vec<usize> = vec![];
    let mut prefix: Vec<Mat> = vec![];
    let mut count = 0usize;
    while !w.is_empty() {
        *w.last_mut().expect("nonempty") += 1;
        let m = w.len();
        if m == l {
            count += 1;
            if count % 64 == 0 && clock.expired() {
                return false;
            }
            let word: Vec<usize> = w.iter().map(|&x| x as usize).collect();
            let common = cached.iter().zip(&word).take_while(|(a, b)| a == b).count();
            cached.truncate(common);
            prefix.truncate(common);
            for &e in &word[common..] {
                let next = match prefix.last() {
                    Some(p) => p.mul(&mats[e]),
                    None => mats[e].clone(),
                };
                prefix.push(next);
                cached.push(e);
            }
            if let Some(rho) = prefix.last().expect("l ≥ 1").spectral_radius() {
                visit(rho, &word);
            }
        }
        while w.len() < l {
            let c = w[w.len() - m];
            w.push(c);
        }
        while w.last().is_some_and(|&x| x == k as i64 - 1) {
            w.pop();
        }
    }
    true
}
