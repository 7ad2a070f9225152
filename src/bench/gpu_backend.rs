//! The GPU backend as a [`BenchBackend`].
//!
//! The schedule, buffers and bind groups are made in `prepare` (not timed).
//! Each run times three steps apart, each waiting for the device to go
//! idle: the upload of the input, the kernels (one submission of every pass,
//! then a blocking poll; nothing is downloaded) and the download of the last
//! level. The total is their sum.
//!
//! A workload whose buffers exceed the device's limits (W4 and W5 on
//! lavapipe) runs tile by tile ([`GpuContext::refine_grid_last_f32`]); each
//! tile uploads, computes and downloads in turn, so such a run reports only
//! its total (as the kernel time too) and no separate upload or download.
//!
//! [`BenchBackend::device_fill`] measures the device's own write bandwidth
//! with `shaders/fill.wgsl`, the GPU-side roofline of the table.

use super::cli::{BackendChoice, BenchArgs};
use super::{BenchBackend, RunTiming, Workload};
use crate::data::Data;
use crate::error::{Error, Result};
use crate::gpu::{curve_schedule, grid_schedule, GpuContext, RunOptions, StagedRun};
use crate::plan::{plan_curve, plan_grid};
use std::time::Instant;

/// The GPU backend (f32) on a [`GpuContext`], fused and separable as
/// [`RunOptions`] say.
pub struct GpuBench {
    ctx: GpuContext,
    opts: RunOptions,
    staged: Option<StagedRun>,
    tiled: Option<(Workload, Data)>,
    input: Vec<f32>,
    out: Vec<f32>,
}

impl GpuBench {
    /// A GPU bench backend on `ctx`; `opts.fuse` and `opts.separable` pick the plan.
    pub fn new(ctx: GpuContext, opts: RunOptions) -> Self {
        GpuBench {
            ctx,
            opts,
            staged: None,
            tiled: None,
            input: Vec::new(),
            out: Vec::new(),
        }
    }
}

/// The GPU bench backends `args` asks for: one on the shared context when
/// `--backend gpu|all` and an adapter opens; none (with a notice on stderr)
/// when no adapter opens.
pub fn gpu_backends(args: &BenchArgs) -> Vec<Box<dyn BenchBackend>> {
    if !matches!(args.backend, BackendChoice::Gpu | BackendChoice::All) {
        return Vec::new();
    }
    match GpuContext::shared() {
        Ok(ctx) => {
            eprintln!("gpu: {}", ctx.adapter_info().name);
            let opts = RunOptions {
                fuse: !args.no_fuse,
                separable: !args.no_separable,
                ..RunOptions::default()
            };
            vec![Box::new(GpuBench::new(ctx, opts))]
        }
        Err(e) => {
            eprintln!("note: no GPU adapter opened ({e}); skipping the GPU backend");
            Vec::new()
        }
    }
}

fn narrow(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

fn timed(f: impl FnOnce() -> Result<()>) -> Result<f64> {
    let s = Instant::now();
    f()?;
    Ok(s.elapsed().as_secs_f64())
}

impl BenchBackend for GpuBench {
    fn name(&self) -> String {
        "gpu".into()
    }

    fn value_bytes(&self) -> usize {
        4
    }

    fn tolerance(&self, levels: usize) -> f64 {
        // f32 throughout; a fused composite sums more terms per output than
        // one level does, so allow a little more than the CPU's f32 bound.
        1e-5 * levels.max(1) as f64
    }

    fn prepare(&mut self, w: &Workload, input: &Data) -> Result<()> {
        let caps = self.ctx.caps_for(&self.opts);
        let caps = crate::gpu::DeviceCaps {
            // Planned without size limits: too large a job is tiled, not refused.
            max_storage_binding: u64::MAX / 8,
            max_buffer: u64::MAX / 8,
            ..caps
        };
        let schedule = match input {
            Data::Curve(c) => {
                let plan = plan_curve(c.len(), c.dim, &w.scheme, w.levels, w.boundary)?;
                self.input = narrow(&c.data);
                curve_schedule(&plan, c.len(), &caps, &self.opts)?
            }
            Data::Grid(g) => {
                let plan = plan_grid(g.rows, g.cols, g.dim, &w.scheme, w.levels, w.boundary)?;
                self.input = narrow(&g.data);
                grid_schedule(&plan, g.rows, g.cols, &caps, &self.opts)?
            }
        };
        self.tiled = None;
        self.staged = None;
        match self.ctx.stage(&schedule, false) {
            Ok(st) => self.staged = Some(st),
            Err(Error::DeviceLimit { .. }) => self.tiled = Some((w.clone(), input.clone())),
            Err(e) => return Err(e),
        }
        Ok(())
    }

    fn run(&mut self) -> Result<RunTiming> {
        if let Some((w, input)) = &self.tiled {
            let (ctx, o) = (&self.ctx, &self.opts);
            let out = &mut self.out;
            let t = timed(|| {
                // Into the previous run's output (as the CPU bench does),
                // so the timing is not that of faulting in fresh pages.
                match input {
                    Data::Curve(c) => {
                        *out = ctx.refine_curve_last_f32(c, &w.scheme, w.levels, w.boundary, o)?;
                    }
                    Data::Grid(g) => {
                        ctx.refine_grid_last_f32_into(g, &w.scheme, w.levels, w.boundary, o, out)?;
                    }
                }
                Ok(())
            })?;
            return Ok(RunTiming {
                total_s: t,
                upload_s: None,
                kernel_s: t,
                download_s: None,
            });
        }
        let st = self
            .staged
            .as_mut()
            .ok_or_else(|| Error::Shape("no workload prepared".into()))?;
        let ctx = &self.ctx;
        let up = timed(|| ctx.upload_input(st, &self.input))?;
        let kernels = timed(|| ctx.run_passes(st))?;
        let out = &mut self.out;
        // Into the previous run's vector: its pages are already mapped.
        let down = timed(|| {
            ctx.download_last_with(st, |v| {
                out.clear();
                out.extend_from_slice(v);
                Ok(())
            })
        })?;
        Ok(RunTiming {
            total_s: up + kernels + down,
            upload_s: Some(up),
            kernel_s: kernels,
            download_s: Some(down),
        })
    }

    fn sample(&self, idx: &[usize]) -> Result<Vec<f64>> {
        idx.iter()
            .map(|&i| {
                self.out.get(i).map(|&x| f64::from(x)).ok_or_else(|| {
                    Error::Shape(format!(
                        "sample index {i} is outside the output ({} values)",
                        self.out.len()
                    ))
                })
            })
            .collect()
    }

    fn device_fill(&mut self, bytes: u64, runs: usize) -> Option<f64> {
        self.ctx.fill_bandwidth(bytes, runs).ok()
    }

    fn release(&mut self) {
        self.staged = None;
        self.tiled = None;
        self.input = Vec::new();
        self.out = Vec::new();
    }
}
