//! One door to every backend: [`refine`] plans a [`Job`] once
//! ([`Plan::new`]) for the backend that runs it, hands the plan to that
//! backend's [`Refiner`], and passes every result through one [`Sink`]
//! (the post-conditions: finite values, checked per level, band or tile;
//! streams written atomically). The backends are the GPU kernels
//! ([`GpuContext`]), the fast CPU backend ([`cpu::Cpu`], f64,
//! multi-threaded, fused and separable) and the f64 reference
//! ([`Reference`], the oracle).
//!
//! [`Backend::Auto`] (the default) runs on the GPU when an adapter opens and
//! falls back to the fast CPU backend otherwise, saying so in one line on
//! stderr. It also falls back when a job exceeds the GPU's limits
//! ([`Error::DeviceLimit`]) or the GPU fails ([`Error::Gpu`]), again with a
//! one-line notice — for every output kind, streams included (a stream's
//! partial file is discarded and the CPU starts it afresh). Errors about the
//! job itself (too few points, bad parameters, a budget below the floor,
//! non-finite values) are returned as they are: the CPU would refuse the job
//! too. [`Backend::Gpu`] never falls back. `--backend` means the same in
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
use crate::gpu::GpuContext;
use crate::job::{Job, Output};
use crate::plan::{Plan, Steps, Target};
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
    /// The GPU when it can do the job, else the CPU (with a notice on stderr).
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
                bar.step();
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
                bar.step();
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
    let cpu = || -> Result<Refined> {
        let engine = cpu::Cpu::new(CpuOptions {
            threads: job.options.threads,
            ..CpuOptions::default()
        })?;
        refine_on(job, &engine)
    };
    match backend {
        Backend::Reference => refine_on(job, &Reference),
        Backend::Cpu => cpu(),
        Backend::Gpu => refine_on(job, &GpuContext::shared()?),
        Backend::Auto => {
            let Some(ctx) = context(backend)? else {
                return cpu();
            };
            match refine_on(job, &ctx) {
                Err(e @ (Error::DeviceLimit { .. } | Error::Gpu(_))) => {
                    notice(&format!("{e}; running on the CPU instead"));
                    cpu()
                }
                r => r,
            }
        }
    }
}

/// One line on stderr, prefixed `subdiv:`.
pub(crate) fn notice(msg: &str) {
    eprintln!("subdiv: {msg}");
}

/// The GPU context to use, or `None` for the CPU.
fn context(backend: Backend) -> Result<Option<GpuContext>> {
    static NOTICE: AtomicBool = AtomicBool::new(false);
    match backend {
        Backend::Cpu | Backend::Reference => Ok(None),
        Backend::Gpu => GpuContext::shared().map(Some),
        Backend::Auto => match GpuContext::shared() {
            Ok(c) => Ok(Some(c)),
            Err(e) => {
                if !NOTICE.swap(true, Ordering::Relaxed) {
                    let why = match e {
                        Error::NoAdapter(s) => s,
                        e => e.to_string(),
                    };
                    notice(&format!("no usable GPU ({why}); running on the CPU"));
                }
                Ok(None)
            }
        },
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
