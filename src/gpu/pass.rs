//! A GPU pass as data: the kernel it runs and its specialisation
//! ([`Kernel`], [`Spec`]), its dispatches ([`Run`], [`Dispatch`],
//! [`PassParams`]) and the slots it reads and writes ([`Slot`]). The passes
//! are built in `passes.rs` and gathered into a [`super::Schedule`] in
//! `schedule.rs`.

use super::caps::WORKGROUP_SIZE;
use super::params::{Stencil1Params, Stencil2Params};
use std::sync::OnceLock;

/// WGSL source of the 1D stencil kernel (`shaders/stencil1d.wgsl`).
pub const STENCIL1D_WGSL: &str = include_str!("../../shaders/stencil1d.wgsl");
/// WGSL source of the general 2D mask kernel (`shaders/stencil2d.wgsl`).
pub const STENCIL2D_WGSL: &str = include_str!("../../shaders/stencil2d.wgsl");

/// Which kernel a pass runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Curves: `shaders/stencil1d.wgsl`.
    Stencil1,
    /// Grids, any 2D mask: `shaders/stencil2d.wgsl`.
    Stencil2,
}

impl Kernel {
    /// The file under `shaders/` that holds the kernel.
    pub fn file(self) -> &'static str {
        match self {
            Kernel::Stencil1 => "stencil1d.wgsl",
            Kernel::Stencil2 => "stencil2d.wgsl",
        }
    }

    /// The WGSL source as written (with its `#import` lines).
    pub fn source(self) -> &'static str {
        match self {
            Kernel::Stencil1 => STENCIL1D_WGSL,
            Kernel::Stencil2 => STENCIL2D_WGSL,
        }
    }

    /// The WGSL the device compiles: [`Kernel::source`] with its imports
    /// resolved ([`super::prelude::assemble`]), built once.
    pub fn wgsl(self) -> &'static str {
        static CACHE: [OnceLock<String>; 2] = [OnceLock::new(), OnceLock::new()];
        CACHE[self.index()].get_or_init(|| super::prelude::assembled(self.source()))
    }

    /// Size in bytes of the kernel's uniform parameter block.
    pub fn params_size(self) -> u64 {
        match self {
            Kernel::Stencil1 => std::mem::size_of::<Stencil1Params>() as u64,
            Kernel::Stencil2 => std::mem::size_of::<Stencil2Params>() as u64,
        }
    }

    /// Bytes of one element of the kernel's data arrays.
    pub(super) fn data_stride(self) -> u64 {
        match self {
            Kernel::Stencil1 => 16,
            Kernel::Stencil2 => 4,
        }
    }

    pub(super) fn index(self) -> usize {
        match self {
            Kernel::Stencil1 => 0,
            Kernel::Stencil2 => 1,
        }
    }
}

/// What a pipeline is specialised for: the values of the kernel's overrides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Spec {
    /// The kernel.
    pub kernel: Kernel,
    /// `ARITY`.
    pub arity: u32,
    /// `N_T` (1D; `[n_t, 1]`) or `N_T_R`, `N_T_C` (2D).
    pub n_t: [u32; 2],
    /// `DIM`.
    pub dim: u32,
    /// `BORDER`.
    pub border: bool,
    /// `VEC` (1D kernel only: points are whole aligned vec4s).
    pub vec: bool,
    /// `TERMS` (1D kernel only: the terms of a low-rank pass; 1 otherwise).
    pub terms: u32,
    /// `SUM` (1D kernel only: the terms add into one output).
    pub sum: bool,
    /// The entry point `main_tiled` (interior runs only) rather than `main`.
    pub tiled: bool,
    /// `CELLS` (1D kernel only: the cells each invocation of `main_tiled`
    /// runs; 1 otherwise).
    pub cells: u32,
}

impl Spec {
    /// The specialisation `run` of `pass` needs: every backend that runs a
    /// schedule (the device and the emulator) takes it from here.
    pub fn of(pass: &Pass, run: &Run) -> Spec {
        Spec {
            kernel: pass.kernel,
            arity: pass.arity,
            n_t: pass.n_t,
            dim: pass.dim,
            border: run.border,
            vec: pass.vec,
            terms: pass.terms,
            sum: pass.sum,
            tiled: run.tiled,
            cells: run.block,
        }
    }

    /// The WGSL entry point this specialisation runs.
    pub fn entry_point(&self) -> &'static str {
        if self.tiled {
            "main_tiled"
        } else {
            "main"
        }
    }

    /// The override values, by WGSL name.
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        let mut c = vec![
            ("ARITY", f64::from(self.arity)),
            ("DIM", f64::from(self.dim)),
            ("BORDER", if self.border { 1.0 } else { 0.0 }),
        ];
        match self.kernel {
            Kernel::Stencil1 => {
                c.push(("N_T", f64::from(self.n_t[0])));
                c.push(("VEC", if self.vec { 1.0 } else { 0.0 }));
                c.push(("TERMS", f64::from(self.terms)));
                c.push(("SUM", if self.sum { 1.0 } else { 0.0 }));
                c.push(("CELLS", f64::from(self.cells)));
            }
            Kernel::Stencil2 => {
                c.push(("N_T_R", f64::from(self.n_t[0])));
                c.push(("N_T_C", f64::from(self.n_t[1])));
            }
        }
        c
    }
}

/// Where a level lives on the GPU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Slot {
    /// The uploaded input (level 0).
    Input,
    /// Ping-pong buffer of the odd levels.
    A,
    /// Ping-pong buffer of the even levels.
    B,
    /// The intermediate of a separable pass (after its column pass).
    Mid,
}

impl Slot {
    /// The slot level `level` is written to (level 0 is the input) when
    /// every level is its own pass.
    pub fn of_level(level: usize) -> Slot {
        match level {
            0 => Slot::Input,
            k if k % 2 == 1 => Slot::A,
            _ => Slot::B,
        }
    }

    /// The slot pass group `g` (0-based) writes: groups ping-pong between
    /// [`Slot::A`] and [`Slot::B`].
    pub fn of_group(g: usize) -> Slot {
        if g % 2 == 0 {
            Slot::A
        } else {
            Slot::B
        }
    }
}

/// One dispatch's workgroups: x runs groups of [`WORKGROUP_SIZE`] fast
/// items (cells, or lines of strided passes), y one slow item each. A range
/// over the per-dimension limit is split into several dispatches
/// ([`Dispatch::split`]), each starting at its own `(fast_base, slow_base)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dispatch {
    /// Workgroups along x.
    pub x: u32,
    /// Workgroups along y.
    pub y: u32,
    /// First fast item.
    pub fast_base: u64,
    /// First slow item.
    pub slow_base: u64,
}

impl Dispatch {
    /// The dispatches covering `fast × slow` items with at most
    /// `max_per_dim` workgroups per dimension each.
    pub fn split(fast: u64, slow: u64, max_per_dim: u32) -> Vec<Dispatch> {
        let max = u64::from(max_per_dim.max(1));
        let wg = u64::from(WORKGROUP_SIZE);
        let groups = fast.div_ceil(wg).max(1);
        let mut out = Vec::new();
        let mut s0 = 0;
        while s0 < slow.max(1) {
            let y = (slow.max(1) - s0).min(max);
            let mut g0 = 0;
            while g0 < groups {
                let x = (groups - g0).min(max);
                out.push(Dispatch {
                    x: x as u32,
                    y: y as u32,
                    fast_base: g0 * wg,
                    slow_base: s0,
                });
                g0 += x;
            }
            s0 += y;
        }
        out
    }

    /// Total workgroups.
    pub fn workgroups(&self) -> u64 {
        u64::from(self.x) * u64::from(self.y)
    }
}

/// A pass's parameter block.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassParams {
    /// For [`Kernel::Stencil1`].
    Curve(Stencil1Params),
    /// For [`Kernel::Stencil2`].
    Grid(Stencil2Params),
}

impl PassParams {
    /// The bytes uploaded to the uniform buffer.
    pub fn bytes(&self) -> &[u8] {
        match self {
            PassParams::Curve(p) => bytemuck::bytes_of(p),
            PassParams::Grid(p) => bytemuck::bytes_of(p),
        }
    }
}

/// One dispatch of a pass: its parameters, its workgroups and whether it
/// runs the border specialisation (cells whose window leaves the input).
/// The interior, the border and any split of either are separate runs.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The uniform parameters.
    pub params: PassParams,
    /// Workgroup counts.
    pub dispatch: Dispatch,
    /// `true`: the cells near the ends (wrap, ghosts, clamping); `false`:
    /// cells reading only inside the input.
    pub border: bool,
    /// Coarse cells of the interior or border range this dispatch belongs
    /// to (all of its split dispatches together).
    pub cells: u64,
    /// An interior run through the kernel's `main_tiled`: each workgroup
    /// loads its input window into workgroup memory once (the general 2D
    /// kernel, and the 1D kernel's passes along a grid's columns).
    pub tiled: bool,
    /// Consecutive cells of a line each invocation runs (the 1D kernel's
    /// `CELLS` when tiled; the slow dispatch index then counts blocks of
    /// cells); 1 otherwise.
    pub block: u32,
}

/// One level, a fused group of levels, or one half (column or row pass) of
/// a separable group: the interior cells and the border cells as separate
/// dispatches ([`Run`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Pass {
    /// The kernel it runs.
    pub kernel: Kernel,
    /// The level this pass produces (1-based): the last level of its group.
    /// The column half of a separable group writes [`Slot::Mid`], not a level.
    pub level: usize,
    /// The plan levels the pass covers (more than one when fused).
    pub levels: std::ops::Range<usize>,
    /// The mask's arity (the `ARITY` override).
    pub arity: u32,
    /// Taps per phase along each axis (the `N_T` / `N_T_R`, `N_T_C`
    /// overrides; `[n_t, 1]` for the 1D kernel).
    pub n_t: [u32; 2],
    /// Components per point the kernel runs with (`DIM`): the level's D,
    /// or 4 when four one-component lines run packed as one.
    pub dim: u32,
    /// Points are whole aligned vec4s (the 1D kernel's `VEC` override).
    pub vec: bool,
    /// Terms of a low-rank pass (the 1D kernel's `TERMS` override; 1 otherwise).
    pub terms: u32,
    /// The terms add into one output (the 1D kernel's `SUM` override: the
    /// row pass of a low-rank group; its column pass writes one intermediate
    /// per term into [`Slot::Mid`]).
    pub sum: bool,
    /// The dispatches: interior cells first, then the border.
    pub runs: Vec<Run>,
    /// Coarse cells of all runs.
    pub cells: u64,
    /// Byte offset of the pass's tap table in the taps buffer.
    pub tap_offset: u64,
    /// Slot read.
    pub src: Slot,
    /// Slot written.
    pub dst: Slot,
    /// Values (f32) the pass writes.
    pub out_values: u64,
}

/// The extent of one level.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A curve of this many points.
    Curve(usize),
    /// A grid of `rows × cols` points.
    Grid(usize, usize),
}

impl Shape {
    /// Points in the level.
    pub fn points(&self) -> usize {
        match *self {
            Shape::Curve(n) => n,
            Shape::Grid(r, c) => r * c,
        }
    }
}

/// The buffer index of a slot (the emulator lays its buffers out the same way).
pub(super) fn slot_index(s: Slot) -> usize {
    match s {
        Slot::Input => 0,
        Slot::A => 1,
        Slot::B => 2,
        Slot::Mid => 3,
    }
}
