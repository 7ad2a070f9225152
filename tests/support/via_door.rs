//! The GPU calls the tests were written against, expressed through the
//! crate's one door: each builds a [`Job`] and runs it with
//! [`GpuContext::refine`] (downloads, tiling, streams; tile counts read from
//! the run's report) or [`GpuContext::refine_on_gpu`] (the last level kept on
//! the GPU), or stages a [`Schedule`] ([`GpuContext::stage`]). The tests keep
//! their assertions; only the spelling of the call is translated here.
#![allow(dead_code)]

use std::path::Path;
use subdiv::gpu::{Download, GpuBuffer, GpuContext, RunOptions, Schedule};
use subdiv::job::{Job, Options, Precision};
use subdiv::plan::{CurvePlan, GridPlan, Plan, Target};
use subdiv::scheme::CustomMasks;
use subdiv::sink::Produced;
use subdiv::{Boundary, Curve, Data, Error, Grid, Result, Scheme};

/// A refinement on the GPU: the levels asked for and the last level kept there.
#[derive(Debug)]
pub struct Run<T> {
    /// `(level, data)` for every level asked for, in increasing order.
    pub levels: Vec<(usize, T)>,
    /// The last level, on the GPU.
    pub buffer: GpuBuffer,
}

/// A staged schedule's downloaded last level.
#[derive(Debug)]
pub struct Downloaded {
    /// `(level, values)`.
    pub levels: Vec<(usize, Vec<f32>)>,
}

/// The job options of the GPU run options `o`. `o` is destructured field
/// by field, so a new `RunOptions` field fails to compile here until it is
/// carried over (one was once dropped silently).
pub fn options_of(o: &RunOptions) -> Options {
    let RunOptions {
        download: _,
        poison,
        max_workgroups_per_dim,
        fuse,
        separable,
        max_tile_values,
        memory_budget,
        gpu_tiles,
    } = o.clone();
    Options {
        fuse,
        separable,
        memory_budget,
        max_tile_values,
        max_workgroups_per_dim,
        poison,
        gpu_tiles,
        ..Options::default()
    }
}

/// The job of `data` by `levels` of `s` under `o` (last level).
pub fn job_of(
    data: impl Into<Data>,
    s: &Scheme,
    levels: usize,
    b: Boundary,
    o: &RunOptions,
) -> Job {
    Job::new(data, s.clone(), levels, b).with_options(options_of(o))
}

/// The scheme whose masks are a plan's own (so a plan built by hand runs as planned).
fn curve_scheme(plan: &CurvePlan) -> Scheme {
    Scheme::Custom(CustomMasks::Curve(plan.masks.clone()))
}

fn grid_scheme(plan: &GridPlan) -> Scheme {
    Scheme::Custom(CustomMasks::Grid(plan.masks.clone()))
}

/// The GPU schedule of a curve plan under `o` (fused unless `o` asks for inner levels).
pub fn curve_schedule(
    plan: &CurvePlan,
    n: usize,
    caps: &subdiv::gpu::DeviceCaps,
    o: &RunOptions,
) -> Result<Schedule> {
    let data = Curve::new(plan.dim, vec![0.0; n * plan.dim])?;
    let job = every_if_needed(
        job_of(
            data,
            &curve_scheme(plan),
            plan.masks.len(),
            plan.boundary,
            o,
        ),
        o,
    );
    subdiv::gpu::schedule(&Plan::new(&job, Target::Gpu)?, caps)
}

/// The GPU schedule of a grid plan under `o`.
pub fn grid_schedule(
    plan: &GridPlan,
    rows: usize,
    cols: usize,
    caps: &subdiv::gpu::DeviceCaps,
    o: &RunOptions,
) -> Result<Schedule> {
    let data = Grid::new(rows, cols, plan.dim, vec![0.0; rows * cols * plan.dim])?;
    let job = every_if_needed(
        job_of(data, &grid_scheme(plan), plan.masks.len(), plan.boundary, o),
        o,
    );
    subdiv::gpu::schedule(&Plan::new(&job, Target::Gpu)?, caps)
}

/// Every level when `o` downloads an inner one (fusion would skip it).
fn every_if_needed(job: Job, o: &RunOptions) -> Job {
    let k = job.levels;
    let inner = match &o.download {
        Download::All => k > 1,
        Download::Levels(v) => v.iter().any(|&l| l != 0 && l != k),
        Download::Last | Download::Nothing => false,
    };
    if inner {
        job.every_level()
    } else {
        job
    }
}

fn levels_of(
    ctx: &GpuContext,
    job: &Job,
    o: &RunOptions,
) -> Result<(Vec<(usize, Data)>, GpuBuffer)> {
    let k = job.levels;
    let wanted = o.download.levels(k)?;
    let mut levels = Vec::new();
    if wanted.iter().any(|&l| l > 0 && l < k) || (wanted.len() > 1 && k > 0) {
        let all = ctx.refine(&job.clone().every_level())?.into_levels();
        for &l in &wanted {
            let d = if l == 0 {
                job.data.clone()
            } else {
                all[l - 1].clone()
            };
            levels.push((l, d));
        }
    } else if !wanted.is_empty() {
        let last = ctx.refine(job)?.into_last()?;
        for &l in &wanted {
            levels.push((
                l,
                if l == 0 {
                    job.data.clone()
                } else {
                    last.clone()
                },
            ));
        }
    }
    let _ = ctx;
    match subdiv::backend::refine_for_drawing(job, subdiv::Backend::Gpu)? {
        subdiv::backend::ForDrawing::Gpu { buffer, .. } => Ok((levels, buffer)),
        subdiv::backend::ForDrawing::Host(_) => Err(Error::Gpu("the GPU kept no buffer".into())),
    }
}

fn check_plan_dims(plan_dim: usize, dim: usize, what: &str) -> Result<()> {
    if plan_dim != dim {
        return Err(Error::Shape(format!(
            "the plan is for {plan_dim}-component points, the {what} has {dim}"
        )));
    }
    Ok(())
}

/// The old method names, through the door.
pub trait ViaDoor {
    /// Refines a curve, downloading the levels `o.download` names.
    fn refine_curve(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Run<Curve>>;
    /// Refines a grid, downloading the levels `o.download` names.
    fn refine_grid(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Run<Grid>>;
    /// Runs a hand-built curve plan.
    fn run_curve_plan(&self, plan: &CurvePlan, c: &Curve, o: &RunOptions) -> Result<Run<Curve>>;
    /// Runs a hand-built grid plan.
    fn run_grid_plan(&self, plan: &GridPlan, g: &Grid, o: &RunOptions) -> Result<Run<Grid>>;
    /// The last level of a curve, tiled as needed.
    fn refine_curve_last(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Curve>;
    /// The last level of a grid, tiled as needed.
    fn refine_grid_last(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Grid>;
    /// [`ViaDoor::refine_curve_last`] and the report's tile count.
    fn refine_curve_last_counted(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<(Curve, usize)>;
    /// [`ViaDoor::refine_grid_last`] and the report's tile count.
    fn refine_grid_last_counted(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<(Grid, usize)>;
    /// A curve streamed to `.npy`: points and tiles.
    #[allow(clippy::too_many_arguments)]
    fn refine_curve_to_npy_counted(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
        path: &Path,
        p: Precision,
    ) -> Result<(usize, usize)>;
    /// A grid streamed to `.npy`: shape and bands.
    #[allow(clippy::too_many_arguments)]
    fn refine_grid_to_npy_counted(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
        path: &Path,
        p: Precision,
    ) -> Result<((usize, usize), usize)>;
    /// A grid streamed to `.npy`: shape.
    #[allow(clippy::too_many_arguments)]
    fn refine_grid_to_npy(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
        path: &Path,
        p: Precision,
    ) -> Result<(usize, usize)> {
        self.refine_grid_to_npy_counted(g, s, k, b, o, path, p)
            .map(|r| r.0)
    }
    /// Runs a schedule on `input` under `o`'s limits; the last level back.
    fn run(&self, s: &Schedule, input: &[f32], o: &RunOptions) -> Result<Downloaded>;
    /// The caps a run with `o` is planned against.
    fn caps_for(&self, o: &RunOptions) -> subdiv::gpu::DeviceCaps;
}

fn curve(d: Data) -> Curve {
    match d {
        Data::Curve(c) => c,
        Data::Grid(_) => panic!("a curve job gave a grid"),
    }
}

fn grid(d: Data) -> Grid {
    match d {
        Data::Grid(g) => g,
        Data::Curve(_) => panic!("a grid job gave a curve"),
    }
}

fn stream(ctx: &GpuContext, job: Job, path: &Path, p: Precision) -> Result<(Vec<usize>, usize)> {
    let r = ctx.refine(&job.stream_to(path, p))?;
    match r.output {
        Produced::File { shape, .. } => Ok((shape, r.report.tiles)),
        Produced::Levels(_) | Produced::Bands { .. } => panic!("a file stream wrote no file"),
    }
}

impl ViaDoor for GpuContext {
    fn refine_curve(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Run<Curve>> {
        let (levels, buffer) = levels_of(self, &job_of(c.clone(), s, k, b, o), o)?;
        Ok(Run {
            levels: levels.into_iter().map(|(l, d)| (l, curve(d))).collect(),
            buffer,
        })
    }
    fn refine_grid(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Run<Grid>> {
        let (levels, buffer) = levels_of(self, &job_of(g.clone(), s, k, b, o), o)?;
        Ok(Run {
            levels: levels.into_iter().map(|(l, d)| (l, grid(d))).collect(),
            buffer,
        })
    }
    fn run_curve_plan(&self, plan: &CurvePlan, c: &Curve, o: &RunOptions) -> Result<Run<Curve>> {
        check_plan_dims(plan.dim, c.dim, "curve")?;
        if plan.steps.first().is_some_and(|s| s.n_in != c.len()) {
            return Err(Error::Shape(format!(
                "the plan is for {} points, the curve has {}",
                plan.steps[0].n_in,
                c.len()
            )));
        }
        self.refine_curve(c, &curve_scheme(plan), plan.masks.len(), plan.boundary, o)
    }
    fn run_grid_plan(&self, plan: &GridPlan, g: &Grid, o: &RunOptions) -> Result<Run<Grid>> {
        check_plan_dims(plan.dim, g.dim, "grid")?;
        if plan
            .steps
            .first()
            .is_some_and(|[r, c]| (r.n_in, c.n_in) != (g.rows, g.cols))
        {
            return Err(Error::Shape(format!(
                "the plan is for a {}×{} grid, the grid is {}×{}",
                plan.steps[0][0].n_in, plan.steps[0][1].n_in, g.rows, g.cols
            )));
        }
        self.refine_grid(g, &grid_scheme(plan), plan.masks.len(), plan.boundary, o)
    }
    fn refine_curve_last(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Curve> {
        self.refine_curve_last_counted(c, s, k, b, o).map(|r| r.0)
    }
    fn refine_grid_last(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<Grid> {
        self.refine_grid_last_counted(g, s, k, b, o).map(|r| r.0)
    }
    fn refine_curve_last_counted(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<(Curve, usize)> {
        let r = self.refine(&job_of(c.clone(), s, k, b, o))?;
        let tiles = r.report.tiles;
        Ok((curve(r.into_last()?), tiles))
    }
    fn refine_grid_last_counted(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
    ) -> Result<(Grid, usize)> {
        let r = self.refine(&job_of(g.clone(), s, k, b, o))?;
        let tiles = r.report.tiles;
        Ok((grid(r.into_last()?), tiles))
    }
    fn refine_curve_to_npy_counted(
        &self,
        c: &Curve,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
        path: &Path,
        p: Precision,
    ) -> Result<(usize, usize)> {
        let (shape, tiles) = stream(self, job_of(c.clone(), s, k, b, o), path, p)?;
        Ok((shape[0], tiles))
    }
    fn refine_grid_to_npy_counted(
        &self,
        g: &Grid,
        s: &Scheme,
        k: usize,
        b: Boundary,
        o: &RunOptions,
        path: &Path,
        p: Precision,
    ) -> Result<((usize, usize), usize)> {
        let (shape, tiles) = stream(self, job_of(g.clone(), s, k, b, o), path, p)?;
        Ok(((shape[0], shape[1]), tiles))
    }
    fn run(&self, s: &Schedule, input: &[f32], o: &RunOptions) -> Result<Downloaded> {
        // A schedule planned for other caps must fit this run's limits.
        s.check(&o.caps(self.caps()))?;
        let mut st = self.stage(s, o.poison)?;
        st.upload_input(input)?;
        st.run_passes()?;
        Ok(Downloaded {
            levels: vec![(s.levels(), st.download_last()?)],
        })
    }
    fn caps_for(&self, o: &RunOptions) -> subdiv::gpu::DeviceCaps {
        o.caps(self.caps())
    }
}
