//! The two inner loops every pass reduces to, written for auto-vectorisation.
//!
//! - [`poly_body`]: a polyphase filter. Output `R·q + p` of a line is
//!   `Σ_{m1, m2} w[p][m1][m2] · rows[m1][(q − base + m2)·D + c]`. With the
//!   points' D components interleaved, phase `p` over a block of `q` is one
//!   FIR over *contiguous* values (`u = q·D + c`, taps `m2·D` apart), so each
//!   phase is a vector loop for any D; the block is then scattered into the
//!   output, `D` values per `(q, p)`. 1D passes are the case of one row;
//!   general 2D passes feed the window's rows of the padded input. With many
//!   phases (long fused curves, `R·D > 2·BLOCK`) that scatter would spread
//!   over a wide span, so the outputs are computed in order instead, all
//!   phases of one `q` sharing its window.
//! - [`rows_body`]: `out[x] = Σ_m w[m]·row_m[x]`, the axis-0 half of a
//!   separable pass.

use crate::float::Float;

/// Values per block of [`poly_body`] and [`rows_body`] (a multiple of every
/// vector width; 256 bytes of f32 accumulators).
pub(crate) const BLOCK: usize = 64;

/// The arguments of [`poly_body`].
pub(crate) struct Poly<'a, T> {
    /// Padded input rows (one for a 1D pass).
    pub rows: &'a [&'a [T]],
    /// Taps, `[p][m1][m2]`, `r × rows.len() × t2`.
    pub w: &'a [T],
    /// Arity.
    pub r: usize,
    /// Taps per row.
    pub t2: usize,
    /// `t_hi + j_min`: point `q − base` of a row starts `q`'s window.
    pub base: i64,
    /// Fine index of the first output.
    pub i0: i64,
}

/// Outputs with fine indices `i0 .. i0 + out.len()/D`, one at a time (the
/// partial phase blocks at either end).
#[inline(always)]
fn poly_scalar<T: Float, const D: usize>(a: &Poly<'_, T>, i0: i64, out: &mut [T]) {
    let (r, t2, t1) = (a.r as i64, a.t2, a.rows.len());
    for (k, oc) in out.chunks_exact_mut(D).enumerate() {
        let i = i0 + k as i64;
        let q = i.div_euclid(r);
        let p = (i - q * r) as usize;
        let s = (q - a.base) as usize * D;
        let mut acc = [T::ZERO; D];
        let wp = &a.w[p * t1 * t2..(p + 1) * t1 * t2];
        for (row, wr) in a.rows.iter().zip(wp.chunks_exact(t2)) {
            for (&wm, xm) in wr.iter().zip(row[s..s + t2 * D].chunks_exact(D)) {
                for c in 0..D {
                    acc[c] = acc[c] + wm * xm[c];
                }
            }
        }
        oc.copy_from_slice(&acc);
    }
}

/// The polyphase filter for many phases (`R·D` beyond two blocks): blocks
/// of `q` would scatter each phase over a wide span, so this walks the
/// outputs in order instead, all phases of one `q` sharing its window.
#[inline(always)]
fn poly_wide<T: Float, const D: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    let n = out.len() / D;
    let (r, t2, t1) = (a.r, a.t2, a.rows.len());
    let ri = r as i64;
    let (mut o, mut i) = (0, a.i0);
    while o < n {
        let q = i.div_euclid(ri);
        let p0 = (i - q * ri) as usize;
        let cnt = (r - p0).min(n - o);
        let s = (q - a.base) as usize * D;
        let ob = &mut out[o * D..(o + cnt) * D];
        let wt = &a.w[p0 * t1 * t2..(p0 + cnt) * t1 * t2];
        for (oc, wp) in ob.chunks_exact_mut(D).zip(wt.chunks_exact(t1 * t2)) {
            let mut acc = [T::ZERO; D];
            for (row, wr) in a.rows.iter().zip(wp.chunks_exact(t2)) {
                for (&wm, xm) in wr.iter().zip(row[s..s + t2 * D].chunks_exact(D)) {
                    for c in 0..D {
                        acc[c] = acc[c] + wm * xm[c];
                    }
                }
            }
            oc.copy_from_slice(&acc);
        }
        o += cnt;
        i += cnt as i64;
    }
}

/// The polyphase filter for scalars (D = 1) with exactly `R` phases,
/// vectorised across the phases: the `R` outputs of one `q` are contiguous,
/// `Σ_m x[q − base + m] · wt[m]` with `wt` the transposed table
/// (`taps × R`), one broadcast multiply-add of an `R`-vector per tap.
#[inline(always)]
pub(crate) fn poly_d1_body<T: Float, const R: usize>(a: &Poly<'_, T>, wt: &[T], out: &mut [T]) {
    let t2 = a.t2;
    let ri = R as i64;
    let (i1, rest) = phase_head::<T, R>(a, out);
    let nq = rest.len() / R;
    let (body, tail) = rest.split_at_mut(nq * R);
    let q0 = i1.div_euclid(ri);
    let x = a.rows[0];
    let s0 = (q0 - a.base) as usize;
    let wt: Vec<&[T; R]> = wt
        .chunks_exact(R)
        .map(|c| c.try_into().expect("row"))
        .collect();
    for (k, ob) in body.chunks_exact_mut(R).enumerate() {
        let xs = &x[s0 + k..s0 + k + t2];
        let mut acc = [T::ZERO; R];
        for (&xm, w) in xs.iter().zip(&wt) {
            for p in 0..R {
                acc[p] = acc[p] + w[p] * xm;
            }
        }
        ob.copy_from_slice(&acc);
    }
    poly_scalar::<T, 1>(a, i1 + (nq * R) as i64, tail);
}

/// The outputs of `out` before its first phase-0 index, by the scalar loop
/// (the vector bodies start there); returns that index and the rest.
#[inline(always)]
fn phase_head<'o, T: Float, const R: usize>(
    a: &Poly<'_, T>,
    out: &'o mut [T],
) -> (i64, &'o mut [T]) {
    let ri = R as i64;
    let head = (((ri - a.i0.rem_euclid(ri)) % ri) as usize).min(out.len());
    let (h, rest) = out.split_at_mut(head);
    poly_scalar::<T, 1>(a, a.i0, h);
    (a.i0 + head as i64, rest)
}

/// The polyphase filter (see the module docs).
#[inline(always)]
pub(crate) fn poly_body<T: Float, const D: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    if a.r * D > 2 * BLOCK {
        return poly_wide::<T, D>(a, out);
    }
    let n = out.len() / D;
    let (r, t2, t1) = (a.r, a.t2, a.rows.len());
    let ri = r as i64;
    let head = ((ri - a.i0.rem_euclid(ri)) % ri) as usize;
    let head = head.min(n);
    let (h, rest) = out.split_at_mut(head * D);
    poly_scalar::<T, D>(a, a.i0, h);
    let i1 = a.i0 + head as i64;
    let nq = (n - head) / r;
    let (body, tail) = rest.split_at_mut(nq * r * D);
    let q0 = i1.div_euclid(ri);
    let qb = (BLOCK / D).max(1);
    for (bi, ob) in body.chunks_mut(qb * r * D).enumerate() {
        let cnt = ob.len() / (r * D);
        let len = cnt * D;
        let xoff = (q0 + (bi * qb) as i64 - a.base) as usize * D;
        for p in 0..r {
            let mut acc = [T::ZERO; BLOCK];
            let acc = &mut acc[..len];
            let wp = &a.w[p * t1 * t2..(p + 1) * t1 * t2];
            for (row, wr) in a.rows.iter().zip(wp.chunks_exact(t2)) {
                for (m, &wm) in wr.iter().enumerate() {
                    if wm == T::ZERO {
                        continue;
                    }
                    let x = &row[xoff + m * D..xoff + m * D + len];
                    for (y, &xv) in acc.iter_mut().zip(x) {
                        *y = *y + wm * xv;
                    }
                }
            }
            for (qq, src) in acc.chunks_exact(D).enumerate() {
                let o = (qq * r + p) * D;
                ob[o..o + D].copy_from_slice(src);
            }
        }
    }
    poly_scalar::<T, D>(a, i1 + (nq * r) as i64, tail);
}

/// `q`s per block of [`poly_q_body`]: two f32 vectors (four f64) per phase.
const QB: usize = 16;

/// The polyphase filter for scalars (D = 1, one row) with few phases
/// (`R` = 2, 3), vectorised across `q`: each phase of a block of [`QB`]
/// consecutive `q`s is `Σ_m w[p][m] · x[q − base + m ..][..QB]`, fixed-length
/// contiguous loads into register accumulators, then the `R` phase vectors
/// are interleaved into the `R·QB` outputs. [`poly_body`]'s blocks have a
/// run-time length and scatter one value per store; for a binary grid's
/// column pass (W6 level by level) that loop cost 27 instructions per output.
#[inline(always)]
pub(crate) fn poly_q_body<T: Float, const R: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    let t2 = a.t2;
    let ri = R as i64;
    let (i1, rest) = phase_head::<T, R>(a, out);
    let nb = rest.len() / (R * QB);
    let (body, tail) = rest.split_at_mut(nb * R * QB);
    let x = a.rows[0];
    let s0 = (i1.div_euclid(ri) - a.base) as usize;
    let w: &[T] = &a.w[..R * t2];
    for (b, ob) in body.chunks_exact_mut(R * QB).enumerate() {
        let s = s0 + b * QB;
        let mut acc = [[T::ZERO; QB]; R];
        for m in 0..t2 {
            let xs: &[T; QB] = x[s + m..s + m + QB].try_into().expect("block");
            for (p, acc) in acc.iter_mut().enumerate() {
                let wm = w[p * t2 + m];
                for l in 0..QB {
                    acc[l] = acc[l] + wm * xs[l];
                }
            }
        }
        for (l, o) in ob.chunks_exact_mut(R).enumerate() {
            for p in 0..R {
                o[p] = acc[p][l];
            }
        }
    }
    poly_scalar::<T, 1>(a, i1 + (nb * R * QB) as i64, tail);
}

/// The input rows of [`rows_body`]: row `m` is `base[offs[m] + at ..]`.
///
/// Why offsets into one slice rather than a list of row slices: the banded
/// pass calls the kernel once per tile and phase, and a list of borrowed
/// tiles had to be built (allocated, filled, freed) for every call — 6 % of
/// W6's instructions (callgrind); the offsets of a window are computed once
/// per window into a reused buffer, and only `at` moves from tile to tile.
#[derive(Clone, Copy)]
pub(crate) struct Rows<'a, T> {
    /// The values every row lies in (the banded pass's ring).
    pub base: &'a [T],
    /// Where each row starts in `base`.
    pub offs: &'a [usize],
    /// The column of `out[0]` within every row.
    pub at: usize,
}

/// `out[x] = Σ_m w[m]·row_m[x]` for the rows of `rows` (each at least
/// `out.len()` long past `at`); `FMA` rounds each multiply-add once (only
/// for callers compiled with FMA enabled, where it is one instruction
/// instead of two).
#[inline(always)]
pub(crate) fn rows_body<T: Float, const FMA: bool>(out: &mut [T], rows: &Rows<'_, T>, w: &[T]) {
    match rows.offs.len().min(w.len()) {
        1 => rows_k::<T, FMA, 1>(out, rows, w),
        2 => rows_k::<T, FMA, 2>(out, rows, w),
        3 => rows_k::<T, FMA, 3>(out, rows, w),
        4 => rows_k::<T, FMA, 4>(out, rows, w),
        5 => rows_k::<T, FMA, 5>(out, rows, w),
        6 => rows_k::<T, FMA, 6>(out, rows, w),
        7 => rows_k::<T, FMA, 7>(out, rows, w),
        8 => rows_k::<T, FMA, 8>(out, rows, w),
        _ => rows_k::<T, FMA, 0>(out, rows, w),
    }
}

/// [`rows_body`] for `K` rows (0: any number): with the count fixed the
/// weights stay in registers across blocks and the row loop unrolls, where
/// a run-time count reloaded every weight and row offset per block.
#[inline(always)]
fn rows_k<T: Float, const FMA: bool, const K: usize>(out: &mut [T], rows: &Rows<'_, T>, w: &[T]) {
    let k = if K == 0 {
        rows.offs.len().min(w.len())
    } else {
        K
    };
    // Fixed counts copy their offsets and weights into locals, which the
    // stores cannot alias, so both stay in registers across blocks.
    let (mut offs_k, mut w_k) = ([0usize; 8], [T::ZERO; 8]);
    let (offs, w): (&[usize], &[T]) = if K > 0 && K <= 8 {
        offs_k[..K].copy_from_slice(&rows.offs[..K]);
        w_k[..K].copy_from_slice(&w[..K]);
        (&offs_k[..K], &w_k[..K])
    } else {
        (&rows.offs[..k], &w[..k])
    };
    let madd = |acc: T, wm: T, x: T| {
        if FMA {
            wm.mul_add(x, acc)
        } else {
            acc + wm * x
        }
    };
    let base = rows.base;
    let n = out.len();
    assert!(
        offs.iter().all(|&o| o + rows.at + n <= base.len()),
        "every row holds the outputs' columns"
    );
    let full = n / BLOCK * BLOCK;
    let one = |x: usize| {
        let mut a = T::ZERO;
        for (&o, &wm) in offs.iter().zip(w) {
            a = madd(a, wm, base[o + rows.at + x]);
        }
        a
    };
    let (body, rest) = out.split_at_mut(full);
    for (bi, ob) in body.chunks_exact_mut(BLOCK).enumerate() {
        let x0 = rows.at + bi * BLOCK;
        let mut acc = [T::ZERO; BLOCK];
        for (&o, &wm) in offs.iter().zip(w) {
            // SAFETY: o + x0 + BLOCK ≤ o + at + n ≤ base.len() (asserted
            // above): the block lies in `base`.
            let s = unsafe { &*(base.as_ptr().add(o + x0) as *const [T; BLOCK]) };
            for b in 0..BLOCK {
                acc[b] = madd(acc[b], wm, s[b]);
            }
        }
        ob.copy_from_slice(&acc);
    }
    // Then vectors of 8 (32 bytes of f32), then single values.
    let small = rest.len() / 8 * 8;
    let (body, tail) = rest.split_at_mut(small);
    for (bi, ob) in body.chunks_exact_mut(8).enumerate() {
        let x0 = rows.at + full + bi * 8;
        let mut acc = [T::ZERO; 8];
        for (&o, &wm) in offs.iter().zip(w) {
            // SAFETY: as for the blocks above.
            let s = unsafe { &*(base.as_ptr().add(o + x0) as *const [T; 8]) };
            for b in 0..8 {
                acc[b] = madd(acc[b], wm, s[b]);
            }
        }
        ob.copy_from_slice(&acc);
    }
    for (k, o) in tail.iter_mut().enumerate() {
        *o = one(full + small + k);
    }
}

/// The first `n` values of `v`, growing it (zero-filled) only when it is
/// shorter. Why not `resize`: the ping-pong buffers alternate between levels
/// of different sizes, and shrinking then growing one zero-filled the whole
/// last level on every run (W6 level by level: 16 % of the instructions).
pub(crate) fn prefix<T: Float>(v: &mut Vec<T>, n: usize) -> &mut [T] {
    if v.len() < n {
        v.resize(n, T::ZERO);
    }
    &mut v[..n]
}
