//! μ sweeps of the binary family P(m, n, μ).
//!
//! The grid `μ_j = LO + j·STEP ≤ HI` is built in exact rational arithmetic
//! (so `0:0.125:1/64` hits 1/16 exactly), each mask is analysed exactly where
//! the rationals allow, and for every k the report lists the maximal runs of
//! grid points where
//!
//! - C^k is proved by the difference-scheme test;
//! - the Hölder lower bound exceeds k (which also implies C^k);
//! - the Hölder upper bound is below k (so the scheme is not C^k, for stable
//!   schemes).
//!
//! Intervals are closed ranges of grid points: nothing is claimed between or
//! beyond them.

use super::analysis::{analyze_mask, MaskAnalysis};
use super::budget::Limits;
use super::symbol::binary_mask_exact;
use crate::error::{Error, Result};
use crate::progress::{ProgressFn, Task};
use crate::rational::{self, to_f64};
use crate::scheme;
use num_rational::BigRational;
use num_traits::Zero;

/// Largest number of grid points in one sweep.
pub const MAX_SWEEP_POINTS: usize = 100_000;

/// One μ of a sweep.
#[derive(Debug, Clone)]
pub struct SweepPoint {
    /// μ as an exact rational.
    pub mu_exact: BigRational,
    /// μ as a double.
    pub mu: f64,
    /// The analysis of q_{m,n,μ}.
    pub analysis: MaskAnalysis,
}

/// The runs of grid points, for one k.
#[derive(Debug, Clone, PartialEq)]
pub struct KIntervals {
    /// The smoothness order k.
    pub k: usize,
    /// Runs `[μ_a, μ_b]` where C^k is proved by the difference-scheme test.
    pub proved: Vec<(f64, f64)>,
    /// Runs where the Hölder lower bound is > k.
    pub holder_above: Vec<(f64, f64)>,
    /// Runs where the Hölder upper bound is < k.
    pub holder_below: Vec<(f64, f64)>,
}

/// A whole sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// m.
    pub m: u32,
    /// n.
    pub n: u32,
    /// `(LO, HI, STEP)` as given.
    pub range: (BigRational, BigRational, BigRational),
    /// Every grid point, in order.
    pub points: Vec<SweepPoint>,
    /// Intervals for k = 0 ..= the largest k that any bound reaches.
    pub by_k: Vec<KIntervals>,
}

/// Parses `LO:HI:STEP` (each a decimal or `p/q`), with `STEP > 0` and `LO ≤ HI`.
pub fn parse_range(s: &str) -> Result<(BigRational, BigRational, BigRational)> {
    let bad = |why: &str| Error::param("sweep-mu", s, why.to_string());
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() != 3 {
        return Err(bad("expected LO:HI:STEP, e.g. 0:0.1:0.005"));
    }
    let p = |x: &str| {
        rational::parse(x).ok_or_else(|| bad(&format!("\"{x}\" is not a decimal or p/q")))
    };
    let (lo, hi, step) = (p(parts[0])?, p(parts[1])?, p(parts[2])?);
    if step <= BigRational::zero() {
        return Err(bad("STEP must be positive"));
    }
    if lo > hi {
        return Err(bad("LO must not exceed HI"));
    }
    Ok((lo, hi, step))
}

/// The grid points of a range, exactly and as doubles.
pub fn grid(
    lo: &BigRational,
    hi: &BigRational,
    step: &BigRational,
) -> Result<Vec<(BigRational, f64)>> {
    // The count is bounded in f64 first, so that a huge count is refused
    // before any point is built.
    let count_f = ((to_f64(hi) - to_f64(lo)) / to_f64(step)).floor() + 1.0;
    if !(count_f.is_finite() && count_f <= MAX_SWEEP_POINTS as f64) {
        return Err(Error::param(
            "sweep-mu",
            format!("{lo}:{hi}:{step}"),
            format!("the range has more than {MAX_SWEEP_POINTS} points; use a larger STEP"),
        ));
    }
    let mut out = Vec::new();
    for j in 0..(count_f as usize + 1) {
        let e = rational::int(j as i64) * step + lo;
        if e > *hi {
            break;
        }
        let f = to_f64(&e);
        out.push((e, f));
    }
    Ok(out)
}

/// Runs the sweep; `limits` apply to each grid point. Each point done is
/// reported to `progress` ([`crate::progress`]).
pub fn sweep_mu(
    m: u32,
    n: u32,
    range: (BigRational, BigRational, BigRational),
    limits: &Limits,
    progress: &ProgressFn,
) -> Result<Sweep> {
    scheme::check_binary(m, n, 0.0)?;
    let pts = grid(&range.0, &range.1, &range.2)?;
    let mut bar = progress.start(Task::Sweep, pts.len());
    let mut points = Vec::with_capacity(pts.len());
    for (e, mu) in pts {
        scheme::check_binary(m, n, mu)?;
        let mask = scheme::binary_mask(m, n, mu);
        let exact = binary_mask_exact(m, n, &e);
        let analysis = analyze_mask(&mask, Some(&exact), limits);
        points.push(SweepPoint {
            mu_exact: e,
            mu,
            analysis,
        });
        bar.step()?;
    }
    drop(bar);
    let by_k = intervals(&points);
    Ok(Sweep {
        m,
        n,
        range,
        points,
        by_k,
    })
}

fn runs(points: &[SweepPoint], pred: impl Fn(&MaskAnalysis) -> bool) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let mut open: Option<(f64, f64)> = None;
    for p in points {
        if pred(&p.analysis) {
            open = Some(open.map_or((p.mu, p.mu), |(a, _)| (a, p.mu)));
        } else if let Some(r) = open.take() {
            out.push(r);
        }
    }
    out.extend(open);
    out
}

fn intervals(points: &[SweepPoint]) -> Vec<KIntervals> {
    let top = points
        .iter()
        .map(|p| {
            let a = &p.analysis;
            let c = a.continuity.k.map_or(0, |k| k + 1);
            let h = a.holder.lower.map_or(0.0, |x| x.floor() + 1.0);
            let u = a
                .holder
                .upper
                .filter(|x| x.is_finite())
                .map_or(0.0, |x| x.ceil());
            c.max(h as usize).max(u as usize)
        })
        .max()
        .unwrap_or(0);
    (0..=top)
        .map(|k| KIntervals {
            k,
            proved: runs(points, |a| a.continuity.k.is_some_and(|c| c >= k)),
            holder_above: runs(points, |a| a.holder.lower.is_some_and(|s| s > k as f64)),
            holder_below: runs(points, |a| a.holder.upper.is_some_and(|s| s < k as f64)),
        })
        .collect()
}
