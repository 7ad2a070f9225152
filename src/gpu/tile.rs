//! Tiling: jobs whose buffers exceed the device's storage limits (or
//! [`RunOptions::max_tile_values`] / [`RunOptions::memory_budget`]) run tile
//! by tile.
//!
//! The tiles and their halos are plan data ([`crate::tiling`]); here each
//! tile's passes become a [`Schedule`], its buffers are reused from the
//! previous tile, and its output is placed on the host (or streamed).

use super::buffer::widen;
use super::context::GpuContext;
use super::exec::{check_finite, RunOptions, StagedRun};
use super::refine::{
    curve_groups, curve_schedule, grid_groups, grid_schedule, last_only_group, narrow,
};
use super::schedule::{DeviceCaps, Schedule};
use crate::boundary::Boundary;
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use crate::fuse::{Pass1, Pass2};
use crate::plan::{plan_curve, plan_grid};
use crate::scheme::Scheme;
use crate::tiling::{curve_axis, grid_axes, probe, split, sub_step, windows, Win};

/// Receives a tile's output rows × columns (inclusive windows) and values.
type TileSink<'a> = dyn FnMut(Win, Win, &[f32]) -> Result<()> + 'a;

/// The most bytes one data buffer (input, level, intermediate) of a tile may
/// hold: the device's storage limits, capped by [`RunOptions::max_tile_values`].
fn buffer_limit(caps: &DeviceCaps, opts: &RunOptions) -> u64 {
    let dev = caps.max_storage_binding.min(caps.max_buffer);
    opts.max_tile_values
        .map_or(dev, |v| dev.min(v.saturating_mul(4)))
}

/// Bytes of the largest data buffer of `s`, and of all of them together.
fn data_bytes(s: &Schedule) -> (u64, u64) {
    let max = s.slot_values.iter().copied().fold(s.values(0), u64::max);
    let total = s.values(0) + s.slot_values.iter().sum::<u64>();
    (max * 4, total * 4)
}

/// `caps` without size limits: schedules are built with these and then
/// tested with [`fits`], so a tile too large is a reason to split, not an error.
fn unlimited(caps: &DeviceCaps) -> DeviceCaps {
    DeviceCaps {
        max_storage_binding: u64::MAX / 8,
        max_buffer: u64::MAX / 8,
        ..*caps
    }
}

/// Whether `s` fits the device, the per-buffer limit and the memory budget.
fn fits(s: &Schedule, caps: &DeviceCaps, opts: &RunOptions) -> bool {
    let (max, total) = data_bytes(s);
    s.check(caps).is_ok()
        && max <= buffer_limit(caps, opts)
        && opts.memory_budget.is_none_or(|b| total <= b)
}

fn too_large(what: &str, s: &Schedule, caps: &DeviceCaps, opts: &RunOptions) -> Error {
    let (max, total) = data_bytes(s);
    match opts.memory_budget {
        Some(budget) if total > budget => Error::MemoryBudget {
            budget,
            needed: total,
            what: format!("the GPU buffers of a one-point {what} tile and its halo"),
        },
        _ => Error::Gpu(format!(
            "{what}: even a one-point tile needs {max} bytes per GPU buffer, over the \
             largest buffer allowed of {} bytes; raise the limit or use --backend cpu",
            buffer_limit(caps, opts)
        )),
    }
}

impl GpuContext {
    /// Runs one tile's schedule on `input` and hands its last level to
    /// `place` (straight from the mapped readback buffer), reusing the
    /// buffers of the previous tile (`staged`).
    fn run_tile(
        &self,
        staged: &mut Option<StagedRun>,
        s: &Schedule,
        input: &[f32],
        poison: bool,
        place: impl FnOnce(&[f32]) -> Result<()>,
    ) -> Result<()> {
        let old = staged.take();
        let st = staged.insert(self.restage(s, poison, old)?);
        self.upload_input(st, input)?;
        self.run_passes(st)?;
        self.download_last_with(st, |v| {
            check_finite(s.levels(), v, s.dim)?;
            place(v)
        })
    }

    /// Refines `curve` by `levels` levels of `scheme` and returns the last
    /// level, fused and separable as `opts` say, tile by tile when the job's
    /// buffers exceed the device's limits, [`RunOptions::max_tile_values`] or
    /// [`RunOptions::memory_budget`] (`opts.download` is ignored).
    pub fn refine_curve_last(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<Curve> {
        let data = self.refine_curve_last_f32(curve, scheme, levels, boundary, opts)?;
        Ok(Curve {
            dim: curve.dim,
            data: widen(&data),
        })
    }

    /// [`GpuContext::refine_curve_last`] returning the f32 values the GPU
    /// computed (interleaved), without widening them to f64.
    pub fn refine_curve_last_f32(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<Vec<f32>> {
        Ok(self
            .curve_last_f32(curve, scheme, levels, boundary, opts)?
            .0)
    }

    /// [`GpuContext::refine_curve_last`] that also returns how many tiles
    /// ran (1: the job fitted in one run), so a caller can see that a job
    /// was tiled.
    pub fn refine_curve_last_counted(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<(Curve, usize)> {
        let (data, tiles) = self.curve_last_f32(curve, scheme, levels, boundary, opts)?;
        let c = Curve {
            dim: curve.dim,
            data: widen(&data),
        };
        Ok((c, tiles))
    }

    fn curve_last_f32(
        &self,
        curve: &Curve,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<(Vec<f32>, usize)> {
        let plan = plan_curve(curve.len(), curve.dim, scheme, levels, boundary)?;
        let o = RunOptions {
            download: super::Download::Last,
            ..opts.clone()
        };
        let caps = self.caps_for(&o);
        let input = narrow(&curve.data, curve.dim, |p| format!("point {p}"))?;
        let whole = curve_schedule(&plan, curve.len(), &unlimited(&caps), &o)?;
        if fits(&whole, &caps, &o) {
            let run = self.run(&whole, &input, &o)?;
            return Ok((run.levels.into_iter().next_back().expect("last level").1, 1));
        }
        let groups = curve_groups(&plan, last_only_group(levels, o.fuse));
        self.curve_tiled(&plan, &groups, &input, &o)
    }

    /// Refines `grid` by `levels` levels of `scheme` and returns the last
    /// level; tiled like [`GpuContext::refine_curve_last`].
    pub fn refine_grid_last(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<Grid> {
        let (rows, cols, data) = self.refine_grid_last_f32(grid, scheme, levels, boundary, opts)?;
        Ok(Grid {
            rows,
            cols,
            dim: grid.dim,
            data: widen(&data),
        })
    }

    /// [`GpuContext::refine_grid_last`] returning the output's rows,
    /// columns and the f32 values the GPU computed (row-major, interleaved),
    /// without widening them to f64.
    pub fn refine_grid_last_f32(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<(usize, usize, Vec<f32>)> {
        let mut out = Vec::new();
        let (rows, cols) =
            self.refine_grid_last_f32_into(grid, scheme, levels, boundary, opts, &mut out)?;
        Ok((rows, cols, out))
    }

    /// [`GpuContext::refine_grid_last_f32`] into `out`, whose memory is
    /// reused when it already has the output's length (a tiled job writes
    /// every value of it); returns the output's rows and columns.
    pub fn refine_grid_last_f32_into(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        out: &mut Vec<f32>,
    ) -> Result<(usize, usize)> {
        Ok(self
            .grid_last_into(grid, scheme, levels, boundary, opts, out)?
            .0)
    }

    /// [`GpuContext::refine_grid_last`] that also returns how many tiles
    /// ran (1: the job fitted in one run), so a caller can see that a job
    /// was tiled.
    pub fn refine_grid_last_counted(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
    ) -> Result<(Grid, usize)> {
        let mut out = Vec::new();
        let ((rows, cols), tiles) =
            self.grid_last_into(grid, scheme, levels, boundary, opts, &mut out)?;
        let g = Grid {
            rows,
            cols,
            dim: grid.dim,
            data: widen(&out),
        };
        Ok((g, tiles))
    }

    /// Output shape and tiles run of [`GpuContext::refine_grid_last_f32_into`].
    fn grid_last_into(
        &self,
        grid: &Grid,
        scheme: &Scheme,
        levels: usize,
        boundary: Boundary,
        opts: &RunOptions,
        out: &mut Vec<f32>,
    ) -> Result<((usize, usize), usize)> {
        let plan = plan_grid(grid.rows, grid.cols, grid.dim, scheme, levels, boundary)?;
        let o = RunOptions {
            download: super::Download::Last,
            ..opts.clone()
        };
        let caps = self.caps_for(&o);
        let cols = grid.cols;
        let input = narrow(&grid.data, grid.dim, |p| {
            format!("row {}, column {}", p / cols, p % cols)
        })?;
        let whole = grid_schedule(&plan, grid.rows, grid.cols, &unlimited(&caps), &o)?;
        let tiles = if fits(&whole, &caps, &o) {
            let run = self.run(&whole, &input, &o)?;
            *out = run.levels.into_iter().next_back().expect("last level").1;
            1
        } else {
            let groups = grid_groups(&plan, o.separable, last_only_group(levels, o.fuse));
            self.grid_tiled_into(&plan, &groups, &input, (grid.rows, grid.cols), &o, out)?
        };
        Ok((plan.output_shape(grid.rows, grid.cols), tiles))
    }

    /// Refines a curve (`input`: f32, interleaved) through `groups`,
    /// tile by tile when one pass would not fit; returns the last level.
    pub fn run_curve_tiled(
        &self,
        plan: &crate::plan::CurvePlan,
        groups: &[Pass1],
        input: &[f32],
        opts: &RunOptions,
    ) -> Result<Vec<f32>> {
        Ok(self.curve_tiled(plan, groups, input, opts)?.0)
    }

    /// [`GpuContext::run_curve_tiled`], with the number of tiles run.
    fn curve_tiled(
        &self,
        plan: &crate::plan::CurvePlan,
        groups: &[Pass1],
        input: &[f32],
        opts: &RunOptions,
    ) -> Result<(Vec<f32>, usize)> {
        let dim = plan.dim;
        let n = input.len() / dim.max(1);
        let mut out = vec![0f32; plan.output_len(n) * dim];
        let tiles = self.run_curve_tiles(plan, groups, input, opts, &mut |tile, v| {
            out[tile.0 as usize * dim..(tile.1 as usize + 1) * dim].copy_from_slice(v);
            Ok(())
        })?;
        Ok((out, tiles))
    }

    /// Runs the tiles of a curve job (see [`GpuContext::run_curve_tiled`])
    /// and hands each tile's output points (inclusive window) and values to
    /// `sink`, in order. Returns the number of tiles.
    pub(crate) fn run_curve_tiles(
        &self,
        plan: &crate::plan::CurvePlan,
        groups: &[Pass1],
        input: &[f32],
        opts: &RunOptions,
        sink: &mut dyn FnMut(Win, &[f32]) -> Result<()>,
    ) -> Result<usize> {
        let dim = plan.dim;
        let n = (input.len() / dim.max(1)) as i64;
        let axis = curve_axis(groups);
        let n_out = axis.last().map_or(n, |p| p.step.n_out as i64);
        let caps = self.caps_for(opts);
        let schedule_of = |tile: Win| -> Result<(Vec<Win>, Schedule)> {
            let w = windows(&axis, tile);
            let sub: Vec<Pass1> = groups
                .iter()
                .zip(&axis)
                .enumerate()
                .map(|(k, (g, p))| Pass1 {
                    levels: g.levels.clone(),
                    mask: g.mask.clone(),
                    step: sub_step(p, w[k], w[k + 1]),
                })
                .collect();
            let len = (w[0].1 - w[0].0 + 1) as usize;
            let s = Schedule::for_curve_passes(plan, &sub, len, &unlimited(&caps))?;
            Ok((w, s))
        };
        let mut parts = 1i64;
        loop {
            let tiles = split(n_out, parts);
            // The first tile that does not fit, if any.
            let mut misfit = None;
            for t in probe(&tiles, 256) {
                let (_, s) = schedule_of(t)?;
                if !fits(&s, &caps, opts) {
                    misfit = Some(s);
                    break;
                }
            }
            let Some(s) = misfit else { break };
            if parts >= n_out {
                return Err(too_large("curve", &s, &caps, opts));
            }
            parts = (parts * 2).min(n_out);
        }
        let mut staged = None;
        let mut tiles = 0;
        let bar = crate::stream::progress(parts as usize);
        for tile in split(n_out, parts) {
            let (w, s) = schedule_of(tile)?;
            let tile_in: Vec<f32> = (w[0].0..=w[0].1)
                .flat_map(|j| {
                    let j = j.rem_euclid(n) as usize;
                    input[j * dim..(j + 1) * dim].iter().copied()
                })
                .collect();
            self.run_tile(&mut staged, &s, &tile_in, opts.poison, |v| sink(tile, v))?;
            tiles += 1;
            bar.inc(1);
        }
        bar.finish_and_clear();
        Ok(tiles)
    }

    /// Refines a `rows × cols` grid (`input`: f32, row-major, interleaved)
    /// through `groups`, tile by tile when one pass would not fit; returns
    /// the last level.
    pub fn run_grid_tiled(
        &self,
        plan: &crate::plan::GridPlan,
        groups: &[Pass2],
        input: &[f32],
        (rows, cols): (usize, usize),
        opts: &RunOptions,
    ) -> Result<Vec<f32>> {
        let mut out = Vec::new();
        self.run_grid_tiled_into(plan, groups, input, (rows, cols), opts, &mut out)?;
        Ok(out)
    }

    /// [`GpuContext::run_grid_tiled`] into `out`, reusing its memory when it
    /// already has the output's length (every value is written by a tile).
    pub fn run_grid_tiled_into(
        &self,
        plan: &crate::plan::GridPlan,
        groups: &[Pass2],
        input: &[f32],
        (rows, cols): (usize, usize),
        opts: &RunOptions,
        out: &mut Vec<f32>,
    ) -> Result<()> {
        self.grid_tiled_into(plan, groups, input, (rows, cols), opts, out)?;
        Ok(())
    }

    /// [`GpuContext::run_grid_tiled_into`], returning the number of tiles run.
    fn grid_tiled_into(
        &self,
        plan: &crate::plan::GridPlan,
        groups: &[Pass2],
        input: &[f32],
        (rows, cols): (usize, usize),
        opts: &RunOptions,
        out: &mut Vec<f32>,
    ) -> Result<usize> {
        let dim = plan.dim;
        let (out_rows, out_cols) = plan.output_shape(rows, cols);
        let n = out_rows * out_cols * dim;
        if out.len() != n {
            out.clear();
            out.resize(n, 0.0);
        }
        self.run_grid_tiles(
            plan,
            groups,
            input,
            (rows, cols),
            opts,
            false,
            &mut |tr, tc, v| {
                let tw = (tc.1 - tc.0 + 1) as usize * dim;
                for (k, i) in (tr.0..=tr.1).enumerate() {
                    let b = (i as usize * out_cols + tc.0 as usize) * dim;
                    out[b..b + tw].copy_from_slice(&v[k * tw..(k + 1) * tw]);
                }
                Ok(())
            },
        )
    }

    /// Runs the tiles of a grid job (see [`GpuContext::run_grid_tiled`]) and
    /// hands each tile's output rows `tr` × columns `tc` (inclusive) to
    /// `sink`, row-major, in row-major tile order; with `bands`, every tile
    /// spans all columns, so the sink sees whole rows in order. Returns the
    /// number of tiles.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_grid_tiles(
        &self,
        plan: &crate::plan::GridPlan,
        groups: &[Pass2],
        input: &[f32],
        (rows, cols): (usize, usize),
        opts: &RunOptions,
        bands: bool,
        sink: &mut TileSink<'_>,
    ) -> Result<usize> {
        let dim = plan.dim;
        let axes = grid_axes(groups);
        let n_in = [rows as i64, cols as i64];
        let n_out = [0, 1].map(|a| axes[a].last().map_or(n_in[a], |p| p.step.n_out as i64));
        let caps = self.caps_for(opts);
        let schedule_of = |tile: [Win; 2]| -> Result<([Vec<Win>; 2], Schedule)> {
            let w = [windows(&axes[0], tile[0]), windows(&axes[1], tile[1])];
            let sub: Vec<Pass2> = groups
                .iter()
                .enumerate()
                .map(|(k, g)| Pass2 {
                    levels: g.levels.clone(),
                    stencil: g.stencil.clone(),
                    steps: [0, 1].map(|a| sub_step(&axes[a][k], w[a][k], w[a][k + 1])),
                })
                .collect();
            let size = |a: usize| (w[a][0].1 - w[a][0].0 + 1) as usize;
            let s = Schedule::for_grid_passes(plan, &sub, size(0), size(1), &unlimited(&caps))?;
            Ok((w, s))
        };
        let mut parts = [1i64, 1];
        loop {
            let tiles = [split(n_out[0], parts[0]), split(n_out[1], parts[1])];
            let widest = [0, 1].map(|a| *tiles[a].iter().max_by_key(|w| w.1 - w.0).expect("tile"));
            let mut misfit = None;
            'probe: for tr in probe(&tiles[0], 16) {
                for &tc in &probe(&tiles[1], 16) {
                    let (_, s) = schedule_of([tr, tc])?;
                    if !fits(&s, &caps, opts) {
                        misfit = Some(s);
                        break 'probe;
                    }
                }
            }
            let Some(s) = misfit else { break };
            // Halve the tiles along the axis where they are larger.
            let ext = [0, 1].map(|a| widest[a].1 - widest[a].0);
            let a = if bands || ext[0] >= ext[1] { 0 } else { 1 };
            if parts[a] >= n_out[a] {
                return Err(too_large("grid", &s, &caps, opts));
            }
            parts[a] = (parts[a] * 2).min(n_out[a]);
        }
        let mut staged = None;
        let mut tiles = 0;
        let bar = crate::stream::progress((parts[0] * parts[1]) as usize);
        for tr in split(n_out[0], parts[0]) {
            for tc in split(n_out[1], parts[1]) {
                let (w, s) = schedule_of([tr, tc])?;
                let mut tile_in = Vec::new();
                for i in w[0][0].0..=w[0][0].1 {
                    let i = i.rem_euclid(n_in[0]) as usize;
                    for j in w[1][0].0..=w[1][0].1 {
                        let j = j.rem_euclid(n_in[1]) as usize;
                        let b = (i * cols + j) * dim;
                        tile_in.extend_from_slice(&input[b..b + dim]);
                    }
                }
                self.run_tile(&mut staged, &s, &tile_in, opts.poison, |v| sink(tr, tc, v))?;
                tiles += 1;
                bar.inc(1);
            }
        }
        bar.finish_and_clear();
        Ok(tiles)
    }
}
