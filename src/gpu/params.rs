//! The uniform parameter blocks of the kernels, byte for byte as WGSL sees them.
//!
//! Every field is a 4-byte scalar, so the `#[repr(C)]` layout equals WGSL's
//! uniform layout without padding rules to get wrong; the size assertions catch
//! a field added on one side only.

use bytemuck::{Pod, Zeroable};

/// Parameters of one dispatch of `shaders/stencil1d.wgsl`; twin of its `struct Params`.
///
/// The dispatch refines `n_batch` lines: point `j` of line `b` starts at value
/// `b·in_batch + j·in_point` of the input, output `o` at
/// `b·out_batch + o·out_point` of the output (components contiguous). A
/// curve is one line with point stride D; separable grid passes run on the
/// rows or the columns of a grid. It runs `n_run` cells of every line: run
/// index `k` is cell `cell_base + k`, plus `jump` once `k ≥ split`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct Stencil1Params {
    /// Input points per line, before ghost extension.
    pub n_in: u32,
    /// Lines refined by the pass.
    pub n_batch: u32,
    /// Output points per line.
    pub n_out: u32,
    /// Cells per line this dispatch runs.
    pub n_run: u32,
    /// Extended fine index of output 0.
    pub first: i32,
    /// Coarse index of cell 0, `floor(first / r)`.
    pub q0: i32,
    /// Ghost points before input 0 (extrapolate).
    pub ghost_lo: i32,
    /// How indices outside the input land: [`crate::boundary::Extension::code`].
    pub mode: u32,
    /// Smallest tap offset `t` of any phase.
    pub t_min: i32,
    /// Cell of run index 0.
    pub cell_base: u32,
    /// Run indices from here on skip `jump` cells.
    pub split: u32,
    /// Cells skipped at `split` (the interior, for a border dispatch).
    pub jump: u32,
    /// 1 when neighbouring invocations take neighbouring lines (strided
    /// lines, so that neighbours touch neighbouring memory).
    pub lines_fast: u32,
    /// Values between consecutive input points of a line.
    pub in_point: u32,
    /// Values between the first input points of consecutive lines.
    pub in_batch: u32,
    /// Values between consecutive output points of a line.
    pub out_point: u32,
    /// Values between the first output points of consecutive lines.
    pub out_batch: u32,
    /// First fast index (x: cells, or lines when `lines_fast`) of this dispatch.
    pub fast_base: u32,
    /// First slow index (y) of this dispatch.
    pub slow_base: u32,
    /// Values between the copies of the lines that the terms of a
    /// low-rank pass (`TERMS` > 1) keep on the intermediate's side: with
    /// `SUM`, term `s` reads its lines from `s·term_stride` on (and all add
    /// into one output); without, every term reads the same lines and term
    /// `s` writes its own copy from `s·term_stride` on. 0 for one term.
    pub term_stride: u32,
}

const _: () = assert!(std::mem::size_of::<Stencil1Params>() == 80);

/// Parameters of one dispatch of `shaders/stencil2d.wgsl`; twin of its `struct Params`.
/// Suffix `_r` is axis 0 (rows, `z1`), `_c` axis 1 (columns, `z2`). The
/// dispatch runs `run_r × run_c` cells; run index `k` on an axis is cell
/// `base + k`, plus `jump` once `k ≥ split`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct Stencil2Params {
    /// Input rows, before ghost extension.
    pub rows_in: u32,
    /// Input columns, before ghost extension.
    pub cols_in: u32,
    /// Output rows.
    pub rows_out: u32,
    /// Output columns.
    pub cols_out: u32,
    /// Extended fine row index of output row 0.
    pub first_r: i32,
    /// Extended fine column index of output column 0.
    pub first_c: i32,
    /// Coarse row of cell row 0.
    pub q0_r: i32,
    /// Coarse column of cell column 0.
    pub q0_c: i32,
    /// Ghost rows before input row 0.
    pub ghost_lo_r: i32,
    /// Ghost columns before input column 0.
    pub ghost_lo_c: i32,
    /// How rows outside the input land: [`crate::boundary::Extension::code`].
    pub mode_r: u32,
    /// How columns outside the input land: [`crate::boundary::Extension::code`].
    pub mode_c: u32,
    /// Smallest tap offset along axis 0.
    pub t_min_r: i32,
    /// Smallest tap offset along axis 1.
    pub t_min_c: i32,
    /// Cell rows this dispatch runs.
    pub run_r: u32,
    /// Cell columns this dispatch runs.
    pub run_c: u32,
    /// Cell row of run row 0.
    pub base_r: u32,
    /// Cell column of run column 0.
    pub base_c: u32,
    /// Run rows from here on skip `jump_r` cell rows.
    pub split_r: u32,
    /// Run columns from here on skip `jump_c` cell columns.
    pub split_c: u32,
    /// Cell rows skipped at `split_r`.
    pub jump_r: u32,
    /// Cell columns skipped at `split_c`.
    pub jump_c: u32,
    /// First run column (x) of this dispatch.
    pub base_x: u32,
    /// First run row (y) of this dispatch.
    pub base_y: u32,
}

const _: () = assert!(std::mem::size_of::<Stencil2Params>() == 96);
