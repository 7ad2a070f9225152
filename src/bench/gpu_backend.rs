//! The GPU backend as a [`BenchBackend`].
//!
//! Every run is timed as a whole job from the f64 input in host memory to
//! the f32 output in host memory, in the same way whether or not the job
//! fits the device in one piece:
//!
//! - **untiled**: the setup (planning, f64 → f32 conversion, the schedule,
//!   fresh device buffers and bind groups; `setup_s`), then three steps
//!   apart, each waiting for the device to go idle: the upload of the
//!   input, the kernels (one submission of every pass, then a blocking
//!   poll; nothing is downloaded) and the download of the last level. The
//!   total is the sum of the four. The kernels are timed by the host's
//!   clock and, where the context has timestamp queries
//!   ([`GpuContext::timestamps`]), by the device's too
//!   ([`StagedRun::time_passes`]), which the runner then reports.
//! - **tiled** (a workload whose buffers exceed the device's limits, W4 and
//!   W5 on lavapipe, or [`RunOptions::max_tile_values`]): the same work
//!   tile by tile (the GPU backend's internal tiler, planned through the same
//!   [`crate::plan::Plan`]), each tile
//!   staged, uploaded, computed and downloaded in turn, so such a run
//!   reports only its total (as the host-timed kernel time too) and no
//!   separate setup, upload or download; where the context has timestamp
//!   queries, the device's time of every tile's passes, summed, is its
//!   kernel time.
//!
//! Both kinds copy the output into the previous run's host vector, whose
//! pages are already mapped; [`BenchBackend::poison`] fills it with NaN
//! before each timed run (the device buffers are fresh, zeroed, each run).
//!
//! [`BenchBackend::device_fill`] measures the device's own write bandwidth
//! with `shaders/fill.wgsl`, the GPU-side roofline of the table, on a buffer
//! of the output's size or of the largest storage binding where that is
//! smaller (one kernel cannot write more; lavapipe: 128 MiB), by both clocks
//! where the device has timestamps, so it is divided by the same clock as
//! the kernels.

use super::suite::{BackendChoice, BenchOptions};
use super::workloads::{sample_of, BenchBackend, DeviceFill, RunTiming, Workload};
use crate::data::Data;
use crate::error::{Error, Result};
use crate::gpu::{schedule, GpuContext, RunOptions, Schedule, StagedRun};
use crate::job::Options;
use crate::plan::{Plan, Target};
use crate::progress::ProgressFn;
use std::time::Instant;

/// The GPU backend (f32) on a [`GpuContext`], fused and separable as
/// [`RunOptions`] say.
pub struct GpuBench {
    ctx: GpuContext,
    opts: RunOptions,
    job: Option<(Workload, Data)>,
    tiled: bool,
    staged: Option<StagedRun>,
    out: Vec<f32>,
    progress: ProgressFn,
}

impl GpuBench {
    /// A GPU bench backend on `ctx`; `opts.fuse` and `opts.separable` pick the plan.
    pub fn new(ctx: GpuContext, opts: RunOptions) -> Self {
        GpuBench {
            ctx,
            opts,
            job: None,
            tiled: false,
            staged: None,
            out: Vec::new(),
            progress: ProgressFn::none(),
        }
    }

    /// The same backend reporting the tiles of its tiled runs to `progress`
    /// ([`crate::progress`]; nowhere by default).
    pub fn with_progress(mut self, progress: ProgressFn) -> Self {
        self.progress = progress;
        self
    }

    /// Whether the prepared workload runs tile by tile.
    pub fn is_tiled(&self) -> bool {
        self.tiled
    }

    /// The last run's output (f32, interleaved).
    pub fn output(&self) -> &[f32] {
        &self.out
    }

    /// The job's plan, through the same [`Plan`] every backend runs.
    fn job_plan(w: &Workload, input: &Data, o: &RunOptions) -> Result<Plan> {
        let options = Options {
            fuse: o.fuse,
            separable: o.separable,
            max_tile_values: o.max_tile_values,
            gpu_tiles: o.gpu_tiles,
            ..Options::default()
        };
        w.plan(input, &options, Target::Gpu)
    }

    /// Plans `w` on `input` and converts the input: the schedule (planned
    /// without size limits) and the f32 input.
    fn plan(&self, w: &Workload, input: &Data) -> Result<(Schedule, Vec<f32>)> {
        let caps = crate::gpu::DeviceCaps {
            // Planned without size limits: too large a job is tiled, not refused.
            max_storage_binding: u64::MAX / 8,
            max_buffer: u64::MAX / 8,
            ..self.opts.caps(self.ctx.caps())
        };
        let plan = Self::job_plan(w, input, &self.opts)?;
        Ok((schedule(&plan, &caps)?, narrow(input.values())))
    }

    /// Whether `s` has a data buffer over [`RunOptions::max_tile_values`].
    fn over_tile_limit(&self, s: &Schedule) -> bool {
        self.opts
            .max_tile_values
            .is_some_and(|v| s.slot_values.iter().chain([&s.values(0)]).any(|&x| x > v))
    }
}

/// The GPU bench backends `args` asks for: one on the shared context when
/// `--backend gpu|all` and an adapter opens; none (with a notice on stderr)
/// when no adapter opens.
pub fn gpu_backends(args: &BenchOptions) -> Vec<Box<dyn BenchBackend>> {
    if !matches!(args.backend, BackendChoice::Gpu | BackendChoice::All) {
        return Vec::new();
    }
    match GpuContext::shared() {
        Ok(ctx) => {
            eprintln!(
                "gpu: {} (kernel ms: {})",
                ctx.adapter_info().name,
                if ctx.timestamps() {
                    "GPU timestamp queries"
                } else {
                    "the host's clock"
                }
            );
            let opts = RunOptions {
                fuse: !args.no_fuse,
                separable: !args.no_separable,
                gpu_tiles: args.gpu_tiles,
                ..RunOptions::default()
            };
            vec![Box::new(
                GpuBench::new(ctx, opts).with_progress(args.progress.clone()),
            )]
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
    /// `gpu`, `-tiles` added with workgroup tiles (`--gpu-tiles`), so
    /// rows of each kind stay apart in one table or JSON file.
    fn name(&self) -> String {
        let mut n = String::from("gpu");
        if self.opts.gpu_tiles {
            n.push_str("-tiles");
        }
        n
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
        self.job = None;
        self.staged = None;
        let (schedule, _) = self.plan(w, input)?;
        self.tiled = self.over_tile_limit(&schedule);
        if !self.tiled {
            match schedule.check(&self.ctx.caps()) {
                Ok(()) => {}
                Err(Error::DeviceLimit { .. }) => self.tiled = true,
                Err(e) => return Err(e),
            }
        }
        self.job = Some((w.clone(), input.clone()));
        Ok(())
    }

    fn run(&mut self) -> Result<RunTiming> {
        let (w, input) = self
            .job
            .as_ref()
            .ok_or_else(|| Error::Shape("no workload prepared".into()))?;
        if self.tiled {
            let (ctx, o, out) = (&self.ctx, &self.opts, &mut self.out);
            let progress = &self.progress;
            let mut device_kernel_s = None;
            let t = timed(|| {
                // Into the previous run's output (as the CPU bench does),
                // so the timing is not that of faulting in fresh pages.
                let plan = Self::job_plan(w, input, o)?;
                device_kernel_s = ctx
                    .last_into(&plan, &crate::gpu::narrow(input)?, o, progress, out)?
                    .device_s;
                Ok(())
            })?;
            return Ok(RunTiming {
                total_s: t,
                setup_s: None,
                upload_s: None,
                kernel_s: t,
                device_kernel_s,
                download_s: None,
            });
        }
        // The previous run's device buffers go first, so that a run does
        // not hold two sets; the new ones are fresh (zeroed) ones.
        self.staged = None;
        let start = Instant::now();
        let (schedule, host_in) = self.plan(w, input)?;
        let (ctx, out) = (&self.ctx, &mut self.out);
        let st = self.staged.insert(ctx.stage(&schedule, false)?);
        let setup = start.elapsed().as_secs_f64();
        let up = timed(|| st.upload_input(&host_in))?;
        let kernels = st.time_passes()?;
        // Into the previous run's vector: its pages are already mapped.
        let down = timed(|| {
            st.download_last_with(|v| {
                out.clear();
                out.extend_from_slice(v);
                Ok(())
            })
        })?;
        Ok(RunTiming {
            total_s: setup + up + kernels.host_s + down,
            setup_s: Some(setup),
            upload_s: Some(up),
            kernel_s: kernels.host_s,
            device_kernel_s: kernels.device_s,
            download_s: Some(down),
        })
    }

    fn poison(&mut self) -> Result<()> {
        self.out.fill(f32::NAN);
        Ok(())
    }

    fn output_values(&self) -> usize {
        self.out.len()
    }

    fn sample(&self, idx: &[usize]) -> Result<Vec<f64>> {
        sample_of(&self.out, idx)
    }

    fn device_fill(&mut self, bytes: u64, runs: usize) -> Option<DeviceFill> {
        // The size `fill_bandwidth` fills: capped at one storage binding.
        let caps = self.ctx.caps();
        let max = caps.max_storage_binding.min(caps.max_buffer);
        let filled = bytes.clamp(16, max) / 16 * 16;
        let rate = self.ctx.fill_rate(bytes, runs).ok()?;
        Some(DeviceFill {
            bytes_per_s: rate.host,
            timestamp_bytes_per_s: rate.device,
            bytes: filled,
        })
    }

    fn release(&mut self) {
        self.job = None;
        self.tiled = false;
        self.staged = None;
        self.out = Vec::new();
    }
}
