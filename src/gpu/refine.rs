//! Curve and grid refinement on the GPU: plan, schedule, run, convert.

use super::buffer::{widen, GpuBuffer};
use super::context::GpuContext;
use super::exec::{Download, RunOptions};
use super::schedule::{DeviceCaps, Schedule};
use crate::boundary::Boundary;
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use crate::fuse;
use crate::plan::{plan_curve, plan_grid, CurvePlan, GridPlan};
use crate::scheme::Scheme;

/// A curve refined on the GPU.
#[derive(Debug, Clone)]
pub struct CurveRun {
    /// `(level, curve)` for every level asked for ([`RunOptions::download`]).
    pub levels: Vec<(usize, Curve)>,
    /// The last level, still on the GPU.
    pub buffer: GpuBuffer,
}

/// A grid refined on the GPU.
#[derive(Debug, Clone)]
pub struct GridRun {
    /// `(level, grid)` for every level asked for ([`RunOptions::download`]).
    pub levels: Vec<(usize, Grid)>,
    /// The last level, still on the GPU.
    pub buffer: GpuBuffer,
}

/// f64 → f32, refusing values f32 cannot hold (they would become infinite).
pub(crate) fn narrow(
    data: &[f64],
    dim: usize,
    place: impl Fn(usize) -> String,
) -> Result<Vec<f32>> {
    let mut out = Vec::with_capacity(data.len());
    for (k, &v) in data.iter().enumerate() {
        let x = v as f32;
        if !x.is_finite() {
            return Err(Error::Shape(format!(
                "{}, component {}: {v} is outside the f32 range the GPU computes in; use --backend cpu",
                place(k / dim),
                k % dim
            )));
        }
        out.push(x);
    }
    Ok(out)
}

/// Whether `d` asks for no level but the input and the last (`k`), so that
/// inner levels may be fused away.
fn ends_only(d: &Download, k: usize) -> bool {
    match d {
        Download::Last | Download::Nothing => true,
        Download::All => k <= 1,
        Download::Levels(v) => v.iter().all(|&l| l == 0 || l == k),
    }
}

/// The level groups a run uses: fused as far as [`fuse::fused_curve_passes`]
/// finds worth it when [`RunOptions::fuse`] is set and only the last level is
/// wanted; one per level otherwise.
fn group_size(levels: usize, opts: &RunOptions) -> usize {
    if opts.fuse && ends_only(&opts.download, levels) {
        levels.max(1)
    } else {
        1
    }
}

/// The group size of a job that keeps only its last level: all levels when
/// fusing, else one.
pub(crate) fn last_only_group(levels: usize, fuse: bool) -> usize {
    if fuse {
        levels.max(1)
    } else {
        1
    }
}

/// The passes of a curve plan on the GPU: groups of at most `group` levels
/// within the GPU kernels' limits ([`fuse::FuseLimits::GPU`]).
pub(crate) fn curve_groups(plan: &CurvePlan, group: usize) -> Vec<fuse::Pass1> {
    fuse::fused_curve_passes_within(plan, group, &fuse::FuseLimits::GPU)
}

/// The passes of a grid plan on the GPU: [`curve_groups`]' rule, rank-1
/// masks separable when `separable`.
pub(crate) fn grid_groups(plan: &GridPlan, separable: bool, group: usize) -> Vec<fuse::Pass2> {
    let factors = if separable {
        fuse::rank1_levels(plan)
    } else {
        vec![None; plan.masks.len()]
    };
    fuse::fused_grid_passes_within(plan, &factors, group, &fuse::FuseLimits::GPU)
}

/// The GPU schedule of a curve plan under `opts` (fused or level by level).
pub fn curve_schedule(
    plan: &CurvePlan,
    n_in: usize,
    caps: &DeviceCaps,
    opts: &RunOptions,
) -> Result<Schedule> {
    let groups = curve_groups(plan, group_size(plan.masks.len(), opts));
    Schedule::for_curve_passes(plan, &groups, n_in, caps)
}

/// The GPU schedule of a grid plan under `opts`: fused or level by level,
/// rank-1 masks separable unless [`RunOptions::separable`] is off.
pub fn grid_schedule(
    plan: &GridPlan,
    rows: usize,
    cols: usize,
    caps: &DeviceCaps,
    opts: &RunOptions,
) -> Result<Schedule> {
    let groups = grid_groups(plan, opts.separable, group_size(plan.masks.len(), opts));
    Schedule::for_grid_passes(plan, &groups, rows, cols, caps)
}

impl GpuContext {
    /// The device caps a run with `opts` is planned against: the device's,
    /// lowered by [`RunOptions::max_workgroups_per_dim`] and
    /// [`RunOptions::max_tile_values`] (a per-buffer binding limit, so an
    /// untiled run over it is refused as on a smaller device).
    pub fn caps_for(&self, opts: &RunOptions) -> DeviceCaps {
        let mut caps = self.caps();
        if let Some(m) = opts.max_workgroups_per_dim {
            caps.max_workgroups_per_dim = caps.max_workgroups_per_dim.min(m.max(1));
        }
        if let Some(v) = opts.max_tile_values {
            caps.max_storage_binding = caps.max_storage_binding.min(v.saturating_mul(4));
        }
        caps
    }

    /// Runs a curve plan (from [`plan_curve`]) on `curve`.
    pub async fn run_curve_plan_async(
        &self,
        plan: &CurvePlan,
        curve: &Curve,
        opts: &RunOptions,
    ) -> Result<CurveRun> {
        if plan.dim != curve.dim {
            return Err(Error::Shape(format!(
                "the plan is for {}-component points, the curve has {}",
                plan.dim, curve.dim
            )));
        }
        if plan.steps.first().is_some_and(|s| s.n_in != curve.len()) {
            return Err(Error::Shape(format!(
                "the plan is for {} points, the curve has {}",
                plan.steps[0].n_in,
                curve.len()
            )));
        }
        let schedule = curve_schedule(plan, curve.len(), &self.caps_for(opts), opts)?;
        let input = narrow(&curve.data, curve.dim, |p| format!("point {p}"))?;
        let run = self.run_async(&schedule, &input, opts).await?;
        Ok(CurveRun {
            levels: run
                .levels
                .into_iter()
                .map(|(k, v)| {
                    (
                        k,
                        Curve {
                            dim: curve.dim,
                            data: widen(&v),
                        },
                    )
                })
                .collect(),
            buffer: run.buffer,
        })
    }

    /// Blocking [`GpuContext::run_curve_plan_async`].
    pub fn run_curve_plan(
        &self,
        plan: &CurvePlan,
        curve: &Curve,
        opts: &RunOptions,
    ) -> Result<CurveRun> {
        pollster::block_on(self.run_curve_plan_async(plan, curve, opts))
    }

    /// Refines `curve` by `levels` levels of `scheme` on the GPU.
    pub async fn refine_curve_async(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<CurveRun> {
        let plan = plan_curve(curve.len(), curve.dim, scheme, levels, boundary)?;
        self.run_curve_plan_async(&plan, curve, opts).await
    }

    /// Blocking [`GpuContext::refine_curve_async`].
    pub fn refine_curve(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<CurveRun> {
        pollster::block_on(self.refine_curve_async(curve, scheme, levels, boundary, opts))
    }

    /// Runs a grid plan (from [`plan_grid`]) on `grid`.
    pub async fn run_grid_plan_async(
        &self,
        plan: &GridPlan,
        grid: &Grid,
        opts: &RunOptions,
    ) -> Result<GridRun> {
        if plan.dim != grid.dim {
            return Err(Error::Shape(format!(
                "the plan is for {}-component points, the grid has {}",
                plan.dim, grid.dim
            )));
        }
        if plan
            .steps
            .first()
            .is_some_and(|[r, c]| (r.n_in, c.n_in) != (grid.rows, grid.cols))
        {
            return Err(Error::Shape(format!(
                "the plan is for a {}×{} grid, the grid is {}×{}",
                plan.steps[0][0].n_in, plan.steps[0][1].n_in, grid.rows, grid.cols
            )));
        }
        let schedule = grid_schedule(plan, grid.rows, grid.cols, &self.caps_for(opts), opts)?;
        let cols = grid.cols;
        let input = narrow(&grid.data, grid.dim, |p| {
            format!("row {}, column {}", p / cols, p % cols)
        })?;
        let run = self.run_async(&schedule, &input, opts).await?;
        let shapes = schedule.shapes;
        Ok(GridRun {
            levels: run
                .levels
                .into_iter()
                .map(|(k, v)| {
                    let (rows, cols) = match shapes[k] {
                        super::Shape::Grid(r, c) => (r, c),
                        super::Shape::Curve(n) => (1, n),
                    };
                    (
                        k,
                        Grid {
                            rows,
                            cols,
                            dim: grid.dim,
                            data: widen(&v),
                        },
                    )
                })
                .collect(),
            buffer: run.buffer,
        })
    }

    /// Blocking [`GpuContext::run_grid_plan_async`].
    pub fn run_grid_plan(
        &self,
        plan: &GridPlan,
        grid: &Grid,
        opts: &RunOptions,
    ) -> Result<GridRun> {
        pollster::block_on(self.run_grid_plan_async(plan, grid, opts))
    }

    /// Refines `grid` by `levels` levels of `scheme` (its full 2D masks) on the GPU.
    pub async fn refine_grid_async(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<GridRun> {
        let plan = plan_grid(grid.rows, grid.cols, grid.dim, scheme, levels, boundary)?;
        self.run_grid_plan_async(&plan, grid, opts).await
    }

    /// Blocking [`GpuContext::refine_grid_async`].
    pub fn refine_grid(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<GridRun> {
        pollster::block_on(self.refine_grid_async(grid, scheme, levels, boundary, opts))
    }
}
