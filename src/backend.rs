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
use crate::plan::{Axis, Plan, Target};
use crate::reference;
pub use crate::refiner::{refine_on, BackendUsed, Refined, Refiner, Report};
pub use crate::sink::{Produced, Sink};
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
/// computes from the job with its own, independent index arithmetic; a
/// stream is computed whole and written through the sink (the reference is
/// the oracle, not a streaming engine: beyond the plan's floor it ignores
/// the budget).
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
    fn run(&self, job: &Job, _plan: &Plan, sink: &mut Sink) -> Result<Report> {
        let (s, k, b) = (&job.scheme, job.levels, job.boundary);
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
