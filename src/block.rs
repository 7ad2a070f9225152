//! One block of a job's output from the window of the input it needs: what a
//! chunked or distributed caller (the Python package's Dask path) runs per
//! chunk.
//!
//! A [`BlockPlan`] is planned once for the whole array (its true shape, so
//! boundaries apply only at the array's real edges). For any box of output
//! points, [`BlockPlan::input_window`] says which input indices (per axis,
//! inclusive; periodic windows may run past the ends and are read modulo
//! the axis length) the box's passes reach, level group by level group — the
//! same halos the GPU tiles and the streamed bands use
//! (the crate's tile windows) — and [`BlockPlan::refine_block`] computes exactly
//! the values the whole-array run computes there, on the fast CPU backend.
//! Blocks are therefore independent: any split of the output into boxes,
//! computed anywhere, reassembles into the whole-array result.

use crate::boundary::{Boundary, Extension};
use crate::cpu::{Cpu, CpuOptions, CurveProgram, Float, GridProgram, Scratch};
use crate::error::{Error, Result};
use crate::fuse::{Pass1, Pass2};

use crate::job::{Output, Precision};
use crate::plan::{self, Plan, Target, What};
use crate::scheme::Scheme;
use crate::sink::check_finite;
use crate::tiling::{curve_axis, grid_axes, tile_passes1, tile_passes2, windows, AxisPass, Win};

/// The passes of a whole job, ready to be cut into blocks.
#[derive(Debug, Clone)]
enum Passes {
    Curve(Vec<Pass1>, Vec<AxisPass>),
    Grid(Vec<Pass2>, [Vec<AxisPass>; 2]),
}

/// A job over a whole curve or grid, planned once, run block by block.
#[derive(Debug, Clone)]
pub struct BlockPlan {
    hint: String,
    levels: usize,
    dim: usize,
    shape_in: Vec<usize>,
    shape_out: Vec<usize>,
    passes: Passes,
}

impl BlockPlan {
    /// Plans `levels` levels of data of `shape` (`[n]` for a curve of `n`
    /// points, `[rows, cols]` for a grid) of `dim` components, planned as the
    /// job's [`Plan`] for the CPU. The whole output may be as large as a
    /// streamed one ([`crate::plan::MAX_STREAMED_VALUES`]); each block must
    /// fit in memory.
    pub fn new(
        shape: &[usize],
        dim: usize,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &CpuOptions,
    ) -> Result<Self> {
        let options = Cpu::new(opts.clone())?.job_options();
        let output = Output::Stream {
            path: Default::default(),
            precision: Precision::F64,
        };
        let what = What {
            scheme,
            levels,
            boundary,
            options: &options,
            output: &output,
        };
        let plan = Plan::for_shape(shape, dim, &what, Target::Cpu)?;
        let passes = match plan.passes {
            plan::Passes::Curve(g) => {
                let axis = curve_axis(&g);
                Passes::Curve(g, axis)
            }
            plan::Passes::Grid(g) => {
                let axes = grid_axes(&g);
                Passes::Grid(g, axes)
            }
        };
        Ok(BlockPlan {
            hint: scheme.overflow_hint(),
            levels,
            dim,
            shape_in: plan.shape_in,
            shape_out: plan.shape_out,
            passes,
        })
    }

    /// Components per point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Points per axis of the whole input (`[n]` or `[rows, cols]`).
    pub fn input_shape(&self) -> &[usize] {
        &self.shape_in
    }

    /// Points per axis of the whole output.
    pub fn output_shape(&self) -> &[usize] {
        &self.shape_out
    }

    /// Whether the input windows wrap around the ends (periodic boundary).
    pub fn wraps(&self) -> bool {
        self.axes()
            .iter()
            .any(|a| a.iter().any(|p| p.step.ext == Extension::Wrap))
    }

    fn axes(&self) -> Vec<&[AxisPass]> {
        match &self.passes {
            Passes::Curve(_, a) => vec![a.as_slice()],
            Passes::Grid(_, [a, b]) => vec![a.as_slice(), b.as_slice()],
        }
    }

    fn check_box(&self, out: &[Win]) -> Result<()> {
        if out.len() != self.shape_out.len() {
            return Err(Error::Shape(format!(
                "a block of this job has {} axes, got {}",
                self.shape_out.len(),
                out.len()
            )));
        }
        for (a, (&(s, e), &n)) in out.iter().zip(&self.shape_out).enumerate() {
            if s < 0 || e < s || e >= n as i64 {
                return Err(Error::Shape(format!(
                    "block {s}..={e} along axis {a} is not inside the output's 0..{n}"
                )));
            }
        }
        Ok(())
    }

    /// The input indices (inclusive, per axis) that the outputs `out`
    /// (inclusive, per axis) depend on. Periodic windows may start below 0 or
    /// end past the axis; read them modulo the axis length. For no levels the
    /// window is the block itself.
    pub fn input_window(&self, out: &[Win]) -> Result<Vec<Win>> {
        self.check_box(out)?;
        Ok(self
            .axes()
            .iter()
            .zip(out)
            .map(|(axis, &o)| windows(axis, o)[0])
            .collect())
    }

    /// Refines the outputs `out` (inclusive, per axis) from `input`, the
    /// values of [`Self::input_window`]'s window (row-major, interleaved
    /// components, periodic windows already read modulo the axis lengths).
    /// Returns the block's values, row-major and interleaved.
    pub fn refine_block<T: Float>(&self, out: &[Win], input: &[T]) -> Result<Vec<T>> {
        let win = self.input_window(out)?;
        let len = |w: &Win| (w.1 - w.0 + 1) as usize;
        let expect: usize = win.iter().map(len).product::<usize>() * self.dim;
        if input.len() != expect {
            return Err(Error::Shape(format!(
                "the block's input window {win:?} holds {expect} values, got {}",
                input.len()
            )));
        }
        // The same pre- and post-conditions as every backend: finite input,
        // finite output.
        if let Some(k) = input.iter().position(|x| !x.to_f64().is_finite()) {
            return Err(Error::NonFinite {
                location: format!(
                    "point {}, component {} of the block's input window {win:?}",
                    k / self.dim.max(1),
                    k % self.dim.max(1)
                ),
                value: input[k].to_f64().to_string(),
            });
        }
        let mut res = Vec::new();
        let mut scratch = Scratch::default();
        match &self.passes {
            Passes::Curve(groups, axis) => {
                if groups.is_empty() {
                    return Ok(input.to_vec());
                }
                let sub = tile_passes1(groups, axis, &windows(axis, out[0]));
                CurveProgram::<T>::from_passes(self.dim, &sub)?.run(
                    input,
                    &mut res,
                    &mut scratch,
                )?;
            }
            Passes::Grid(groups, axes) => {
                if groups.is_empty() {
                    return Ok(input.to_vec());
                }
                let w = [windows(&axes[0], out[0]), windows(&axes[1], out[1])];
                let sub = tile_passes2(groups, axes, &w);
                GridProgram::<T>::from_passes(self.dim, &sub)?.run(
                    input,
                    &mut res,
                    &mut scratch,
                )?;
            }
        }
        check_finite(self.levels, 0, &res, self.dim, &self.hint)?;
        Ok(res)
    }

    /// Refines the outputs `out` reading the window from the whole input
    /// `whole` (row-major, interleaved): a convenience for callers that hold
    /// the whole array, and the check that blocks reassemble exactly.
    pub fn refine_block_from<T: Float>(&self, out: &[Win], whole: &[T]) -> Result<Vec<T>> {
        let win = self.input_window(out)?;
        let d = self.dim;
        let n = &self.shape_in;
        let idx = |k: i64, a: usize| k.rem_euclid(n[a] as i64) as usize;
        let mut input = Vec::new();
        match win.as_slice() {
            [w] => {
                for j in w.0..=w.1 {
                    let j = idx(j, 0);
                    input.extend_from_slice(&whole[j * d..(j + 1) * d]);
                }
            }
            [wr, wc] => {
                for i in wr.0..=wr.1 {
                    let i = idx(i, 0);
                    for j in wc.0..=wc.1 {
                        let b = (i * n[1] + idx(j, 1)) * d;
                        input.extend_from_slice(&whole[b..b + d]);
                    }
                }
            }
            _ => unreachable!("curves and grids only"),
        }
        self.refine_block(out, &input)
    }
}
