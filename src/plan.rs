//! A job planned once for every backend: [`Plan`] carries the masks of each
//! level and the index bookkeeping ([`AxisStep`](crate::boundary::AxisStep)) of each step, the
//! separable factors, the fused passes, the output shape, and the checks
//! every backend must pass (output limits, finite taps that fit f32, the
//! memory-budget floor). The backends receive the plan and derive none of it.
//!
//! The fused groups depend on the backend's table limits
//! ([`FuseLimits::CPU`] against [`FuseLimits::GPU`]: the GPU unrolls its
//! tap tables and keeps them small), so a plan is built *for a target*
//! ([`Target`]); everything else in it is the same for every target. The
//! tile split of a job over a device's limits or a budget is chosen by the
//! backend that runs it (the GPU's depends on its adapter's limits) from the
//! plan's passes, and the count is reported ([`crate::backend::Report`]).

use crate::boundary::Boundary;
use crate::data::Data;
use crate::error::{Error, Result};
use crate::fuse::{self, FuseLimits, Pass1, Pass2};
use crate::job::{Job, Output};
use crate::levels::{curve_levels, grid_levels, Levels};
use crate::mask::Mask1;
use crate::scheme::Scheme;
use crate::tiling::{
    band_splits, curve_axis, curve_least, level_axes, level_axis, reference_grid_least,
};

pub use crate::levels::{plan_curve, plan_grid, Axis, CurvePlan, GridPlan};
pub use crate::limits::{MAX_OUTPUT_VALUES, MAX_STREAMED_VALUES};

/// The backend a [`Plan`] is built for: it fixes the fused groups' table limits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Target {
    /// The f64 reference: one pass per level (it reads only the checks).
    Reference,
    /// The fast CPU backend ([`FuseLimits::CPU`]).
    Cpu,
    /// The GPU ([`FuseLimits::GPU`]).
    Gpu,
}

impl Target {
    /// The fused-table limits of this target.
    pub fn fuse_limits(self) -> FuseLimits {
        match self {
            Target::Gpu => FuseLimits::GPU,
            Target::Cpu | Target::Reference => FuseLimits::CPU,
        }
    }
}

/// The per-level masks and steps of a planned job.
#[derive(Debug, Clone, PartialEq)]
pub enum Steps {
    /// A curve's levels.
    Curve(CurvePlan),
    /// A grid's levels.
    Grid(GridPlan),
}

/// The passes a backend runs (fused groups of levels, or one per level).
#[derive(Debug, Clone)]
pub enum Passes {
    /// Curve passes.
    Curve(Vec<Pass1>),
    /// Grid passes (separable or general 2D).
    Grid(Vec<Pass2>),
}

impl Passes {
    /// Number of passes.
    pub fn len(&self) -> usize {
        match self {
            Passes::Curve(v) => v.len(),
            Passes::Grid(v) => v.len(),
        }
    }

    /// Whether there are none (a job of 0 levels).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A job planned once for a target (see the module docs).
#[derive(Debug, Clone)]
pub struct Plan {
    /// The target it was built for.
    pub target: Target,
    /// Levels of the job.
    pub levels: usize,
    /// Components per point.
    pub dim: usize,
    /// The masks and steps of every level.
    pub steps: Steps,
    /// Grids: each level's separable factors, exact from the scheme where it
    /// knows them ([`fuse::scheme_factors`]; numerical rank-1 detection only
    /// for custom masks); all `None` when separable passes are off. Empty for curves.
    pub factors: Vec<Option<(Mask1, Mask1)>>,
    /// The passes: fused groups of at most `group` levels within the
    /// target's limits; one per level for [`Output::Every`].
    pub passes: Passes,
    /// The most levels one pass may cover.
    pub group: usize,
    /// Points per axis of the input (`[n]` or `[rows, cols]`).
    pub shape_in: Vec<usize>,
    /// Points per axis of the last level.
    pub shape_out: Vec<usize>,
}

impl Plan {
    /// Plans `job` for `target`, refusing what no backend may run: outputs
    /// over [`MAX_OUTPUT_VALUES`] ([`MAX_STREAMED_VALUES`] for a stream),
    /// taps that are not finite or beyond f32's range, inputs too short for
    /// the boundary, and a memory budget below the floor every backend
    /// needs ([`Plan::budget_floor`]).
    pub fn new(job: &Job, target: Target) -> Result<Plan> {
        let shape = match &job.data {
            Data::Curve(c) => vec![c.len()],
            Data::Grid(g) => vec![g.rows, g.cols],
        };
        let what = What {
            scheme: &job.scheme,
            levels: job.levels,
            boundary: job.boundary,
            options: &job.options,
            output: &job.output,
        };
        Self::for_shape(&shape, job.data.dim(), &what, target)
    }

    /// [`Plan::new`] for data of `shape` (`[n]` or `[rows, cols]`) and
    /// `dim` components that the caller does not hold (blocks of a larger array).
    pub fn for_shape(shape: &[usize], dim: usize, job: &What<'_>, target: Target) -> Result<Plan> {
        let streamed = job.output.streamed().is_some();
        let limit = if streamed {
            MAX_STREAMED_VALUES
        } else {
            MAX_OUTPUT_VALUES
        };
        let (k, o) = (job.levels, job.options);
        let group = if *job.output == Output::Every || !o.fuse || target == Target::Reference {
            1
        } else {
            let own = match target {
                Target::Gpu => k.max(1),
                _ => DEFAULT_CPU_GROUP,
            };
            o.max_group.unwrap_or(own).max(1)
        };
        let plan = match Self::build(shape, dim, job, target, limit, group) {
            Err(Error::TooLarge {
                levels,
                values,
                limit,
            }) if *job.output == Output::Every => {
                return Err(Error::EveryLevelTooLarge {
                    levels,
                    values,
                    limit,
                })
            }
            r => r?,
        };
        plan.check_budget(job)?;
        Ok(plan)
    }

    /// The plan of [`Plan::for_shape`] before the budget is checked.
    fn build(
        shape: &[usize],
        dim: usize,
        job: &What<'_>,
        target: Target,
        limit: u128,
        group: usize,
    ) -> Result<Plan> {
        let (k, o, b, s) = (job.levels, job.options, job.boundary, job.scheme);
        let limits = target.fuse_limits();
        let per = Levels {
            scheme: s,
            levels: k,
            boundary: b,
            limit,
        };
        let plan = match *shape {
            [n] => {
                let lv = curve_levels(n, dim, per)?;
                Plan {
                    target,
                    levels: k,
                    dim,
                    factors: Vec::new(),
                    passes: Passes::Curve(fuse::fused_curve_passes_within(&lv, group, &limits)),
                    group,
                    shape_in: vec![n],
                    shape_out: vec![lv.output_len(n)],
                    steps: Steps::Curve(lv),
                }
            }
            [rows, cols] => {
                let lv = grid_levels(rows, cols, dim, per)?;
                let factors = if o.separable {
                    fuse::scheme_factors(s, k)
                } else {
                    vec![None; k]
                };
                // Low-rank stencils go with the separable ones (`--no-separable`
                // turns off both).
                let passes = fuse::grid_passes(&lv, &factors, o.separable, group, &limits);
                let (ro, co) = lv.output_shape(rows, cols);
                Plan {
                    target,
                    levels: k,
                    dim,
                    factors,
                    passes: Passes::Grid(passes),
                    group,
                    shape_in: vec![rows, cols],
                    shape_out: vec![ro, co],
                    steps: Steps::Grid(lv),
                }
            }
            _ => {
                return Err(Error::Shape(format!(
                    "data of {} axes: use a curve or a grid",
                    shape.len()
                )))
            }
        };
        Ok(plan)
    }

    /// Values (points × components) of the last level.
    pub fn output_values(&self) -> u64 {
        self.shape_out.iter().product::<usize>() as u64 * self.dim as u64
    }

    /// Where the last level's points sit along each axis (`[points]` or
    /// `[rows, cols]`), in input indices: see [`Axis`].
    pub fn axes(&self) -> Vec<Axis> {
        match &self.steps {
            Steps::Curve(p) => vec![p.axis()],
            Steps::Grid(p) => p.axes().to_vec(),
        }
    }

    /// Points per axis of level `level` (0: the input).
    pub fn shape_at(&self, level: usize) -> Vec<usize> {
        match (&self.steps, level) {
            (_, 0) => self.shape_in.clone(),
            (Steps::Curve(p), k) => vec![p.steps[k - 1].n_out],
            (Steps::Grid(p), k) => p.steps[k - 1].iter().map(|s| s.n_out).collect(),
        }
    }

    /// Level `level`'s values (interleaved, row-major) as data of its shape.
    pub fn level_data(&self, level: usize, data: Vec<f64>) -> Data {
        let dim = self.dim;
        match self.shape_at(level).as_slice() {
            [rows, cols] => Data::Grid(crate::data::Grid {
                rows: *rows,
                cols: *cols,
                dim,
                data,
            }),
            _ => Data::Curve(crate::data::Curve { dim, data }),
        }
    }

    /// The least memory budget `job` (the job this plan was built from)
    /// runs under on every backend, in bytes, and what it covers: the
    /// largest of
    /// - the input plus one output row (curves: one point), in the output's
    ///   precision (f64 in memory, the file's when streamed);
    /// - what the fast CPU backend's streamer holds at its smallest (a
    ///   curve: the input and a one-point tile with its halo; a grid: the
    ///   split of levels in memory and a banded last pass that needs least,
    ///   [`crate::stream`]), in the same precision;
    /// - what the reference holds when it streams at its smallest (the
    ///   input and a one-point tile or one-row band with its halo, level by
    ///   level, in f64);
    /// - for [`Output::Every`], the input and every level in memory (f64).
    ///
    /// It is one function of the job, whichever target this plan is for, so
    /// every backend accepts and refuses the same budgets with the same
    /// message; each backend then tiles within the budget (the GPU counts
    /// its f32 buffers, which need less).
    pub fn budget_floor(&self, job: &What<'_>) -> Result<(u64, String)> {
        let elem = job
            .output
            .streamed()
            .map_or(8, crate::job::Precision::bytes);
        let d = self.dim as u64;
        let input = self.shape_in.iter().product::<usize>() as u64 * d;
        let (row, what) = match self.shape_out.as_slice() {
            [_, cols] => (*cols as u64 * d, "the input plus one output row"),
            _ => (d, "the input plus one output point"),
        };
        let mut floor = ((input + row).saturating_mul(elem), what.to_string());
        let mut raise = |need: u64, what: String| {
            if need > floor.0 {
                floor = (need, what);
            }
        };
        if *job.output == Output::Every {
            let kept: u64 = (1..=self.levels)
                .map(|k| self.shape_at(k).iter().product::<usize>() as u64 * d)
                .sum();
            raise(
                (input + kept).saturating_mul(8),
                "the input and every level in memory, as every level is kept".into(),
            );
        }
        if self.levels == 0 {
            return Ok(floor);
        }
        let mut plain_options = job.options.clone();
        plain_options.memory_budget = None;
        let plain = What {
            options: &plain_options,
            ..*job
        };
        for target in [Target::Cpu, Target::Reference] {
            let other;
            let p = if target == self.target {
                self
            } else {
                other = Plan::for_shape(&self.shape_in, self.dim, &plain, target)?;
                &other
            };
            let elem = if target == Target::Reference { 8 } else { elem };
            match (&p.passes, &p.steps) {
                (Passes::Curve(g), Steps::Curve(lv)) => {
                    // The reference tiles its levels one by one.
                    let axis = if target == Target::Reference {
                        level_axis(lv)
                    } else {
                        curve_axis(g)
                    };
                    raise(
                        curve_least(&axis, p.shape_in[0], p.shape_out[0], p.dim, elem),
                        "the curve's input and a one-point tile with its halo".into(),
                    )
                }
                (Passes::Grid(_), Steps::Grid(lv)) if target == Target::Cpu => {
                    let [rows, cols] = [p.shape_in[0], p.shape_in[1]];
                    let splits = band_splits(lv, &p.factors, p.group, rows, cols, elem);
                    if let Some(s) = splits.into_iter().min_by_key(|s| s.need) {
                        raise(s.need, s.what);
                    }
                }
                (Passes::Grid(_), Steps::Grid(lv)) => raise(
                    reference_grid_least(
                        &level_axes(lv),
                        input,
                        [p.shape_out[0], p.shape_out[1]],
                        p.dim,
                    ),
                    "the grid's input and a one-row band with its halo, level by level".into(),
                ),
                _ => return Err(Error::Shape("a plan mixes curve and grid passes".into())),
            }
        }
        Ok(floor)
    }

    /// The memory-budget floor of [`Plan::new`] ([`Plan::budget_floor`]).
    fn check_budget(&self, job: &What<'_>) -> Result<()> {
        let Some(budget) = job.options.memory_budget else {
            return Ok(());
        };
        let (needed, what) = self.budget_floor(job)?;
        if needed > budget {
            return Err(Error::MemoryBudget {
                budget,
                needed,
                what,
            });
        }
        Ok(())
    }
}

/// A job without its data: what [`Plan::for_shape`] plans.
#[derive(Debug, Clone, Copy)]
pub struct What<'a> {
    /// The scheme.
    pub scheme: &'a Scheme,
    /// Levels.
    pub levels: usize,
    /// The boundary rule.
    pub boundary: Boundary,
    /// Pass and memory options.
    pub options: &'a crate::job::Options,
    /// What to produce.
    pub output: &'a Output,
}

/// Most levels one fused CPU pass covers unless [`crate::job::Options::max_group`] says otherwise.
pub const DEFAULT_CPU_GROUP: usize = 16;
