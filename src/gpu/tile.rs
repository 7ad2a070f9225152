//! Tiling (internal): jobs whose buffers exceed the device's storage
//! limits (or [`RunOptions::max_tile_values`] / [`RunOptions::memory_budget`])
//! run tile by tile, curves and grids alike (one or two axes).
//!
//! The tiles and their halos are plan data ([`crate::tiling`]); here each
//! tile's passes become a [`Schedule`], its buffers are reused from the
//! previous tile, and its output goes to a sink (placed on the host, or
//! streamed through [`crate::sink::Sink`]).

use super::caps::DeviceCaps;
use super::context::GpuContext;
use super::exec::StagedRun;
use super::options::RunOptions;
use super::schedule::Schedule;
use crate::error::{Error, Result};
use crate::plan::{Passes, Plan, Steps};
use crate::progress::{ProgressFn, Task};
pub(crate) use crate::tiling::Win;
use crate::tiling::{
    curve_axis, grid_axes, probe, split, tile_passes1, tile_passes2, windows, AxisPass,
};

/// Receives a tile's output window per axis (inclusive) and its values.
pub(crate) type TileSink<'a> = dyn FnMut(&[Win], &[f32]) -> Result<()> + 'a;

/// What a tiled run did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct TiledRun {
    /// Tiles run.
    pub(crate) tiles: usize,
    /// The tiles' passes by the device's timestamps, summed over the tiles,
    /// where every tile's came back ([`super::timing`]); uploads, downloads
    /// and the host's work between tiles are not in it.
    pub(crate) device_s: Option<f64>,
}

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
pub(crate) fn unlimited(caps: &DeviceCaps) -> DeviceCaps {
    DeviceCaps {
        max_storage_binding: u64::MAX / 8,
        max_buffer: u64::MAX / 8,
        ..*caps
    }
}

/// Whether `s` fits the device, the per-buffer limit and the memory budget.
pub(crate) fn fits(s: &Schedule, caps: &DeviceCaps, opts: &RunOptions) -> bool {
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
    /// buffers of the previous tile (`staged`); returns the passes' time on
    /// the device, where it has timestamps.
    fn run_tile(
        &self,
        staged: &mut Option<StagedRun>,
        s: &Schedule,
        input: &[f32],
        poison: bool,
        place: impl FnOnce(&[f32]) -> Result<()>,
    ) -> Result<Option<f64>> {
        let old = staged.take();
        let st = staged.insert(self.restage(s, poison, old)?);
        self.upload_input(st, input)?;
        let t = self.time_passes(st)?;
        self.download_last_with(st, place)?;
        Ok(t.device_s)
    }

    /// Runs the tiles of `plan` on `input` (f32, interleaved, row-major)
    /// and hands each tile's output window and values to `sink`, in
    /// row-major tile order; with `bands`, every grid tile spans all
    /// columns, so the sink sees whole rows in order. Tiles halve along
    /// their widest axis until every probed tile fits. Returns the number
    /// of tiles and their kernels' time on the device; each tile is
    /// reported to `progress`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn run_tiles(
        &self,
        plan: &Plan,
        input: &[f32],
        opts: &RunOptions,
        bands: bool,
        progress: &ProgressFn,
        sink: &mut TileSink<'_>,
    ) -> Result<TiledRun> {
        let dim = plan.dim;
        let axes: Vec<Vec<AxisPass>> = match &plan.passes {
            Passes::Curve(g) => vec![curve_axis(g)],
            Passes::Grid(g) => grid_axes(g).into(),
        };
        let n_in: Vec<i64> = plan.shape_in.iter().map(|&n| n as i64).collect();
        let n_out: Vec<i64> = plan.shape_out.iter().map(|&n| n as i64).collect();
        let caps = opts.caps(self.caps());
        let free = unlimited(&caps);
        let schedule_of = |tile: &[Win]| -> Result<(Vec<Vec<Win>>, Schedule)> {
            let w: Vec<Vec<Win>> = axes
                .iter()
                .zip(tile)
                .map(|(ax, &t)| windows(ax, t))
                .collect();
            let len = |a: usize| (w[a][0].1 - w[a][0].0 + 1) as usize;
            let s = match (&plan.steps, &plan.passes) {
                (Steps::Curve(lv), Passes::Curve(g)) => {
                    let sub = tile_passes1(g, &axes[0], &w[0]);
                    Schedule::for_curve_passes(lv, &sub, len(0), &free)?
                }
                (Steps::Grid(lv), Passes::Grid(g)) => {
                    let sub = tile_passes2(g, &axes, &w);
                    Schedule::for_grid_passes(lv, &sub, len(0), len(1), &free)?
                }
                _ => return Err(Error::Shape("a plan mixes curve and grid passes".into())),
            };
            Ok((w, s))
        };
        let what = if axes.len() == 1 { "curve" } else { "grid" };
        let per_axis = if axes.len() == 1 { 256 } else { 16 };
        let mut parts = vec![1i64; axes.len()];
        loop {
            let tiles: Vec<Vec<Win>> = (0..axes.len()).map(|a| split(n_out[a], parts[a])).collect();
            let probes: Vec<Vec<Win>> = tiles.iter().map(|t| probe(t, per_axis)).collect();
            // The first tile that does not fit, if any.
            let mut misfit = None;
            for t in boxes(&probes) {
                let (_, s) = schedule_of(&t)?;
                if !fits(&s, &caps, opts) {
                    misfit = Some(s);
                    break;
                }
            }
            let Some(s) = misfit else { break };
            // Halve the tiles along the axis where they are widest.
            let ext: Vec<i64> = (tiles.iter())
                .map(|t| t.iter().map(|w| w.1 - w.0).max().unwrap_or(0))
                .collect();
            let a = if bands {
                0
            } else {
                (0..ext.len()).rev().max_by_key(|&a| ext[a]).unwrap_or(0)
            };
            if parts[a] >= n_out[a] {
                return Err(too_large(what, &s, &caps, opts));
            }
            parts[a] = (parts[a] * 2).min(n_out[a]);
        }
        let tiles: Vec<Vec<Win>> = (0..axes.len()).map(|a| split(n_out[a], parts[a])).collect();
        let all = boxes(&tiles);
        let (mut staged, mut tile_in) = (None, Vec::new());
        let mut bar = progress.start(Task::Refine, all.len());
        let mut device_s = Some(0.0);
        for tile in &all {
            let (w, s) = schedule_of(tile)?;
            let first: Vec<Win> = w.iter().map(|wa| wa[0]).collect();
            gather(input, &n_in, &first, dim, &mut tile_in);
            let t = self.run_tile(&mut staged, &s, &tile_in, opts.poison, |v| sink(tile, v))?;
            device_s = device_s.zip(t).map(|(a, b)| a + b);
            bar.step()?;
        }
        Ok(TiledRun {
            tiles: all.len(),
            device_s,
        })
    }
}

/// Every box of one window per axis, row-major (the last axis fastest).
fn boxes(per_axis: &[Vec<Win>]) -> Vec<Vec<Win>> {
    per_axis.iter().fold(vec![Vec::new()], |acc, ws| {
        acc.iter()
            .flat_map(|b| ws.iter().map(move |&w| [b.as_slice(), &[w]].concat()))
            .collect()
    })
}

/// The input points of window `win` (per axis, read modulo the axis
/// length `n`), interleaved and row-major, into `out`.
fn gather(input: &[f32], n: &[i64], win: &[Win], dim: usize, out: &mut Vec<f32>) {
    out.clear();
    // A curve is one row of a grid.
    let (rows, cols, wr, wc) = match (n, win) {
        ([c], [w]) => (1, *c, (0, 0), *w),
        ([r, c], [wr, wc]) => (*r, *c, *wr, *wc),
        _ => unreachable!("tiles have one or two axes"),
    };
    for i in wr.0..=wr.1 {
        let i = i.rem_euclid(rows);
        for j in wc.0..=wc.1 {
            let b = ((i * cols + j.rem_euclid(cols)) as usize) * dim;
            out.extend_from_slice(&input[b..b + dim]);
        }
    }
}
