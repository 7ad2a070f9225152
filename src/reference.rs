//! The f64 CPU reference refiner: the oracle every faster path is tested against.
//!
//! Written straight from the contract (docs/contract.md, "Boundaries"), in
//! textbook loops: for each level, each boundary rule says which fine
//! indices `i` are kept and what an input index `j` outside `0..N` reads,
//! and each kept output is `g_i = Σ_l a_l f_{(i − l)/r}` over the exponents
//! `l ≡ i (mod r)`, `l` increasing — the summation order of the golden files,
//! so binary results match them bit for bit.
//!
//! ## What it shares with the backends, and why that is safe
//! It shares **only the scheme's mask coefficients** ([`Scheme::curve_masks`],
//! [`Scheme::grid_masks`]): those are pinned independently of every backend
//! by the golden files (tests/cpu/golden.rs) and by the papers' closed forms
//! (tests/cpu/algebra.rs). It does *not* use the plan ([`crate::plan`]), fusion,
//! the tilers, the boundary table ([`crate::boundary::land`],
//! [`crate::boundary::axis_steps`]) or any tolerance of theirs: which
//! outputs each rule keeps (the trim condition checked exponent by exponent,
//! the centre τ = a'(1)/a(1) computed here, the mirror folded step by step)
//! and the size limit checks are its own code. So a bug in the shared index
//! bookkeeping makes the backends disagree with it instead of with nothing.
//!
//! A *streamed* run on the reference (the door's `Reference` refiner, under
//! a memory budget) takes its tiles' windows from the plan and runs each
//! tile through [`step_curve`] / [`step_grid`] below; the tests check those
//! runs against this module's untiled results.
//!
//! [`step_curve`] and [`step_grid`] run one *given* [`AxisStep`] (tests use
//! them to check planned steps); they interpret the step with this module's
//! own arithmetic, too.

use crate::boundary::Boundary;
use crate::boundary::{AxisStep, Extension};
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use crate::mask::{Mask1, Mask2};
use crate::scheme::Scheme;

/// What an input index outside `0..n` reads along one axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outside {
    /// Never read (trim keeps only outputs that stay inside).
    Never,
    /// Modulo `n` (periodic).
    Wrap,
    /// Linear extrapolation through the two end points (extrapolate).
    Line,
    /// Mirrored at the end samples, again and again (reflect).
    Mirror,
}

/// One step along one axis: `n` inputs, kept fine indices `first ..
/// first + n_out` (indices of the unextended input: `g_i = Σ_j a_{i − rj} f_j`).
#[derive(Debug, Clone, Copy)]
struct Axis {
    n: usize,
    first: i64,
    n_out: usize,
    outside: Outside,
}

/// The shape of a mask along one axis: arity, exponents `lo..=hi`, centre τ.
#[derive(Debug, Clone, Copy)]
struct Shape {
    r: i64,
    lo: i64,
    hi: i64,
    tau: f64,
}

/// `x` rounded to an integer when it is within 1e-9 of one (τ computed in
/// floating point), else `round_away(x)`.
fn snap(x: f64, round_away: fn(f64) -> f64) -> i64 {
    if (x - x.round()).abs() < 1e-9 {
        x.round() as i64
    } else {
        round_away(x) as i64
    }
}

/// The kept outputs of one step of `n` points under `boundary`, or `None`
/// when nothing would remain.
fn axis(boundary: Boundary, n: usize, m: Shape) -> Option<Axis> {
    let ni = n as i64;
    match boundary {
        Boundary::Periodic => (n > 0).then_some(Axis {
            n,
            first: 0,
            n_out: m.r as usize * n,
            outside: Outside::Wrap,
        }),
        Boundary::Trim => {
            // Keep g_i when every j with lo ≤ i − r·j ≤ hi lies in 0..n,
            // checked exponent by exponent over every i that any input reaches.
            let inside = |i: i64| {
                let mut any = false;
                for l in m.lo..=m.hi {
                    if (i - l).rem_euclid(m.r) == 0 {
                        let j = (i - l).div_euclid(m.r);
                        if j < 0 || j >= ni {
                            return false;
                        }
                        any = true;
                    }
                }
                any
            };
            let kept: Vec<i64> = (m.lo..=m.r * (ni - 1) + m.hi)
                .filter(|&i| inside(i))
                .collect();
            let (&a, &b) = (kept.first()?, kept.last()?);
            debug_assert_eq!(kept.len() as i64, b - a + 1, "trim keeps a run");
            Some(Axis {
                n,
                first: a,
                n_out: kept.len(),
                outside: Outside::Never,
            })
        }
        Boundary::Extrapolate | Boundary::Reflect => {
            if n < 2 {
                return None;
            }
            // Keep i with (i − τ)/r in [0, n − 1].
            let a = snap(m.tau, f64::ceil);
            let b = snap(m.tau + (m.r * (ni - 1)) as f64, f64::floor);
            (b >= a).then_some(Axis {
                n,
                first: a,
                n_out: (b - a + 1) as usize,
                outside: if boundary == Boundary::Reflect {
                    Outside::Mirror
                } else {
                    Outside::Line
                },
            })
        }
    }
}

/// Folds `j` into `0..n` by mirroring at `0` and `n − 1` until it lands.
fn fold(mut j: i64, n: i64) -> i64 {
    if n == 1 {
        return 0;
    }
    while j < 0 || j >= n {
        if j < 0 {
            j = -j;
        }
        if j >= n {
            j = 2 * (n - 1) - j;
        }
    }
    j
}

/// Input `j` of one axis as `(a, b, k)`: the value is `F(a) − k·(F(b) − F(a))`
/// (`k = 0`: just `F(a)`).
fn read(ax: &Axis, j: i64) -> (usize, usize, f64) {
    let n = ax.n as i64;
    if (0..n).contains(&j) {
        return (j as usize, j as usize, 0.0);
    }
    match ax.outside {
        Outside::Never => panic!("reference: a kept trim output reads outside the input"),
        Outside::Wrap => {
            let x = j.rem_euclid(n) as usize;
            (x, x, 0.0)
        }
        Outside::Mirror => {
            let x = fold(j, n) as usize;
            (x, x, 0.0)
        }
        // f_j = f_0 + j·(f_1 − f_0) below, f_{n−1} + (j − n + 1)(f_{n−1} − f_{n−2}) above.
        Outside::Line if j < 0 => (0, 1, -j as f64),
        Outside::Line => (ax.n - 1, ax.n - 2, (j - (n - 1)) as f64),
    }
}

/// One 1D step of `dim`-component points.
fn curve_step(f: &[f64], dim: usize, mask: &Mask1, ax: &Axis) -> Vec<f64> {
    let r = mask.arity as i64;
    let mut out = vec![0.0; ax.n_out * dim];
    for k in 0..ax.n_out {
        let i = ax.first + k as i64;
        let g = &mut out[k * dim..(k + 1) * dim];
        for (t, &a) in mask.coeffs.iter().enumerate() {
            let l = mask.lo + t as i64;
            if (i - l).rem_euclid(r) != 0 || a == 0.0 {
                continue;
            }
            let (p, q, s) = read(ax, (i - l).div_euclid(r));
            for c in 0..dim {
                let fp = f[p * dim + c];
                let v = if s == 0.0 {
                    fp
                } else {
                    fp - s * (f[q * dim + c] - fp)
                };
                g[c] += a * v;
            }
        }
    }
    out
}

/// One 2D step of a row-major grid with `axes[1].n` columns. Outside values
/// are extended along columns first, then along rows (bilinear corners).
fn grid_step(f: &[f64], dim: usize, mask: &Mask2, [ar, ac]: &[Axis; 2]) -> Vec<f64> {
    let r = mask.arity as i64;
    let cols = ac.n;
    let at = |row: usize, j2: i64, c: usize| -> f64 {
        let (p, q, s) = read(ac, j2);
        let x = f[(row * cols + p) * dim + c];
        if s == 0.0 {
            x
        } else {
            x - s * (f[(row * cols + q) * dim + c] - x)
        }
    };
    let mut out = vec![0.0; ar.n_out * ac.n_out * dim];
    for k1 in 0..ar.n_out {
        let i1 = ar.first + k1 as i64;
        for k2 in 0..ac.n_out {
            let i2 = ac.first + k2 as i64;
            let o = (k1 * ac.n_out + k2) * dim;
            for t1 in 0..mask.rows {
                let l1 = mask.lo[0] + t1 as i64;
                if (i1 - l1).rem_euclid(r) != 0 {
                    continue;
                }
                let (p, q, s) = read(ar, (i1 - l1).div_euclid(r));
                for t2 in 0..mask.cols {
                    let l2 = mask.lo[1] + t2 as i64;
                    let a = mask.coeffs[t1 * mask.cols + t2];
                    if (i2 - l2).rem_euclid(r) != 0 || a == 0.0 {
                        continue;
                    }
                    let j2 = (i2 - l2).div_euclid(r);
                    for c in 0..dim {
                        let x = at(p, j2, c);
                        let v = if s == 0.0 {
                            x
                        } else {
                            x - s * (at(q, j2, c) - x)
                        };
                        out[o + c] += a * v;
                    }
                }
            }
        }
    }
    out
}

/// The reference's reading of a planned step: the same outputs in the
/// unextended input's fine indices.
fn axis_of(step: &AxisStep, arity: usize) -> Axis {
    Axis {
        n: step.n_in,
        first: step.first - arity as i64 * step.ghost_lo as i64,
        n_out: step.n_out,
        outside: match step.ext {
            Extension::Wrap => Outside::Wrap,
            Extension::Mirror => Outside::Mirror,
            Extension::Linear => Outside::Line,
        },
    }
}

/// One 1D step of `dim`-component points `f` by `mask` as the planned
/// `step` says (ghosts, wrapping and mirroring are applied here).
pub fn step_curve(f: &[f64], dim: usize, mask: &Mask1, step: &AxisStep) -> Vec<f64> {
    curve_step(f, dim, mask, &axis_of(step, mask.arity))
}

/// One 2D step of a row-major grid `f` with `cols` columns by a general 2D
/// mask as the planned `steps` (`[rows, cols]`) say.
pub fn step_grid(
    f: &[f64],
    cols: usize,
    dim: usize,
    mask: &Mask2,
    steps: &[AxisStep; 2],
) -> Vec<f64> {
    debug_assert_eq!(cols, steps[1].n_in);
    let axes = [
        axis_of(&steps[0], mask.arity),
        axis_of(&steps[1], mask.arity),
    ];
    grid_step(f, dim, mask, &axes)
}

/// The shape of a 1D mask, τ = a'(1)/a(1).
fn shape1(m: &Mask1) -> Shape {
    let (mut num, mut den) = (0.0, 0.0);
    for (t, &a) in m.coeffs.iter().enumerate() {
        num += (m.lo + t as i64) as f64 * a;
        den += a;
    }
    Shape {
        r: m.arity as i64,
        lo: m.lo,
        hi: m.lo + m.coeffs.len() as i64 - 1,
        tau: num / den,
    }
}

/// The shapes of a 2D mask along rows and columns (τ: centre of mass along the axis).
fn shape2(m: &Mask2) -> [Shape; 2] {
    let (mut n1, mut n2, mut den) = (0.0, 0.0, 0.0);
    for t1 in 0..m.rows {
        for t2 in 0..m.cols {
            let a = m.coeffs[t1 * m.cols + t2];
            n1 += (m.lo[0] + t1 as i64) as f64 * a;
            n2 += (m.lo[1] + t2 as i64) as f64 * a;
            den += a;
        }
    }
    let r = m.arity as i64;
    [
        Shape {
            r,
            lo: m.lo[0],
            hi: m.lo[0] + m.rows as i64 - 1,
            tau: n1 / den,
        },
        Shape {
            r,
            lo: m.lo[1],
            hi: m.lo[1] + m.cols as i64 - 1,
            tau: n2 / den,
        },
    ]
}

/// The steps of every level along one axis, or the typed error naming the
/// smallest input that works.
fn axes(boundary: Boundary, n: usize, shapes: &[Shape], what: &str) -> Result<Vec<Axis>> {
    if matches!(boundary, Boundary::Extrapolate | Boundary::Reflect) {
        if let Some(m) = shapes
            .iter()
            .find(|m| !(m.tau.is_finite() && m.tau >= m.lo as f64 && m.tau <= m.hi as f64))
        {
            return Err(Error::InvalidMask(format!(
                "{boundary} places outputs by the mask's centre τ = a'(1)/a(1), which is {} for a mask \
                 with exponents {}..={} (its coefficients sum to 0 or it is centred outside its support); \
                 use --boundary trim or periodic",
                m.tau, m.lo, m.hi
            )));
        }
    }
    let run = |n0: usize| -> Option<Vec<Axis>> {
        let mut cur = n0;
        let mut out = Vec::new();
        for m in shapes {
            let a = axis(boundary, cur, *m)?;
            cur = a.n_out;
            out.push(a);
        }
        Some(out)
    };
    if let Some(a) = run(n) {
        return Ok(a);
    }
    let Some(min) = (1..=1 << 20).find(|&k| run(k).is_some()) else {
        return Err(Error::InvalidMask(format!(
            "no input of up to 2^20 points survives {} {boundary} level(s) of this mask",
            shapes.len()
        )));
    };
    Err(Error::TooFewPoints {
        axis: what.to_string(),
        got: n,
        min,
        boundary: boundary.name().to_string(),
        levels: shapes.len(),
    })
}

/// Refuses jobs over [`crate::MAX_OUTPUT_VALUES`]: first a quick bound from
/// the arity (before any mask is built), then the exact count
/// ([`check_out`]). Written here again on purpose, not taken from the plan
/// (module docs); tests/cpu/properties.rs checks its refusals.
fn too_large(levels: usize, cap: usize, grow: u128, values: u128) -> Result<()> {
    let limit = crate::limits::MAX_OUTPUT_VALUES;
    let bound = grow.checked_pow(levels.min(cap) as u32);
    match bound {
        Some(g) if g.saturating_mul(values) <= limit.saturating_mul(4) => Ok(()),
        _ => Err(Error::TooLarge {
            levels,
            values: bound.map_or(u128::MAX, |g| g.saturating_mul(values)),
            limit,
        }),
    }
}

/// Refuses taps beyond f32's range (what the GPU can compute with), so the
/// oracle accepts exactly the jobs every backend accepts.
fn check_taps(scheme: &Scheme, level: usize, coeffs: &[f64]) -> Result<()> {
    for &a in coeffs {
        if !a.is_finite() || a.abs() > f32::MAX as f64 {
            return Err(Error::TapOutOfRange {
                level: level + 1,
                value: format!("{a:e}"),
                hint: scheme.overflow_hint(),
            });
        }
    }
    Ok(())
}

/// The first non-finite value of level `level` (1-based), as the typed error.
fn check_finite(scheme: &Scheme, level: usize, v: &[f64], dim: usize) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFiniteOutput {
            level,
            point: i / dim,
            component: i % dim,
            value: v[i].to_string(),
            hint: scheme.overflow_hint(),
        }),
    }
}

/// The exact count of [`too_large`]. The same rule as the plan's
/// `check_size`, written again on purpose: the oracle shares only mask
/// coefficients with the code it checks.
fn check_out(levels: usize, values: u128) -> Result<()> {
    let limit = crate::limits::MAX_OUTPUT_VALUES;
    if values > limit {
        return Err(Error::TooLarge {
            levels,
            values,
            limit,
        });
    }
    Ok(())
}

/// The steps of a curve refinement, checked.
fn curve_axes(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    b: Boundary,
) -> Result<(Vec<Mask1>, Vec<Axis>)> {
    let values = (curve.len() * curve.dim) as u128;
    too_large(levels, 200, scheme.arity() as u128, values)?;
    let masks = scheme.curve_masks(levels)?;
    for (k, m) in masks.iter().enumerate() {
        check_taps(scheme, k, &m.coeffs)?;
    }
    let shapes: Vec<Shape> = masks.iter().map(shape1).collect();
    let ax = axes(b, curve.len(), &shapes, "the curve")?;
    let last = ax.last().map_or(curve.len(), |a| a.n_out);
    check_out(levels, (last * curve.dim) as u128)?;
    Ok((masks, ax))
}

/// Refines a curve by `levels` levels; returns every level `1..=levels`.
pub fn refine_curve_levels(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Vec<Curve>> {
    let (masks, ax) = curve_axes(curve, scheme, levels, boundary)?;
    let mut cur = curve.data.clone();
    let mut out = Vec::with_capacity(levels);
    for (k, (mask, a)) in masks.iter().zip(&ax).enumerate() {
        cur = curve_step(&cur, curve.dim, mask, a);
        check_finite(scheme, k + 1, &cur, curve.dim)?;
        out.push(Curve {
            dim: curve.dim,
            data: cur.clone(),
        });
    }
    Ok(out)
}

/// Refines a curve by `levels` levels; returns the last (the input when `levels = 0`).
pub fn refine_curve(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Curve> {
    let (masks, ax) = curve_axes(curve, scheme, levels, boundary)?;
    let mut cur = curve.data.clone();
    for (k, (mask, a)) in masks.iter().zip(&ax).enumerate() {
        cur = curve_step(&cur, curve.dim, mask, a);
        check_finite(scheme, k + 1, &cur, curve.dim)?;
    }
    Ok(Curve {
        dim: curve.dim,
        data: cur,
    })
}

fn grid_levels(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    mut each: impl FnMut(&Grid),
) -> Result<Grid> {
    let cells = (grid.rows * grid.cols * grid.dim) as u128;
    too_large(levels, 100, (scheme.arity() as u128).pow(2), cells)?;
    let masks = scheme.grid_masks(levels)?;
    for (k, m) in masks.iter().enumerate() {
        check_taps(scheme, k, &m.coeffs)?;
    }
    let (s0, s1): (Vec<Shape>, Vec<Shape>) = masks
        .iter()
        .map(|m| {
            let [a, b] = shape2(m);
            (a, b)
        })
        .unzip();
    let rows = axes(boundary, grid.rows, &s0, "grid rows")?;
    let cols = axes(boundary, grid.cols, &s1, "grid columns")?;
    let (ro, co) = rows
        .last()
        .zip(cols.last())
        .map_or((grid.rows, grid.cols), |(a, b)| (a.n_out, b.n_out));
    check_out(levels, (ro * co * grid.dim) as u128)?;
    let mut cur = grid.clone();
    for (k, ((mask, ar), ac)) in masks.iter().zip(rows).zip(cols).enumerate() {
        cur = Grid {
            rows: ar.n_out,
            cols: ac.n_out,
            dim: grid.dim,
            data: grid_step(&cur.data, grid.dim, mask, &[ar, ac]),
        };
        check_finite(scheme, k + 1, &cur.data, grid.dim)?;
        each(&cur);
    }
    Ok(cur)
}

/// Refines a grid by `levels` levels with the scheme's full 2D masks; returns
/// every level `1..=levels`.
pub fn refine_grid_levels(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Vec<Grid>> {
    let mut out = Vec::with_capacity(levels);
    grid_levels(grid, scheme, levels, boundary, |g| out.push(g.clone()))?;
    Ok(out)
}

/// Refines a grid by `levels` levels; returns the last.
pub fn refine_grid(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<Grid> {
    grid_levels(grid, scheme, levels, boundary, |_| {})
}
