//! The fast CPU backend: the same plan as every backend, in f32 or f64, on
//! all cores.
//!
//! A refinement is planned once ([`crate::plan::Plan`] for
//! [`crate::plan::Target::Cpu`]: fused groups of levels where the boundary
//! allows, a separable row/column pass for rank-1 masks, a banded low-rank
//! pass for masks of a few separable terms, a general 2D kernel otherwise);
//! [`Cpu`] runs the plan's passes as the door's
//! [`Refiner`](crate::refiner::Refiner) (its `impl` is in [`crate::stream`],
//! where it sends streams), each prepared
//! once as tap tables in the working precision ([`CurveProgram`],
//! [`GridProgram`]). Once its buffers have grown, running a program
//! allocates only each task's window of intermediate rows and, when levels
//! are chained, its bands of the levels between (about 1 MiB at most per
//! task), so it can be timed on warm memory.
//!
//! Precision: taps are composed in f64 and rounded once to the working type;
//! the f32 path's error against the f64 reference is a few ulps of the output's
//! largest magnitude per pass (tests/cpu/fast_cpu.rs bounds it by `2e-6` times
//! the number of levels, relative to `max |ref|`; the f64 path by `1e-12`,
//! only the summation order differing from the reference).
//!
//! Speed: the hot loops are compiled for the baseline target
//! and for AVX2, picked at run time; work is split over rayon's pool (or the
//! pool of [`CpuOptions::threads`]). Limits on the development machine are
//! in the `grid` module's docs and the crate README.

mod banded;
mod grid;
mod line;
mod pairs;
mod poly;
mod simd;

pub use crate::float::Float;
pub use banded::TILE as GRID_TILE_VALUES;

/// Values per task of a curve pass (whole points: `CURVE_CHUNK_VALUES / D`
/// points, at least one arity): outputs longer than that are computed in
/// several chunks. Public so that tests and the bench check can reach the
/// chunk seams.
pub const CURVE_CHUNK_VALUES: usize = 16 * 1024;

use crate::data::{Curve, Grid, MAX_DIM};
use crate::error::{Error, Result};
use crate::fuse::{Pass1, Pass2, Stencil2};
use crate::plan::{Passes, Plan};
use banded::{run_chain, SepPass, TaskPool};
use grid::GenPass;
use line::LineTable;
use poly::prefix;
use rayon::prelude::*;

/// Switches of the CPU backend.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct CpuOptions {
    /// Fuse groups of levels into one pass where the boundary allows (`--no-fuse` clears it).
    pub fuse: bool,
    /// Use the row/column passes for rank-1 and low-rank grid masks (`--no-separable` clears it).
    pub separable: bool,
    /// Worker threads; `None` uses rayon's global pool (one per core).
    pub threads: Option<usize>,
    /// Most levels one fused pass may cover.
    pub max_group: usize,
}

impl Default for CpuOptions {
    fn default() -> Self {
        CpuOptions {
            fuse: true,
            separable: true,
            threads: None,
            max_group: 16,
        }
    }
}

impl CpuOptions {
    /// The most levels one fused pass may cover: 1 without `fuse`.
    pub fn group(&self) -> usize {
        if self.fuse {
            self.max_group.max(1)
        } else {
            1
        }
    }
}

/// A refined curve in the working precision.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveOf<T> {
    /// Components per point.
    pub dim: usize,
    /// Interleaved values.
    pub data: Vec<T>,
}

/// A refined grid in the working precision.
#[derive(Debug, Clone, PartialEq)]
pub struct GridOf<T> {
    /// Rows (axis 0).
    pub rows: usize,
    /// Columns (axis 1).
    pub cols: usize,
    /// Components per point.
    pub dim: usize,
    /// Row-major interleaved values.
    pub data: Vec<T>,
}

/// Reusable buffers of a program run (grown on first use, kept after).
#[derive(Debug, Clone, Default)]
pub struct Scratch<T> {
    a: Vec<T>,
    mid: Vec<T>,
    tasks: TaskPool<T>,
}

impl<T: Float> Scratch<T> {
    /// Overwrites every value the buffers hold with `value` (NaN for a
    /// poisoned benchmark run): a pass that skips its work then leaves
    /// `value` behind instead of the previous run's correct result.
    pub fn poison(&mut self, value: T) {
        self.a.fill(value);
        self.mid.fill(value);
        self.tasks.poison(value);
    }
}

fn check_dim(dim: usize) -> Result<()> {
    if dim == 0 || dim > MAX_DIM {
        return Err(Error::Shape(format!(
            "points must have 1 to {MAX_DIM} components, got {dim}"
        )));
    }
    Ok(())
}

/// Refuses an input that is not the `want` values a plan reads.
fn check_input<T>(want: usize, what: impl FnOnce() -> String, input: &[T]) -> Result<()> {
    if input.len() != want {
        return Err(Error::Shape(format!(
            "the plan is for {}, got {} values",
            what(),
            input.len()
        )));
    }
    Ok(())
}

/// Runs `passes` over `input` ping-ponging so that the last one writes
/// `out`, after refusing an input that is not the `want` values the first
/// pass reads (`what` names them in the error). Without passes the input is
/// copied whatever its length.
fn run_passes<P, T: Float>(
    passes: &[P],
    want: usize,
    what: impl FnOnce() -> String,
    input: &[T],
    out: &mut Vec<T>,
    scratch: &mut Scratch<T>,
    mut pass: impl FnMut(&P, &[T], &mut Vec<T>, &mut Vec<T>) -> usize,
) -> Result<()> {
    let n = passes.len();
    if n == 0 {
        out.clear();
        out.extend_from_slice(input);
        return Ok(());
    }
    check_input(want, what, input)?;
    let Scratch { a, mid, .. } = scratch;
    let mut bufs = [std::mem::take(out), std::mem::take(a)];
    // Pass k writes bufs[(n − 1 − k) % 2], so the last pass writes bufs[0] =
    // out; each writes a prefix of its buffer ([`prefix`]) and says how long.
    let mut len = input.len();
    for (k, p) in passes.iter().enumerate() {
        let dst = (n - 1 - k) % 2;
        let [x, y] = &mut bufs;
        let (src, dstbuf): (&[T], &mut Vec<T>) = match (k, dst) {
            (0, 0) => (input, x),
            (0, _) => (input, y),
            (_, 0) => (&y[..len], x),
            (_, _) => (&x[..len], y),
        };
        len = pass(p, src, dstbuf, mid);
    }
    let [mut x, y] = bufs;
    x.truncate(len);
    *out = x;
    *a = y;
    Ok(())
}

/// A curve plan prepared for the CPU in precision `T`.
#[derive(Debug, Clone)]
pub struct CurveProgram<T> {
    dim: usize,
    n_in: usize,
    passes: Vec<LineTable<T>>,
}

impl<T: Float> CurveProgram<T> {
    /// Prepares passes (a [`Plan`]'s, or explicit ones from [`crate::fuse::curve_group`]) of
    /// `dim`-component points; each pass must take the previous one's output.
    pub fn from_passes(dim: usize, passes: &[Pass1]) -> Result<Self> {
        check_dim(dim)?;
        if let Some(w) = passes
            .windows(2)
            .find(|w| w[0].step.n_out != w[1].step.n_in)
        {
            return Err(Error::Shape(format!(
                "pass for levels {:?} makes {} points but the next pass expects {}",
                w[0].levels, w[0].step.n_out, w[1].step.n_in
            )));
        }
        Ok(CurveProgram {
            dim,
            n_in: passes.first().map_or(0, |p| p.step.n_in),
            passes: passes
                .iter()
                .map(|p| LineTable::new(&p.mask, &p.step))
                .collect(),
        })
    }

    /// Number of passes (levels after fusion).
    pub fn passes(&self) -> usize {
        self.passes.len()
    }

    /// Output points for an input of `n_in` points.
    pub fn output_len(&self, n_in: usize) -> usize {
        self.passes.last().map_or(n_in, |p| p.step().n_out)
    }

    /// Refines `input` (interleaved, the plan's length) into `out`.
    pub fn run(&self, input: &[T], out: &mut Vec<T>, scratch: &mut Scratch<T>) -> Result<()> {
        let d = self.dim;
        run_passes(
            &self.passes,
            self.n_in * d,
            || format!("{} points of {d} components", self.n_in),
            input,
            out,
            scratch,
            |p, src, dst, pad| {
                p.pad.pad(src, d, pad);
                let pad: &[T] = pad;
                let n = p.step().n_out * d;
                // Chunks of whole points, large enough to amortise the task.
                let chunk = (CURVE_CHUNK_VALUES / d).max(p.win.arity);
                prefix(dst, n)
                    .par_chunks_mut(chunk * d)
                    .enumerate()
                    .for_each(|(c, o)| p.run(pad, d, c * chunk, o));
                n
            },
        )
    }
}

#[derive(Debug, Clone)]
enum GridPass<T> {
    Sep(SepPass<T>),
    // Boxed: a general pass holds its windows and pads inline.
    Gen(Box<GenPass<T>>),
}

/// A grid plan prepared for the CPU in precision `T`.
#[derive(Debug, Clone)]
pub struct GridProgram<T> {
    dim: usize,
    shape_in: (usize, usize),
    shape_out: (usize, usize),
    passes: Vec<GridPass<T>>,
}

impl<T: Float> GridProgram<T> {
    /// Prepares passes (a [`Plan`]'s, or explicit ones from [`crate::fuse::grid_group`]) of
    /// `dim`-component points; each pass must take the previous one's output.
    pub fn from_passes(dim: usize, passes: &[Pass2]) -> Result<Self> {
        check_dim(dim)?;
        for w in passes.windows(2) {
            for a in 0..2 {
                if w[0].steps[a].n_out != w[1].steps[a].n_in {
                    return Err(Error::Shape(format!(
                        "pass for levels {:?} makes {} points along axis {a} but the next pass expects {}",
                        w[0].levels, w[0].steps[a].n_out, w[1].steps[a].n_in
                    )));
                }
            }
        }
        let shape_in = passes
            .first()
            .map_or((0, 0), |p| (p.steps[0].n_in, p.steps[1].n_in));
        let shape_out = passes
            .last()
            .map_or(shape_in, |p| (p.steps[0].n_out, p.steps[1].n_out));
        Ok(GridProgram {
            dim,
            shape_in,
            shape_out,
            passes: passes
                .iter()
                .map(|p| match &p.stencil {
                    Stencil2::Separable { rows, cols } => {
                        GridPass::Sep(SepPass::new(&[(rows.clone(), cols.clone())], &p.steps))
                    }
                    Stencil2::LowRank { terms } => GridPass::Sep(SepPass::new(terms, &p.steps)),
                    Stencil2::General(m) => GridPass::Gen(Box::new(GenPass::new(m, &p.steps))),
                })
                .collect(),
        })
    }

    /// Number of passes (levels after fusion).
    pub fn passes(&self) -> usize {
        self.passes.len()
    }

    /// How many passes run separably (one term).
    pub fn separable_passes(&self) -> usize {
        self.factored_passes(|k| k == 1)
    }

    /// How many passes run as low-rank passes (more than one term).
    pub fn low_rank_passes(&self) -> usize {
        self.factored_passes(|k| k > 1)
    }

    fn factored_passes(&self, terms: impl Fn(usize) -> bool) -> usize {
        self.passes
            .iter()
            .filter(|p| matches!(p, GridPass::Sep(s) if terms(s.rows.len())))
            .count()
    }

    /// `(rows, cols)` of the output (`(0, 0)` for a program without passes,
    /// which copies its input).
    pub fn output_shape(&self) -> (usize, usize) {
        self.shape_out
    }

    /// Refines `input` (row-major interleaved, the plan's shape) into `out`.
    pub fn run(&self, input: &[T], out: &mut Vec<T>, scratch: &mut Scratch<T>) -> Result<()> {
        let d = self.dim;
        let (r, c) = self.shape_in;
        // Only separable and low-rank passes: one chain, so the levels
        // between never go to memory (see `banded`).
        let chain: Option<Vec<&SepPass<T>>> = self
            .passes
            .iter()
            .map(|p| match p {
                GridPass::Sep(s) => Some(s),
                GridPass::Gen(_) => None,
            })
            .collect();
        let what = || format!("a {r}×{c} grid of {d} components");
        if let Some(chain) = chain.filter(|c| c.len() > 1) {
            check_input(r * c * d, what, input)?;
            let n = run_chain(&chain, input, d, out, &mut scratch.tasks);
            out.truncate(n);
            return Ok(());
        }
        let mut pool = std::mem::take(&mut scratch.tasks);
        let done = run_passes(
            &self.passes,
            r * c * d,
            what,
            input,
            out,
            scratch,
            |pass, src, dst, mid| match pass {
                GridPass::Sep(p) => run_chain(&[p], src, d, dst, &mut pool),
                GridPass::Gen(p) => p.run(src, d, mid, dst),
            },
        );
        scratch.tasks = pool;
        done
    }
}

/// A CPU engine: options plus the thread pool they ask for.
#[derive(Debug)]
pub struct Cpu {
    opts: CpuOptions,
    pool: Option<rayon::ThreadPool>,
}

impl Cpu {
    /// An engine with `opts` (builds a pool when `opts.threads` is set).
    pub fn new(opts: CpuOptions) -> Result<Self> {
        let pool = match opts.threads {
            None => None,
            Some(0) => return Err(Error::param("threads", 0, "use at least one thread")),
            Some(n) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| {
                        Error::param("threads", n, format!("cannot start the thread pool: {e}"))
                    })?,
            ),
        };
        Ok(Cpu { opts, pool })
    }

    /// The options.
    pub fn options(&self) -> &CpuOptions {
        &self.opts
    }

    /// Runs `f` on this engine's threads.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        match &self.pool {
            Some(p) => p.install(f),
            None => f(),
        }
    }

    /// The job options these engine options stand for.
    pub fn job_options(&self) -> crate::job::Options {
        crate::job::Options {
            fuse: self.opts.fuse,
            separable: self.opts.separable,
            max_group: Some(self.opts.max_group),
            threads: self.opts.threads,
            ..crate::job::Options::default()
        }
    }

    /// Runs `plan`'s passes `range` on `input` (the plan's input, or the
    /// previous passes' output) in precision `T`.
    pub(crate) fn run_range<T: Float>(
        &self,
        plan: &Plan,
        range: std::ops::Range<usize>,
        input: &[T],
    ) -> Result<Vec<T>> {
        let mut out = Vec::new();
        let mut scratch = Scratch::default();
        match &plan.passes {
            Passes::Curve(p) => {
                let prog = CurveProgram::<T>::from_passes(plan.dim, &p[range])?;
                self.install(|| prog.run(input, &mut out, &mut scratch))?;
            }
            Passes::Grid(p) => {
                let prog = GridProgram::<T>::from_passes(plan.dim, &p[range])?;
                self.install(|| prog.run(input, &mut out, &mut scratch))?;
            }
        }
        Ok(out)
    }
}

impl From<CurveOf<f64>> for Curve {
    fn from(r: CurveOf<f64>) -> Curve {
        Curve {
            dim: r.dim,
            data: r.data,
        }
    }
}

impl From<GridOf<f64>> for Grid {
    fn from(r: GridOf<f64>) -> Grid {
        Grid {
            rows: r.rows,
            cols: r.cols,
            dim: r.dim,
            data: r.data,
        }
    }
}
