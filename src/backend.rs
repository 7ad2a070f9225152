//! One door to every backend: [`refine`] plans a [`Job`] once
//! ([`Plan::new`]) for the backend that runs it, hands the plan to that
//! backend's [`Refiner`], and passes every result through one [`Sink`]
//! (the post-conditions: finite values, checked per level, band or tile;
//! streams written atomically). The backends are the GPU kernels
//! ([`GpuContext`]), the fast CPU backend ([`cpu::Cpu`], f64,
//! multi-threaded, fused and separable) and the f64 reference
//! ([`Reference`], the oracle).
//!
//! [`Backend::Auto`] (the default) runs on a hardware GPU when one opens and
//! on the fast CPU backend (f64) otherwise. When no adapter opens it says so
//! in one line on stderr; when the adapter is a software one (a CPU device
//! such as lavapipe, [`GpuContext::is_software`]) it runs on the CPU without
//! a notice, since the CPU backend is then both faster and exact to f64
//! (the result's [`Refined::used`] says what ran, and
//! [`Refined::precision`] in which precision). On a hardware GPU it
//! follows [`refine_auto_on`]: it runs on the CPU, with a one-line notice,
//! when the input holds values the GPU's f32 cannot represent, and falls
//! back to the CPU, again with a notice, when a job exceeds the GPU's limits
//! ([`Error::DeviceLimit`]), the GPU fails ([`Error::Gpu`]) or its f32
//! values overflow ([`Error::NonFiniteOutput`]) — for every output kind,
//! streams included (a stream's partial file is discarded and the CPU starts
//! it afresh). Other errors about the job itself (too few points, bad
//! parameters, a budget below the floor, non-finite input) are returned as
//! they are: the CPU would refuse the job too. [`Backend::Gpu`] never falls
//! back and runs on software adapters too. `--backend` means the same in
//! every command, because every command comes through here.
//!
//! Why a trait and not an enum of backends: the door owns everything the
//! backends share (planning, the sink, the fallback rule), and a backend is
//! only "run this plan into this sink". Tests and the GPU facade
//! ([`GpuContext::refine`]) run one chosen backend through [`refine_on`]
//! with the same post-conditions.

use crate::cpu::{self, CpuOptions};
use crate::data::Data;
use crate::error::{Error, Result};
use crate::gpu::{GpuBuffer, GpuContext};
use crate::job::{Job, Output, Precision};
use crate::plan::{Axis, Plan, Steps, Target};
use crate::progress::Task;
use crate::reference;
pub use crate::refiner::{refine_on, BackendUsed, Refined, Refiner, Report};
pub use crate::sink::{Produced, Sink};
use crate::tiling::{
    curve_least, curve_tile_values, level_axes, level_axis, probe, reference_band_values,
    reference_grid_least, split, sub_step, windows, Win, PROBE,
};
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which backend to refine on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Backend {
    /// The fast CPU backend in f64 ([`crate::cpu`]).
    Cpu,
    /// The plain f64 CPU reference ([`crate::reference`]): slow, the oracle.
    Reference,
    /// The GPU; fails if there is none.
    Gpu,
    /// A hardware GPU when it can do the job, else the fast CPU backend
    /// (see the module docs for when a notice is printed).
    #[default]
    Auto,
}

impl Backend {
    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Reference => "reference",
            Backend::Gpu => "gpu",
            Backend::Auto => "auto",
        }
    }
}

impl fmt::Display for Backend {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "cpu" => Ok(Backend::Cpu),
            "reference" | "ref" => Ok(Backend::Reference),
            "gpu" => Ok(Backend::Gpu),
            "auto" => Ok(Backend::Auto),
            _ => Err(Error::param(
                "backend",
                s,
                "use cpu, gpu, auto or reference",
            )),
        }
    }
}

/// The f64 reference as a backend: it reads only the plan's checks and
/// computes from the job with its own, independent index arithmetic. A
/// stream is computed tile by tile under the budget: the tiles' windows are
/// the plan's (its levels one by one, as every backend tiles), and each tile's
/// levels are run by the reference's own reading of a planned step
/// ([`reference::step_curve`], [`reference::step_grid`]) with every level's
/// full mask, so it holds the input plus one tile's windows (f64), never
/// the whole output.
#[derive(Debug, Clone, Copy, Default)]
pub struct Reference;

impl Refiner for Reference {
    fn target(&self) -> Target {
        Target::Reference
    }
    fn used(&self) -> BackendUsed {
        BackendUsed::Reference
    }
    fn precision(&self, _job: &Job) -> Precision {
        Precision::F64
    }
    fn run(&self, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<Report> {
        let (s, k, b) = (&job.scheme, job.levels, job.boundary);
        if sink.streams() {
            let tiles = reference_stream(job, plan, sink)?;
            return Ok(Report { passes: k, tiles });
        }
        let levels: Vec<Data> = match (&job.data, &job.output) {
            (Data::Curve(c), Output::Every) => reference::refine_curve_levels(c, s, k, b)?
                .into_iter()
                .map(Data::Curve)
                .collect(),
            (Data::Grid(g), Output::Every) => reference::refine_grid_levels(g, s, k, b)?
                .into_iter()
                .map(Data::Grid)
                .collect(),
            (Data::Curve(c), _) => vec![Data::Curve(reference::refine_curve(c, s, k, b)?)],
            (Data::Grid(g), _) => vec![Data::Grid(reference::refine_grid(g, s, k, b)?)],
        };
        let first = if job.output == Output::Every { 1 } else { k };
        for (i, d) in levels.into_iter().enumerate() {
            sink.level(first + i, d)?;
        }
        Ok(Report {
            passes: k,
            tiles: 1,
        })
    }
}

/// The fewest tiles (a power of two, or one per output) of `0..n_out`
/// whose probed tiles all take at most `budget` bytes by `bytes`; `None`
/// when even one-point tiles do not fit.
fn tiles_within(n_out: i64, budget: u64, bytes: impl Fn(Win) -> u64) -> Option<Vec<Win>> {
    let mut parts = 1i64;
    loop {
        let tiles = split(n_out, parts);
        if probe(&tiles, PROBE).iter().all(|&t| bytes(t) <= budget) {
            return Some(tiles);
        }
        if parts >= n_out {
            return None;
        }
        parts = (parts * 2).min(n_out);
    }
}

/// The reference's stream (see [`Reference`]): returns the tiles run.
fn reference_stream(job: &Job, plan: &Plan, sink: &mut Sink) -> Result<usize> {
    let budget = job.options.memory_budget.unwrap_or(u64::MAX);
    let dim = plan.dim;
    let over = |needed: u64, what: &str| Error::MemoryBudget {
        budget,
        needed,
        what: what.into(),
    };
    match (&job.data, &plan.steps) {
        (Data::Curve(c), Steps::Curve(lv)) => {
            let axis = level_axis(lv);
            let n = c.len();
            let n_out = plan.shape_out[0];
            let base = (n * dim) as u64;
            let bytes = |t: Win| (base + curve_tile_values(&axis, t, dim)).saturating_mul(8);
            let what = "the curve's input and a one-point tile with its halo";
            let tiles = tiles_within(n_out as i64, budget, bytes)
                .ok_or_else(|| over(curve_least(&axis, n, n_out, dim, 8), what))?;
            let mut bar = job.options.progress.start(Task::Refine, tiles.len());
            for &tile in &tiles {
                let w = windows(&axis, tile);
                let mut cur = Vec::with_capacity(((w[0].1 - w[0].0 + 1) as usize) * dim);
                for j in w[0].0..=w[0].1 {
                    let j = j.rem_euclid(n as i64) as usize;
                    cur.extend_from_slice(&c.data[j * dim..(j + 1) * dim]);
                }
                for (l, p) in axis.iter().enumerate() {
                    let step = sub_step(p, w[l], w[l + 1]);
                    cur = reference::step_curve(&cur, dim, &lv.masks[l], &step);
                }
                sink.band(&cur)?;
                bar.step()?;
            }
            Ok(tiles.len())
        }
        (Data::Grid(g), Steps::Grid(lv)) => {
            let axes = level_axes(lv);
            let shape_out = [plan.shape_out[0], plan.shape_out[1]];
            let input = (g.rows * g.cols * dim) as u64;
            let bytes = |t: Win| {
                (input + reference_band_values(&axes, t, shape_out[1], dim)).saturating_mul(8)
            };
            let what = "the grid's input and a one-row band with its halo, level by level";
            let tiles = tiles_within(shape_out[0] as i64, budget, bytes)
                .ok_or_else(|| over(reference_grid_least(&axes, input, shape_out, dim), what))?;
            let mut bar = job.options.progress.start(Task::Refine, tiles.len());
            let all_cols = (0, shape_out[1] as i64 - 1);
            for &tile in &tiles {
                let w = [windows(&axes[0], tile), windows(&axes[1], all_cols)];
                let mut cur = Vec::new();
                for i in w[0][0].0..=w[0][0].1 {
                    let i = i.rem_euclid(g.rows as i64) as usize;
                    for j in w[1][0].0..=w[1][0].1 {
                        let j = j.rem_euclid(g.cols as i64) as usize;
                        let at = (i * g.cols + j) * dim;
                        cur.extend_from_slice(&g.data[at..at + dim]);
                    }
                }
                for (l, mask) in lv.masks.iter().enumerate() {
                    let steps = [0, 1].map(|a| sub_step(&axes[a][l], w[a][l], w[a][l + 1]));
                    cur = reference::step_grid(&cur, steps[1].n_in, dim, mask, &steps);
                }
                sink.band(&cur)?;
                bar.step()?;
            }
            Ok(tiles.len())
        }
        _ => Err(Error::Shape(
            "the plan does not match the job's data".into(),
        )),
    }
}

/// Refines `job` on `backend` (see the module docs): the one entry point of
/// the library, the CLI, the renderer and the Python package.
pub fn refine(job: &Job, backend: Backend) -> Result<Refined> {
    on_backend(job, backend, |ctx| refine_on(job, ctx), |b| host(job, b))
}

/// A job's last level where [`refine_for_drawing`] left it.
#[derive(Debug)]
pub enum ForDrawing {
    /// Refined on the CPU (or downloaded): the door's usual result.
    Host(Refined),
    /// Refined on the GPU and kept there, in the process-wide context's
    /// device ([`GpuContext::shared`]), for a renderer on that device.
    Gpu {
        /// The last level, as f32 values on the device.
        buffer: GpuBuffer,
        /// Where its points sit ([`Refined::axes`]).
        axes: Vec<Axis>,
        /// The backend that ran.
        used: BackendUsed,
        /// Passes and tiles.
        report: Report,
    },
}

/// [`refine`]'s one variant, for drawing: on the GPU the last level stays in
/// a device buffer (nothing is downloaded, so nothing is checked: a drawing
/// shows what was computed); on the CPU and after a fallback the result is
/// [`refine`]'s. `backend` means what it means for [`refine`], fallback
/// included. Only the last level of a job kept in memory can stay on the
/// GPU; streams and every-level jobs run as [`refine`] runs them.
pub fn refine_for_drawing(job: &Job, backend: Backend) -> Result<ForDrawing> {
    if job.output != Output::Last {
        return refine(job, backend).map(ForDrawing::Host);
    }
    on_backend(
        job,
        backend,
        |ctx| {
            let kept = ctx.refine_on_gpu(job)?;
            Ok(ForDrawing::Gpu {
                buffer: kept.buffer,
                axes: kept.axes,
                used: ctx.used(),
                report: kept.report,
            })
        },
        |b| host(job, b).map(ForDrawing::Host),
    )
}

/// `job` on the CPU (the fast backend, f64, with the job's thread count)
/// or the reference.
fn host(job: &Job, backend: Backend) -> Result<Refined> {
    match backend {
        Backend::Reference => refine_on(job, &Reference),
        _ => refine_on(
            job,
            &cpu::Cpu::new(CpuOptions {
                threads: job.options.threads,
                ..CpuOptions::default()
            })?,
        ),
    }
}

/// The backend rule, in one place: `cpu`/`reference` run `on_host`; `gpu`
/// runs `on_gpu` on the shared context and never falls back; `auto` runs
/// `on_gpu` on a hardware GPU ([`auto_gpu`]) under [`auto_rule`], and
/// `on_host` on the CPU otherwise.
fn on_backend<T>(
    job: &Job,
    backend: Backend,
    on_gpu: impl FnOnce(&GpuContext) -> Result<T>,
    on_host: impl FnOnce(Backend) -> Result<T>,
) -> Result<T> {
    match backend {
        Backend::Reference | Backend::Cpu => on_host(backend),
        Backend::Gpu => on_gpu(&GpuContext::shared()?),
        Backend::Auto => match auto_gpu() {
            Some(ctx) => auto_rule(job, || on_gpu(&ctx), || on_host(Backend::Cpu)),
            None => on_host(Backend::Cpu),
        },
    }
}

/// [`Backend::Auto`]'s rule once a hardware GPU is chosen, with `gpu` as
/// that GPU (the door passes the shared context; tests pass a stand-in):
/// the fast CPU backend (f64) runs the job instead, with a one-line notice
/// on stderr, when an input value lies outside the f32 range the GPU
/// computes in; and after the GPU ran, when it reports
/// [`Error::DeviceLimit`], [`Error::Gpu`] or [`Error::NonFiniteOutput`]
/// (its f32 values overflowed, where f64 may not). Any other error is
/// returned as it is.
pub fn refine_auto_on(job: &Job, gpu: &dyn Refiner) -> Result<Refined> {
    auto_rule(job, || refine_on(job, gpu), || host(job, Backend::Cpu))
}

/// [`refine_auto_on`]'s rule for any result type: `on_gpu` runs the job on
/// the GPU, `on_cpu` on the fast CPU backend.
fn auto_rule<T>(
    job: &Job,
    on_gpu: impl FnOnce() -> Result<T>,
    on_cpu: impl FnOnce() -> Result<T>,
) -> Result<T> {
    if let Some(v) = outside_f32(job.data.values()) {
        notice(&format!(
            "the input holds {v:e}, outside the f32 range the GPU computes in; running on the CPU (f64)"
        ));
        return on_cpu();
    }
    match on_gpu() {
        Err(e @ (Error::DeviceLimit { .. } | Error::Gpu(_))) => {
            notice(&format!("{e}; running on the CPU instead"));
            on_cpu()
        }
        Err(Error::NonFiniteOutput { level, value, .. }) => {
            notice(&format!(
                "level {level}: the GPU's f32 values overflowed ({value}); running on the CPU (f64) instead"
            ));
            on_cpu()
        }
        r => r,
    }
}

/// The first finite value of `values` that f32 cannot hold (it would round
/// to an infinity), if any: a job with such input is one `auto` keeps off
/// the GPU.
fn outside_f32(values: &[f64]) -> Option<f64> {
    values
        .iter()
        .copied()
        .find(|v| v.is_finite() && !(*v as f32).is_finite())
}

/// One line on stderr, prefixed `subdiv:`.
pub(crate) fn notice(msg: &str) {
    eprintln!("subdiv: {msg}");
}

/// The GPU [`Backend::Auto`] tries first: the shared context
/// ([`GpuContext::shared`]) when it opens on a hardware adapter; `None`
/// for a software adapter ([`GpuContext::is_software`]: the CPU backend is
/// then used silently) and when no adapter opens (said once per process, in
/// one line on stderr).
pub fn auto_gpu() -> Option<GpuContext> {
    static NOTICE: AtomicBool = AtomicBool::new(false);
    match GpuContext::shared() {
        Ok(c) if c.is_software() => None,
        Ok(c) => Some(c),
        Err(e) => {
            if !NOTICE.swap(true, Ordering::Relaxed) {
                let why = match e {
                    Error::NoAdapter(s) => s,
                    e => e.to_string(),
                };
                notice(&format!("no usable GPU ({why}); running on the CPU"));
            }
            None
        }
    }
}

/// Whether a GPU adapter opens (the process-wide context; see [`GpuContext::shared`]).
pub fn gpu_available() -> bool {
    GpuContext::shared().is_ok()
}

/// A multi-line report of the GPU: adapter name, backend, driver, the limits
/// that bound a job, and the largest curve and grid that fit untiled. Fails
/// with [`Error::NoAdapter`] when there is no GPU.
pub fn gpu_info() -> Result<String> {
    Ok(GpuContext::shared()?.info().to_string())
}
