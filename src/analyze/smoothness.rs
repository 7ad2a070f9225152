//! C^k smoothness by the difference-scheme test (Dyn 1992; Dyn & Levin 2002).
//!
//! With `a(z) = σ_r(z)^N b(z)`, the scheme of k-th divided differences has the
//! symbol `a_k = r^k a/σ^k`, and its difference scheme the symbol
//! `d_k = a_k/σ = r^k a/σ^{k+1}` (`k ≤ N − 1`). If `‖S_{d_k}^L‖_∞ < 1` for some
//! L, the k-th divided differences converge and the scheme is C^k.
//!
//! Tests run for `k = 0, 1, …` and stop at the first k not proved: since
//! `d_k = (σ/r)·d_{k+1}` and multiplying by `σ/r` never raises the norm of a
//! power, a proof for k+1 at some L gives one for k at the same L, so nothing
//! is lost. [`Continuity::with_holder`] adds the second proof of C^k: a
//! rigorous Hölder lower bound `s > k`. A test is abandoned early when a transition matrix of `d_k` has
//! spectral radius ≥ 1: then no power can have norm < 1.

use super::budget::Clock;
use super::holder::{matrix_order, transition_matrices, MAX_MATRIX_ORDER};
use super::norms::PowerNorms;
use super::symbol::Factored;
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::Pow;

/// The outcome of the test for one k.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuityTest {
    /// The order k tested (C^k).
    pub k: usize,
    /// Whether some power had norm < 1.
    pub proved: bool,
    /// The L that proved it.
    pub l: Option<usize>,
    /// The norm (upper bound) at that L, or the smallest seen when not proved.
    pub norm: f64,
    /// The L of `norm`.
    pub norm_l: usize,
    /// Whether `norm` is exact (rational arithmetic) rather than an f64 bound.
    pub exact: bool,
    /// The largest L tried.
    pub l_max: usize,
    /// `Some(ρ)` when a transition matrix of `d_k` has spectral radius ρ ≥ 1,
    /// so no L can prove the test.
    pub hopeless: Option<f64>,
}

/// The largest k proved, with the test and the L that proved it.
#[derive(Debug, Clone, PartialEq)]
pub struct Continuity {
    /// The largest k with C^k proved by any test (`None`: not even C^0).
    pub k: Option<usize>,
    /// The L of the test that proved C^k.
    pub l: Option<usize>,
    /// Which test proved C^k: [`Proof::DifferenceScheme`] or [`Proof::Holder`]
    /// (the difference-scheme test is named when both reach the same k).
    pub proved_by: Option<Proof>,
    /// The largest k proved by the difference-scheme test alone.
    pub difference_k: Option<usize>,
    /// The largest k implied by the Hölder lower bound alone (`s > k ⇒ C^k`).
    pub holder_k: Option<usize>,
    /// Every difference-scheme test run, in order of k.
    pub tests: Vec<ContinuityTest>,
}

/// A test that proves C^k.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Proof {
    /// `‖S_{d_k}^L‖∞ < 1`.
    DifferenceScheme,
    /// A rigorous Hölder lower bound `s > k` (then the limit functions are C^k).
    Holder,
}

impl Proof {
    /// A short name for reports.
    pub fn name(self) -> &'static str {
        match self {
            Proof::DifferenceScheme => "difference-scheme test",
            Proof::Holder => "Hölder lower bound",
        }
    }
}

/// The largest k with `k < s` for a lower bound `s` (exact when given):
/// `⌈s⌉ − 1`, `None` when `s ≤ 0`.
pub fn k_below(s: f64, exact: Option<&super::rigor::Q>) -> Option<usize> {
    if let Some(e) = exact {
        // s = p/q exactly: largest integer k < p/q.
        if !num_traits::Signed::is_positive(e) {
            return None;
        }
        let c = e.ceil().to_integer();
        let k: i64 = num_traits::ToPrimitive::to_i64(&c)? - 1;
        return usize::try_from(k).ok();
    }
    if s.is_nan() || s <= 0.0 || !s.is_finite() {
        return None;
    }
    Some(s.ceil() as usize - 1)
}

impl Continuity {
    /// Adds what the Hölder lower bound proves (`s > k ⇒ C^k`).
    pub fn with_holder(mut self, lower: Option<f64>, exact: Option<&super::rigor::Q>) -> Self {
        self.holder_k = lower.and_then(|s| k_below(s, exact));
        self.difference_k = self.k;
        match (self.k, self.holder_k) {
            (Some(d), Some(h)) if h > d => {
                self.k = Some(h);
                self.l = None;
                self.proved_by = Some(Proof::Holder);
            }
            (None, Some(h)) => {
                self.k = Some(h);
                self.l = None;
                self.proved_by = Some(Proof::Holder);
            }
            _ => {}
        }
        self
    }
}

/// `r^k · q` for a coefficient list (exact when given).
fn scaled(
    q: &[f64],
    qe: Option<&Vec<BigRational>>,
    r: usize,
    k: usize,
) -> (Vec<f64>, Option<Vec<BigRational>>) {
    let s = (r as f64).powi(k as i32);
    let f = q.iter().map(|x| x * s).collect();
    let rk = BigRational::from_integer(Pow::pow(BigInt::from(r), k));
    let e = qe.map(|v| v.iter().map(|x| x * &rk).collect());
    (f, e)
}

/// Runs the difference-scheme tests on a factored symbol within `clock`.
pub fn continuity(f: &Factored, sum_rules: bool, clock: &Clock) -> Continuity {
    continuity_to(f, sum_rules, clock, usize::MAX)
}

/// [`continuity`] that stops once C^`k_max` is proved: the tests it runs
/// are the first ones [`continuity`] runs, with the same results, so a
/// question about one k ("is it C^k?") need not pay for the higher ones.
pub fn continuity_to(f: &Factored, sum_rules: bool, clock: &Clock, k_max: usize) -> Continuity {
    let r = f.arity;
    let mut tests = Vec::new();
    let mut best: Option<(usize, usize)> = None;
    if !sum_rules {
        return Continuity {
            k: None,
            l: None,
            proved_by: None,
            difference_k: None,
            holder_k: None,
            tests,
        };
    }
    for k in 0..f.factors() {
        let qe = f.exact.as_ref().map(|v| &v[k + 1]);
        let (d, de) = scaled(&f.quotients[k + 1], qe, r, k);
        let t = test_one(k, r, &d, de.as_deref(), clock);
        let proved = t.proved;
        if proved {
            best = Some((k, t.l.expect("proved has L")));
        }
        tests.push(t);
        if !proved || k >= k_max {
            break;
        }
    }
    Continuity {
        k: best.map(|b| b.0),
        l: best.map(|b| b.1),
        proved_by: best.map(|_| Proof::DifferenceScheme),
        difference_k: best.map(|b| b.0),
        holder_k: None,
        tests,
    }
}

fn test_one(
    k: usize,
    r: usize,
    d: &[f64],
    de: Option<&[BigRational]>,
    clock: &Clock,
) -> ContinuityTest {
    let small = matrix_order(d.len(), r) <= MAX_MATRIX_ORDER;
    let hopeless = (if small {
        transition_matrices(d, r)
    } else {
        vec![]
    })
    .iter()
    .filter_map(|t| t.spectral_radius())
    .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))))
    .filter(|&rho| rho >= 1.0 - 1e-9);
    let mut pn = PowerNorms::new(r, d, de);
    let mut out = ContinuityTest {
        k,
        proved: false,
        l: None,
        norm: f64::INFINITY,
        norm_l: 0,
        exact: false,
        l_max: 0,
        hopeless,
    };
    loop {
        let l = pn.l() + 1;
        if !clock.allows(l, pn.next_work()) {
            break;
        }
        let Some(n) = pn.next_norm() else { break };
        clock.spend(n.work);
        out.l_max = l;
        let v = if n.exact { n.value } else { n.upper };
        if v < out.norm {
            out.norm = v;
            out.norm_l = l;
            out.exact = n.exact;
        }
        if n.below_one() {
            out.proved = true;
            out.l = Some(l);
            out.norm = v;
            out.norm_l = l;
            out.exact = n.exact;
            break;
        }
        if hopeless.is_some() {
            break;
        }
    }
    out
}
