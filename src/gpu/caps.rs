//! What bounds a job on a device, as data: the kernels' fixed sizes (the
//! twins of the WGSL constants), a device's limits ([`DeviceCaps`]) and the
//! checks against them, and the report of an adapter ([`GpuInfo`]).

use crate::error::{Error, Result};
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

/// The device limits a plan must respect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceCaps {
    /// `max_storage_buffer_binding_size`, bytes.
    pub max_storage_binding: u64,
    /// `max_buffer_size`, bytes.
    pub max_buffer: u64,
    /// `max_compute_workgroups_per_dimension`.
    pub max_workgroups_per_dim: u32,
    /// `min_uniform_buffer_offset_alignment`, bytes.
    pub uniform_align: u32,
    /// `max_compute_workgroup_storage_size`, bytes.
    pub workgroup_storage: u32,
    /// Plan the interior of the general 2D kernel's passes and of the 1D
    /// kernel's passes along grid columns through workgroup tiles
    /// ([`Run::tiled`](super::Run::tiled)) where the tile fits (a choice, not a
    /// limit: [`DeviceCaps::from_limits`] leaves it off, as the plain kernels
    /// measured faster on lavapipe; [`crate::job::Options::gpu_tiles`] turns it on).
    pub workgroup_tiles: bool,
}

impl DeviceCaps {
    /// The caps of a device with these limits.
    pub fn from_limits(l: &wgpu::Limits) -> Self {
        DeviceCaps {
            max_storage_binding: l.max_storage_buffer_binding_size,
            max_buffer: l.max_buffer_size,
            max_workgroups_per_dim: l.max_compute_workgroups_per_dimension,
            uniform_align: l.min_uniform_buffer_offset_alignment,
            workgroup_storage: l.max_compute_workgroup_storage_size,
            workgroup_tiles: false,
        }
    }

    /// The largest f32 array one kernel binding can hold, in values.
    pub fn max_values(&self) -> u64 {
        self.max_storage_binding.min(self.max_buffer) / 4
    }
}

pub(super) fn check(limit_name: &str, requested: u64, limit: u64) -> Result<()> {
    if requested > limit {
        return Err(Error::DeviceLimit {
            limit_name: limit_name.to_string(),
            requested,
            limit,
        });
    }
    Ok(())
}

/// Checks one storage buffer of `values` f32 against both size limits.
pub(super) fn check_storage(values: u64, caps: &DeviceCaps) -> Result<()> {
    let bytes = values * 4;
    check(
        "max_storage_buffer_binding_size",
        bytes,
        caps.max_storage_binding,
    )?;
    check("max_buffer_size", bytes, caps.max_buffer)
}

/// What [`GpuContext::info`](super::GpuContext::info) reports: the adapter and the
/// limits that bound a job.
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
    /// [`ContextOptions::timestamps`](super::ContextOptions::timestamps) asks for them)
    /// or `"host"`.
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
