//! The uniform parameter blocks of the kernels, byte for byte as WGSL sees them.
//!
//! Every field is a 4-byte scalar, so the `#[repr(C)]` layout equals WGSL's
//! uniform layout without padding rules to get wrong; the size assertions catch
//! a field added on one side only.

use bytemuck::{Pod, Zeroable};

/// Parameters of one pass of `shaders/stencil1d.wgsl`; twin of its `struct Params`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct Stencil1Params {
    /// Input points, before ghost extension.
    pub n_in: u32,
    /// Padding (the kernels take the component count as the `DIM` override).
    pub _pad0: u32,
    /// Output points.
    pub n_out: u32,
    /// Coarse cells, one per invocation.
    pub n_cells: u32,
    /// Extended fine index of output 0.
    pub first: i32,
    /// Coarse index of the first cell, `floor(first / r)`.
    pub q0: i32,
    /// Ghost points before input 0 (extrapolate).
    pub ghost_lo: i32,
    /// 1 when indices wrap modulo `n_in` (periodic).
    pub wrap: u32,
    /// Smallest tap offset `t` of any phase.
    pub t_min: i32,
    /// Taps per phase.
    pub n_t: u32,
    /// This level's first tap in the taps buffer (in f32 elements).
    pub tap_offset: u32,
    /// Padding to WGSL's 16-byte struct size.
    pub _pad: u32,
}

const _: () = assert!(std::mem::size_of::<Stencil1Params>() == 48);

/// Parameters of one pass of `shaders/stencil2d.wgsl`; twin of its `struct Params`.
/// Suffix `_r` is axis 0 (rows, `z1`), `_c` axis 1 (columns, `z2`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct Stencil2Params {
    /// Input rows, before ghost extension.
    pub rows_in: u32,
    /// Input columns, before ghost extension.
    pub cols_in: u32,
    /// Padding (the kernels take the component count as the `DIM` override).
    pub _pad0: u32,
    /// Coarse cells (`cell rows × cell_cols`), one per invocation.
    pub n_cells: u32,
    /// Output rows.
    pub rows_out: u32,
    /// Output columns.
    pub cols_out: u32,
    /// Cells along axis 1.
    pub cell_cols: u32,
    /// This level's first tap in the taps buffer (in f32 elements).
    pub tap_offset: u32,
    /// Extended fine row index of output row 0.
    pub first_r: i32,
    /// Extended fine column index of output column 0.
    pub first_c: i32,
    /// Coarse row of the first cell.
    pub q0_r: i32,
    /// Coarse column of the first cell.
    pub q0_c: i32,
    /// Ghost rows before input row 0.
    pub ghost_lo_r: i32,
    /// Ghost columns before input column 0.
    pub ghost_lo_c: i32,
    /// 1 when rows wrap (periodic).
    pub wrap_r: u32,
    /// 1 when columns wrap (periodic).
    pub wrap_c: u32,
    /// Smallest tap offset along axis 0.
    pub t_min_r: i32,
    /// Smallest tap offset along axis 1.
    pub t_min_c: i32,
    /// Tap offsets along axis 0.
    pub n_t_r: u32,
    /// Tap offsets along axis 1.
    pub n_t_c: u32,
}

const _: () = assert!(std::mem::size_of::<Stencil2Params>() == 80);
