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
