//! The levels of a job planned one by one: each level's mask and the index
//! bookkeeping of each step ([`AxisStep`]), refused past the size limits
//! ([`MAX_OUTPUT_VALUES`], [`crate::limits::MAX_STREAMED_VALUES`] for streams) and for
//! taps that are not finite or beyond f32's range. What [`crate::fuse`]
//! composes into passes and [`crate::plan::Plan`] holds.

use crate::boundary::{axis_steps, AxisMask, AxisStep, Boundary};
use crate::error::{Error, Result};
use crate::limits::MAX_OUTPUT_VALUES;
use crate::mask::{Mask1, Mask2};
use crate::scheme::Scheme;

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

    /// Where the last step's points sit, in input indices ([`Axis`]).
    pub fn axis(&self) -> Axis {
        self.masks
            .iter()
            .zip(&self.steps)
            .fold(Axis::INDEX, |a, (m, s)| a.refined(s, m.centre(), m.arity))
    }
}

impl GridPlan {
    /// `(rows, cols)` at the end of the last step.
    pub fn output_shape(&self, rows: usize, cols: usize) -> (usize, usize) {
        self.steps
            .last()
            .map_or((rows, cols), |s| (s[0].n_out, s[1].n_out))
    }

    /// Where the last step's rows and columns sit, in input indices ([`Axis`]).
    pub fn axes(&self) -> [Axis; 2] {
        let mut a = [Axis::INDEX; 2];
        for (mask, steps) in self.masks.iter().zip(&self.steps) {
            let [a0, a1] = mask.axis_masks();
            a[0] = a[0].refined(&steps[0], a0.centre, a0.arity);
            a[1] = a[1].refined(&steps[1], a1.centre, a1.arity);
        }
        a
    }
}

/// A uniform axis: point `j` sits at `origin + j·step`.
///
/// A refinement's output axis is given in input indices (input point `j` at
/// `j`): fine index `i` of one step sits at coarse parameter `(i − τ)/r` of
/// the extended input (τ the mask's centre, `r` its arity), i.e. at
/// `(first + k − τ)/r − ghost_lo` in input indices for output `k`. So a
/// uniform axis stays uniform, with `origin' = origin + step·((first − τ)/r −
/// ghost_lo)` and `step' = step/r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Coordinate of point 0.
    pub origin: f64,
    /// Distance between neighbours.
    pub step: f64,
}

impl Axis {
    /// Point 0 at 0, unit spacing: coordinates are indices.
    pub const INDEX: Axis = Axis {
        origin: 0.0,
        step: 1.0,
    };

    /// Coordinate of point `j`.
    pub fn at(&self, j: usize) -> f64 {
        self.origin + j as f64 * self.step
    }

    /// The axis after one step with mask centre `centre` and arity `arity`.
    pub fn refined(&self, step: &AxisStep, centre: f64, arity: usize) -> Axis {
        let r = arity as f64;
        Axis {
            origin: self.origin
                + self.step * ((step.first as f64 - centre) / r - step.ghost_lo as f64),
            step: self.step / r,
        }
    }

    /// `self` read in the coordinates of `input`: where the points of an
    /// axis given in input indices (a refinement's output axis) sit when
    /// input point `j` sits at `input.at(j)`.
    pub fn placed_on(&self, input: Axis) -> Axis {
        Axis {
            origin: input.origin + input.step * self.origin,
            step: input.step * self.step,
        }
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

/// Refuses a job of `levels` levels cheaply, before any mask is built: each
/// level multiplies the `values` by at most `grow` (`arity`, or `arity²` for a
/// grid), counted over at most `cap` levels (past it the power overflows
/// anyway), and a bound over four times `limit` cannot come back under it.
/// The reference shares it, so it refuses exactly the jobs the backends do.
pub(crate) fn check_growth(
    levels: usize,
    cap: usize,
    grow: u128,
    values: u128,
    limit: u128,
) -> Result<()> {
    let bound = grow.checked_pow(levels.min(cap) as u32);
    if bound.is_none_or(|g| g.saturating_mul(values) > limit.saturating_mul(4)) {
        return Err(Error::TooLarge {
            levels,
            values: bound.map_or(u128::MAX, |g| g.saturating_mul(values)),
            limit,
        });
    }
    Ok(())
}

/// Refuses a job of `levels` levels whose last level holds more than `limit`
/// values (the reference keeps its own copy of this check, so that the
/// oracle shares nothing with the code it checks but mask coefficients).
pub(crate) fn check_size(levels: usize, values: u128, limit: u128) -> Result<()> {
    if values > limit {
        return Err(Error::TooLarge {
            levels,
            values,
            limit,
        });
    }
    Ok(())
}

/// What the level planners read besides the data's shape: `levels` levels
/// of `scheme` under `boundary`, refused past `limit` values at the last
/// level.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Levels<'a> {
    pub(crate) scheme: &'a Scheme,
    pub(crate) levels: usize,
    pub(crate) boundary: Boundary,
    pub(crate) limit: u128,
}

impl<'a> Levels<'a> {
    /// A job whose output is held in memory: at most [`MAX_OUTPUT_VALUES`].
    fn in_memory(scheme: &'a Scheme, levels: usize, boundary: Boundary) -> Self {
        Levels {
            scheme,
            levels,
            boundary,
            limit: MAX_OUTPUT_VALUES,
        }
    }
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
    curve_levels(n, dim, Levels::in_memory(scheme, levels, boundary))
}

/// [`plan_curve`] under `job`'s limit (the streamed paths use
/// [`crate::limits::MAX_STREAMED_VALUES`]).
pub(crate) fn curve_levels(n: usize, dim: usize, job: Levels<'_>) -> Result<CurvePlan> {
    let (scheme, levels, boundary, limit) = (job.scheme, job.levels, job.boundary, job.limit);
    // Refuse absurd level counts before building masks: arity^levels overflows fast.
    let values = n as u128 * dim as u128;
    check_growth(levels, 200, scheme.arity() as u128, values, limit)?;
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
    grid_levels(rows, cols, dim, Levels::in_memory(scheme, levels, boundary))
}

/// [`plan_grid`] under `job`'s limit (the streamed paths use
/// [`crate::limits::MAX_STREAMED_VALUES`]).
pub(crate) fn grid_levels(
    rows: usize,
    cols: usize,
    dim: usize,
    job: Levels<'_>,
) -> Result<GridPlan> {
    let (scheme, levels, boundary, limit) = (job.scheme, job.levels, job.boundary, job.limit);
    let r2 = (scheme.arity() as u128).pow(2);
    let cells = rows as u128 * cols as u128 * dim as u128;
    check_growth(levels, 100, r2, cells, limit)?;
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
