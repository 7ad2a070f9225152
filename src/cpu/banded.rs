//! Separable and low-rank grid passes, banded, and chains of them.
//!
//! A pass is `k` terms `u_k ⊗ v_k`: a column pass (along each input row)
//! per term, then one axis-0 pass that sums the terms' weighted
//! intermediate rows (`k = 1`: separable). Every output row is a weighted
//! sum of `taps` whole intermediate rows per term, a streaming loop over
//! contiguous memory that writes the output exactly once.
//!
//! Banded: one task walks a run of consecutive coarse rows `q` and keeps,
//! per term, a ring of the `taps` intermediate rows its window reads;
//! stepping to the next `q` computes one new row per term and drops the
//! oldest, so intermediates never go to memory (W6's last level: 2 terms ×
//! 4 rows × 16 KiB). The `R` output rows of one `q` read the same
//! intermediate rows and are computed tile by tile, so the window's tiles
//! are served from L1 to every phase.
//!
//! Chained: consecutive passes of a program (levels the plan does not fuse,
//! e.g. W6 level by level) run as one: each task of the last pass first
//! computes the rows of the earlier passes' outputs its window reads (a band
//! per level, in the cache), so the intermediate levels are never written to
//! memory either; the price is a few rows of each band computed by two
//! tasks.
//!
//! Stores are plain: non-temporal stores for outputs over 8 MiB (which skip
//! reading the lines they overwrite) were measured against them on the
//! 2-core development machine, alternated release builds, and lost or tied
//! on every grid workload (W6 18.2 → 14.4 ms with plain stores, W2 11.3 →
//! 10.4, W4's 1 GiB 145 → 139, W5 tied), so they were removed.

use super::line::{LineTable, Src};
use super::poly::prefix;
use super::poly::Rows;
use super::simd;
use crate::boundary::AxisStep;
use crate::float::Float;
use crate::mask::Mask1;
use rayon::prelude::*;

/// Values per tile of the axis-0 pass: `taps` input tiles of this many f32
/// values fit in a 32 KiB L1 cache. Tiles are cut at 32-byte boundaries of
/// each group's first output row, so a seam lies within 32 bytes after a
/// multiple of this. Public so that tests and the bench check can sample
/// the seams.
pub const TILE: usize = 512;

/// Bytes of the earlier levels' rows one task of a chain aims to hold
/// (within a core's L2 cache, with the rings beside them).
const BAND_BYTES: usize = 512 << 10;

/// A prepared separable or low-rank pass.
///
/// Why one summing row pass rather than `k` row passes accumulating into the
/// output: the row pass is bound by writing the output, so writing it once
/// costs far less than writing and re-reading it `k` times. All terms share
/// one box, so one task's rows of every term sit at the same padded indices
/// and the `k · taps` weighted rows go to the same output kernel as one
/// longer window.
#[derive(Debug, Clone)]
pub(crate) struct SepPass<T> {
    /// Along axis 0, one per term (combines intermediate rows).
    pub rows: Vec<LineTable<T>>,
    /// Along axis 1, one per term (within each input row).
    pub cols: Vec<LineTable<T>>,
    /// Per phase, the nonzero ones of the `k · taps` row weights of all
    /// terms (term-major), with their positions in that list: zero weights
    /// (a phase's padding to the window, and a sparse term's zeros) cost a
    /// multiply-add per output otherwise.
    live: Vec<(Vec<usize>, Vec<T>)>,
}

/// The rows of one level a task holds: sorted row indices and their values.
struct Band<'a, T> {
    idx: &'a [usize],
    vals: &'a [T],
    width: usize,
}

impl<'a, T: Float> Band<'a, T> {
    fn row(&self, j: usize) -> &'a [T] {
        let k = self
            .idx
            .binary_search(&j)
            .expect("the band holds every row it is asked for");
        &self.vals[k * self.width..(k + 1) * self.width]
    }
}

/// The buffers of one call of [`SepPass::rows_of`]: the ring, a ghost row
/// and a padded row. Grown, never cleared: every value is written before it
/// is read.
#[derive(Debug, Default)]
struct Work<T> {
    ring: Vec<T>,
    ghost: Vec<T>,
    pad: Vec<T>,
}

/// One task's buffers: its [`Work`] and a band per earlier pass of a chain.
#[derive(Debug, Default)]
struct TaskBufs<T> {
    work: Work<T>,
    bands: Vec<Vec<T>>,
}

/// Task buffers kept from task to task and run to run, one set per pool
/// thread (a program's [`super::Scratch`] holds one).
///
/// Why: a chain's tasks allocated and zero-filled their bands and rings
/// afresh — as many bytes as the earlier levels hold, a third of W6's
/// output again, and page faults on the first touch — where reused buffers
/// are written once per run.
#[derive(Debug, Default)]
pub(crate) struct TaskPool<T> {
    slots: Vec<std::sync::Mutex<TaskBufs<T>>>,
}

impl<T> Clone for TaskPool<T> {
    /// A clone starts empty: the buffers hold no state between runs.
    fn clone(&self) -> Self {
        TaskPool { slots: Vec::new() }
    }
}

impl<T: Float> TaskPool<T> {
    /// Overwrites every value the buffers hold (see [`super::Scratch::poison`]).
    pub fn poison(&mut self, value: T) {
        for slot in &mut self.slots {
            let b = slot.get_mut().unwrap_or_else(|e| e.into_inner());
            for v in [&mut b.work.ring, &mut b.work.ghost, &mut b.work.pad] {
                v.fill(value);
            }
            b.bands.iter_mut().for_each(|v| v.fill(value));
        }
    }

    /// One slot per thread of the current pool.
    fn ensure(&mut self) {
        let n = rayon::current_num_threads().max(1);
        if self.slots.len() < n {
            self.slots.resize_with(n, Default::default);
        }
    }

    /// Runs `f` on the calling pool thread's buffers, or on fresh ones if
    /// they are taken (a task run nested inside another, which a chain's
    /// tasks never do).
    fn with<R>(&self, f: impl FnOnce(&mut TaskBufs<T>) -> R) -> R {
        let slot = rayon::current_thread_index().and_then(|i| self.slots.get(i));
        match slot.and_then(|s| s.try_lock().ok()) {
            Some(mut b) => f(&mut b),
            None => f(&mut TaskBufs::default()),
        }
    }
}

impl<T: Float> SepPass<T> {
    pub fn new(terms: &[(Mask1, Mask1)], steps: &[AxisStep; 2]) -> Self {
        let rows: Vec<LineTable<T>> = terms
            .iter()
            .map(|(u, _)| LineTable::new(u, &steps[0]))
            .collect();
        let cols = terms
            .iter()
            .map(|(_, v)| LineTable::new(v, &steps[1]))
            .collect();
        let (r, taps) = (rows[0].win.arity, rows[0].win.taps);
        assert!(
            rows.iter().all(|t| t.win == rows[0].win),
            "the terms of a low-rank pass share one window"
        );
        let live = (0..r)
            .map(|p| {
                rows.iter()
                    .flat_map(|t| t.w[p * taps..(p + 1) * taps].iter().copied())
                    .enumerate()
                    .filter(|&(_, w)| w != T::ZERO)
                    .unzip()
            })
            .collect();
        SepPass { rows, cols, live }
    }

    fn steps(&self) -> (&AxisStep, &AxisStep) {
        (self.rows[0].step(), self.cols[0].step())
    }

    /// The window start (padded index) of output row `k`, and its phase.
    fn window(&self, k: usize) -> (usize, usize) {
        let t = &self.rows[0];
        let r = t.win.arity as i64;
        let i = t.step().first + k as i64;
        let q = i.div_euclid(r);
        (
            (q - t.win.t_hi - t.pad.j_min) as usize,
            (i - q * r) as usize,
        )
    }

    /// The input rows (sorted, each once) that output rows `outs` read.
    fn inputs_for(&self, outs: &[usize]) -> Vec<usize> {
        let taps = self.rows[0].win.taps;
        let srcs = &self.rows[0].pad.srcs;
        let mut need = Vec::new();
        let mut last = None;
        for &k in outs {
            let start = self.window(k).0;
            if last == Some(start) {
                continue;
            }
            last = Some(start);
            for s in &srcs[start..start + taps] {
                match *s {
                    Src::Real(j) => need.push(j),
                    Src::Ghost { near, far, .. } => need.extend([near, far]),
                    Src::Zero => {}
                }
            }
        }
        need.sort_unstable();
        need.dedup();
        need
    }

    /// Output rows `outs` (sorted) into `dst` (`outs.len()` rows), reading
    /// input row `j` as `src(j)`.
    fn rows_of<'s>(
        &self,
        dim: usize,
        outs: &[usize],
        src: impl Fn(usize) -> &'s [T],
        dst: &mut [T],
        work: &mut Work<T>,
    ) where
        T: 's,
    {
        let (_, sc) = self.steps();
        let (w_in, w_mid) = (sc.n_in * dim, sc.n_out * dim);
        let taps = self.rows[0].win.taps;
        let nterms = self.cols.len();
        let kt = taps * nterms;
        let srcs = &self.rows[0].pad.srcs;
        let share_pad = self.cols.iter().all(|c| c.win == self.cols[0].win);
        let Work { ring, ghost, pad } = work;
        let ring = prefix(ring, nterms * taps * w_mid);
        let ghost = prefix(ghost, w_in);
        // Padded row `x` of every term into its ring slot `x % taps`; ghost
        // rows are extended before the column pass (it is linear).
        let mut intermediate = |x: usize, ring: &mut [T]| {
            let line: &[T] = match srcs[x] {
                Src::Real(j) => src(j),
                Src::Zero => {
                    ghost.fill(T::ZERO);
                    &*ghost
                }
                Src::Ghost { near, far, k } => {
                    let k = T::from_f64(k);
                    for ((g, &a), &b) in ghost.iter_mut().zip(src(near)).zip(src(far)) {
                        *g = a + k * (a - b);
                    }
                    &*ghost
                }
            };
            for (t, cols) in self.cols.iter().enumerate() {
                if t == 0 || !share_pad {
                    cols.pad.pad(line, dim, pad);
                }
                let slot = (t * taps + x % taps) * w_mid;
                cols.run(pad, dim, 0, &mut ring[slot..slot + w_mid]);
            }
        };
        // Per phase, the ring offsets of its live rows in the current window
        // (reused from window to window: no allocation per tile).
        let mut offs: Vec<Vec<usize>> = vec![Vec::with_capacity(kt); self.live.len()];
        let sz = std::mem::size_of::<T>();
        let mut next: Option<usize> = None;
        let mut k = 0;
        while k < outs.len() {
            let start = self.window(outs[k]).0;
            let mut e = k + 1;
            while e < outs.len() && self.window(outs[e]).0 == start {
                e += 1;
            }
            // Rows before `next` are in the ring from the previous window.
            for x in next.map_or(start, |n| n.max(start))..start + taps {
                intermediate(x, ring);
            }
            next = Some(start + taps);
            // The window's `k · taps` rows, term-major, as `live` numbers them.
            let slot = |i: usize| (i / taps * taps + (start + i % taps) % taps) * w_mid;
            for (o, (at, _)) in offs.iter_mut().zip(&self.live) {
                o.clear();
                o.extend(at.iter().map(|&i| slot(i)));
            }
            let o = &mut dst[k * w_mid..e * w_mid];
            // Tiles small enough that the window's tiles stay in L1 while
            // every phase of this q reads them, cut at 32-byte boundaries
            // of the first output row: the first ends at `lead` (when not
            // 0), the others are `TILE` long.
            let a = o.as_ptr() as usize;
            let lead = if a % sz == 0 {
                (32 - a % 32) % 32 / sz
            } else {
                0
            };
            let mut x0 = 0;
            while x0 < w_mid {
                let x1 = if x0 == 0 && lead > 0 { lead } else { x0 + TILE }.min(w_mid);
                for (kk, o) in (k..e).zip(o.chunks_mut(w_mid)) {
                    let p = self.window(outs[kk]).1;
                    let rows = Rows {
                        base: ring,
                        offs: &offs[p],
                        at: x0,
                    };
                    simd::rows(&mut o[x0..x1], &rows, &self.live[p].1);
                }
                x0 = x1;
            }
            k = e;
        }
    }
}

/// Runs `chain` (each pass taking the previous one's output) on a grid of
/// `dim` components, writing only the last pass's output; returns its
/// length in values.
pub(crate) fn run_chain<T: Float>(
    chain: &[&SepPass<T>],
    src: &[T],
    dim: usize,
    out: &mut Vec<T>,
    pool: &mut TaskPool<T>,
) -> usize {
    pool.ensure();
    let pool = &*pool;
    let last = chain.last().expect("a chain has a pass");
    let (sr, sc) = last.steps();
    let w_out = sc.n_out * dim;
    let len = sr.n_out * w_out;
    let out = prefix(out, len);
    // Tasks: runs of whole q's of the last pass. Enough per pool thread to
    // balance, long enough that the re-computed window starts stay a small
    // share, short enough that the earlier levels' bands stay in L2.
    let taps = last.rows[0].win.taps;
    let r = last.rows[0].win.arity;
    let n_q = sr.n_out.div_ceil(r) + 1;
    let mut per = n_q.div_ceil(8 * rayon::current_num_threads());
    if chain.len() > 1 {
        let band_row = std::mem::size_of::<T>() * sc.n_in * dim;
        per = per.min(BAND_BYTES / band_row.max(1));
    }
    let per = per.max(2 * taps);
    let mut tasks: Vec<(std::ops::Range<usize>, &mut [T])> = Vec::new();
    let (mut rest, mut k): (&mut [T], usize) = (out, 0);
    while k < sr.n_out {
        // Whole q's: end where the window start changes.
        let mut e = k;
        let mut qs = 0;
        let mut cur = None;
        while e < sr.n_out {
            let s = last.window(e).0;
            if cur != Some(s) {
                if qs == per {
                    break;
                }
                qs += 1;
                cur = Some(s);
            }
            e += 1;
        }
        let (c, tail) = std::mem::take(&mut rest).split_at_mut((e - k) * w_out);
        tasks.push((k..e, c));
        rest = tail;
        k = e;
    }
    tasks.into_par_iter().for_each(|(rows, dst)| {
        pool.with(|bufs| {
            let TaskBufs { work, bands } = bufs;
            if bands.len() < chain.len() {
                bands.resize_with(chain.len(), Vec::new);
            }
            let outs: Vec<usize> = rows.collect();
            // Which rows of each earlier output the task needs, top down;
            // then those bands, bottom up.
            let mut need: Vec<Vec<usize>> = vec![Vec::new(); chain.len()];
            need[chain.len() - 1] = outs;
            for p in (1..chain.len()).rev() {
                need[p - 1] = chain[p].inputs_for(&need[p]);
            }
            for (p, pass) in chain.iter().enumerate().take(chain.len() - 1) {
                let width = pass.steps().1.n_out * dim;
                let (done, rest) = bands.split_at_mut(p);
                let vals = prefix(&mut rest[0], need[p].len() * width);
                match p.checked_sub(1) {
                    None => {
                        let w_in = pass.steps().1.n_in * dim;
                        let f = |j: usize| &src[j * w_in..(j + 1) * w_in];
                        pass.rows_of(dim, &need[p], f, vals, work);
                    }
                    Some(b) => {
                        let below = Band {
                            idx: &need[b],
                            vals: &done[b],
                            width: chain[b].steps().1.n_out * dim,
                        };
                        pass.rows_of(dim, &need[p], |j| below.row(j), vals, work);
                    }
                }
            }
            let outs = &need[chain.len() - 1];
            match chain.len().checked_sub(2) {
                None => {
                    let w_in = sc.n_in * dim;
                    let f = |j: usize| &src[j * w_in..(j + 1) * w_in];
                    last.rows_of(dim, outs, f, dst, work);
                }
                Some(b) => {
                    let below = Band {
                        idx: &need[b],
                        vals: &bands[b],
                        width: chain[b].steps().1.n_out * dim,
                    };
                    last.rows_of(dim, outs, |j| below.row(j), dst, work);
                }
            }
        })
    });
    len
}
