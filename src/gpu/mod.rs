//! The GPU backend: WGSL compute kernels run through wgpu.
//!
//! - [`GpuContext`] opens a headless adapter and device (honouring
//!   `WGPU_BACKEND`, `WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF`), builds the
//!   kernels once and caches one pipeline per specialisation (arity, taps
//!   per phase, D, border or interior, vec4 moves).
//! - [`Schedule`] is the plan of K levels as data — passes, tap tables, buffer
//!   sizes, dispatch sizes — built from a [`crate::plan::CurvePlan`] or
//!   [`crate::plan::GridPlan`] and checked against the device's limits before
//!   any buffer is created ([`crate::Error::DeviceLimit`]).
//! - [`emulate`] runs a [`Schedule`] on the CPU exactly as the kernels
//!   would (every dispatch, its decoded parameter bytes, f32 arithmetic), so
//!   schedules are tested against the reference without an adapter
//!   (`tests/cpu/schedule_emulate.rs`).
//! - [`GpuContext::refine`] runs a [`crate::Job`] through the crate's one
//!   door ([`crate::backend::refine_on`]): the job's [`crate::plan::Plan`]
//!   becomes a [`Schedule`] whose passes are recorded into one submission;
//!   levels ping-pong between two buffers and stay on the GPU. Jobs over the
//!   device's limits or a memory budget run tile by tile, and streams go to
//!   `.npy` band by band (both internal; the tile count is in the run's
//!   [`crate::backend::Report`]). [`GpuContext::refine_on_gpu`] keeps the
//!   last level on the GPU as a [`GpuBuffer`] for drawing;
//!   [`GpuContext::stage`] and [`GpuContext::fill_bandwidth`] serve the
//!   benchmarks.
//! - The facade is small on purpose: twelve public methods in two files,
//!   `context.rs` (open, open with options, shared, adapter info, caps,
//!   info — which names the kernel timer —, device, queue) and `refine.rs`
//!   (refine, refine_on_gpu, stage, fill_bandwidth).
//! - Kernels are timed by the device's timestamp queries where the adapter
//!   has them (`timing.rs`, [`StagedRun::time_passes`]), else by the host's
//!   clock; [`TIMESTAMPS_ENV`] or [`ContextOptions::timestamps`] turns them off.
//! - Failures inside wgpu (validation, out of memory, device loss) are caught
//!   with error scopes and a device-lost callback and returned as
//!   [`crate::Error::Gpu`]; nothing here panics on a GPU error.
//!
//! The kernels (`shaders/stencil1d.wgsl`, `shaders/stencil2d.wgsl`) compute in
//! f32 and apply the same index bookkeeping ([`crate::boundary::AxisStep`]) as
//! [`crate::reference`]; they agree with it to f32 rounding (see the tests'
//! tolerance). The methods block (with `pollster`) on async cores.

mod buffer;
mod context;
mod emulate;
mod exec;
mod fill;
mod kernels;
mod params;
mod passes;
pub mod prelude;
mod refine;
mod schedule;
mod tile;
mod timing;

pub use buffer::GpuBuffer;
pub(crate) use context::pick_adapter;
pub use context::{ensure_runtime_dir, GpuContext};
pub use emulate::{emulate, Emulated};
pub use exec::{Download, GpuRun, RunOptions, StagedRun};
pub use fill::{FillParams, FILL_STORES, FILL_WGSL};
pub use kernels::{Kernel, Spec, STENCIL1D_WGSL, STENCIL2D_WGSL};
pub use params::{Stencil1Params, Stencil2Params};
pub use passes::{taps_1d, taps_2d};
pub(crate) use refine::narrow;
pub use refine::schedule;
pub use schedule::{DeviceCaps, Dispatch, Pass, PassParams, Run, Schedule, Shape, Slot};
pub use timing::{ContextOptions, PassTime, TIMESTAMPS_ENV};

use std::fmt;

/// Invocations per workgroup of both kernels (twin of `WG` in the WGSL).
pub const WORKGROUP_SIZE: u32 = 64;

/// vec4s in the uniform tap block every pass binds (twin of `TAP_BLOCK` in
/// the WGSL): 64 KiB, so one pass's table holds at most 16384 taps.
pub const TAP_BLOCK_VEC4: u32 = 4096;

/// Phase accumulators per invocation (twin of `MAX_PHASES` in the WGSL): 1D
/// arities up to this, and 2D arities up to its square root, read each input
/// once per cell.
pub const MAX_PHASES: u32 = 16;

/// f32 values of the workgroup tile of the general 2D kernel's
/// `main_tiled` (twin of `TILE_VALUES` in the WGSL): 16 KiB, WebGPU's
/// least `max_compute_workgroup_storage_size`. A pass is tiled when its
/// window, `N_T_R` rows of `WORKGROUP_SIZE + N_T_C − 1` points, fits.
pub const TILE_VALUES: u32 = 4096;

/// What [`GpuContext::info`] reports: the adapter and the limits that bound a job.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuInfo {
    /// Adapter name.
    pub name: String,
    /// Backend (Vulkan, Metal, Dx12, Gl).
    pub backend: String,
    /// Device type (discrete, integrated, CPU, …).
    pub device_type: String,
    /// Driver name and version.
    pub driver: String,
    /// `max_storage_buffer_binding_size`, bytes.
    pub max_storage_binding: u64,
    /// `max_buffer_size`, bytes.
    pub max_buffer: u64,
    /// `max_compute_workgroups_per_dimension`.
    pub max_workgroups_per_dim: u32,
    /// The most f32 values one level may hold untiled (device limits and
    /// [`crate::plan::MAX_OUTPUT_VALUES`] together).
    pub max_level_values: u64,
    /// How the benchmarks time kernels on this context: `"timestamp"`
    /// (device timestamp queries where the adapter offers them and
    /// [`ContextOptions::timestamps`] asks for them) or `"host"`.
    pub kernel_timer: String,
}

impl GpuInfo {
    /// The longest curve (output level, points) of `dim` components that fits untiled.
    pub fn max_curve_points(&self, dim: usize) -> u64 {
        self.max_level_values / dim.max(1) as u64
    }

    /// The side of the largest square grid (output level) of `dim` components that fits untiled.
    pub fn max_grid_side(&self, dim: usize) -> u64 {
        let n = self.max_curve_points(dim);
        let mut s = (n as f64).sqrt() as u64;
        while s * s > n {
            s -= 1;
        }
        while (s + 1) * (s + 1) <= n {
            s += 1;
        }
        s
    }
}

fn bytes(b: u64) -> String {
    if b >= 1 << 30 {
        format!("{b} bytes ({:.1} GiB)", b as f64 / (1u64 << 30) as f64)
    } else {
        format!("{b} bytes ({:.1} MiB)", b as f64 / (1u64 << 20) as f64)
    }
}

impl fmt::Display for GpuInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "adapter: {}", self.name)?;
        writeln!(f, "backend: {} ({})", self.backend, self.device_type)?;
        writeln!(f, "driver: {}", self.driver)?;
        writeln!(
            f,
            "max storage buffer binding: {}",
            bytes(self.max_storage_binding)
        )?;
        writeln!(f, "max buffer size: {}", bytes(self.max_buffer))?;
        writeln!(
            f,
            "max workgroups per dimension: {}",
            self.max_workgroups_per_dim
        )?;
        writeln!(
            f,
            "kernel timer: {}",
            if self.kernel_timer == "timestamp" {
                "timestamp (device timestamp queries)"
            } else {
                "host (no timestamp queries on this adapter, or turned off by SUBDIV_GPU_TIMESTAMPS)"
            }
        )?;
        write!(f, "largest untiled output (f32):")?;
        for d in 1..=4 {
            let s = self.max_grid_side(d);
            write!(
                f,
                "\n  D={d}: curve of {} points, grid of {s}×{s}",
                self.max_curve_points(d)
            )?;
        }
        Ok(())
    }
}
