//! Instruction-set dispatch of the hot loops.
//!
//! The kernel bodies are plain Rust written so the compiler vectorises them;
//! each is compiled twice, for the baseline target and with AVX2 enabled (the
//! default x86-64 target only has SSE2), and the AVX2 copy is used when the
//! CPU has it. No fused multiply-add is used, so both copies round alike.

use super::float::Float;
use super::grid::{general_body, rows_body};
use super::line::line_body;

#[cfg(target_arch = "x86_64")]
fn has_avx2() -> bool {
    use std::sync::OnceLock;
    static HAS: OnceLock<bool> = OnceLock::new();
    *HAS.get_or_init(|| std::is_x86_feature_detected!("avx2"))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn line_avx2<T: Float, const D: usize>(
    pad: &[T],
    w: &[T],
    r: usize,
    taps: usize,
    base: i64,
    i0: i64,
    out: &mut [T],
) {
    line_body::<T, D>(pad, w, r, taps, base, i0, out)
}

/// [`line_body`], on the best instruction set available.
pub(crate) fn line<T: Float, const D: usize>(
    pad: &[T],
    w: &[T],
    r: usize,
    taps: usize,
    base: i64,
    i0: i64,
    out: &mut [T],
) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { line_avx2::<T, D>(pad, w, r, taps, base, i0, out) };
    }
    line_body::<T, D>(pad, w, r, taps, base, i0, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn rows_avx2<T: Float>(out: &mut [T], rows: &[&[T]], w: &[T]) {
    rows_body(out, rows, w)
}

/// [`rows_body`], on the best instruction set available.
pub(crate) fn rows<T: Float>(out: &mut [T], rows: &[&[T]], w: &[T]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { rows_avx2(out, rows, w) };
    }
    rows_body(out, rows, w)
}

/// The arguments of one output row of a general 2D pass.
pub(crate) struct GeneralRow<'a, T> {
    /// Padded input from the row the window starts on.
    pub pad: &'a [T],
    /// Values per padded row.
    pub stride: usize,
    /// Taps of this row's phase: `[p2][m1][m2]`.
    pub w: &'a [T],
    /// Arity.
    pub r: usize,
    /// Window rows.
    pub t1: usize,
    /// Window columns.
    pub t2: usize,
    /// `t_hi + j_min` along the columns.
    pub base2: i64,
    /// Fine column index of the first output.
    pub i0: i64,
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn general_avx2<T: Float, const D: usize>(a: &GeneralRow<'_, T>, out: &mut [T]) {
    general_body::<T, D>(a, out)
}

/// [`general_body`], on the best instruction set available.
pub(crate) fn general<T: Float, const D: usize>(a: &GeneralRow<'_, T>, out: &mut [T]) {
    #[cfg(target_arch = "x86_64")]
    if has_avx2() {
        // SAFETY: the CPU supports AVX2 (checked at run time).
        return unsafe { general_avx2::<T, D>(a, out) };
    }
    general_body::<T, D>(a, out)
}
