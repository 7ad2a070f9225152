//! Shape preservation: the sufficient conditions of paper 002 for the ternary
//! non-stationary scheme (SPEC §4), and an empirical check of refined data for
//! any scheme.
//!
//! ## Indexing of the conditions
//! The step from level n to n+1 uses `γ_{n+1}`, and `λ_n`, `ν_n` are formed
//! from that same `γ_{n+1}` (paper 002's Tables 1–2 list `λ_n`, `ν_n` under
//! "first level" for n = 0: `P^0 < λ_0` is the condition for the first
//! iteration). The paper's induction keeps `P^k < λ` at every level, so data
//! with `P^0 < min_{j≤n} λ_j` are guaranteed positive through level n+1 (the
//! paper argues that `λ_j` decreases, so the minimum is `λ_n`; the code takes
//! the minimum and does not rely on that). Likewise convexity with `ν`, and
//! monotonicity with the constant 9/2 at every level.
//!
//! The lemmas assume `γ_{n+1} ∈ (1/90, 1/27]` (positivity, monotonicity) or
//! `γ_{n+1} ∈ [3/90, 1/27]` (convexity); the paper turns these into ranges of
//! β0, which [`beta0_range`] recomputes. A guarantee is reported only when
//! the γ of every level involved lies in its range; for β0 outside the
//! paper's range the conditions are still evaluated and reported, marked as
//! not established.
//!
//! ## Empirical check
//! [`empirical`] refines the data with [`crate::reference`] (trim boundary,
//! so no ghost points enter) and checks, at each level, the properties the
//! input has: `f_i > 0`, monotonicity (`D_i = f_{i+1} − f_i` of one sign),
//! convexity (`d_i = f_{i−1} − 2f_i + f_{i+1}` of one sign), strict when the
//! input is strictly monotone / convex and weak (`≥ 0`) when it is only
//! weakly so (as paper 000's monotone data are), reporting the worst index of
//! each level's array when one fails. For 2-component data (x, y) the properties are those
//! of y, and x is checked to stay strictly increasing (the curve stays a graph).

use crate::boundary::Boundary;
use crate::data::Curve;
use crate::error::Result;
use crate::rational::{int, sqrt_exact, to_f64};
use crate::scheme::{self, Scheme};
use num_rational::BigRational;
use num_traits::Zero;

/// The monotonicity bound 9/2 of paper 002, Lemma 4.2 (the same at every level).
pub const MONOTONICITY_BOUND: f64 = 4.5;

/// `λ(γ) = min{(−90γ + 43)/(90γ + 1), (90γ + 17)/(90γ − 1)}` (SPEC §4).
pub fn lambda(g: f64) -> f64 {
    let a = (-90.0 * g + 43.0) / (90.0 * g + 1.0);
    let b = (90.0 * g + 17.0) / (90.0 * g - 1.0);
    a.min(b)
}

/// `ν(γ) = (21 − 270γ + sqrt(15(31 − 852γ + 540γ²)))/(4(90γ − 1))`; `None`
/// where the root is imaginary or the denominator vanishes.
pub fn nu(g: f64) -> Option<f64> {
    let disc = 15.0 * (31.0 - 852.0 * g + 540.0 * g * g);
    let den = 4.0 * (90.0 * g - 1.0);
    (disc >= 0.0 && den != 0.0).then(|| (21.0 - 270.0 * g + disc.sqrt()) / den)
}

/// `λ(γ)` exactly, for rational γ; `None` where a denominator vanishes
/// (γ = ±1/90).
pub fn lambda_exact(g: &BigRational) -> Option<BigRational> {
    let n90 = int(90) * g;
    let (da, db) = (&n90 + int(1), &n90 - int(1));
    if da.is_zero() || db.is_zero() {
        return None;
    }
    let a = (int(43) - &n90) / da;
    let b = (n90 + int(17)) / db;
    Some(a.min(b))
}

/// `ν(γ)` exactly, when γ is rational and the square root is too; `None`
/// where the root is irrational or imaginary or the denominator vanishes.
pub fn nu_exact(g: &BigRational) -> Option<BigRational> {
    let disc = int(15) * (int(31) - int(852) * g + int(540) * g * g);
    let den = int(4) * (int(90) * g - int(1));
    if den.is_zero() {
        return None;
    }
    Some((int(21) - int(270) * g + sqrt_exact(&disc)?) / den)
}

/// The β0 interval in which every `γ_k` stays in `[1/27, γ_max]` — i.e.
/// `β0 ∈ [2, b]` with `γ_1(b) = γ_max`, found by bisection on the decreasing
/// map β ↦ γ(β) for β > 2.
pub fn beta0_range(gamma_max: f64) -> (f64, f64) {
    let gamma = |b: f64| 1.0 / (3.0 * (b * b - 1.0) * (1.0 + b));
    let (mut lo, mut hi) = (2.0f64, 1e3f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if gamma(mid) > gamma_max {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let b = 0.5 * (lo + hi);
    (2.0, b * b - 2.0)
}

/// The γ range of the positivity and monotonicity lemmas: `(1/90, 1/27]`.
pub fn gamma_ok_positivity(g: f64) -> bool {
    g > 1.0 / 90.0 && g <= 1.0 / 27.0 + 1e-15
}

/// The γ range of the convexity lemma: `[3/90, 1/27]`.
pub fn gamma_ok_convexity(g: f64) -> bool {
    (3.0 / 90.0 - 1e-15..=1.0 / 27.0 + 1e-15).contains(&g)
}

/// The parameters of step n (level n → n+1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShapeLevel {
    /// n.
    pub n: usize,
    /// β_{n+1}.
    pub beta: f64,
    /// γ_{n+1}.
    pub gamma: f64,
    /// λ_n.
    pub lambda: f64,
    /// ν_n (`None` where undefined).
    pub nu: Option<f64>,
    /// γ_{n+1} ∈ (1/90, 1/27].
    pub positivity_gamma_ok: bool,
    /// γ_{n+1} ∈ [3/90, 1/27].
    pub convexity_gamma_ok: bool,
}

/// The shape parameters of the ternary scheme from β0.
#[derive(Debug, Clone, PartialEq)]
pub struct TernaryShape {
    /// β0.
    pub beta0: f64,
    /// Steps n = 0..levels.
    pub levels: Vec<ShapeLevel>,
    /// lim λ_n, exactly (λ at γ = 1/27).
    pub lambda_limit: BigRational,
    /// lim ν_n, exactly (ν at γ = 1/27).
    pub nu_limit: BigRational,
    /// The β0 range of the positivity/monotonicity results, `[2, b)`.
    pub positivity_range: (f64, f64),
    /// The β0 range of the convexity results, `[2, b]`.
    pub convexity_range: (f64, f64),
}

impl TernaryShape {
    /// β0 lies in the paper's range for positivity and monotonicity.
    pub fn in_positivity_range(&self) -> bool {
        self.beta0 >= self.positivity_range.0 && self.beta0 < self.positivity_range.1
    }

    /// β0 lies in the paper's range for convexity.
    pub fn in_convexity_range(&self) -> bool {
        self.beta0 >= self.convexity_range.0 && self.beta0 <= self.convexity_range.1
    }
}

/// β, γ, λ, ν of the first `levels` steps from β0, and their limits.
pub fn ternary_shape(beta0: f64, levels: usize) -> Result<TernaryShape> {
    scheme::check_beta0(beta0)?;
    let levels = scheme::ternary_levels(beta0, levels)
        .into_iter()
        .enumerate()
        .map(|(n, p)| ShapeLevel {
            n,
            beta: p.beta,
            gamma: p.gamma,
            lambda: lambda(p.gamma),
            nu: nu(p.gamma),
            positivity_gamma_ok: gamma_ok_positivity(p.gamma),
            convexity_gamma_ok: gamma_ok_convexity(p.gamma),
        })
        .collect();
    let g = super::analysis::ternary_limit_gamma();
    Ok(TernaryShape {
        beta0,
        levels,
        lambda_limit: lambda_exact(&g).expect("90γ ± 1 ≠ 0 at γ = 1/27"),
        nu_limit: nu_exact(&g).expect("the root is rational at γ = 1/27"),
        positivity_range: beta0_range(1.0 / 90.0),
        convexity_range: beta0_range(3.0 / 90.0),
    })
}

/// Direction of a strict property (`+1`, `−1`) or none (`0`).
pub type Sign = i8;

/// The shape of one data sequence (SPEC §4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DataShape {
    /// Number of values.
    pub len: usize,
    /// All values > 0.
    pub positive: bool,
    /// `P = max max(p_i, 1/p_i)`, `p_i = f_{i+1}/f_i` (positive data).
    pub p: Option<f64>,
    /// +1 strictly increasing, −1 strictly decreasing, 0 neither.
    pub monotone: Sign,
    /// `Q = max max(q_i, 1/q_i)`, `q_i = D_{i+1}/D_i` (monotone data; 1 with no ratio).
    pub q: Option<f64>,
    /// +1 strictly convex, −1 strictly concave, 0 neither.
    pub convex: Sign,
    /// +1 non-decreasing, −1 non-increasing (not constant), 0 neither.
    pub weakly_monotone: Sign,
    /// +1 convex, −1 concave (not linear), 0 neither.
    pub weakly_convex: Sign,
    /// `R = max max(r_i, 1/r_i)`, `r_i = d_{i+1}/d_i` (convex or concave data; 1 with no ratio).
    pub r: Option<f64>,
}

fn ratio_max(v: &[f64]) -> f64 {
    v.windows(2)
        .map(|w| {
            let q = w[1] / w[0];
            q.max(1.0 / q)
        })
        .fold(1.0, f64::max)
}

fn strict_sign(v: &[f64]) -> Sign {
    if v.is_empty() {
        0
    } else if v.iter().all(|&x| x > 0.0) {
        1
    } else if v.iter().all(|&x| x < 0.0) {
        -1
    } else {
        0
    }
}

fn weak_sign(v: &[f64]) -> Sign {
    if v.iter().all(|&x| x == 0.0) {
        0
    } else if v.iter().all(|&x| x >= 0.0) {
        1
    } else if v.iter().all(|&x| x <= 0.0) {
        -1
    } else {
        0
    }
}

fn diffs(f: &[f64]) -> Vec<f64> {
    f.windows(2).map(|w| w[1] - w[0]).collect()
}

fn second_diffs(f: &[f64]) -> Vec<f64> {
    f.windows(3).map(|w| w[0] - 2.0 * w[1] + w[2]).collect()
}

/// P, Q, R and the strict properties of `f`.
pub fn data_shape(f: &[f64]) -> DataShape {
    let positive = !f.is_empty() && f.iter().all(|&x| x > 0.0);
    let d1 = diffs(f);
    let d2 = second_diffs(f);
    let monotone = strict_sign(&d1);
    let convex = strict_sign(&d2);
    DataShape {
        len: f.len(),
        positive,
        p: positive.then(|| ratio_max(f)),
        monotone,
        q: (monotone != 0).then(|| ratio_max(&d1)),
        convex,
        r: (convex != 0).then(|| ratio_max(&d2)),
        weakly_monotone: weak_sign(&d1),
        weakly_convex: weak_sign(&d2),
    }
}

/// What the sufficient conditions say for one property.
#[derive(Debug, Clone, PartialEq)]
pub struct Guarantee {
    /// "positivity", "monotonicity" or "convexity".
    pub property: &'static str,
    /// Whether the input data have the property at all.
    pub applies: bool,
    /// P, Q or R of the data.
    pub value: Option<f64>,
    /// β0 lies in the paper's range for this property.
    pub in_paper_range: bool,
    /// Number of leading levels (1..=this) for which the condition holds
    /// (value below the bound, γ in range), whatever β0.
    pub condition_levels: usize,
    /// Number of leading levels guaranteed: `condition_levels` when β0 is in
    /// the paper's range, else 0.
    pub guaranteed_levels: usize,
    /// The value is below the limiting bound (61/7, 9/2 or 19/14).
    pub limit_condition: bool,
    /// Guaranteed in the limit (limit condition and β0 in range).
    pub limit_guaranteed: bool,
}

impl Guarantee {
    /// `property`'s guarantee from what the conditions say: whatever they
    /// say, nothing is guaranteed unless β0 is in the paper's range.
    fn new(
        property: &'static str,
        applies: bool,
        value: Option<f64>,
        in_paper_range: bool,
        condition_levels: usize,
        limit_condition: bool,
    ) -> Guarantee {
        Guarantee {
            property,
            applies,
            value,
            in_paper_range,
            condition_levels,
            guaranteed_levels: if in_paper_range { condition_levels } else { 0 },
            limit_condition,
            limit_guaranteed: limit_condition && in_paper_range,
        }
    }
}

/// Leading levels for which `ok(level, bound)` holds, where `bound` is the
/// least `level_bound` so far: the data's value must stay below every bound
/// met on the way, not only the current one.
fn leading(
    levels: &[ShapeLevel],
    level_bound: impl Fn(&ShapeLevel) -> f64,
    ok: impl Fn(&ShapeLevel, f64) -> bool,
) -> usize {
    let mut bound = f64::INFINITY;
    let mut count = 0;
    for lv in levels {
        bound = bound.min(level_bound(lv));
        if !ok(lv, bound) {
            break;
        }
        count += 1;
    }
    count
}

/// The conditions of paper 002 for data shape `d` under the parameters `s`.
pub fn guarantees(s: &TernaryShape, d: &DataShape) -> Vec<Guarantee> {
    let pos_range = s.in_positivity_range();
    let p = d.p.filter(|_| d.positive);
    let cl = p.map_or(0, |p| {
        leading(
            &s.levels,
            |lv| lv.lambda,
            |lv, min_lambda| lv.positivity_gamma_ok && p < min_lambda,
        )
    });
    let plim = p.is_some_and(|p| p < to_f64(&s.lambda_limit));
    let positivity = Guarantee::new("positivity", d.positive, p, pos_range, cl, plim);
    let q = d.q.filter(|_| d.monotone != 0);
    let qok = q.is_some_and(|q| q < MONOTONICITY_BOUND);
    // Monotonicity has no per-level bound on Q: only γ must stay in range.
    let cl = if qok {
        leading(&s.levels, |_| f64::INFINITY, |lv, _| lv.positivity_gamma_ok)
    } else {
        0
    };
    let monotonicity = Guarantee::new("monotonicity", d.monotone != 0, q, pos_range, cl, qok);
    let conv_range = s.in_convexity_range();
    let r = d.r.filter(|_| d.convex != 0);
    // An undefined ν bounds nothing from below: the condition fails there.
    let cl = r.map_or(0, |r| {
        leading(
            &s.levels,
            |lv| lv.nu.unwrap_or(f64::NEG_INFINITY),
            |lv, bound| lv.convexity_gamma_ok && r < bound,
        )
    });
    let rlim = r.is_some_and(|r| r < to_f64(&s.nu_limit));
    let convexity = Guarantee::new("convexity", d.convex != 0, r, conv_range, cl, rlim);
    vec![positivity, monotonicity, convexity]
}

/// The outcome of one property at one level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// Whether the property held everywhere.
    pub held: bool,
    /// Index (into that level's array of values, differences or second
    /// differences) of the worst value.
    pub worst_index: usize,
    /// The worst value (f, D or d, with its sign).
    pub worst_value: f64,
    /// Whether the strict property was checked (`> 0`) or the weak one (`≥ 0`).
    pub strict: bool,
}

/// `held` = every `sign·v_i > 0` (strict) or `≥ 0`; worst = smallest `sign·v_i`.
fn check(v: &[f64], sign: f64, strict: bool) -> Option<Check> {
    let (i, &w) = v
        .iter()
        .enumerate()
        .min_by(|a, b| (sign * a.1).total_cmp(&(sign * b.1)))?;
    Some(Check {
        held: if strict {
            sign * w > 0.0
        } else {
            sign * w >= 0.0
        },
        worst_index: i,
        worst_value: w,
        strict,
    })
}

/// The direction and strictness to check: strict if the input has the strict
/// property, else weak if it has the weak one.
fn direction(strict: Sign, weak: Sign) -> Option<(f64, bool)> {
    match (strict, weak) {
        (0, 0) => None,
        (0, w) => Some((w as f64, false)),
        (s, _) => Some((s as f64, true)),
    }
}

/// The empirical shape of one level.
#[derive(Debug, Clone, PartialEq)]
pub struct LevelCheck {
    /// The level (0 = input).
    pub level: usize,
    /// Number of points.
    pub points: usize,
    /// Positivity, when the input is positive.
    pub positivity: Option<Check>,
    /// Monotonicity in the input's direction, strict or weak as the input is.
    pub monotonicity: Option<Check>,
    /// Convexity (or concavity), strict or weak as the input is.
    pub convexity: Option<Check>,
    /// x stays strictly increasing (2-component data only).
    pub x_increasing: Option<Check>,
    /// P, Q, R of this level's values (where defined).
    pub shape: DataShape,
}

/// The most values the empirical check holds, every level together
/// (2^25, 256 MiB as f64): it keeps every level of the refinement, and
/// checks each level on copies of its last level's size.
pub const MAX_EMPIRICAL_VALUES: u128 = 1 << 25;

/// Refuses, before any refinement, an empirical check whose levels
/// together would hold more than [`MAX_EMPIRICAL_VALUES`], naming the most
/// levels this input allows.
fn check_kept(curve: &Curve, scheme: &Scheme, levels: usize) -> Result<()> {
    let (n, dim) = (curve.len(), curve.dim);
    // Level counts by the arity alone first (no masks are built for absurd ones).
    let r = scheme.arity() as u128;
    let mut total = (n * dim) as u128;
    let mut points = n as u128;
    let mut fits = 0;
    for k in 1..=levels {
        points = points.saturating_mul(r);
        total = total.saturating_add(points.saturating_mul(dim as u128));
        if total > 4 * MAX_EMPIRICAL_VALUES {
            break;
        }
        fits = k;
    }
    // The exact counts for trim (fewer points than r·n per level).
    let per = crate::levels::Levels {
        scheme,
        levels: fits.min(levels),
        boundary: Boundary::Trim,
        limit: u128::MAX,
    };
    let kept: Vec<u128> = match crate::levels::curve_levels(n, dim, per) {
        Ok(lv) => lv.steps.iter().map(|s| (s.n_out * dim) as u128).collect(),
        // Too few points and the like: the refinement reports them.
        Err(_) => return Ok(()),
    };
    let mut total = (n * dim) as u128;
    let mut most = 0;
    for (k, v) in kept.iter().enumerate() {
        total += v;
        if total > MAX_EMPIRICAL_VALUES {
            break;
        }
        most = k + 1;
    }
    if most >= levels {
        return Ok(());
    }
    Err(crate::error::Error::param(
        "levels",
        levels,
        format!(
            "the shape check keeps every level of this {n}-point input in memory, more than \
             {MAX_EMPIRICAL_VALUES} values in all; ask for --levels {most} or fewer, or a shorter --input"
        ),
    ))
}

/// Refines `curve` (1 component: f; 2 components: x, y with properties of y)
/// by `levels` levels of `scheme` with the trim boundary and checks, at each
/// level, the strict properties the input has.
pub fn empirical(curve: &Curve, scheme: &Scheme, levels: usize) -> Result<Vec<LevelCheck>> {
    check_kept(curve, scheme, levels)?;
    let dim = curve.dim;
    let comp =
        |c: &Curve, k: usize| -> Vec<f64> { c.data.iter().skip(k).step_by(dim).copied().collect() };
    let f0 = comp(curve, dim - 1);
    let s0 = data_shape(&f0);
    let refined = crate::reference::refine_curve_levels(curve, scheme, levels, Boundary::Trim)?;
    let all = std::iter::once(curve).chain(refined.iter());
    Ok(all
        .enumerate()
        .map(|(level, c)| {
            let f = comp(c, dim - 1);
            LevelCheck {
                level,
                points: f.len(),
                positivity: s0.positive.then(|| check(&f, 1.0, true)).flatten(),
                monotonicity: direction(s0.monotone, s0.weakly_monotone)
                    .and_then(|(s, strict)| check(&diffs(&f), s, strict)),
                convexity: direction(s0.convex, s0.weakly_convex)
                    .and_then(|(s, strict)| check(&second_diffs(&f), s, strict)),
                x_increasing: (dim == 2)
                    .then(|| check(&diffs(&comp(c, 0)), 1.0, true))
                    .flatten(),
                shape: data_shape(&f),
            }
        })
        .collect())
}
