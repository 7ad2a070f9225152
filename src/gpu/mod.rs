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
//!   [`crate::backend::Report`]). The door's drawing variant
//!   ([`crate::backend::refine_for_drawing`]) keeps the last level on the
//!   GPU as a [`GpuBuffer`];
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
mod caps;
mod context;
mod emulate;
mod exec;
mod fill;
mod kernels;
mod options;
mod params;
mod pass;
mod passes;
pub mod prelude;
mod refine;
mod schedule;
mod tile;
mod timing;

pub use buffer::GpuBuffer;
pub use caps::{DeviceCaps, GpuInfo, MAX_PHASES, TAP_BLOCK_VEC4, TILE_VALUES, WORKGROUP_SIZE};
pub(crate) use context::pick_adapter;
pub use context::{ensure_runtime_dir, GpuContext};
pub use emulate::{emulate, Emulated};
pub use exec::{GpuRun, StagedRun};
pub use fill::{FillParams, FILL_STORES, FILL_WGSL};
pub use options::{ContextOptions, Download, RunOptions, TIMESTAMPS_ENV};
pub use params::{Stencil1Params, Stencil2Params};
pub use pass::{
    Dispatch, Kernel, Pass, PassParams, Run, Shape, Slot, Spec, STENCIL1D_WGSL, STENCIL2D_WGSL,
};
pub use passes::{taps_1d, taps_2d};
pub(crate) use refine::narrow;
pub use refine::schedule;
pub use schedule::Schedule;
pub use timing::PassTime;
