//! Instruction-set dispatch of the hot loops.
//!
//! The loop bodies ([`super::poly`]) are plain Rust written so the compiler
//! vectorises them; each is compiled twice, for the baseline target and with
//! AVX2 enabled (the default x86-64 target only has SSE2), and the AVX2 copy
//! is used when the CPU has it. No fused multiply-add is used, so both copies
//! round alike. Outputs larger than the caches are written with
//! non-temporal stores ([`rows`] with `stream`): a plain store first reads
//! the line it overwrites, which halves the write bandwidth.

use super::float::Float;
use super::poly::{poly_body, poly_d1_body, rows_body, Plain, Poly};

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
mod stream {
    use super::super::poly::{rows_body, BlockStore};
    use super::Float;
    use std::arch::x86_64::{__m256i, _mm256_loadu_si256, _mm256_stream_si256, _mm_sfence};

    /// Non-temporal 32-byte stores. Only used inside [`rows_stream_avx2`].
    pub(super) struct Stream;

    impl<T: Float> BlockStore<T> for Stream {
        const ALIGN: usize = 32;
        #[inline(always)]
        fn store(dst: &mut [T], src: &[T]) {
            let n = std::mem::size_of_val(src) / 32;
            assert!(dst.len() == src.len() && dst.as_ptr() as usize % 32 == 0);
            assert!(std::mem::size_of_val(src) % 32 == 0);
            let d = dst.as_mut_ptr() as *mut __m256i;
            let s = src.as_ptr() as *const __m256i;
            for k in 0..n {
                // SAFETY: `dst` and `src` hold the same multiple of 32 bytes and
                // `dst` is 32-byte aligned (asserted); this is only inlined into
                // `rows_stream_avx2`, which runs on AVX2 CPUs.
                unsafe { _mm256_stream_si256(d.add(k), _mm256_loadu_si256(s.add(k))) };
            }
        }
    }

    #[target_feature(enable = "avx2")]
    pub(super) fn rows_stream_avx2<T: Float>(out: &mut [T], rows: &[&[T]], w: &[T]) {
        rows_body::<T, Stream>(out, rows, w);
    }

    /// Orders this thread's non-temporal stores before its later stores.
    pub(super) fn fence() {
        // SAFETY: SSE is part of the x86-64 baseline.
        unsafe { _mm_sfence() };
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rows_avx2<T: Float>(out: &mut [T], rows: &[&[T]], w: &[T]) {
    rows_body::<T, Plain>(out, rows, w)
}

/// Non-temporal stores are weakly ordered: a task that streamed calls this
/// before it ends, so the results are visible to whoever joins it.
pub(crate) fn stream_fence() {
    #[cfg(target_arch = "x86_64")]
    stream::fence();
}

/// [`rows_body`], on the best instruction set available; `stream` asks for
/// non-temporal stores (used when the CPU has AVX2; call [`stream_fence`]
/// after the last one of a task).
pub(crate) fn rows<T: Float>(out: &mut [T], rows: &[&[T]], w: &[T], stream: bool) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe {
            if stream {
                stream::rows_stream_avx2(out, rows, w)
            } else {
                rows_avx2(out, rows, w)
            }
        };
    }
    let _ = stream;
    rows_body::<T, Plain>(out, rows, w)
}
