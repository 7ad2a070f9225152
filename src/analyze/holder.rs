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
//! The word search runs in f64; the best word of each length is then
//! certified exactly: its product is formed in rational arithmetic and
//! [`super::rigor::certify_rho`] turns the f64 eigenvalue into a proved lower
//! bound on ρ(T_w), so the reported upper bound is a theorem (for stable
//! schemes it bounds the exponent; for any scheme it bounds `−log_r ρ*`).
//! Both bounds are rounded outward, and are exact rationals `j/L` when the
//! norm or the eigenvalue is exactly `r^{−j}`.
//!
//! **B-splines.** When `b` is a single term `c z^k` (the mask is a B-spline
//! times a constant, shifted), every product is a power of `c`, so
//! `ρ* = ‖S_b^L‖^{1/L} = |c|` for every L: both bounds are `−log_r |c|`
//! (exactly `N − 1` under the sum rules) and the searches stop at L = 1.

use super::budget::{Clock, Limits};
use super::linalg::Mat;
use super::norms::PowerNorms;
use super::rigor::{self, Dir, Q};
use super::symbol::Factored;
use num_bigint::BigInt;
use num_traits::Zero;

/// Largest `r^L` for which all products of length L are searched.
pub const MAX_WORDS: usize = 1 << 18;

/// Largest order of transition matrices whose spectra are computed; longer
/// symbols get no upper bound (and no early stop in the C^k test).
pub const MAX_MATRIX_ORDER: usize = 128;

/// Largest order whose best product is certified in exact arithmetic; above
/// it no upper bound is reported (an uncertified one could be wrong).
pub const MAX_CERTIFIED_ORDER: usize = 40;

/// The transition matrices' order for `len` coefficients at arity `r`.
pub fn matrix_order(len: usize, r: usize) -> usize {
    if len < 2 {
        1
    } else {
        (len - 2) / (r - 1) + 1
    }
}

fn transition_entries<T: Clone>(b: &[T], r: usize, zero: T) -> Vec<Vec<Vec<T>>> {
    let l = b.len();
    let m = matrix_order(l, r);
    (0..r)
        .map(|e| {
            (0..m)
                .map(|i| {
                    (0..m)
                        .map(|j| {
                            let idx = (e + r * j) as i64 - i as i64;
                            if idx >= 0 && (idx as usize) < l {
                                b[idx as usize].clone()
                            } else {
                                zero.clone()
                            }
                        })
                        .collect()
                })
                .collect()
        })
        .collect()
}

/// The transition matrices `T_0 … T_{r−1}` of the coefficients `b` (lowest exponent first).
pub fn transition_matrices(b: &[f64], r: usize) -> Vec<Mat> {
    transition_entries(b, r, 0.0)
        .into_iter()
        .map(|t| Mat {
            n: t.len(),
            a: t.into_iter().flatten().collect(),
        })
        .collect()
}

/// A bound on the exponent: a double rounded outward, and the exact rational
/// when the bound is one.
#[derive(Debug, Clone, PartialEq)]
pub struct Bound {
    /// The bound (rounded down for lower bounds, up for upper bounds).
    pub value: f64,
    /// Its exact value, when it is a rational `j/L`.
    pub exact: Option<Q>,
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
    /// The lower bound as an exact rational, when it is one.
    pub lower_rational: Option<Q>,
    /// Whether the norm that gave `lower` was computed exactly.
    pub lower_norm_exact: bool,
    /// The largest L whose norm was computed.
    pub lower_l_max: usize,
    /// The best upper bound (`None` without sum rules or when no product could
    /// be certified; `+∞` if all products are nilpotent).
    pub upper: Option<f64>,
    /// The upper bound as an exact rational, when it is one.
    pub upper_rational: Option<Q>,
    /// The length of the product that gave `upper`.
    pub upper_l: Option<usize>,
    /// That product's word `ε_1 … ε_L` (`T_{ε_1} ⋯ T_{ε_L}`).
    pub upper_word: Vec<usize>,
    /// The largest L whose products were all searched.
    pub upper_l_max: usize,
    /// The order M of the transition matrices.
    pub matrix_order: usize,
    /// `Some(s)`: the exponent is known exactly (`lower = upper = s`, both exact).
    pub exact: Option<Q>,
    /// Set when the exponent comes from a closed form rather than the searches.
    pub closed_form: Option<&'static str>,
    /// Set when `lower` comes from an invariant polygon ([`super::polygon`]):
    /// every `T_i / c` keeps a polygon with this many vertices, so the joint
    /// spectral radius is at most `c` (given rounded up).
    pub lower_polygon: Option<(usize, f64)>,
    /// The bounds after each L.
    pub history: Vec<HolderStep>,
}

/// The closed form of the B-spline case.
pub const BSPLINE_FORM: &str =
    "b = c·z^k is one term (a B-spline times a constant): ρ* = |c|, s = −log_r |c|";

impl HolderBounds {
    fn empty(n: usize, order: usize) -> HolderBounds {
        HolderBounds {
            factors: n,
            lower: None,
            lower_l: None,
            lower_rational: None,
            lower_norm_exact: false,
            lower_l_max: 0,
            upper: None,
            upper_rational: None,
            upper_l: None,
            upper_word: vec![],
            upper_l_max: 0,
            matrix_order: order,
            exact: None,
            closed_form: None,
            lower_polygon: None,
            history: vec![],
        }
    }

    /// Whether the lower bound is an exact rational.
    pub fn lower_exact(&self) -> bool {
        self.lower_rational.is_some()
    }
}

/// The lower bound `−log_r(v)/L` from one computed norm.
fn lower_from_norm(n: &super::norms::PowerNorm, r: usize) -> Bound {
    if let Some((num, den)) = n.fraction {
        let v = Q::new(num.into(), den.into());
        if let Some(e) = rigor::exact_neg_log_r(&v, r, n.l) {
            return Bound {
                value: rigor::to_f64_down(&e),
                exact: Some(e),
            };
        }
        return Bound {
            value: rigor::neg_log_r(rigor::to_f64_up(&v), r, n.l, Dir::Down),
            exact: None,
        };
    }
    Bound {
        value: rigor::neg_log_r(n.upper, r, n.l, Dir::Down),
        exact: None,
    }
}

/// The exact coefficients of `b`: the rational form when known, else the
/// doubles read exactly.
fn exact_b(f: &Factored) -> Vec<Q> {
    let n = f.factors();
    match &f.exact {
        Some(v) => v[n].clone(),
        None => f.quotients[n].iter().map(|&c| rigor::q_of(c)).collect(),
    }
}

/// The certified upper bound `−log_r ρ(T_w)^{1/L}` for one word; the
/// transition matrices are `tq[e]/den` with integer `tq`.
fn certified_upper(
    tq: &[Vec<Vec<BigInt>>],
    den: &BigInt,
    w: &[usize],
    ev: (f64, f64),
    r: usize,
) -> Option<Bound> {
    let mut p = tq[w[0]].clone();
    for &e in &w[1..] {
        p = rigor::mat_mul_int(&p, &tq[e]);
    }
    let l = w.len();
    let rho = rigor::certify_rho(&p, &num_traits::Pow::pow(den, l as u32), ev)?;
    if let Some(e) = rho
        .exact
        .as_ref()
        .and_then(|c| rigor::exact_neg_log_r(c, r, l))
    {
        return Some(Bound {
            value: rigor::to_f64_up(&e),
            exact: Some(e),
        });
    }
    Some(Bound {
        value: rigor::neg_log_r(rho.value, r, l, Dir::Up),
        exact: None,
    })
}

/// Computes the bounds for a factored symbol. Each of the two searches gets
/// 30% of the work budget of `limits`.
pub fn holder_bounds(f: &Factored, sum_rules: bool, limits: &Limits) -> HolderBounds {
    let r = f.arity;
    let n = f.factors();
    let b = &f.quotients[n];
    let order = matrix_order(b.len(), r);
    let mut out = HolderBounds::empty(n, order);
    if !sum_rules || n == 0 {
        return out;
    }
    let bq = exact_b(f);
    let nonzero: Vec<usize> = (0..bq.len()).filter(|&i| !bq[i].is_zero()).collect();
    if let [k] = nonzero[..] {
        // The B-spline case (module docs): exact at L = 1.
        let c = num_traits::Signed::abs(&bq[k]);
        let (lo, hi) = match rigor::exact_neg_log_r(&c, r, 1) {
            Some(e) => {
                let v = rigor::to_f64_down(&e);
                (
                    Bound {
                        value: v,
                        exact: Some(e.clone()),
                    },
                    Bound {
                        value: rigor::to_f64_up(&e),
                        exact: Some(e),
                    },
                )
            }
            None => (
                Bound {
                    value: rigor::neg_log_r(rigor::to_f64_up(&c), r, 1, Dir::Down),
                    exact: None,
                },
                Bound {
                    value: rigor::neg_log_r(rigor::to_f64_down(&c), r, 1, Dir::Up),
                    exact: None,
                },
            ),
        };
        out.exact = lo.exact.clone().filter(|e| Some(e) == hi.exact.as_ref());
        out.lower = Some(lo.value);
        out.lower_rational = lo.exact;
        out.lower_l = Some(1);
        out.lower_norm_exact = true;
        out.lower_l_max = 1;
        out.upper = Some(hi.value);
        out.upper_rational = hi.exact;
        out.upper_l = Some(1);
        out.upper_word = vec![k % r];
        out.upper_l_max = 1;
        out.closed_form = Some(BSPLINE_FORM);
        out.history = vec![HolderStep {
            l: 1,
            lower: out.lower,
            upper: out.upper,
        }];
        return out;
    }
    let mut lowers: Vec<Option<f64>> = vec![];
    let be = f.exact.as_ref().map(|v| v[n].as_slice());
    let mut pn = PowerNorms::new(r, b, be);
    let lower_clock = limits.clock(0.3);
    let mut best_lower: Option<Bound> = None;
    loop {
        let l = pn.l() + 1;
        if !lower_clock.allows(l, pn.next_work()) {
            break;
        }
        let Some(norm) = pn.next_norm() else { break };
        lower_clock.spend(norm.work);
        let s = lower_from_norm(&norm, r);
        if best_lower.as_ref().is_none_or(|best| s.value > best.value) {
            out.lower_l = Some(l);
            out.lower_norm_exact = norm.exact;
            best_lower = Some(s);
        }
        out.lower_l_max = l;
        lowers.push(best_lower.as_ref().map(|b| b.value));
    }
    if let Some(bl) = best_lower {
        out.lower = Some(bl.value);
        out.lower_rational = bl.exact;
    }
    let mats = if order <= MAX_MATRIX_ORDER {
        transition_matrices(b, r)
    } else {
        vec![]
    };
    let (bi, den) = rigor::common_denominator(&bq);
    let tq = if order <= MAX_CERTIFIED_ORDER {
        transition_entries(&bi, r, BigInt::zero())
    } else {
        vec![]
    };
    let mut uppers: Vec<Option<f64>> = vec![];
    let mut best: Option<(Bound, Vec<usize>)> = None;
    let mut all_nilpotent = true;
    let upper_clock = limits.clock(0.3);
    let mut last: u64 = 0;
    let mut l = 1;
    while !tq.is_empty()
        && r.checked_pow(l as u32).is_some_and(|w| w <= MAX_WORDS)
        && upper_clock.allows(l, last.saturating_mul(r as u64))
    {
        let before = upper_clock.spent.get();
        let mut cand: Option<(f64, Vec<usize>, (f64, f64))> = None;
        let complete = search_words(&mats, l, &upper_clock, |rho, ev, w| {
            let g = rho.powf(1.0 / l as f64);
            if cand.as_ref().is_none_or(|c| g > c.0) {
                cand = Some((g, w.to_vec(), ev));
            }
        });
        last = upper_clock.spent.get() - before;
        // A partial search would still give a valid (weaker) bound, but only
        // complete lengths are reported, so that "up to L" means what it says.
        if !complete {
            break;
        }
        if let Some((g, w, ev)) = cand {
            if g > 0.0 {
                all_nilpotent = false;
                if let Some(bd) = certified_upper(&tq, &den, &w, ev, r) {
                    if best.as_ref().is_none_or(|b| bd.value < b.0.value) {
                        best = Some((bd, w));
                    }
                }
            }
        }
        out.upper_l_max = l;
        out.upper = match &best {
            Some(b) => Some(b.0.value),
            None if all_nilpotent => Some(f64::INFINITY),
            None => None,
        };
        uppers.push(out.upper);
        l += 1;
    }
    if let Some((bd, w)) = best {
        out.upper_l = Some(w.len());
        out.upper_word = w;
        out.upper_rational = bd.exact;
    }
    if order == 2 && tq.len() == r && out.upper.is_some_and(f64::is_finite) && out.exact.is_none() {
        polygon_lower(&mut out, &tq, &den, &mats, r);
    }
    if let (Some(a), Some(b)) = (&out.lower_rational, &out.upper_rational) {
        if a == b {
            out.exact = Some(a.clone());
        }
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

/// Tries invariant polygons ([`super::polygon`]) of the 2×2 transition
/// matrices `tq/den` scaled by `c` a little above the best product's
/// spectral radius, and keeps `−log_r c` (rounded down) as the lower bound
/// when one closes and beats the norm bound.
fn polygon_lower(
    out: &mut HolderBounds,
    tq: &[Vec<Vec<BigInt>>],
    den: &BigInt,
    mats: &[Mat],
    r: usize,
) {
    let Some(upper) = out.upper else { return };
    let rho = (r as f64).powf(-upper);
    // The best product in f64, for a start vector: its leading eigenvector
    // when real, else e1.
    let mut p = [1.0, 0.0, 0.0, 1.0];
    for &e in &out.upper_word {
        let t = &mats[e].a;
        p = [
            p[0] * t[0] + p[1] * t[2],
            p[0] * t[1] + p[1] * t[3],
            p[2] * t[0] + p[3] * t[2],
            p[2] * t[1] + p[3] * t[3],
        ];
    }
    let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
    let disc = (a - d) * (a - d) + 4.0 * b * c;
    let start = if disc >= 0.0 {
        let tr = a + d;
        let l = if tr >= 0.0 {
            (tr + disc.sqrt()) / 2.0
        } else {
            (tr - disc.sqrt()) / 2.0
        };
        if b.abs() >= c.abs() && b != 0.0 {
            [b, l - a]
        } else if c != 0.0 {
            [l - d, c]
        } else if (a - l).abs() <= (d - l).abs() {
            [1.0, 0.0]
        } else {
            [0.0, 1.0]
        }
    } else {
        [1.0, 0.0]
    };
    if !start.iter().all(|x| x.is_finite()) {
        return;
    }
    let start = [rigor::q_of(start[0]), rigor::q_of(start[1])];
    for margin in [2f64.powi(-30), 2f64.powi(-20), 2f64.powi(-12)] {
        let cq = rigor::q_of(rho * (1.0 + margin));
        if !num_traits::Signed::is_positive(&cq) {
            return;
        }
        let scale = Q::from_integer(den.clone()) * &cq;
        let a: Vec<[[Q; 2]; 2]> = tq
            .iter()
            .map(|t| {
                let e = |i: usize, j: usize| Q::from_integer(t[i][j].clone()) / &scale;
                [[e(0, 0), e(0, 1)], [e(1, 0), e(1, 1)]]
            })
            .collect();
        if let Some(v) = super::polygon::invariant_polygon(&a, std::slice::from_ref(&start)) {
            let c_up = rigor::to_f64_up(&cq);
            let s = rigor::neg_log_r(c_up, r, 1, Dir::Down);
            if out.lower.is_none_or(|lo| s > lo) {
                out.lower = Some(s);
                out.lower_rational = None;
                out.lower_l = None;
                out.lower_norm_exact = false;
                out.lower_polygon = Some((2 * v.len(), c_up));
            }
            return;
        }
    }
}

/// The eigenvalue of largest modulus.
fn dominant(m: &Mat) -> Option<(f64, f64)> {
    let ev = super::linalg::eigenvalues(m)?;
    ev.into_iter()
        .max_by(|a, b| a.0.hypot(a.1).total_cmp(&b.0.hypot(b.1)))
        .map(|(re, im)| (re, im.abs()))
}

/// Calls `visit(ρ(T_w), λ, w)` (λ the dominant eigenvalue) for one aperiodic
/// word `w` of length `l` per necklace (the Lyndon words, generated by
/// Duval's algorithm), with prefix products cached. Each product costs `M³`
/// units of work and each eigenvalue problem `10·M³`. Returns false if the
/// budget ran out first.
fn search_words(
    mats: &[Mat],
    l: usize,
    clock: &Clock,
    mut visit: impl FnMut(f64, (f64, f64), &[usize]),
) -> bool {
    let k = mats.len();
    let m3 = (mats[0].n as u64).pow(3).max(1);
    let mut w: Vec<i64> = vec![-1];
    let mut cached: Vec<usize> = vec![];
    let mut prefix: Vec<Mat> = vec![];
    while !w.is_empty() {
        *w.last_mut().expect("nonempty") += 1;
        let m = w.len();
        if m == l {
            if clock.expired() {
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
            clock.spend(m3 * (l - common) as u64 + 10 * m3);
            if let Some(ev) = dominant(prefix.last().expect("l ≥ 1")) {
                visit(ev.0.hypot(ev.1), ev, &word);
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
