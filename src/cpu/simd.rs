//! Instruction-set dispatch of the hot loops.
//!
//! The loop bodies ([`super::poly`]) are plain Rust written so the compiler
//! vectorises them; each is compiled twice, for the baseline target and with
//! AVX2 enabled (the default x86-64 target only has SSE2), and the AVX2 copy
//! is used when the CPU has it; these use no fused multiply-add, so both
//! copies round alike, except [`rows`], whose third copy (AVX2 + FMA, used
//! when the CPU has both) rounds each multiply-add once: it is the grids'
//! output pass, where a multiply and an add per tap were half its
//! instructions. The 1D passes instead run [`lanes`], written with
//! explicit AVX2 + FMA intrinsics (used when the CPU has both) over a plain
//! scalar copy; its FMA rounds each multiply-add once where the plain copy
//! rounds twice (see [`lanes`] for the bound).

use super::poly::{poly_body, poly_d1_body, poly_q_body, rows_body, Poly, Rows};
use crate::float::Float;

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| std::is_x86_feature_detected!("avx2"))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn poly_avx2<T: Float, const D: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    poly_body::<T, D>(a, out)
}

/// [`poly_body`], on the best instruction set available.
pub(crate) fn poly<T: Float, const D: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { poly_avx2::<T, D>(a, out) };
    }
    poly_body::<T, D>(a, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn poly_d1_avx2<T: Float, const R: usize>(a: &Poly<'_, T>, wt: &[T], out: &mut [T]) {
    poly_d1_body::<T, R>(a, wt, out)
}

/// [`poly_d1_body`] for `R` phases, on the best instruction set available.
pub(crate) fn poly_d1<T: Float, const R: usize>(a: &Poly<'_, T>, wt: &[T], out: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { poly_d1_avx2::<T, R>(a, wt, out) };
    }
    poly_d1_body::<T, R>(a, wt, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn poly_q_avx2<T: Float, const R: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    poly_q_body::<T, R>(a, out)
}

/// [`poly_q_body`] for `R` phases, on the best instruction set available.
pub(crate) fn poly_q<T: Float, const R: usize>(a: &Poly<'_, T>, out: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { poly_q_avx2::<T, R>(a, out) };
    }
    poly_q_body::<T, R>(a, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rows_avx2<T: Float>(out: &mut [T], rows: &Rows<'_, T>, w: &[T]) {
    rows_body::<T, false>(out, rows, w)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn rows_fma<T: Float>(out: &mut [T], rows: &Rows<'_, T>, w: &[T]) {
    rows_body::<T, true>(out, rows, w)
}

/// [`rows_body`], on the best instruction set available: with FMA where the
/// CPU has AVX2 and FMA (each multiply-add rounded once, as in [`lanes`]),
/// else AVX2, else the baseline.
pub(crate) fn rows<T: Float>(out: &mut [T], rows: &Rows<'_, T>, w: &[T]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2, and FMA where `has_lanes` (checked
        // at run time).
        return unsafe {
            if has_lanes() {
                rows_fma(out, rows, w)
            } else {
                rows_avx2(out, rows, w)
            }
        };
    }
    rows_body::<T, false>(out, rows, w)
}

/// Most taps [`lanes`] keeps in registers (longer windows use [`poly`]).
pub(crate) const LANE_TAPS: usize = 16;

/// Whether the CPU runs [`lanes`]' explicit AVX2 + FMA kernel.
pub(crate) fn has_lanes() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        use std::sync::OnceLock;
        static HAS: OnceLock<bool> = OnceLock::new();
        *HAS.get_or_init(|| has_avx2() && std::is_x86_feature_detected!("fma"))
    }
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// The arguments of [`lanes`]: a 1D pass seen as contiguous output lanes.
///
/// The `R` outputs of one coarse index `q` are `R·D` contiguous values;
/// value `u = p·D + c` of them is `Σ_m e[m·R·D + u] · x[(q − base + m)·D + c]`,
/// with `e` the tap table expanded to one entry per lane
/// ([`lane_table`]). So a vector of lanes from `u` on multiplies one
/// contiguous row of `e` by the point window `q − base + m` *tiled* across
/// the lanes with component pattern `(u + l) mod D`; the `D` patterns of every
/// tap are built once per `q` and reused by all `R·D / L` vectors of it. No
/// lane is wasted and no value is loaded with a stride.
pub(crate) struct Lanes<'a, T> {
    /// The padded line.
    pub x: &'a [T],
    /// The expanded taps, `taps × R·D`.
    pub e: &'a [T],
    /// Arity.
    pub r: usize,
    /// Taps (at most [`LANE_TAPS`]).
    pub t: usize,
    /// Components (1 to 4).
    pub d: usize,
    /// `t_hi + j_min` (see [`Poly::base`]).
    pub base: i64,
    /// Fine index of the first output.
    pub i0: i64,
}

/// `e[m·R·D + p·D + c] = w[p·taps + m]`: the phase table expanded to lanes.
pub(crate) fn lane_table<T: Float>(w: &[T], r: usize, t: usize, d: usize) -> Vec<T> {
    let rd = r * d;
    (0..t * rd).map(|k| w[(k % rd) / d * t + k / rd]).collect()
}

/// Scalar outputs `u` in `ua..ub` of one `q` (window starting at point `s`);
/// `FUSED`: one rounding per multiply-add, as the AVX2 + FMA vectors (the
/// tail of a run then rounds as its body, so a value does not depend on
/// where it falls in the run), else a separate multiply and add.
#[inline(always)]
fn lanes_scalar<T: Float, const FUSED: bool>(
    a: &Lanes<'_, T>,
    s: usize,
    ua: usize,
    ub: usize,
    out: &mut [T],
) {
    let rd = a.r * a.d;
    for (o, u) in out.iter_mut().zip(ua..ub) {
        let c = u % a.d;
        let mut acc = T::ZERO;
        for m in 0..a.t {
            let (w, x) = (a.e[m * rd + u], a.x[(s + m) * a.d + c]);
            acc = if FUSED {
                w.mul_add(x, acc)
            } else {
                acc + w * x
            };
        }
        *o = acc;
    }
}

/// Calls `f(s, ua, ub, out)` for each `q` the outputs touch: window start
/// `s`, lane range `ua..ub` of that `q` and its slice of `out`.
#[inline(always)]
fn lanes_walk<T: Float>(
    a: &Lanes<'_, T>,
    out: &mut [T],
    mut f: impl FnMut(usize, usize, usize, &mut [T]),
) {
    let (rd, ri) = (a.r * a.d, a.r as i64);
    let q0 = a.i0.div_euclid(ri);
    let mut ua = (a.i0 - q0 * ri) as usize * a.d;
    let mut rest = out;
    let mut s = (q0 - a.base) as usize;
    while !rest.is_empty() {
        let ub = rd.min(ua + rest.len());
        let (o, r) = rest.split_at_mut(ub - ua);
        f(s, ua, ub, o);
        rest = r;
        ua = 0;
        s += 1;
    }
}

/// [`lanes`] without vector instructions (separate multiply and add).
fn lanes_plain<T: Float>(a: &Lanes<'_, T>, out: &mut [T]) {
    lanes_walk(a, out, |s, ua, ub, o| {
        lanes_scalar::<T, false>(a, s, ua, ub, o)
    });
}

#[cfg(target_arch = "x86_64")]
mod avx {
    //! The explicit AVX2 + FMA copies of [`super::lanes`], one per float type.
    use super::{lanes_scalar, lanes_walk, Lanes, LANE_TAPS};
    use std::arch::x86_64::*;

    macro_rules! lanes_kernel {
        ($name:ident, $t:ty, $v:ty, $l:expr, $zero:ident, $load:ident, $fma:ident, $store:ident) => {
            /// One `q` at a time: the tiled windows of every tap and pattern
            /// are built first (`D·taps` vectors, through a small stack
            /// buffer), then each group of four output vectors takes `taps`
            /// fused multiply-adds with four independent accumulators.
            #[target_feature(enable = "avx2,fma")]
            pub(crate) fn $name(a: &Lanes<'_, $t>, out: &mut [$t]) {
                const L: usize = $l;
                let (rd, d, t) = (a.r * a.d, a.d, a.t);
                assert!(t <= LANE_TAPS && (1..=4).contains(&d));
                assert!(a.e.len() >= t * rd);
                let mut tiled: [[$v; LANE_TAPS]; 4] = [[$zero(); LANE_TAPS]; 4];
                lanes_walk(a, out, |s, ua, ub, o| {
                    let x = &a.x[s * d..(s + t) * d];
                    for (k, tk) in tiled.iter_mut().enumerate().take(d) {
                        for (m, tm) in tk.iter_mut().enumerate().take(t) {
                            let mut buf = [0.0 as $t; L];
                            for (l, b) in buf.iter_mut().enumerate() {
                                *b = x[m * d + (k + l) % d];
                            }
                            // SAFETY: `buf` holds L values.
                            *tm = unsafe { $load(buf.as_ptr()) };
                        }
                    }
                    let nv = (ub - ua) / L;
                    let e = a.e.as_ptr();
                    let op = o.as_mut_ptr();
                    let vec_at = |u: usize| -> $v {
                        let tk = &tiled[u % d];
                        let mut acc = $zero();
                        for (m, &tv) in tk.iter().enumerate().take(t) {
                            // SAFETY: `m·rd + u + L ≤ t·rd` (u + L ≤ ub ≤ rd), asserted above.
                            acc = $fma(unsafe { $load(e.add(m * rd + u)) }, tv, acc);
                        }
                        acc
                    };
                    let mut j = 0;
                    while j + 4 <= nv {
                        let u = ua + j * L;
                        let (t0, t1, t2, t3) = (
                            &tiled[u % d],
                            &tiled[(u + L) % d],
                            &tiled[(u + 2 * L) % d],
                            &tiled[(u + 3 * L) % d],
                        );
                        let (mut a0, mut a1, mut a2, mut a3) = ($zero(), $zero(), $zero(), $zero());
                        for m in 0..t {
                            // SAFETY: as in `vec_at`, for u + 4L ≤ ub.
                            unsafe {
                                let p = e.add(m * rd + u);
                                a0 = $fma($load(p), t0[m], a0);
                                a1 = $fma($load(p.add(L)), t1[m], a1);
                                a2 = $fma($load(p.add(2 * L)), t2[m], a2);
                                a3 = $fma($load(p.add(3 * L)), t3[m], a3);
                            }
                        }
                        // SAFETY: `o` holds `ub − ua ≥ (j + 4)·L` values.
                        unsafe {
                            let q = op.add(j * L);
                            $store(q, a0);
                            $store(q.add(L), a1);
                            $store(q.add(2 * L), a2);
                            $store(q.add(3 * L), a3);
                        }
                        j += 4;
                    }
                    while j < nv {
                        let v = vec_at(ua + j * L);
                        // SAFETY: `o` holds at least `(j + 1)·L` values.
                        unsafe { $store(op.add(j * L), v) };
                        j += 1;
                    }
                    let done = nv * L;
                    lanes_scalar::<$t, true>(a, s, ua + done, ub, &mut o[done..]);
                });
            }
        };
    }

    lanes_kernel!(
        lanes_f32,
        f32,
        __m256,
        8,
        _mm256_setzero_ps,
        _mm256_loadu_ps,
        _mm256_fmadd_ps,
        _mm256_storeu_ps
    );
    lanes_kernel!(
        lanes_f64,
        f64,
        __m256d,
        4,
        _mm256_setzero_pd,
        _mm256_loadu_pd,
        _mm256_fmadd_pd,
        _mm256_storeu_pd
    );
}

/// Reinterprets `x` as `[U]` when `T` is `U`.
pub(crate) fn same<T: 'static, U: 'static>(x: &[T]) -> Option<&[U]> {
    (std::any::TypeId::of::<T>() == std::any::TypeId::of::<U>())
        // SAFETY: T and U are the same type.
        .then(|| unsafe { std::slice::from_raw_parts(x.as_ptr() as *const U, x.len()) })
}

/// [`same`] for a mutable slice.
pub(crate) fn same_mut<T: 'static, U: 'static>(x: &mut [T]) -> Option<&mut [U]> {
    (std::any::TypeId::of::<T>() == std::any::TypeId::of::<U>())
        // SAFETY: T and U are the same type.
        .then(|| unsafe { std::slice::from_raw_parts_mut(x.as_mut_ptr() as *mut U, x.len()) })
}

/// The 1D pass of [`Lanes`], on the explicit AVX2 + FMA kernel when the CPU
/// has both ([`has_lanes`]), else as plain scalar code.
///
/// Rounding: the AVX2 copy rounds each multiply-add once (FMA), the plain copy
/// twice, so the two differ by at most one rounding of each product, about
/// `taps · ε · Σ|w·x|` per value, far inside the backend's tolerance.
pub(crate) fn lanes<T: Float>(a: &Lanes<'_, T>, out: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if has_lanes() && a.t <= LANE_TAPS && (1..=4).contains(&a.d) {
        let (r, t, d, base, i0) = (a.r, a.t, a.d, a.base, a.i0);
        if let (Some(x), Some(e)) = (same::<T, f32>(a.x), same::<T, f32>(a.e)) {
            let o = same_mut::<T, f32>(out).expect("same type");
            let b = Lanes {
                x,
                e,
                r,
                t,
                d,
                base,
                i0,
            };
            // SAFETY: the CPU has AVX2 and FMA (checked at run time).
            return unsafe { avx::lanes_f32(&b, o) };
        }
        if let (Some(x), Some(e)) = (same::<T, f64>(a.x), same::<T, f64>(a.e)) {
            let o = same_mut::<T, f64>(out).expect("same type");
            let b = Lanes {
                x,
                e,
                r,
                t,
                d,
                base,
                i0,
            };
            // SAFETY: as above.
            return unsafe { avx::lanes_f64(&b, o) };
        }
    }
    lanes_plain(a, out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Output `i` straight from the phase table `w` (`r × t`), in f64.
    fn direct(w: &[f64], x: &[f64], r: usize, t: usize, d: usize, base: i64, i: i64) -> Vec<f64> {
        let q = i.div_euclid(r as i64);
        let p = (i - q * r as i64) as usize;
        let s = (q - base) as usize;
        (0..d)
            .map(|c| (0..t).map(|m| w[p * t + m] * x[(s + m) * d + c]).sum())
            .collect()
    }

    /// The dispatched kernel (AVX2 + FMA here when the CPU has it) and the
    /// plain copy both match the f64 sum at awkward arities, tap counts,
    /// component counts, start phases and lengths.
    fn agree<T: Float>(eps: f64) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(14);
        for &(r, t, d) in &[
            (2, 15, 2),
            (3, 6, 2),
            (1024, 6, 3),
            (7, 1, 4),
            (33, 16, 1),
            (5, 9, 3),
        ] {
            let w: Vec<f64> = (0..r * t).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let base = 3i64;
            let i0: i64 = rng.gen_range(3 * r as i64..5 * r as i64);
            let n = rng.gen_range(1..6 * r) + 5;
            let npts = ((i0 + n as i64) / r as i64 - base) as usize + t + 1;
            let x: Vec<f64> = (0..npts * d).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let wt: Vec<T> = w.iter().map(|&v| T::from_f64(v)).collect();
            let xt: Vec<T> = x.iter().map(|&v| T::from_f64(v)).collect();
            let e = lane_table(&wt, r, t, d);
            let a = Lanes {
                x: &xt,
                e: &e,
                r,
                t,
                d,
                base,
                i0,
            };
            let nan = T::from_f64(f64::NAN);
            let (mut fast, mut plain) = (vec![nan; n * d], vec![nan; n * d]);
            lanes(&a, &mut fast);
            lanes_plain(&a, &mut plain);
            for k in 0..n {
                let want = direct(&w, &x, r, t, d, base, i0 + k as i64);
                for c in 0..d {
                    let (f, p) = (fast[k * d + c].to_f64(), plain[k * d + c].to_f64());
                    let tol = eps * t as f64;
                    assert!(
                        (f - want[c]).abs() <= tol,
                        "{} fast r={r} t={t} d={d} k={k}: {f} vs {}",
                        T::NAME,
                        want[c]
                    );
                    assert!(
                        (p - want[c]).abs() <= tol,
                        "{} plain r={r} t={t} d={d} k={k}: {p} vs {}",
                        T::NAME,
                        want[c]
                    );
                }
            }
        }
    }

    #[test]
    fn lanes_match_the_direct_sum_f32() {
        agree::<f32>(1e-6);
    }

    #[test]
    fn lanes_match_the_direct_sum_f64() {
        agree::<f64>(1e-15);
    }

    /// [`rows`] (every row count up to 12: each fixed-count copy and the
    /// run-time one) against the f64 sum, for outputs at every offset of a
    /// 32-byte line and lengths around the block and vector sizes, into
    /// poisoned outputs.
    fn rows_agree<T: Float>(eps: f64) {
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        let width = 300;
        for k in 1..=12 {
            let base: Vec<f64> = (0..k * width + 7)
                .map(|_| rng.gen_range(-1.0..1.0))
                .collect();
            let bt: Vec<T> = base.iter().map(|&v| T::from_f64(v)).collect();
            let w: Vec<f64> = (0..k).map(|_| rng.gen_range(-1.0..1.0)).collect();
            let wt: Vec<T> = w.iter().map(|&v| T::from_f64(v)).collect();
            let offs: Vec<usize> = (0..k).map(|m| ((m * 5) % k) * width).collect();
            for n in [0, 1, 7, 8, 9, 63, 64, 65, 130, 200] {
                for shift in 0..8 {
                    let at = rng.gen_range(0..width - n);
                    let mut out = vec![T::from_f64(f64::NAN); n + shift];
                    let rows_at = super::Rows {
                        base: &bt,
                        offs: &offs,
                        at,
                    };
                    rows(&mut out[shift..], &rows_at, &wt);
                    for (x, o) in out[shift..].iter().enumerate() {
                        let want: f64 = (0..k).map(|m| w[m] * base[offs[m] + at + x]).sum();
                        assert!(
                            (o.to_f64() - want).abs() <= eps * k as f64,
                            "{} k={k} n={n} shift={shift} x={x}: {} vs {want}",
                            T::NAME,
                            o.to_f64()
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn rows_match_the_direct_sum_f32() {
        rows_agree::<f32>(1e-6);
    }

    #[test]
    fn rows_match_the_direct_sum_f64() {
        rows_agree::<f64>(1e-15);
    }
}
