//! Grid passes: separable or low-rank (a pass along every input row, then
//! an axis-0 pass that combines whole rows) and general 2D.
//!
//! The separable order keeps the big pass simple: the column pass produces
//! rows of `cols_out` values (1/R of the output per term), and every output
//! row is then a weighted sum of `taps` whole intermediate rows per term, a
//! streaming loop over contiguous memory that the compiler vectorises and
//! that writes the output exactly once. The pass is banded: one task walks a
//! run of consecutive coarse rows `q` and keeps only the window of
//! intermediate rows they read, so intermediates never go to memory. The
//! `R` output rows of one `q` read the same intermediate rows, and are
//! computed tile by tile, so the window's tiles are served from L1 to every
//! phase; outputs larger than [`STREAM_BYTES`] are written with
//! non-temporal stores.
//!
//! Measured on the 2-core development machine (W6 level by level, 512² →
//! 4096², f32): the axis-0 pass is about two thirds of the time and runs
//! near the store bandwidth; the column passes are the rest.

use super::float::Float;
use super::line::{fill, LineTable, Pad, Src};
use super::poly::Poly;
use super::prefix;
use super::simd;
use crate::boundary::AxisStep;
use crate::fuse::{table2, Window};
use crate::mask::{Mask1, Mask2};
use rayon::prelude::*;

/// Outputs of a separable pass larger than this many bytes are written with
/// non-temporal stores (they would not stay in the last-level cache anyway).
/// Public so that tests can size outputs on either side of it.
pub const STREAM_BYTES: usize = 8 << 20;

/// Values per tile of the axis-0 pass: `taps` input tiles of this many f32
/// values fit in a 32 KiB L1 cache. Tiles are cut at 32-byte boundaries of
/// each task's first output row, so a seam lies within 32 bytes after a
/// multiple of this. Public so that tests and the bench check can sample
/// the seams.
pub const TILE: usize = 512;

/// The output rows of one `q`: first row (from the pass's first), count.
type Group = (usize, usize);

/// A prepared separable or low-rank pass: `k` terms `u_k ⊗ v_k`, each a
/// column pass into its own intermediate, then one axis-0 pass that sums all
/// `k` terms' rows (`k = 1`: separable).
///
/// Why one summing row pass rather than `k` row passes accumulating into the
/// output: the row pass is bound by writing the output (see the module
/// docs), so writing it once and reading `k` intermediates (each `1/R` of
/// the output) costs far less than writing and re-reading the output `k`
/// times. All terms share one box, so one task's rows of every term sit at
/// the same padded indices and the `k · taps` weighted rows go to the same
/// streaming kernel as one longer window.
#[derive(Debug, Clone)]
pub(crate) struct SepPass<T> {
    /// Along axis 0, one per term (combines intermediate rows).
    pub rows: Vec<LineTable<T>>,
    /// Along axis 1, one per term (within each input row).
    pub cols: Vec<LineTable<T>>,
    /// Per phase, the `k · taps` row weights of all terms, term-major.
    w: Vec<T>,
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
        let w = (0..r)
            .flat_map(|p| {
                rows.iter()
                    .flat_map(move |t| t.w[p * taps..(p + 1) * taps].iter().copied())
            })
            .collect();
        SepPass { rows, cols, w }
    }

    /// Runs the pass on a `rows_in × cols_in` grid of `dim` components.
    ///
    /// Banded: one task walks a run of consecutive `q`s and keeps, per term,
    /// a ring of the `taps` intermediate rows its window reads; stepping to
    /// the next `q` computes one new row per term (its column pass) and
    /// drops the oldest. The intermediates never leave the cache (W6's last
    /// level: 2 terms × 4 rows × 16 KiB), so the pass moves its input and
    /// output through memory and nothing else; a task's first `taps − 1`
    /// rows are the only column passes computed twice.
    pub fn run(&self, src: &[T], dim: usize, out: &mut Vec<T>) -> usize {
        let (sr, sc) = (self.rows[0].step(), self.cols[0].step());
        let w_in = sc.n_in * dim;
        let w_mid = sc.n_out * dim;
        let rows = &self.rows[0];
        let r = rows.win.arity as i64;
        let base = rows.win.t_hi + rows.pad.j_min;
        let taps = rows.win.taps;
        let nterms = self.cols.len();
        let kt = taps * nterms;
        let len = sr.n_out * w_mid;
        let out = prefix(out, len);
        let stream = std::mem::size_of_val(out) > STREAM_BYTES;
        // The output rows of one q read the same intermediate rows.
        let mut groups: Vec<Group> = Vec::new();
        let mut k = 0;
        while k < sr.n_out {
            let i = sr.first + k as i64;
            let np = ((r - i.rem_euclid(r)) as usize).min(sr.n_out - k);
            groups.push((k, np));
            k += np;
        }
        // Runs of consecutive q's: enough per pool thread to balance, long
        // enough that the re-computed window start stays a small share.
        let per = groups
            .len()
            .div_ceil(8 * rayon::current_num_threads())
            .max(2 * taps);
        let mut tasks: Vec<(&mut [T], &[Group])> = Vec::new();
        let mut rest: &mut [T] = out;
        for run in groups.chunks(per) {
            let n: usize = run.iter().map(|g| g.1).sum();
            let (c, tail) = std::mem::take(&mut rest).split_at_mut(n * w_mid);
            tasks.push((c, run));
            rest = tail;
        }
        let srcs = &rows.pad.srcs;
        let share_pad = self.cols.iter().all(|c| c.win == self.cols[0].win);
        tasks.into_par_iter().for_each(|(c, run)| {
            let mut ring = vec![T::ZERO; nterms * taps * w_mid];
            let (mut ghost, mut pad) = (Vec::new(), Vec::new());
            // Padded row `x` of every term into its ring slot `x % taps`.
            let mut intermediate = |x: usize, ring: &mut [T]| {
                let line: &[T] = match srcs[x] {
                    Src::Real(j) => &src[j * w_in..(j + 1) * w_in],
                    s => {
                        ghost.resize(w_in, T::ZERO);
                        fill(s, src, w_in, &mut ghost);
                        &ghost
                    }
                };
                for (t, cols) in self.cols.iter().enumerate() {
                    if t == 0 || !share_pad {
                        cols.pad.pad(line, dim, &mut pad);
                    }
                    let slot = (t * taps + x % taps) * w_mid;
                    cols.run(&pad, dim, 0, &mut ring[slot..slot + w_mid]);
                }
            };
            let mut next = None;
            let mut c = c;
            for &(k1, np) in run {
                let i = sr.first + k1 as i64;
                let q = i.div_euclid(r);
                let p0 = (i - q * r) as usize;
                let start = (q - base) as usize;
                let from = next.map_or(start, |n: usize| n.max(start));
                for x in from..start + taps {
                    intermediate(x, &mut ring);
                }
                next = Some(start + taps);
                let (o, tail) = std::mem::take(&mut c).split_at_mut(np * w_mid);
                c = tail;
                // Tiles small enough that the window's tiles stay in L1 while
                // every phase of this q reads them, cut at 32-byte boundaries
                // of the first output row.
                let sz = std::mem::size_of::<T>();
                let a = o.as_ptr() as usize;
                let lead = if a % sz == 0 {
                    (32 - a % 32) % 32 / sz
                } else {
                    0
                };
                let cuts: Vec<usize> = std::iter::once(0)
                    .chain(
                        (lead.min(w_mid)..w_mid)
                            .step_by(TILE)
                            .skip(usize::from(lead == 0)),
                    )
                    .chain(std::iter::once(w_mid))
                    .collect();
                for win in cuts.windows(2) {
                    let (x0, x1) = (win[0], win[1]);
                    if x0 == x1 {
                        continue;
                    }
                    let mut ins: Vec<&[T]> = Vec::with_capacity(kt);
                    for t in 0..nterms {
                        ins.extend((start..start + taps).map(|x| {
                            let slot = (t * taps + x % taps) * w_mid;
                            &ring[slot + x0..slot + x1]
                        }));
                    }
                    for (dp, o) in o.chunks_mut(w_mid).enumerate() {
                        let p = p0 + dp;
                        simd::rows(&mut o[x0..x1], &ins, &self.w[p * kt..(p + 1) * kt], stream);
                    }
                }
            }
            if stream {
                simd::stream_fence();
            }
        });
        len
    }
}

/// A prepared general 2D pass.
#[derive(Debug, Clone)]
pub(crate) struct GenPass<T> {
    wins: [Window; 2],
    pads: [Pad; 2],
    table: Vec<T>,
}

impl<T: Float> GenPass<T> {
    pub fn new(mask: &Mask2, steps: &[AxisStep; 2]) -> Self {
        let hi = mask.hi();
        let wins = [
            Window::new(mask.arity, mask.lo[0], hi[0]),
            Window::new(mask.arity, mask.lo[1], hi[1]),
        ];
        GenPass {
            wins,
            pads: [Pad::new(&wins[0], &steps[0]), Pad::new(&wins[1], &steps[1])],
            table: table2(mask, &wins[0], &wins[1])
                .into_iter()
                .map(T::from_f64)
                .collect(),
        }
    }

    /// Runs the pass on a grid of `dim` components; `padbuf` is scratch.
    pub fn run(&self, src: &[T], dim: usize, padbuf: &mut Vec<T>, out: &mut Vec<T>) -> usize {
        let [p1, p2] = &self.pads;
        let [w1, w2] = &self.wins;
        let (s1, s2) = (&p1.step, &p2.step);
        let stride = p2.j_len * dim;
        // Pad along the columns (each input row), then along the rows.
        let mut colpad = vec![T::ZERO; s1.n_in * stride];
        colpad
            .par_chunks_mut(stride)
            .zip(src.par_chunks(s2.n_in * dim))
            .for_each_init(Vec::new, |tmp, (o, s)| {
                p2.pad(s, dim, tmp);
                o.copy_from_slice(tmp);
            });
        p1.pad(&colpad, stride, padbuf);
        let pad: &[T] = padbuf;

        let r = w1.arity;
        let phase_len = r * w1.taps * w2.taps;
        let base1 = w1.t_hi + p1.j_min;
        let base2 = w2.t_hi + p2.j_min;
        let w_out = s2.n_out * dim;
        let len = s1.n_out * w_out;
        prefix(out, len)
            .par_chunks_mut(w_out)
            .enumerate()
            .for_each_init(Vec::new, |rows: &mut Vec<&[T]>, (k1, o)| {
                let i = s1.first + k1 as i64;
                let q = i.div_euclid(r as i64);
                let p = (i - q * r as i64) as usize;
                let start = (q - base1) as usize;
                rows.clear();
                rows.extend(
                    (0..w1.taps).map(|m| &pad[(start + m) * stride..(start + m + 1) * stride]),
                );
                let a = Poly {
                    rows,
                    w: &self.table[p * phase_len..(p + 1) * phase_len],
                    r,
                    t2: w2.taps,
                    base: base2,
                    i0: s2.first,
                };
                match dim {
                    1 => simd::poly::<T, 1>(&a, o),
                    2 => simd::poly::<T, 2>(&a, o),
                    3 => simd::poly::<T, 3>(&a, o),
                    _ => simd::poly::<T, 4>(&a, o),
                }
            });
        len
    }
}
