//! One facade over the backends: the GPU kernels, the fast CPU backend
//! ([`crate::cpu`], f64, multi-threaded, fused and separable) and the f64 CPU
//! reference ([`crate::reference`], the oracle).
//!
//! [`Backend::Auto`] (the default) runs on the GPU when an adapter opens and
//! falls back to the CPU otherwise, saying so in one line on stderr. It also
//! falls back when a job exceeds the GPU's limits ([`Error::DeviceLimit`]) or
//! the GPU fails ([`Error::Gpu`]), again with a one-line notice. Errors about
//! the input itself (too few points, bad parameters) are returned as they are:
//! the CPU would refuse the job too. [`Backend::Gpu`] never falls back.

use crate::boundary::Boundary;
use crate::cpu::{self, CpuOptions};
use crate::data::{Curve, Data, Grid};
use crate::error::{Error, Result};
use crate::gpu::{Download, GpuContext, RunOptions};
use crate::reference;
use crate::scheme::Scheme;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};

/// Which backend to refine on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Backend {
    /// The fast CPU backend in f64 ([`crate::cpu`]); every-level runs use the reference.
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

/// The backend that actually ran a job.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BackendUsed {
    /// The fast CPU backend (f64).
    Cpu,
    /// The f64 CPU reference.
    Reference,
    /// The GPU.
    Gpu {
        /// The adapter's name.
        adapter: String,
    },
}

impl fmt::Display for BackendUsed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BackendUsed::Cpu => f.write_str("cpu (fast f64)"),
            BackendUsed::Reference => f.write_str("cpu (f64 reference)"),
            BackendUsed::Gpu { adapter } => write!(f, "gpu ({adapter})"),
        }
    }
}

fn notice(msg: &str) {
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

/// Runs `gpu` on the chosen backend's context, or `cpu` when there is none
/// (or, under `Auto`, when the GPU cannot do the job). `cpu(true)` must run
/// the f64 reference, `cpu(false)` may run the fast CPU backend.
fn dispatch<T>(
    backend: Backend,
    gpu: impl FnOnce(&GpuContext) -> Result<T>,
    cpu: impl FnOnce(bool) -> Result<(T, BackendUsed)>,
) -> Result<(T, BackendUsed)> {
    if backend == Backend::Reference {
        return cpu(true);
    }
    let Some(ctx) = context(backend)? else {
        return cpu(false);
    };
    match gpu(&ctx) {
        Ok(v) => Ok((
            v,
            BackendUsed::Gpu {
                adapter: ctx.adapter_info().name.clone(),
            },
        )),
        Err(e @ (Error::DeviceLimit { .. } | Error::Gpu(_))) if backend == Backend::Auto => {
            notice(&format!("{e}; running on the CPU instead"));
            cpu(false)
        }
        Err(e) => Err(e),
    }
}

/// The fast CPU backend with the same fusing and separable choices as the GPU's.
fn fast_with(gpu: &RunOptions) -> CpuOptions {
    CpuOptions {
        fuse: gpu.fuse,
        separable: gpu.separable,
        ..CpuOptions::default()
    }
}

fn last_only() -> RunOptions {
    RunOptions {
        download: Download::Last,
        ..RunOptions::default()
    }
}

fn all_levels() -> RunOptions {
    RunOptions {
        download: Download::All,
        ..RunOptions::default()
    }
}

/// Refines a curve by `levels` levels; returns the last level (the input for 0 levels).
pub fn refine_curve(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
) -> Result<(Curve, BackendUsed)> {
    refine_curve_with(curve, scheme, levels, boundary, backend, &last_only())
}

/// [`refine_curve`] with the GPU's options (fusion, separable passes, tile
/// limits, memory budget); jobs over the GPU's limits run tile by tile
/// ([`GpuContext::refine_curve_last`]). `gpu.download` is ignored.
pub fn refine_curve_with(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
    gpu: &RunOptions,
) -> Result<(Curve, BackendUsed)> {
    dispatch(
        backend,
        |ctx| ctx.refine_curve_last(curve, scheme, levels, boundary, gpu),
        |oracle| {
            if oracle {
                Ok((
                    reference::refine_curve(curve, scheme, levels, boundary)?,
                    BackendUsed::Reference,
                ))
            } else {
                Ok((
                    cpu::refine_curve_f64(curve, scheme, levels, boundary, &fast_with(gpu))?,
                    BackendUsed::Cpu,
                ))
            }
        },
    )
}

/// Refines a curve by `levels` levels; returns every level `1..=levels`.
pub fn refine_curve_levels(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
) -> Result<(Vec<Curve>, BackendUsed)> {
    dispatch(
        backend,
        |ctx| {
            let run = ctx.refine_curve(curve, scheme, levels, boundary, &all_levels())?;
            Ok(run.levels.into_iter().map(|(_, c)| c).collect())
        },
        // Every level on the CPU: the reference (the fast backend fuses levels away).
        |_| {
            Ok((
                reference::refine_curve_levels(curve, scheme, levels, boundary)?,
                BackendUsed::Reference,
            ))
        },
    )
}

/// Refines a grid by `levels` levels with the scheme's full 2D masks; returns the last level.
pub fn refine_grid(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
) -> Result<(Grid, BackendUsed)> {
    refine_grid_with(grid, scheme, levels, boundary, backend, &last_only())
}

/// [`refine_grid`] with the GPU's options; tiled past the GPU's limits
/// ([`GpuContext::refine_grid_last`]). `gpu.download` is ignored.
pub fn refine_grid_with(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
    gpu: &RunOptions,
) -> Result<(Grid, BackendUsed)> {
    dispatch(
        backend,
        |ctx| ctx.refine_grid_last(grid, scheme, levels, boundary, gpu),
        |oracle| {
            if oracle {
                Ok((
                    reference::refine_grid(grid, scheme, levels, boundary)?,
                    BackendUsed::Reference,
                ))
            } else {
                Ok((
                    cpu::refine_grid_f64(grid, scheme, levels, boundary, &fast_with(gpu))?,
                    BackendUsed::Cpu,
                ))
            }
        },
    )
}

/// Refines a grid by `levels` levels; returns every level `1..=levels`.
pub fn refine_grid_levels(
    grid: &Grid,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
) -> Result<(Vec<Grid>, BackendUsed)> {
    dispatch(
        backend,
        |ctx| {
            let run = ctx.refine_grid(grid, scheme, levels, boundary, &all_levels())?;
            Ok(run.levels.into_iter().map(|(_, g)| g).collect())
        },
        |_| {
            Ok((
                reference::refine_grid_levels(grid, scheme, levels, boundary)?,
                BackendUsed::Reference,
            ))
        },
    )
}

/// Refines a curve or a grid; returns the last level.
pub fn refine(
    data: &Data,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    backend: Backend,
) -> Result<(Data, BackendUsed)> {
    match data {
        Data::Curve(c) => {
            refine_curve(c, scheme, levels, boundary, backend).map(|(c, u)| (Data::Curve(c), u))
        }
        Data::Grid(g) => {
            refine_grid(g, scheme, levels, boundary, backend).map(|(g, u)| (Data::Grid(g), u))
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
