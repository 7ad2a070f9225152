//! What to refine and what to produce: a [`Job`], the one description every
//! backend receives (through [`crate::refine`]).
//!
//! A job holds the data (a curve or a grid), the scheme, the number of
//! levels, the boundary rule, the [`Options`] that shape the passes (fusion,
//! separable passes, tile limits, a memory budget) and the [`Output`]: the
//! last level, every level, or a stream of the last level to a `.npy` file.
//! It is planned once ([`crate::plan::Plan::new`]) and the plan is what the
//! backends run.

use crate::boundary::Boundary;
use crate::data::Data;
use crate::progress::ProgressFn;
use crate::scheme::Scheme;
use std::path::PathBuf;
use std::sync::Arc;

/// Where [`Output::Bands`] hands the last level: a callback called with
/// each band of whole points in order, as `(first, values)`: `first` is
/// the index of the band's first value in the level (row-major,
/// interleaved, `D` values per point) and `values` the band's values,
/// computed in the output's precision and widened to f64. It returns an
/// error to stop the run. Two `BandFn`s are equal when they share one
/// callback.
#[derive(Clone)]
pub struct BandFn(Arc<BandCallback>);

/// The callback type of a [`BandFn`].
type BandCallback = dyn Fn(u64, &[f64]) -> crate::error::Result<()> + Send + Sync;

impl BandFn {
    /// Bands go to `f`.
    pub fn new(
        f: impl Fn(u64, &[f64]) -> crate::error::Result<()> + Send + Sync + 'static,
    ) -> BandFn {
        BandFn(Arc::new(f))
    }

    /// Hands one band to the callback.
    pub fn send(&self, first: u64, values: &[f64]) -> crate::error::Result<()> {
        (self.0)(first, values)
    }
}

impl std::fmt::Debug for BandFn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("BandFn(callback)")
    }
}

impl PartialEq for BandFn {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Eq for BandFn {}

/// A floating-point precision: the element type of a streamed output, and
/// what the fast CPU backend computes in ([`Options::precision`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Precision {
    /// 32-bit floats (`<f4`): half the size.
    #[default]
    F32,
    /// 64-bit floats (`<f8`).
    F64,
}

impl Precision {
    /// Bytes per value.
    pub fn bytes(self) -> u64 {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }
}

/// What a job produces.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Output {
    /// The last level, in memory (the input itself for 0 levels).
    #[default]
    Last,
    /// Every level `1..=K`, in memory (levels are never fused away).
    Every,
    /// The last level streamed to a `.npy` file (shape `(points, D)`,
    /// `(rows, cols)` or `(rows, cols, D)`, as written whole), atomically: on any error nothing is left at
    /// `path`. The working memory is bounded by [`Options::memory_budget`].
    Stream {
        /// The file to write.
        path: PathBuf,
        /// The file's element type.
        precision: Precision,
    },
    /// The last level streamed, band by band, to the caller's [`BandFn`]
    /// (e.g. into memory the caller owns): run as [`Output::Stream`] is,
    /// under [`Options::memory_budget`], without a file. Without a budget,
    /// the fast CPU backend's bands hold about
    /// [`crate::stream::UNBUDGETED_BAND_VALUES`] values each (a stream's
    /// bands are also its cancellation points, [`crate::progress`]).
    Bands {
        /// Where the bands go.
        to: BandFn,
        /// The precision they are computed in.
        precision: Precision,
    },
}

impl Output {
    /// Whether the last level is streamed (to a file or to bands), and in
    /// which precision.
    pub fn streamed(&self) -> Option<Precision> {
        match self {
            Output::Stream { precision, .. } | Output::Bands { precision, .. } => Some(*precision),
            _ => None,
        }
    }
}

/// Switches that shape the passes of a job; the defaults suit every backend.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Options {
    /// Fuse groups of levels into one pass where the boundary allows
    /// (`--no-fuse` clears it). [`Output::Every`] never fuses.
    pub fuse: bool,
    /// Run rank-1 grid masks as a row pass and a column pass, and low-rank
    /// ones as k of them ([`crate::lowrank`]) (`--no-separable` clears it:
    /// every grid pass then runs the general 2D kernel).
    pub separable: bool,
    /// Most levels one fused pass may cover; `None`: the target's own
    /// choice (16 on the CPU, all levels on the GPU).
    pub max_group: Option<usize>,
    /// At most this many bytes of working buffers at once (see
    /// [`crate::plan::Plan::new`] for what every backend checks, and the
    /// backends' docs for how they tile under it). `None`: no budget.
    pub memory_budget: Option<u64>,
    /// GPU: at most this many f32 values per buffer, so that small jobs are
    /// tiled as on a smaller device.
    pub max_tile_values: Option<u64>,
    /// GPU: at most this many workgroups per dispatch dimension, so that
    /// small jobs split their dispatches.
    pub max_workgroups_per_dim: Option<u32>,
    /// GPU: fill output buffers with NaN first, so an element a kernel
    /// fails to write shows up as [`crate::Error::NonFiniteOutput`].
    pub poison: bool,
    /// Fast CPU backend: worker threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Fast CPU backend: the precision it computes in, [`Precision::F64`]
    /// by default. [`Precision::F32`] computes in f32 as the GPU does, for
    /// data that is f32 to begin with (the Python package's float32 arrays):
    /// half the arithmetic width, and the values a chunked (Dask) run
    /// computes bit for bit. The levels still come back as f64 (each an
    /// f32 value, widened exactly). The GPU always computes in f32 and the
    /// reference in f64. A stream to an f32 file computes in f32 either way.
    pub precision: Precision,
    /// GPU: run the interior of the general 2D kernel's passes and of the
    /// passes along a grid's columns through workgroup tiles
    /// (`--gpu-tiles`): each workgroup loads its input window into
    /// workgroup memory once instead of once per tap, built for real GPUs.
    /// Off by default: on lavapipe the plain kernels are faster (docs/benchmarks.md,
    /// *GPU on lavapipe*), and no real GPU has timed them yet.
    pub gpu_tiles: bool,
    /// Where a streamed or tiled run reports its bands or tiles
    /// ([`crate::progress`]); nowhere by default. It changes no result.
    pub progress: ProgressFn,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            fuse: true,
            separable: true,
            max_group: None,
            memory_budget: None,
            max_tile_values: None,
            max_workgroups_per_dim: None,
            poison: false,
            threads: None,
            precision: Precision::F64,
            gpu_tiles: false,
            progress: ProgressFn::none(),
        }
    }
}

/// One refinement: data, scheme, levels, boundary, options and output.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The curve or grid to refine.
    pub data: Data,
    /// The scheme (masks per level).
    pub scheme: Scheme,
    /// Refinement levels (0 copies the input).
    pub levels: usize,
    /// The boundary rule.
    pub boundary: Boundary,
    /// Pass and memory options.
    pub options: Options,
    /// What to produce.
    pub output: Output,
}

impl Job {
    /// A job producing the last level with default options.
    pub fn new(data: impl Into<Data>, scheme: Scheme, levels: usize, boundary: Boundary) -> Job {
        Job {
            data: data.into(),
            scheme,
            levels,
            boundary,
            options: Options::default(),
            output: Output::Last,
        }
    }

    /// The same job producing every level.
    pub fn every_level(mut self) -> Job {
        self.output = Output::Every;
        self
    }

    /// The same job streaming its last level to `path` in `precision`.
    pub fn stream_to(mut self, path: impl Into<PathBuf>, precision: Precision) -> Job {
        self.output = Output::Stream {
            path: path.into(),
            precision,
        };
        self
    }

    /// The same job streaming its last level to `to`, band by band, in
    /// `precision` ([`Output::Bands`]).
    pub fn bands_to(mut self, to: BandFn, precision: Precision) -> Job {
        self.output = Output::Bands { to, precision };
        self
    }

    /// The same job with `options`.
    pub fn with_options(mut self, options: Options) -> Job {
        self.options = options;
        self
    }

    /// The same job with at most `bytes` of working buffers.
    pub fn with_budget(mut self, bytes: u64) -> Job {
        self.options.memory_budget = Some(bytes);
        self
    }
}
