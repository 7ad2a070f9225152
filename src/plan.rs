//! Size planning shared by every backend: the masks of each level and the index
//! bookkeeping ([`AxisStep`]) of each step, checked against the output limit.

use crate::boundary::{axis_steps, AxisMask, AxisStep, Boundary};
use crate::error::{Error, Result};
use crate::mask::{Mask1, Mask2};
use crate::scheme::Scheme;

/// The most values (points × components) a refinement may produce at its last
/// level: 2^29, i.e. 4 GiB as f64 (2 GiB as f32). Larger jobs are refused with
/// [`Error::TooLarge`] before any work is done.
pub const MAX_OUTPUT_VALUES: u128 = 1 << 29;

/// The most values a refinement streamed to disk may produce
/// ([`plan_curve_within`], [`plan_grid_within`]): 2^38, so 2 TiB of the
/// float64 `.npy` that `subdiv refine` streams (1 TiB as f32). The
/// streamed paths hold one band or tile at a time, so only the file grows.
pub const MAX_STREAMED_VALUES: u128 = 1 << 38;

/// K levels of a curve refinement, as data.
#[derive(Debug, Clone, PartialEq)]
pub struct CurvePlan {
    /// Components per point.
    pub dim: usize,
    /// Boundary mode.
    pub boundary: Boundary,
    /// The mask of each step.
    pub masks: Vec<Mask1>,
    /// The index bookkeeping of each step.
    pub steps: Vec<AxisStep>,
}

/// K levels of a grid refinement, as data.
#[derive(Debug, Clone, PartialEq)]
pub struct GridPlan {
    /// Components per point.
    pub dim: usize,
    /// Boundary mode.
    pub boundary: Boundary,
    /// The mask of each step.
    pub masks: Vec<Mask2>,
    /// The index bookkeeping of each step: `[rows, cols]`.
    pub steps: Vec<[AxisStep; 2]>,
}

impl CurvePlan {
    /// Points at the end of the last step (the input length when there are no levels).
    pub fn output_len(&self, n_in: usize) -> usize {
        self.steps.last().map_or(n_in, |s| s.n_out)
    }
}

impl GridPlan {
    /// `(rows, cols)` at the end of the last step.
    pub fn output_shape(&self, rows: usize, cols: usize) -> (usize, usize) {
        self.steps
            .last()
            .map_or((rows, cols), |s| (s[0].n_out, s[1].n_out))
    }
}

/// Refuses a level whose mask has a coefficient that is not finite or is
/// beyond f32's range: the GPU computes in f32, so no backend accepts such a
/// job (e.g. `--mu 1e300`, or a ternary β0 so close to −1 that γ is infinite).
fn check_taps<'a>(scheme: &Scheme, masks: impl Iterator<Item = &'a [f64]>) -> Result<()> {
    for (k, c) in masks.enumerate() {
        if let Some(&a) = c
            .iter()
            .find(|a| !a.is_finite() || a.abs() > f32::MAX as f64)
        {
            return Err(Error::TapOutOfRange {
                level: k + 1,
                value: format!("{a:e}"),
                hint: scheme.overflow_hint(),
            });
        }
    }
    Ok(())
}

fn check_size(levels: usize, values: u128, limit: u128) -> Result<()> {
    if values > limit {
        return Err(Error::TooLarge {
            levels,
            values,
            limit,
        });
    }
    Ok(())
}

/// Plans `levels` steps of a curve of `n` points, at most
/// [`MAX_OUTPUT_VALUES`] values at the last level.
pub fn plan_curve(
    n: usize,
    dim: usize,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<CurvePlan> {
    plan_curve_within(n, dim, scheme, levels, boundary, MAX_OUTPUT_VALUES)
}

/// [`plan_curve`] with at most `limit` values at the last level (the
/// streamed paths use [`MAX_STREAMED_VALUES`]).
pub fn plan_curve_within(
    n: usize,
    dim: usize,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    limit: u128,
) -> Result<CurvePlan> {
    // Refuse absurd level counts before building masks: arity^levels overflows fast.
    let grow = (scheme.arity() as u128).checked_pow(levels.min(200) as u32);
    if grow.is_none_or(|g| g.saturating_mul(n as u128 * dim as u128) > limit.saturating_mul(4)) {
        return Err(Error::TooLarge {
            levels,
            values: grow.map_or(u128::MAX, |g| g.saturating_mul(n as u128 * dim as u128)),
            limit,
        });
    }
    let masks = scheme.curve_masks(levels)?;
    check_taps(scheme, masks.iter().map(|m| m.coeffs.as_slice()))?;
    let shapes: Vec<AxisMask> = masks.iter().map(AxisMask::from).collect();
    let steps = axis_steps(boundary, n, &shapes, "the curve")?;
    let plan = CurvePlan {
        dim,
        boundary,
        masks,
        steps,
    };
    check_size(levels, plan.output_len(n) as u128 * dim as u128, limit)?;
    Ok(plan)
}

/// Plans `levels` steps of a `rows × cols` grid, at most
/// [`MAX_OUTPUT_VALUES`] values at the last level.
pub fn plan_grid(
    rows: usize,
    cols: usize,
    dim: usize,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
) -> Result<GridPlan> {
    plan_grid_within(rows, cols, dim, scheme, levels, boundary, MAX_OUTPUT_VALUES)
}

/// [`plan_grid`] with at most `limit` values at the last level (the
/// streamed paths use [`MAX_STREAMED_VALUES`]).
pub fn plan_grid_within(
    rows: usize,
    cols: usize,
    dim: usize,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    limit: u128,
) -> Result<GridPlan> {
    let r2 = (scheme.arity() as u128).pow(2);
    let grow = r2.checked_pow(levels.min(100) as u32);
    let cells = rows as u128 * cols as u128 * dim as u128;
    if grow.is_none_or(|g| g.saturating_mul(cells) > limit.saturating_mul(4)) {
        return Err(Error::TooLarge {
            levels,
            values: grow.map_or(u128::MAX, |g| g.saturating_mul(cells)),
            limit,
        });
    }
    let masks = scheme.grid_masks(levels)?;
    check_taps(scheme, masks.iter().map(|m| m.coeffs.as_slice()))?;
    let (s0, s1): (Vec<AxisMask>, Vec<AxisMask>) = masks
        .iter()
        .map(|m| {
            let [a, b] = m.axis_masks();
            (a, b)
        })
        .unzip();
    let r = axis_steps(boundary, rows, &s0, "grid rows")?;
    let c = axis_steps(boundary, cols, &s1, "grid columns")?;
    let plan = GridPlan {
        dim,
        boundary,
        masks,
        steps: r.into_iter().zip(c).map(|(a, b)| [a, b]).collect(),
    };
    let (ro, co) = plan.output_shape(rows, cols);
    check_size(levels, ro as u128 * co as u128 * dim as u128, limit)?;
    Ok(plan)
}
