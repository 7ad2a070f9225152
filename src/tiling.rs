//! Tiles as plan data, for every backend: the input window each pass of a
//! tile needs, and each pass of the tile as an ordinary pass over its window.
//!
//! A tile is a box of output points. Walking the passes backwards, each
//! pass's output window needs the input window its stencil reaches
//! (`floor((o + first − hi)/r) − ghost_lo ..= floor((o + first − lo)/r) −
//! ghost_lo` along each axis): that is the tile's halo, level by level, for
//! fused groups as for single levels. Each pass of a tile is then an
//! ordinary pass over its window ([`sub_step`]): periodic windows are read
//! modulo N from the input once and never wrap again; trim, extrapolate and
//! reflect windows are clamped to the level, widened to what their ghosts
//! read ([`crate::boundary::reach`]: the end point and its neighbour for
//! linear ghosts, the mirrored points for reflect — the whole level when the
//! mirror folds more than once), and a window touching an end keeps that
//! end's ghosts. So every tile computes exactly the values
//! the untiled run computes, seams included.

use crate::boundary::{reach, AxisStep, Extension};
use crate::fuse::{Pass1, Pass2};

/// One pass along one axis: arity, exponent range and index bookkeeping.
#[derive(Debug, Clone, Copy)]
pub(crate) struct AxisPass {
    pub(crate) r: i64,
    pub(crate) lo: i64,
    pub(crate) hi: i64,
    pub(crate) step: AxisStep,
}

/// Inclusive index window `[a, b]`.
pub(crate) type Win = (i64, i64);

/// The input window pass `p` needs for outputs `w`: the extended inputs
/// its stencil reaches, mapped to input points by the boundary table
/// ([`crate::boundary::reach`]).
pub(crate) fn need(p: &AxisPass, (oa, ob): Win) -> Win {
    let s = &p.step;
    let g = s.ghost_lo as i64;
    let ja = (oa + s.first - p.hi).div_euclid(p.r) - g;
    let jb = (ob + s.first - p.lo).div_euclid(p.r) - g;
    reach(s, ja, jb)
}

/// The step of pass `p` computing outputs `out` from the stored input window `inp`.
pub(crate) fn sub_step(p: &AxisPass, inp: Win, out: Win) -> AxisStep {
    let s = &p.step;
    let n = s.n_in as i64;
    let (gl, gh) = if s.wraps() {
        (0, 0)
    } else {
        (
            if inp.0 == 0 { s.ghost_lo } else { 0 },
            if inp.1 == n - 1 { s.ghost_hi } else { 0 },
        )
    };
    AxisStep {
        n_in: (inp.1 - inp.0 + 1) as usize,
        ghost_lo: gl,
        ghost_hi: gh,
        first: out.0 + s.first + p.r * (gl as i64 - s.ghost_lo as i64 - inp.0),
        n_out: (out.1 - out.0 + 1) as usize,
        // A periodic window is read modulo N once and never wraps again.
        ext: if s.wraps() { Extension::Linear } else { s.ext },
    }
}

/// Windows of every pass boundary for output tile `tile`: `[0]` is the
/// input window, the last the tile itself.
pub(crate) fn windows(axis: &[AxisPass], tile: Win) -> Vec<Win> {
    let mut w = vec![tile];
    for p in axis.iter().rev() {
        let next = need(p, *w.last().expect("window"));
        w.push(next);
    }
    w.reverse();
    w
}

pub(crate) fn curve_axis(groups: &[Pass1]) -> Vec<AxisPass> {
    groups
        .iter()
        .map(|g| AxisPass {
            r: g.mask.arity as i64,
            lo: g.mask.lo,
            hi: g.mask.hi(),
            step: g.step,
        })
        .collect()
}

pub(crate) fn grid_axes(groups: &[Pass2]) -> [Vec<AxisPass>; 2] {
    let axis = |a: usize| {
        groups
            .iter()
            .map(|g| {
                let e = g.stencil.extents()[a];
                AxisPass {
                    r: g.stencil.arity() as i64,
                    lo: e.0,
                    hi: e.1,
                    step: g.steps[a],
                }
            })
            .collect::<Vec<_>>()
    };
    [axis(0), axis(1)]
}

/// Splits `0..n` into `parts` near-equal windows.
pub(crate) fn split(n: i64, parts: i64) -> Vec<Win> {
    (0..parts)
        .map(|k| (k * n / parts, (k + 1) * n / parts - 1))
        .filter(|w| w.1 >= w.0)
        .collect()
}

/// The tiles a fit check looks at: all of `tiles` when there are at most
/// `max`, else the first and last quarter of `max` and the rest spread
/// between. Tiles of one width differ in halo by the phase of their first
/// point and near the ends, so checking only the widest is not enough.
pub(crate) fn probe(tiles: &[Win], max: usize) -> Vec<Win> {
    let max = max.max(4);
    if tiles.len() <= max {
        return tiles.to_vec();
    }
    let q = max / 4;
    let n = tiles.len();
    let mid = max - 2 * q;
    let mut out: Vec<Win> = tiles[..q].to_vec();
    out.extend((0..mid).map(|k| tiles[q + k * (n - 2 * q) / mid]));
    out.extend_from_slice(&tiles[n - q..]);
    out
}

/// One-point tiles at the positions [`probe`] would look at among `0..n`.
pub(crate) fn probe_points(n: i64, max: usize) -> Vec<Win> {
    let max = max.max(4) as i64;
    if n <= max {
        return (0..n).map(|i| (i, i)).collect();
    }
    let q = max / 4;
    let mid = max - 2 * q;
    (0..q)
        .chain((0..mid).map(|k| q + k * (n - 2 * q) / mid))
        .chain(n - q..n)
        .map(|i| (i, i))
        .collect()
}

/// The passes of one curve tile: each group's pass over its windows `w`
/// (from [`windows`]) instead of the whole level.
pub(crate) fn tile_passes1(groups: &[Pass1], axis: &[AxisPass], w: &[Win]) -> Vec<Pass1> {
    (groups.iter().enumerate())
        .map(|(k, g)| Pass1 {
            step: sub_step(&axis[k], w[k], w[k + 1]),
            ..g.clone()
        })
        .collect()
}

/// The passes of one grid tile: [`tile_passes1`] along both axes.
pub(crate) fn tile_passes2(groups: &[Pass2], axes: &[Vec<AxisPass>], w: &[Vec<Win>]) -> Vec<Pass2> {
    (groups.iter().enumerate())
        .map(|(k, g)| Pass2 {
            steps: [0, 1].map(|a| sub_step(&axes[a][k], w[a][k], w[a][k + 1])),
            ..g.clone()
        })
        .collect()
}

// ---- What a tile holds: the memory models every streamed backend tiles
// under, and from which the plan's budget floor is computed
// ([`crate::plan::Plan::budget_floor`]).

/// Tiles checked against the budget per tile count ([`probe`]).
pub(crate) const PROBE: usize = 4096;

/// Values one curve tile holds at its peak: its input window, and for each
/// pass its source, the padded copy the CPU kernels read and its output
/// (`2·source + output`, the largest over the passes).
pub(crate) fn curve_tile_values(axis: &[AxisPass], tile: Win, dim: usize) -> u64 {
    let lens: Vec<u64> = windows(axis, tile)
        .iter()
        .map(|w| (w.1 - w.0 + 1) as u64)
        .collect();
    let peak = lens.windows(2).map(|p| 2 * p[0] + p[1]).max().unwrap_or(0);
    (lens[0] + peak) * dim as u64
}

/// The least bytes a curve stream of `n` input points and `n_out` output
/// points needs in elements of `elem` bytes: the input plus the largest
/// one-point tile with its halo among those [`probe_points`] looks at.
pub(crate) fn curve_least(axis: &[AxisPass], n: usize, n_out: usize, dim: usize, elem: u64) -> u64 {
    let base = (n * dim) as u64;
    let tile = probe_points(n_out as i64, PROBE)
        .into_iter()
        .map(|t| curve_tile_values(axis, t, dim))
        .max()
        .unwrap_or(0);
    (base + tile).saturating_mul(elem)
}

fn vals(a: usize, b: usize, d: usize) -> u64 {
    a as u64 * b as u64 * d as u64
}

/// Peak values held while running `prefix` on a `rows × cols` input in
/// memory (input, the previous and the current level, the pass's scratch).
pub(crate) fn prefix_peak(prefix: &[Pass2], rows: usize, cols: usize, d: usize) -> u64 {
    use crate::fuse::Stencil2;
    let input = vals(rows, cols, d);
    let mut worst = 0;
    let mut prev_out = 0;
    for p in prefix {
        let [s0, s1] = &p.steps;
        let out = vals(s0.n_out, s1.n_out, d);
        let [w0, w1] = p.stencil.windows();
        let mid = match &p.stencil {
            Stencil2::Separable { .. } => vals(s0.n_in, s1.n_out, d),
            Stencil2::LowRank { terms } => terms.len() as u64 * vals(s0.n_in, s1.n_out, d),
            Stencil2::General(_) => 2 * vals(s0.n_ext() + w0.taps, s1.n_ext() + w1.taps, d),
        };
        worst = worst.max(prev_out + out + mid);
        prev_out = out;
    }
    input + worst
}

/// Values one band of `h` output rows of `last` holds on the CPU (window,
/// scratch, output).
pub(crate) fn band_values(last: &Pass2, h: usize, d: usize) -> u64 {
    use crate::fuse::Stencil2;
    let s1 = &last.steps[1];
    let [w0, w1] = last.stencil.windows();
    let wr = h.div_ceil(w0.arity) + w0.taps + 1;
    let window = vals(wr, s1.n_in, d);
    let scratch = match &last.stencil {
        Stencil2::Separable { .. } => vals(wr, s1.n_out, d),
        Stencil2::LowRank { terms } => terms.len() as u64 * vals(wr, s1.n_out, d),
        Stencil2::General(_) => 2 * vals(wr + w0.taps, s1.n_ext() + w1.taps, d),
    };
    window + scratch + vals(h, s1.n_out, d)
}

/// One way the CPU streams a grid: `prefix` in memory, then `last` in bands.
#[derive(Debug, Clone)]
pub(crate) struct BandSplit {
    /// The passes run in memory first.
    pub(crate) prefix: Vec<Pass2>,
    /// The pass run band by band.
    pub(crate) last: Pass2,
    /// Bytes of the prefix's peak.
    pub(crate) peak: u64,
    /// Bytes of the prefix's output (the banded pass's input).
    pub(crate) prev: u64,
    /// Bytes of the split with a one-row band.
    pub(crate) need: u64,
    /// The split in words, for an error.
    pub(crate) what: String,
}

/// Every split of a CPU grid plan (its level steps, separable factors and
/// group size) the banded streamer may run, in elements of `elem` bytes, the
/// fewest levels in the banded pass first.
pub(crate) fn band_splits(
    plan: &crate::levels::GridPlan,
    factors: &[Option<(crate::mask::Mask1, crate::mask::Mask1)>],
    most: usize,
    rows: usize,
    cols: usize,
    elem: u64,
) -> Vec<BandSplit> {
    let (d, levels) = (plan.dim, plan.steps.len());
    let mut out = Vec::new();
    for i in (levels.saturating_sub(most)..levels).rev() {
        let Some(last) = crate::fuse::grid_group(plan, factors, i..levels) else {
            continue;
        };
        let sub = crate::levels::GridPlan {
            dim: d,
            boundary: plan.boundary,
            masks: plan.masks[..i].to_vec(),
            steps: plan.steps[..i].to_vec(),
        };
        let prefix = crate::fuse::fused_grid_passes(&sub, &factors[..i], most);
        let peak = prefix_peak(&prefix, rows, cols, d) * elem;
        let prev = vals(last.steps[0].n_in, last.steps[1].n_in, d) * elem;
        let one = prev + band_values(&last, 1, d) * elem;
        let what = if peak >= one {
            format!("levels 1..={i} in memory")
        } else {
            format!(
                "level {i}'s {}×{} grid plus one output row of the last {} level(s)",
                last.steps[0].n_in,
                last.steps[1].n_in,
                levels - i
            )
        };
        out.push(BandSplit {
            prefix,
            last,
            peak,
            prev,
            need: peak.max(one),
            what,
        });
    }
    out
}

/// Values the reference holds for one band of a grid (`rows` the band's
/// output rows, every column): its input window, and for each level its
/// source and output windows (the largest pair).
pub(crate) fn reference_band_values(
    axes: &[Vec<AxisPass>; 2],
    rows: Win,
    cols_out: usize,
    dim: usize,
) -> u64 {
    let w0 = windows(&axes[0], rows);
    let w1 = windows(&axes[1], (0, cols_out as i64 - 1));
    let lens: Vec<u64> = (w0.iter().zip(&w1))
        .map(|(a, b)| ((a.1 - a.0 + 1) * (b.1 - b.0 + 1)) as u64)
        .collect();
    let peak = lens.windows(2).map(|p| p[0] + p[1]).max().unwrap_or(0);
    (lens[0] + peak) * dim as u64
}

/// The least bytes the reference needs to stream a grid of `input` values
/// (f64): the input plus the largest one-row band among those
/// [`probe_points`] looks at.
pub(crate) fn reference_grid_least(
    axes: &[Vec<AxisPass>; 2],
    input: u64,
    shape_out: [usize; 2],
    dim: usize,
) -> u64 {
    let band = probe_points(shape_out[0] as i64, PROBE)
        .into_iter()
        .map(|t| reference_band_values(axes, t, shape_out[1], dim))
        .max()
        .unwrap_or(0);
    (input + band).saturating_mul(8)
}

/// The passes of a curve's levels one by one, from their full masks.
pub(crate) fn level_axis(lv: &crate::levels::CurvePlan) -> Vec<AxisPass> {
    (lv.masks.iter().zip(&lv.steps))
        .map(|(m, s)| AxisPass {
            r: m.arity as i64,
            lo: m.lo,
            hi: m.hi(),
            step: *s,
        })
        .collect()
}

/// The passes of a grid's levels one by one along each axis, from their
/// full 2D masks (every row and column of the mask, zero or not).
pub(crate) fn level_axes(lv: &crate::levels::GridPlan) -> [Vec<AxisPass>; 2] {
    [0, 1].map(|a| {
        (lv.masks.iter().zip(&lv.steps))
            .map(|(m, s)| AxisPass {
                r: m.arity as i64,
                lo: m.lo[a],
                hi: m.lo[a] + [m.rows, m.cols][a] as i64 - 1,
                step: s[a],
            })
            .collect()
    })
}
