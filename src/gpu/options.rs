//! How a context is opened ([`ContextOptions`]) and how one run goes
//! ([`RunOptions`], [`Download`]), as data.

use super::caps::DeviceCaps;
use crate::error::{Error, Result};

/// The environment variable that turns timestamp queries off for contexts
/// opened by [`GpuContext::new`](super::GpuContext::new) and
/// [`GpuContext::shared`](super::GpuContext::shared) (hence by the
/// CLI): `0`, `off`, `false` or `no` times kernels by the host's clock even
/// where the adapter has timestamp queries.
pub const TIMESTAMPS_ENV: &str = "SUBDIV_GPU_TIMESTAMPS";

/// How a [`GpuContext`](super::GpuContext) is opened
/// ([`GpuContext::with_options`](super::GpuContext::with_options)).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ContextOptions {
    /// Ask for [`wgpu::Features::TIMESTAMP_QUERY`] where the adapter offers
    /// it, so kernels are timed on the device
    /// ([`GpuContext::info`](super::GpuContext::info) names the timer);
    /// `false`: never ask for it, and time kernels by the host's clock.
    pub timestamps: bool,
}

impl Default for ContextOptions {
    fn default() -> Self {
        ContextOptions { timestamps: true }
    }
}

impl ContextOptions {
    /// The default options, with timestamp queries off where
    /// [`TIMESTAMPS_ENV`] says so.
    pub fn from_env() -> ContextOptions {
        let off = std::env::var(TIMESTAMPS_ENV).is_ok_and(|v| {
            matches!(
                v.trim().to_ascii_lowercase().as_str(),
                "0" | "off" | "false" | "no"
            )
        });
        ContextOptions { timestamps: !off }
    }

    /// The features to ask of an adapter that offers `offered`: timestamp
    /// queries only where offered and wanted (asking for a feature the
    /// adapter lacks fails the device).
    pub(super) fn features(&self, offered: wgpu::Features) -> wgpu::Features {
        if self.timestamps && offered.contains(wgpu::Features::TIMESTAMP_QUERY) {
            wgpu::Features::TIMESTAMP_QUERY
        } else {
            wgpu::Features::empty()
        }
    }
}

/// Which levels come back to the host after a run.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Download {
    /// Only the last level (the input when there are no levels).
    #[default]
    Last,
    /// Every level `1..=K`.
    All,
    /// These levels (1-based; 0 is the input), in increasing order.
    Levels(Vec<usize>),
    /// None: keep the result on the GPU ([`GpuRun::buffer`](super::GpuRun::buffer)).
    Nothing,
}

/// Options of one GPU run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunOptions {
    /// Which levels to download.
    pub download: Download,
    /// Fill the output buffers with NaN before running, so an element a kernel
    /// fails to write shows up (as [`Error::Gpu`] on download). For tests.
    pub poison: bool,
    /// Plan with at most this many workgroups per dispatch dimension (capped
    /// by the device's limit), to exercise split dispatches on small jobs.
    pub max_workgroups_per_dim: Option<u32>,
    /// Fuse groups of levels into one pass ([`crate::fuse`]) when only the
    /// input and the last level are downloaded; `false`: one pass per level.
    pub fuse: bool,
    /// Run rank-1 grid masks as a column pass and a row pass (low-rank ones
    /// as a k-term column pass and a summing row pass)
    /// ([`crate::mask::Mask2::rank1_factors`]); `false`: the general 2D kernel.
    pub separable: bool,
    /// At most this many f32 values per GPU buffer: larger jobs are tiled
    /// tile by tile by [`GpuContext::refine`](super::GpuContext::refine)
    /// (last level and streams) and refused with
    /// [`Error::DeviceLimit`] by the untiled ones, as on a device with this
    /// binding limit. `None`: the device's limits.
    pub max_tile_values: Option<u64>,
    /// At most this many bytes of GPU buffers at once (all of a tile's
    /// buffers together); larger jobs are tiled. `None`: no budget.
    pub memory_budget: Option<u64>,
    /// Workgroup tiles for the interior of the general 2D kernel and of the
    /// passes along grid columns ([`crate::job::Options::gpu_tiles`],
    /// [`DeviceCaps::workgroup_tiles`]).
    pub gpu_tiles: bool,
}

impl RunOptions {
    /// The GPU options of a job's [`crate::job::Options`] (downloading the last level).
    pub fn of(o: &crate::job::Options) -> RunOptions {
        RunOptions {
            download: Download::Last,
            poison: o.poison,
            max_workgroups_per_dim: o.max_workgroups_per_dim,
            fuse: o.fuse,
            separable: o.separable,
            max_tile_values: o.max_tile_values,
            memory_budget: o.memory_budget,
            gpu_tiles: o.gpu_tiles,
        }
    }

    /// The device caps a run with these options is planned against:
    /// `device`'s, lowered by [`RunOptions::max_workgroups_per_dim`] and
    /// [`RunOptions::max_tile_values`] (a per-buffer binding limit, so an
    /// untiled run over it is refused as on a smaller device), with
    /// workgroup tiles as [`RunOptions::gpu_tiles`] asks.
    pub fn caps(&self, device: DeviceCaps) -> DeviceCaps {
        let mut caps = device;
        caps.workgroup_tiles = self.gpu_tiles;
        if let Some(m) = self.max_workgroups_per_dim {
            caps.max_workgroups_per_dim = caps.max_workgroups_per_dim.min(m.max(1));
        }
        if let Some(v) = self.max_tile_values {
            caps.max_storage_binding = caps.max_storage_binding.min(v.saturating_mul(4));
        }
        caps
    }
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            download: Download::Last,
            poison: false,
            max_workgroups_per_dim: None,
            fuse: true,
            separable: true,
            max_tile_values: None,
            memory_budget: None,
            gpu_tiles: false,
        }
    }
}

impl Download {
    /// The levels (0 = the input) that come back from a run of `k` levels,
    /// increasing and without repeats; a level past `k` is an error.
    pub fn levels(&self, k: usize) -> Result<Vec<usize>> {
        Ok(match self {
            Download::Last => vec![k],
            Download::All => (1..=k).collect(),
            Download::Nothing => vec![],
            Download::Levels(v) => {
                if let Some(&bad) = v.iter().find(|&&l| l > k) {
                    return Err(Error::param(
                        "download level",
                        bad,
                        format!("the run has levels 0..={k}"),
                    ));
                }
                let mut v = v.clone();
                v.sort_unstable();
                v.dedup();
                v
            }
        })
    }
}
