//! Curve refinement under a memory budget, streamed tile by tile.
//!
//! The output points are split into consecutive tiles; each tile's passes
//! are ordinary passes over the windows its stencils reach
//! (the same halos and windows the GPU tiles use), run on the fast
//! CPU backend from the tile's window of the input and handed to a sink in
//! order. The budget covers the input in the working precision plus one
//! tile's windows: its input window, and for each pass its source, the
//! padded copy the CPU kernels read and its output. Tiles double in number
//! until the widest fits; if a one-point tile does not,
//! [`Error::MemoryBudget`] names the budget and the least that would do.

use super::{progress, Precision};
use crate::boundary::Boundary;
use crate::cpu::{CpuOptions, CurveProgram, Float, Scratch};
use crate::data::Curve;
use crate::error::{Error, Result};
use crate::fuse::{fused_curve_passes, Pass1};
use crate::io::npy_stream::{npy_shape, NpyFloat, NpyStream};
use crate::plan::{plan_curve_within, MAX_STREAMED_VALUES};
use crate::scheme::Scheme;
use crate::tiling::{curve_axis, probe, probe_points, split, sub_step, windows, AxisPass, Win};

/// Tiles checked against the budget per tile count ([`probe`]).
const PROBE: usize = 4096;
use std::path::Path;

/// Values one tile holds at its peak (see the module docs).
fn tile_values(axis: &[AxisPass], tile: Win, dim: usize) -> u64 {
    let lens: Vec<u64> = windows(axis, tile)
        .iter()
        .map(|w| (w.1 - w.0 + 1) as u64)
        .collect();
    let peak = lens.windows(2).map(|p| 2 * p[0] + p[1]).max().unwrap_or(0);
    (lens[0] + peak) * dim as u64
}

/// Refines `curve` under `budget_bytes` (see the module docs), calling
/// `sink(first_point, values)` with each tile's output in order; returns
/// the output's points.
pub fn refine_curve_tiled<T: Float>(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    budget_bytes: u64,
    opts: &CpuOptions,
    sink: &mut dyn FnMut(usize, &[T]) -> Result<()>,
) -> Result<usize> {
    let (n, dim) = (curve.len(), curve.dim);
    let plan = plan_curve_within(n, dim, scheme, levels, boundary, MAX_STREAMED_VALUES)?;
    let groups = fused_curve_passes(&plan, opts.group());
    let axis = curve_axis(&groups);
    let n_out = plan.output_len(n) as i64;
    let size = std::mem::size_of::<T>() as u64;
    let base = (n * dim) as u64 * size;
    let bytes = |tile: Win| base + tile_values(&axis, tile, dim) * size;
    let mut parts = 1i64;
    loop {
        let tiles = split(n_out, parts);
        if probe(&tiles, PROBE)
            .iter()
            .all(|&t| bytes(t) <= budget_bytes)
        {
            break;
        }
        if parts >= n_out {
            let needed = probe_points(n_out, PROBE).into_iter().map(bytes).max();
            return Err(Error::MemoryBudget {
                budget: budget_bytes,
                needed: needed.unwrap_or(base),
                what: "the curve's input and a one-point tile with its halo".into(),
            });
        }
        parts = (parts * 2).min(n_out);
    }
    let input: Vec<T> = curve.data.iter().map(|&x| T::from_f64(x)).collect();
    let (mut tile_in, mut out, mut scratch) = (Vec::new(), Vec::new(), Scratch::default());
    let tiles = split(n_out, parts);
    let bar = progress(tiles.len());
    for tile in tiles {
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
        tile_in.clear();
        for j in w[0].0..=w[0].1 {
            let j = j.rem_euclid(n as i64) as usize;
            tile_in.extend_from_slice(&input[j * dim..(j + 1) * dim]);
        }
        CurveProgram::<T>::from_passes(dim, &sub)?.run(&tile_in, &mut out, &mut scratch)?;
        sink(tile.0 as usize, &out)?;
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(n_out as usize)
}

/// Refines `curve` under `budget_bytes` and streams the result to the
/// `.npy` file `path` (shape `(points,)` for D = 1, else `(points, D)`) in
/// `precision`, atomically: on any error nothing is left at `path`.
/// Returns the output's points.
#[allow(clippy::too_many_arguments)]
pub fn refine_curve_to_npy(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    budget_bytes: u64,
    opts: &CpuOptions,
    path: &Path,
    precision: Precision,
) -> Result<usize> {
    match precision {
        Precision::F32 => to_npy::<f32>(curve, scheme, levels, boundary, budget_bytes, opts, path),
        Precision::F64 => to_npy::<f64>(curve, scheme, levels, boundary, budget_bytes, opts, path),
    }
}

fn to_npy<T: NpyFloat>(
    curve: &Curve,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    budget_bytes: u64,
    opts: &CpuOptions,
    path: &Path,
) -> Result<usize> {
    let plan = plan_curve_within(
        curve.len(),
        curve.dim,
        scheme,
        levels,
        boundary,
        MAX_STREAMED_VALUES,
    )?;
    let n_out = plan.output_len(curve.len());
    let shape = npy_shape(&[n_out], curve.dim);
    // A temporary file beside `path`: dropped (deleted) on any error.
    let mut file = NpyStream::<T>::create(path, &shape)?;
    refine_curve_tiled::<T>(
        curve,
        scheme,
        levels,
        boundary,
        budget_bytes,
        opts,
        &mut |_, v| file.push(v),
    )?;
    file.finish()?;
    Ok(n_out)
}
