//! Refinement under a memory budget, streamed: grids band by band (here),
//! curves tile by tile ([`curve`]).
//!
//! A job is split into a *prefix* (the first levels, run in memory on the fast
//! CPU backend) and a *last pass* (the remaining levels, fused into one
//! stencil where the boundary allows, see [`crate::fuse::grid_group`]) that
//! is computed in bands of output rows and handed to a sink as each band is
//! done, so the full output never sits in memory.
//!
//! For an output row band `[a, b)` of the last pass, whose row step is `s`,
//! the extended input rows it reads form a window `j_lo ..= j_hi`. The
//! window is built from the prefix's output (periodic: rows taken modulo N;
//! extrapolate: linear ghost rows `f_near + k (f_near − f_far)`, as the
//! untiled kernels make them; trim: plain rows) and refined with the same
//! CPU kernels under a row step for the window alone (`ghost 0`, no wrap,
//! `first = s.first + a − R·j_lo`, `n_out = b − a`) and the pass's own column
//! step, so each band equals the corresponding rows of the untiled result.
//!
//! ## Memory model
//! The budget covers the working precision's buffers: during the prefix its
//! input copy, the two largest consecutive level buffers and the kernels'
//! scratch; during the bands the prefix's output plus one band's window,
//! scratch and output. The caller's f64 input grid and the sink's own
//! buffers (1 MiB for [`crate::io::npy_stream::NpyStream`]) are outside it. The last pass fuses
//! as few levels as fit: one level when its input fits, more (periodic and
//! trim) when only a smaller prefix does. If no split fits,
//! [`Error::MemoryBudget`] names the budget and the least that would do.

use crate::boundary::{AxisStep, Boundary, Extension, Land};
use crate::cpu::{Cpu, CpuOptions, Float, GridProgram, Scratch};
use crate::data::{Data, Grid};
use crate::error::{Error, Result};
use crate::fuse::Pass2;
use crate::job::{Job, Output};
use crate::plan::{Plan, Steps, Target};
use crate::progress::{ProgressFn, Task};
use crate::refiner::{BackendUsed, Refiner, Report};
use crate::scheme::Scheme;
use crate::sink::Sink;
use crate::tiling::{band_splits, band_values};

pub mod curve;
pub use crate::job::Precision;
pub use curve::refine_curve_tiled;
use curve::stream_plan;

/// Streams `plan` (a CPU plan of `job`, whose output is a stream) into
/// `sink` under the job's budget; returns the number of bands or tiles.
pub(crate) fn run_plan(cpu: &Cpu, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<usize> {
    let budget = job.options.memory_budget.unwrap_or(u64::MAX);
    let bands_capped = job.options.memory_budget.is_none();
    if computes_in_f32(job) {
        run_in::<f32>(cpu, job, plan, budget, bands_capped, sink)
    } else {
        run_in::<f64>(cpu, job, plan, budget, bands_capped, sink)
    }
}

fn run_in<T: Float>(
    cpu: &Cpu,
    job: &Job,
    plan: &Plan,
    budget: u64,
    capped: bool,
    sink: &mut Sink,
) -> Result<usize> {
    let cap = if capped {
        UNBUDGETED_BAND_VALUES
    } else {
        u64::MAX
    };
    match &job.data {
        Data::Curve(c) => {
            curve::run_tiles::<T>(c, plan, budget, cap, &job.options.progress, &mut |_, v| {
                sink.band(v)
            })
        }
        Data::Grid(g) => {
            let mut t = TiledJob::from_plan(plan, budget, std::mem::size_of::<T>(), cpu.options())?
                .with_progress(job.options.progress.clone());
            let row = (t.shape_out.1 * t.dim).max(1) as u64;
            t.band_rows = t.band_rows.min((cap / row).max(1) as usize);
            t.run::<T>(g, &mut |_, v| sink.band(v))?;
            Ok(t.bands())
        }
    }
}

/// Whether the fast CPU backend computes `job` in f32: when asked
/// ([`crate::job::Options::precision`]) and for a stream in f32.
fn computes_in_f32(job: &Job) -> bool {
    job.options.precision == Precision::F32 || job.output.streamed() == Some(Precision::F32)
}

/// About how many values a band or tile of a stream holds when the job has
/// no memory budget (1 Mi: 8 MiB of f64), so that an unbudgeted stream
/// still runs in bands, each a cancellation point ([`crate::progress`]),
/// and holds little besides its output.
pub const UNBUDGETED_BAND_VALUES: u64 = 1 << 20;

/// A grid refinement planned for a memory budget (see the module docs).
#[derive(Debug, Clone)]
pub struct TiledJob {
    dim: usize,
    shape_in: (usize, usize),
    shape_out: (usize, usize),
    prefix: Vec<Pass2>,
    last: Option<Pass2>,
    band_rows: usize,
    peak_bytes: u64,
    opts: CpuOptions,
    progress: ProgressFn,
}

fn vals(a: usize, b: usize, d: usize) -> u64 {
    a as u64 * b as u64 * d as u64
}

impl TiledJob {
    /// Plans `levels` levels of `grid` in elements of `elem_bytes` bytes
    /// (4 for f32, 8 for f64) so that no more than `budget_bytes` are held
    /// (`u64::MAX`: no budget; the last pass then fuses as many levels as
    /// the in-memory plan does, so the bands equal its rows bit for bit).
    pub fn new(
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        budget_bytes: u64,
        elem_bytes: usize,
        opts: &CpuOptions,
    ) -> Result<Self> {
        let cpu = Cpu::new(opts.clone())?;
        let (_, plan) = stream_plan(
            Data::Grid(grid.clone()),
            scheme,
            levels,
            boundary,
            &cpu,
            elem_bytes,
        )?;
        Self::from_plan(&plan, budget_bytes, elem_bytes, opts)
    }

    /// [`TiledJob::new`] from a CPU plan of a grid job: its level steps,
    /// separable factors and group size.
    pub(crate) fn from_plan(
        plan: &Plan,
        budget_bytes: u64,
        elem_bytes: usize,
        opts: &CpuOptions,
    ) -> Result<Self> {
        let Steps::Grid(plan_g) = &plan.steps else {
            return Err(Error::Shape("a banded stream needs a grid plan".into()));
        };
        let (rows, cols) = (plan.shape_in[0], plan.shape_in[1]);
        let (shape_out, factors, most, levels) = (
            (plan.shape_out[0], plan.shape_out[1]),
            &plan.factors,
            plan.group,
            plan.levels,
        );
        let plan = plan_g;
        let d = plan.dim;
        let sz = elem_bytes as u64;
        let mut job = TiledJob {
            dim: d,
            shape_in: (rows, cols),
            shape_out,
            prefix: Vec::new(),
            last: None,
            band_rows: 0,
            peak_bytes: 0,
            opts: opts.clone(),
            progress: ProgressFn::none(),
        };
        if levels == 0 {
            let row = vals(1, cols, d) * sz;
            let need = vals(rows, cols, d) * sz + row;
            if need > budget_bytes {
                return Err(Error::MemoryBudget {
                    budget: budget_bytes,
                    needed: need,
                    what: "the input plus one output row".into(),
                });
            }
            job.band_rows = (((budget_bytes - need) / row) as usize + 1).min(rows.max(1));
            job.peak_bytes = vals(rows, cols, d) * sz + row * job.band_rows as u64;
            return Ok(job);
        }
        let mut splits = band_splits(plan, factors, most, rows, cols, sz);
        // Without a budget (`u64::MAX`) the last pass takes as many levels
        // as it may, so that the bands equal the rows of the in-memory
        // result bit for bit (the same fused groups) and only the input
        // is held besides a band; under a budget, as few as fit.
        if budget_bytes == u64::MAX {
            splits.reverse();
        }
        for split in &splits {
            if split.need <= budget_bytes {
                // Largest band that fits: band_values grows with h.
                let (last, prev) = (&split.last, split.prev);
                let n_out = last.steps[0].n_out;
                let (mut lo, mut hi) = (1usize, n_out.max(1));
                while lo < hi {
                    let mid = lo + (hi - lo).div_ceil(2);
                    if prev + band_values(last, mid, d) * sz <= budget_bytes {
                        lo = mid;
                    } else {
                        hi = mid - 1;
                    }
                }
                job.band_rows = lo;
                job.peak_bytes = split.peak.max(prev + band_values(last, lo, d) * sz);
                job.prefix = split.prefix.clone();
                job.last = Some(last.clone());
                return Ok(job);
            }
        }
        let least = splits
            .iter()
            .min_by_key(|s| s.need)
            .expect("the last level alone is always a candidate");
        Err(Error::MemoryBudget {
            budget: budget_bytes,
            needed: least.need,
            what: least.what.clone(),
        })
    }

    /// `(rows, cols)` of the output.
    pub fn output_shape(&self) -> (usize, usize) {
        self.shape_out
    }

    /// Output rows per band (the last band may be shorter).
    pub fn band_rows(&self) -> usize {
        self.band_rows
    }

    /// Number of bands.
    pub fn bands(&self) -> usize {
        self.shape_out.0.div_ceil(self.band_rows.max(1))
    }

    /// Levels run in memory before the banded pass (0 when every level is in it).
    pub fn prefix_levels(&self) -> usize {
        self.last.as_ref().map_or(0, |p| p.levels.start)
    }

    /// The modelled peak of the job's buffers, in bytes (at most the budget).
    pub fn peak_bytes(&self) -> u64 {
        self.peak_bytes
    }

    /// The same job reporting its bands to `progress` as it runs
    /// ([`crate::progress`]; nowhere by default).
    pub fn with_progress(mut self, progress: ProgressFn) -> Self {
        self.progress = progress;
        self
    }

    /// Runs the job on `grid` (the grid it was planned for) in precision
    /// `T` (whose size must be the `elem_bytes` it was planned for), calling
    /// `sink(first_row, values)` with each band of whole output rows
    /// (row-major, interleaved), in order.
    pub fn run<T: Float>(
        &self,
        grid: &Grid,
        sink: &mut dyn FnMut(usize, &[T]) -> Result<()>,
    ) -> Result<()> {
        let d = self.dim;
        if (grid.rows, grid.cols, grid.dim) != (self.shape_in.0, self.shape_in.1, d) {
            return Err(Error::Shape(format!(
                "the job is planned for a {}×{} grid of {d} components, got {}×{} of {}",
                self.shape_in.0, self.shape_in.1, grid.rows, grid.cols, grid.dim
            )));
        }
        let cpu = Cpu::new(self.opts.clone())?;
        let mut bar = self.progress.start(Task::Refine, self.bands());
        let Some(last) = &self.last else {
            // No levels: the output is the input, sent in bands.
            let w = grid.cols * d;
            let mut band: Vec<T> = Vec::with_capacity(self.band_rows * w);
            for (k, chunk) in grid
                .data
                .chunks(self.band_rows.max(1) * w.max(1))
                .enumerate()
            {
                band.clear();
                band.extend(chunk.iter().map(|&x| T::from_f64(x)));
                sink(k * self.band_rows, &band)?;
                bar.step()?;
            }
            return Ok(());
        };
        let prev = self.run_prefix::<T>(grid, &cpu)?;
        let [s0, s1] = last.steps;
        let r = last.stencil.arity() as i64;
        let [w0, _] = last.stencil.windows();
        let w_row = s1.n_in * d;
        let mut window: Vec<T> = Vec::new();
        let mut out: Vec<T> = Vec::new();
        let mut scratch = Scratch::default();
        let mut a = 0;
        while a < s0.n_out {
            let b = (a + self.band_rows).min(s0.n_out);
            let i0 = s0.first + a as i64;
            let i1 = s0.first + b as i64 - 1;
            let mut j_lo = i0.div_euclid(r) - w0.t_hi;
            let mut j_hi = i1.div_euclid(r) - w0.t_hi + w0.taps as i64 - 1;
            if !s0.wraps() {
                // Rows outside the extended input meet only zero taps.
                j_lo = j_lo.max(0);
                j_hi = j_hi.min(s0.n_ext() as i64 - 1);
            }
            window.clear();
            for j in j_lo..=j_hi {
                push_row(&s0, &prev, w_row, j, &mut window);
            }
            let wstep = AxisStep {
                n_in: (j_hi - j_lo + 1) as usize,
                ghost_lo: 0,
                ghost_hi: 0,
                first: i0 - r * j_lo,
                n_out: b - a,
                ext: Extension::Linear,
            };
            let pass = Pass2 {
                levels: last.levels.clone(),
                stencil: last.stencil.clone(),
                steps: [wstep, s1],
            };
            let prog = GridProgram::<T>::from_passes(d, &[pass])?;
            cpu.install(|| prog.run(&window, &mut out, &mut scratch))?;
            sink(a, &out)?;
            bar.step()?;
            a = b;
        }
        Ok(())
    }

    /// The prefix's output (the last pass's input) in precision `T`.
    fn run_prefix<T: Float>(&self, grid: &Grid, cpu: &Cpu) -> Result<Vec<T>> {
        let input: Vec<T> = grid.data.iter().map(|&x| T::from_f64(x)).collect();
        if self.prefix.is_empty() {
            return Ok(input);
        }
        let prog = GridProgram::<T>::from_passes(self.dim, &self.prefix)?;
        let mut out = Vec::new();
        cpu.install(|| prog.run(&input, &mut out, &mut Scratch::default()))?;
        Ok(out)
    }
}

/// Appends extended row `j` of `step` (wrapped, mirrored, a linear ghost or
/// real: [`crate::boundary::land`]) of `src` (rows of `w` values).
fn push_row<T: Float>(step: &AxisStep, src: &[T], w: usize, j: i64, out: &mut Vec<T>) {
    let row = |k: usize| &src[k * w..(k + 1) * w];
    match crate::boundary::land(step, j) {
        Land::Real(x) => out.extend_from_slice(row(x)),
        Land::Ghost { near, far, k } => {
            let k = T::from_f64(k);
            out.extend(
                row(near)
                    .iter()
                    .zip(row(far))
                    .map(|(&a, &b)| a + k * (a - b)),
            );
        }
        // The band window is clamped to the extended input.
        Land::Zero => out.extend(std::iter::repeat_n(T::ZERO, w)),
    }
}

/// The fast CPU backend as the door's [`Refiner`]: here rather than in
/// [`crate::cpu`], since a stream runs through this module.
impl Refiner for Cpu {
    fn target(&self) -> Target {
        Target::Cpu
    }
    fn used(&self) -> BackendUsed {
        BackendUsed::Cpu
    }
    fn precision(&self, job: &Job) -> Precision {
        if computes_in_f32(job) {
            Precision::F32
        } else {
            Precision::F64
        }
    }
    /// Last level: all passes in one program. Every level: one pass per
    /// level (the plan does not fuse them). A stream: band by band or tile by
    /// tile (`run_plan`).
    fn run(&self, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<Report> {
        let passes = plan.passes.len();
        if sink.streams() {
            let tiles = run_plan(self, job, plan, sink)?;
            return Ok(Report { passes, tiles });
        }
        if job.options.precision == Precision::F32 {
            self.run_in_f32(job, plan, sink)?;
            return Ok(Report { passes, tiles: 1 });
        }
        if job.output != Output::Every {
            // No level: the output is a copy of the input (the one copy).
            let out = if passes == 0 {
                job.data.values().to_vec()
            } else {
                self.run_range::<f64>(plan, 0..passes, job.data.values())?
            };
            sink.last_owned(out)?;
            return Ok(Report { passes, tiles: 1 });
        }
        // Each level is kept once: level k goes to the sink once level k + 1
        // is made from it.
        let mut prev: Option<Data> = None;
        let mut bar = job.options.progress.start(Task::Refine, passes);
        for k in 0..passes {
            let from = prev.as_ref().map_or(job.data.values(), Data::values);
            let next = self.run_range::<f64>(plan, k..k + 1, from)?;
            if let Some(p) = prev.replace(plan.level_data(k + 1, next)) {
                sink.level(k, p)?;
            }
            bar.step()?;
        }
        if let Some(p) = prev {
            sink.level(passes, p)?;
        }
        Ok(Report { passes, tiles: 1 })
    }
}

impl Cpu {
    /// [`Refiner::run`] for an output kept in memory, computed in f32
    /// ([`crate::job::Options::precision`]) and handed on widened to f64.
    fn run_in_f32(&self, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<()> {
        let passes = plan.passes.len();
        let widen = |v: &[f32]| v.iter().map(|&x| x as f64).collect::<Vec<f64>>();
        let input: Vec<f32> = job.data.values().iter().map(|&x| x as f32).collect();
        if job.output != Output::Every {
            return sink.last_values(&widen(&self.run_range::<f32>(plan, 0..passes, &input)?));
        }
        let mut cur = input;
        let mut bar = job.options.progress.start(Task::Refine, passes);
        for k in 0..passes {
            cur = self.run_range::<f32>(plan, k..k + 1, &cur)?;
            sink.level(k + 1, plan.level_data(k + 1, widen(&cur)))?;
            bar.step()?;
        }
        Ok(())
    }
}
