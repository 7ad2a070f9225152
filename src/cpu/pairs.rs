//! The two-phase scalar polyphase kernel (D = 1, arity 2) in explicit AVX2 +
//! FMA: a binary grid's column pass, the inner loop of W6.
//!
//! Vectors run across `q`: for a vector of consecutive `q`s, phase `p` is
//! `Σ_m w[p][m] · x[q − base + m ..]`, one unaligned load of the input per
//! tap shared by both phases' fused multiply-adds; the two phase vectors are
//! then interleaved (unpack, then swap 128-bit halves) into the outputs
//! `2q, 2q + 1`. Per 16 f32 outputs that is `taps` loads, `2·taps` FMAs,
//! four shuffles and two stores. The portable [`super::poly::poly_q_body`],
//! which the compiler vectorises along the interleaved outputs instead
//! (a load, a permute, a multiply and an add per 8 outputs and tap), is the
//! fallback; W6's column passes took 1.6× as long on it (perf samples,
//! one thread).
//!
//! Rounding: one rounding per multiply-add (FMA), as in [`super::simd::lanes`].

use super::poly::Poly;
use crate::float::Float;

/// Most taps the kernel keeps as broadcast registers (longer windows use
/// the portable kernel).
pub(crate) const PAIR_TAPS: usize = 16;

/// The outputs `i0 .. i0 + out.len()` of a two-phase pass over one padded
/// row (`a.rows[0]`), on the AVX2 + FMA kernel when the CPU has both.
pub(crate) fn pairs<T: Float>(a: &Poly<'_, T>, out: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if super::simd::has_lanes() && a.r == 2 && a.t2 <= PAIR_TAPS && a.rows.len() == 1 {
        use super::simd::{same, same_mut};
        // Outputs before the first whole q (phase 1 of the q before).
        let head = (a.i0.rem_euclid(2) as usize).min(out.len());
        let (h, rest) = out.split_at_mut(head);
        // The head and the tail round as the vector body does (one rounding
        // per multiply-add), so an output's value does not depend on where
        // it falls in the run (a block of the output computes what the
        // whole run computes there).
        scalar(a, a.i0, h);
        let i1 = a.i0 + head as i64;
        let nq = rest.len() / 2;
        let (body, tail) = rest.split_at_mut(2 * nq);
        let s0 = (i1.div_euclid(2) - a.base) as usize;
        let x = a.rows[0];
        assert!(s0 + nq + a.t2 <= x.len() + 1, "the window stays in the row");
        if let (Some(x), Some(w)) = (same::<T, f32>(x), same::<T, f32>(a.w)) {
            let o = same_mut::<T, f32>(body).expect("same type");
            // SAFETY: the CPU has AVX2 and FMA (checked); the loads stay in
            // `x` (asserted above) and the stores in `o`.
            unsafe { avx::pairs_f32(x, w, a.t2, s0, o) };
        } else if let (Some(x), Some(w)) = (same::<T, f64>(x), same::<T, f64>(a.w)) {
            let o = same_mut::<T, f64>(body).expect("same type");
            // SAFETY: as above.
            unsafe { avx::pairs_f64(x, w, a.t2, s0, o) };
        } else {
            return super::simd::poly_q::<T, 2>(a, out);
        }
        scalar(a, i1 + 2 * nq as i64, tail);
        return;
    }
    super::simd::poly_q::<T, 2>(a, out)
}

/// Outputs from fine index `i0` on, one at a time, with one rounding per
/// multiply-add, as the AVX2 + FMA body.
fn scalar<T: Float>(a: &Poly<'_, T>, i0: i64, out: &mut [T]) {
    let t = a.t2;
    for (k, o) in out.iter_mut().enumerate() {
        let i = i0 + k as i64;
        let q = i.div_euclid(2);
        let p = (i - 2 * q) as usize;
        let s = (q - a.base) as usize;
        let mut acc = T::ZERO;
        for m in 0..t {
            acc = a.w[p * t + m].mul_add(a.rows[0][s + m], acc);
        }
        *o = acc;
    }
}

#[cfg(target_arch = "x86_64")]
mod avx {
    //! One copy per float type: `o[2l + p] = Σ_m w[p·t + m] · x[s0 + l + m]`.
    use super::PAIR_TAPS;
    use std::arch::x86_64::*;

    macro_rules! pairs_kernel {
        ($name:ident, $fixed:ident, $rest:ident, $t:ty, $l:expr, $zero:ident, $set1:ident,
         $load:ident, $fma:ident, $store:ident, $lo:ident, $hi:ident, $swap:ident) => {
            /// # Safety
            /// The CPU must have AVX2 and FMA.
            #[target_feature(enable = "avx2,fma")]
            pub(crate) unsafe fn $name(x: &[$t], w: &[$t], t: usize, s0: usize, o: &mut [$t]) {
                assert!(t <= PAIR_TAPS && w.len() >= 2 * t);
                let nq = o.len() / 2;
                assert!(nq == 0 || s0 + nq + t - 1 <= x.len());
                // SAFETY (every arm): as this function's, with `T = t`.
                let l = unsafe {
                    match t {
                        1 => $fixed::<1>(x, w, t, s0, o),
                        2 => $fixed::<2>(x, w, t, s0, o),
                        3 => $fixed::<3>(x, w, t, s0, o),
                        4 => $fixed::<4>(x, w, t, s0, o),
                        5 => $fixed::<5>(x, w, t, s0, o),
                        6 => $fixed::<6>(x, w, t, s0, o),
                        7 => $fixed::<7>(x, w, t, s0, o),
                        8 => $fixed::<8>(x, w, t, s0, o),
                        _ => $fixed::<PAIR_TAPS>(x, w, t, s0, o),
                    }
                };
                $rest(x, w, t, s0, l, nq, o);
            }

            /// The whole vectors of `q`s for `t = T` taps (or, for `T =`
            /// [`PAIR_TAPS`], any `t` up to it, the count read at run time);
            /// returns the first `q` left. With the count fixed the
            /// `2·T` broadcast taps stay in registers (up to 6 taps) and the
            /// tap loop unrolls: with a run-time count each multiply-add
            /// also loaded its tap from the stack, three loads per two FMAs.
            ///
            /// # Safety
            /// The CPU must have AVX2 and FMA; `x` holds the window (asserted
            /// by the caller).
            #[target_feature(enable = "avx2,fma")]
            unsafe fn $fixed<const T: usize>(
                x: &[$t],
                w: &[$t],
                t: usize,
                s0: usize,
                o: &mut [$t],
            ) -> usize {
                const L: usize = $l;
                debug_assert!(t == T || T == PAIR_TAPS);
                let t = if T == PAIR_TAPS { t } else { T };
                let nq = o.len() / 2;
                let mut w0 = [$zero(); T];
                let mut w1 = [$zero(); T];
                for m in 0..t {
                    w0[m] = $set1(w[m]);
                    w1[m] = $set1(w[t + m]);
                }
                let (xp, op) = (x.as_ptr(), o.as_mut_ptr());
                let mut l = 0;
                while l + L <= nq {
                    let (mut a0, mut a1) = ($zero(), $zero());
                    for m in 0..t {
                        // SAFETY: s0 + l + m + L ≤ s0 + nq + t − 1 ≤ x.len()
                        // (asserted by the caller).
                        let v = unsafe { $load(xp.add(s0 + l + m)) };
                        a0 = $fma(w0[m], v, a0);
                        a1 = $fma(w1[m], v, a1);
                    }
                    let (lo, hi) = ($lo(a0, a1), $hi(a0, a1));
                    // SAFETY: 2l + 2L ≤ 2nq ≤ o.len().
                    unsafe {
                        $store(op.add(2 * l), $swap(lo, hi, 0x20));
                        $store(op.add(2 * l + L), $swap(lo, hi, 0x31));
                    }
                    l += L;
                }
                l
            }

            /// The last `q`s (fewer than a vector), with the same rounding.
            #[target_feature(enable = "avx2,fma")]
            fn $rest(x: &[$t], w: &[$t], t: usize, s0: usize, l0: usize, nq: usize, o: &mut [$t]) {
                for l in l0..nq {
                    for p in 0..2 {
                        let mut acc: $t = 0.0;
                        for m in 0..t {
                            acc = w[p * t + m].mul_add(x[s0 + l + m], acc);
                        }
                        o[2 * l + p] = acc;
                    }
                }
            }
        };
    }

    pairs_kernel!(
        pairs_f32,
        fixed_f32,
        rest_f32,
        f32,
        8,
        _mm256_setzero_ps,
        _mm256_set1_ps,
        _mm256_loadu_ps,
        _mm256_fmadd_ps,
        _mm256_storeu_ps,
        _mm256_unpacklo_ps,
        _mm256_unpackhi_ps,
        _mm256_permute2f128_ps
    );
    pairs_kernel!(
        pairs_f64,
        fixed_f64,
        rest_f64,
        f64,
        4,
        _mm256_setzero_pd,
        _mm256_set1_pd,
        _mm256_loadu_pd,
        _mm256_fmadd_pd,
        _mm256_storeu_pd,
        _mm256_unpacklo_pd,
        _mm256_unpackhi_pd,
        _mm256_permute2f128_pd
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The dispatched kernel (AVX2 + FMA here when the CPU has it) against
    /// the f64 sum, at odd and even first outputs, lengths around the
    /// vector widths and every tap count up to [`PAIR_TAPS`] and one more.
    fn agree<T: Float>(eps: f64) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(2);
        for t in 1..=PAIR_TAPS + 1 {
            for n in [0, 1, 2, 7, 15, 16, 17, 31, 33, 64] {
                let w: Vec<f64> = (0..2 * t).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let base = 2i64;
                let i0: i64 = rng.gen_range(4..9);
                let npts = ((i0 + n as i64) / 2 - base) as usize + t + 1;
                let x: Vec<f64> = (0..npts).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let wt: Vec<T> = w.iter().map(|&v| T::from_f64(v)).collect();
                let xt: Vec<T> = x.iter().map(|&v| T::from_f64(v)).collect();
                let rows = [xt.as_slice()];
                let a = Poly {
                    rows: &rows,
                    w: &wt,
                    r: 2,
                    t2: t,
                    base,
                    i0,
                };
                let mut out = vec![T::from_f64(f64::NAN); n];
                pairs(&a, &mut out);
                for (k, o) in out.iter().enumerate() {
                    let i = i0 + k as i64;
                    let (q, p) = (i.div_euclid(2), i.rem_euclid(2) as usize);
                    let s = (q - base) as usize;
                    let want: f64 = (0..t).map(|m| w[p * t + m] * x[s + m]).sum();
                    let got = o.to_f64();
                    assert!(
                        (got - want).abs() <= eps * t as f64,
                        "{} t={t} n={n} i0={i0} k={k}: {got} vs {want}",
                        T::NAME
                    );
                }
            }
        }
    }

    #[test]
    fn pairs_match_the_direct_sum_f32() {
        agree::<f32>(1e-6);
    }

    #[test]
    fn pairs_match_the_direct_sum_f64() {
        agree::<f64>(1e-15);
    }
}
