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

use crate::boundary::Boundary;
use crate::cpu::{Cpu, CpuOptions, CurveProgram, Float, Scratch};
use crate::data::{Curve, Data};
use crate::error::{Error, Result};
use crate::progress::{ProgressFn, Task};

use crate::job::{Job, Precision};
use crate::plan::{Passes, Plan, Target};
use crate::scheme::Scheme;
use crate::tiling::{
    curve_axis, curve_tile_values, probe, probe_points, split, tile_passes1, windows, Win, PROBE,
};

/// The plan of a streamed CPU job without a budget of its own (the
/// budget is the caller's argument, checked by the streamer's model).
pub(crate) fn stream_plan(
    data: Data,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    opts: &Cpu,
    elem: usize,
) -> Result<(Job, Plan)> {
    let precision = if elem == 4 {
        Precision::F32
    } else {
        Precision::F64
    };
    let job = Job::new(data, scheme.clone(), levels, boundary)
        .stream_to("", precision)
        .with_options(opts.job_options());
    let plan = Plan::new(&job, Target::Cpu)?;
    Ok((job, plan))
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
    let cpu = Cpu::new(opts.clone())?;
    let data = Data::Curve(curve.clone());
    let (_, plan) = stream_plan(
        data,
        scheme,
        levels,
        boundary,
        &cpu,
        std::mem::size_of::<T>(),
    )?;
    run_tiles(
        curve,
        &plan,
        budget_bytes,
        u64::MAX,
        &ProgressFn::none(),
        sink,
    )?;
    Ok(plan.shape_out[0])
}

/// The tiles of a CPU curve plan under `budget_bytes`, handed to `sink`
/// in order, each reported to `progress`; returns the number of tiles.
pub(crate) fn run_tiles<T: Float>(
    curve: &Curve,
    plan: &Plan,
    budget_bytes: u64,
    cap_values: u64,
    progress: &ProgressFn,
    sink: &mut dyn FnMut(usize, &[T]) -> Result<()>,
) -> Result<usize> {
    let Passes::Curve(groups) = &plan.passes else {
        return Err(Error::Shape(
            "a tiled curve stream needs a curve plan".into(),
        ));
    };
    let (n, dim) = (curve.len(), curve.dim);
    let axis = curve_axis(groups);
    let n_out = plan.shape_out[0] as i64;
    let size = std::mem::size_of::<T>() as u64;
    let base = (n * dim) as u64 * size;
    let bytes = |tile: Win| base + curve_tile_values(&axis, tile, dim) * size;
    // At most about `cap_values` output values per tile, and fewer where
    // the budget asks.
    let cap_points = (cap_values / dim.max(1) as u64).max(1);
    let mut parts = (n_out as u64)
        .div_ceil(cap_points)
        .clamp(1, n_out.max(1) as u64) as i64;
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
    let count = tiles.len();
    let mut bar = progress.start(Task::Refine, count);
    for tile in tiles {
        let w = windows(&axis, tile);
        let sub = tile_passes1(groups, &axis, &w);
        tile_in.clear();
        for j in w[0].0..=w[0].1 {
            let j = j.rem_euclid(n as i64) as usize;
            tile_in.extend_from_slice(&input[j * dim..(j + 1) * dim]);
        }
        CurveProgram::<T>::from_passes(dim, &sub)?.run(&tile_in, &mut out, &mut scratch)?;
        sink(tile.0 as usize, &out)?;
        bar.step()?;
    }
    Ok(count)
}
