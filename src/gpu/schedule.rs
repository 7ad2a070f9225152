//! The plan of a GPU refinement, as data: passes, buffers, sizes, dispatches.
//!
//! Built from a [`CurvePlan`]/[`GridPlan`] (which own the index bookkeeping)
//! and the device's [`DeviceCaps`], and checked against them before any GPU
//! resource exists, so a job the device cannot hold is an
//! [`Error::DeviceLimit`] rather than a wgpu validation failure.
//!
//! Level `k` (1-based) is written to ping-pong slot [`Slot::A`] when `k` is
//! odd and [`Slot::B`] when even; pass 1 reads [`Slot::Input`]. Every level's
//! taps sit in one uniform buffer, uploaded once; each pass binds its own
//! block. A pass is up to three dispatches ([`Run`], built in `passes.rs`):
//! the interior cells with the kernel specialised without boundary logic,
//! and the border cells.

use super::kernels::Kernel;
use super::params::{Stencil1Params, Stencil2Params};
use super::passes::{grid_pass, line_pass, LineTerms, Lines, PassIo, TapTables};
use super::{TAP_BLOCK_VEC4, WORKGROUP_SIZE};
use crate::data::MAX_DIM;
use crate::error::{Error, Result};
use crate::fuse::{self, Pass1, Pass2, Stencil2};
use crate::mask::Mask1;
use crate::plan::{CurvePlan, GridPlan};

/// The device limits a plan must respect.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DeviceCaps {
    /// `max_storage_buffer_binding_size`, bytes.
    pub max_storage_binding: u64,
    /// `max_buffer_size`, bytes.
    pub max_buffer: u64,
    /// `max_compute_workgroups_per_dimension`.
    pub max_workgroups_per_dim: u32,
    /// `min_uniform_buffer_offset_alignment`, bytes.
    pub uniform_align: u32,
    /// `max_compute_workgroup_storage_size`, bytes.
    pub workgroup_storage: u32,
    /// Plan the interior of the general 2D kernel's passes and of the 1D
    /// kernel's passes along grid columns through workgroup tiles
    /// ([`Run::tiled`]) where the tile fits (a choice, not a
    /// limit: [`DeviceCaps::from_limits`] leaves it off, as the plain kernels
    /// measured faster on lavapipe; [`crate::job::Options::gpu_tiles`] turns it on).
    pub workgroup_tiles: bool,
}

impl DeviceCaps {
    /// The caps of a device with these limits.
    pub fn from_limits(l: &wgpu::Limits) -> Self {
        DeviceCaps {
            max_storage_binding: l.max_storage_buffer_binding_size,
            max_buffer: l.max_buffer_size,
            max_workgroups_per_dim: l.max_compute_workgroups_per_dimension,
            uniform_align: l.min_uniform_buffer_offset_alignment,
            workgroup_storage: l.max_compute_workgroup_storage_size,
            workgroup_tiles: false,
        }
    }

    /// The largest f32 array one kernel binding can hold, in values.
    pub fn max_values(&self) -> u64 {
        self.max_storage_binding.min(self.max_buffer) / 4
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

/// The GPU schedule of K levels.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    /// Components per point.
    pub dim: usize,
    /// The extent of every level, `0..=K` (level 0 is the input), whether
    /// or not a pass writes it (fused groups skip their inner levels).
    pub shapes: Vec<Shape>,
    /// The dispatches, in order.
    pub passes: Vec<Pass>,
    /// Every pass's tap table, each at its [`Pass::tap_offset`] (f32; a
    /// multiple of the uniform offset alignment, zero-padded between).
    pub taps: Vec<f32>,
    /// Values (f32) that slots [`Slot::A`], [`Slot::B`] and [`Slot::Mid`]
    /// must hold (0: unused).
    pub slot_values: [u64; 3],
    /// Byte stride of the per-pass parameter blocks in the uniform buffer.
    pub params_stride: u64,
}

pub(super) fn check(limit_name: &str, requested: u64, limit: u64) -> Result<()> {
    if requested > limit {
        return Err(Error::DeviceLimit {
            limit_name: limit_name.to_string(),
            requested,
            limit,
        });
    }
    Ok(())
}

/// Checks one storage buffer of `values` f32 against both size limits.
pub(super) fn check_storage(values: u64, caps: &DeviceCaps) -> Result<()> {
    let bytes = values * 4;
    check(
        "max_storage_buffer_binding_size",
        bytes,
        caps.max_storage_binding,
    )?;
    check("max_buffer_size", bytes, caps.max_buffer)
}

impl Schedule {
    fn finish(
        dim: usize,
        shapes: Vec<Shape>,
        passes: Vec<Pass>,
        taps: Vec<f32>,
        caps: &DeviceCaps,
    ) -> Result<Schedule> {
        if !(1..=MAX_DIM).contains(&dim) {
            return Err(Error::Shape(format!(
                "points must have 1 to {MAX_DIM} components, got {dim}"
            )));
        }
        let mut slot_values = [0u64; 3];
        for p in &passes {
            let i = match p.dst {
                Slot::A => 0,
                Slot::B => 1,
                Slot::Mid => 2,
                Slot::Input => continue,
            };
            slot_values[i] = slot_values[i].max(p.out_values);
        }
        let align = u64::from(caps.uniform_align.max(1));
        let size = Kernel::Stencil1
            .params_size()
            .max(Kernel::Stencil2.params_size());
        let params_stride = size.div_ceil(align) * align;
        let schedule = Schedule {
            dim,
            shapes,
            passes,
            taps,
            slot_values,
            params_stride,
        };
        schedule.check(caps)?;
        Ok(schedule)
    }

    /// Checks every buffer and dispatch against `caps`:
    /// [`Error::DeviceLimit`] names the first limit a buffer exceeds.
    pub fn check(&self, caps: &DeviceCaps) -> Result<()> {
        check_storage(self.values(0), caps)?;
        for v in self.slot_values {
            check_storage(v, caps)?;
        }
        check("max_buffer_size", self.taps_bytes(), caps.max_buffer)?;
        check(
            "max_buffer_size",
            self.params_stride * self.run_count() as u64,
            caps.max_buffer,
        )?;
        if self.params_stride % u64::from(caps.uniform_align.max(1)) != 0 {
            return Err(Error::Gpu(format!(
                "parameter stride {} is not a multiple of the device's uniform offset alignment {}",
                self.params_stride, caps.uniform_align
            )));
        }
        let max = caps.max_workgroups_per_dim;
        if let Some((p, d)) = self.passes.iter().find_map(|p| {
            p.runs
                .iter()
                .map(|r| r.dispatch)
                .find(|d| d.x > max || d.y > max)
                .map(|d| (p, d))
        }) {
            return Err(Error::Gpu(format!(
                "level {} dispatches {}×{} workgroups, over max_compute_workgroups_per_dimension = {max}",
                p.level, d.x, d.y
            )));
        }
        let tiled = self.passes.iter().flat_map(|p| &p.runs).any(|r| r.tiled);
        if tiled {
            check(
                "max_compute_workgroup_storage_size",
                u64::from(super::TILE_VALUES) * 4,
                u64::from(caps.workgroup_storage),
            )?;
        }
        Ok(())
    }

    /// The schedule of `plan` on a curve of `n_in` points, one pass per level.
    pub fn for_curve(plan: &CurvePlan, n_in: usize, caps: &DeviceCaps) -> Result<Schedule> {
        Self::for_curve_passes(plan, &fuse::level_curve_passes(plan), n_in, caps)
    }

    /// The schedule of `plan` on a curve of `n_in` points running `groups`
    /// (from [`fuse::fused_curve_passes`]; each a level or a fused group).
    pub fn for_curve_passes(
        plan: &CurvePlan,
        groups: &[Pass1],
        n_in: usize,
        caps: &DeviceCaps,
    ) -> Result<Schedule> {
        let dim = plan.dim;
        // Levels a group skips are never written; they take its output's shape.
        let mut shapes = vec![Shape::Curve(n_in)];
        for g in groups {
            shapes.extend(g.levels.clone().map(|_| Shape::Curve(g.step.n_out)));
        }
        if shapes.len() != plan.masks.len() + 1 {
            return Err(Error::Shape(format!(
                "the passes cover {} levels, the plan has {}",
                shapes.len() - 1,
                plan.masks.len()
            )));
        }
        let mut passes = Vec::with_capacity(groups.len());
        let mut taps = TapTables::new(caps);
        let mut src = Slot::Input;
        for (g, group) in groups.iter().enumerate() {
            let dst = Slot::of_group(g);
            let d = dim as u64;
            let lines = Lines {
                dim: d,
                n_batch: 1,
                lines_fast: false,
                in_point: d,
                in_batch: 0,
                out_point: d,
                out_batch: 0,
            };
            let io = PassIo::new(&group.levels, (src, dst), &mut taps, caps);
            passes.push(line_pass(
                LineTerms::one(&group.mask),
                &group.step,
                lines,
                io,
            )?);
            src = dst;
        }
        Self::finish(dim, shapes, passes, taps.values, caps)
    }

    /// The schedule of `plan` on a `rows × cols` grid, one general 2D pass per level.
    pub fn for_grid(
        plan: &GridPlan,
        rows: usize,
        cols: usize,
        caps: &DeviceCaps,
    ) -> Result<Schedule> {
        let none = vec![None; plan.masks.len()];
        Self::for_grid_passes(
            plan,
            &fuse::fused_grid_passes(plan, &none, 1),
            rows,
            cols,
            caps,
        )
    }

    /// The schedule of `plan` on a `rows × cols` grid running `groups` (from
    /// [`fuse::fused_grid_passes`]): general groups as one 2D pass, separable
    /// ones as a column pass into [`Slot::Mid`] and a row pass out of it,
    /// low-rank ones likewise with one intermediate per term in [`Slot::Mid`]
    /// (one column pass writes them all, one row pass sums them).
    pub fn for_grid_passes(
        plan: &GridPlan,
        groups: &[Pass2],
        rows: usize,
        cols: usize,
        caps: &DeviceCaps,
    ) -> Result<Schedule> {
        let dim = plan.dim;
        let d = dim as u64;
        let mut shapes = vec![Shape::Grid(rows, cols)];
        for g in groups {
            let [r, c] = &g.steps;
            shapes.extend(g.levels.clone().map(|_| Shape::Grid(r.n_out, c.n_out)));
        }
        if shapes.len() != plan.masks.len() + 1 {
            return Err(Error::Shape(format!(
                "the passes cover {} levels, the plan has {}",
                shapes.len() - 1,
                plan.masks.len()
            )));
        }
        let mut passes = Vec::with_capacity(2 * groups.len());
        let mut taps = TapTables::new(caps);
        let mut src = Slot::Input;
        for (g, group) in groups.iter().enumerate() {
            let dst = Slot::of_group(g);
            let [sr, sc] = &group.steps;
            let lv = &group.levels;
            let (us, vs): (Vec<Mask1>, Vec<Mask1>) = match &group.stencil {
                Stencil2::General(mask) => {
                    passes.push(grid_pass(
                        mask,
                        d,
                        [sr, sc],
                        PassIo::new(lv, (src, dst), &mut taps, caps),
                    )?);
                    src = dst;
                    continue;
                }
                Stencil2::Separable { rows: u, cols: v } => (vec![u.clone()], vec![v.clone()]),
                Stencil2::LowRank { terms } => terms.iter().cloned().unzip(),
            };
            // A separable pass is a low-rank one of one term: the column
            // pass writes one intermediate per term into Mid, the row pass
            // sums the terms' rows into the output (written once).
            let (n_in, mid_cols) = (sr.n_in as u64, sc.n_out as u64);
            let stride = if us.len() > 1 { n_in * mid_cols * d } else { 0 };
            // Along axis 1: every input row is a line of contiguous points.
            let along_cols = Lines {
                dim: d,
                n_batch: n_in,
                lines_fast: false,
                in_point: d,
                in_batch: sc.n_in as u64 * d,
                out_point: d,
                out_batch: mid_cols * d,
            };
            let split = LineTerms {
                masks: &vs,
                sum: false,
                stride,
            };
            passes.push(line_pass(
                split,
                sc,
                along_cols,
                PassIo::new(lv, (src, Slot::Mid), &mut taps, caps),
            )?);
            // Along axis 0: every column of the intermediate is a line
            // of points one row apart; neighbouring invocations take
            // neighbouring columns so their accesses are contiguous.
            let along_rows = Lines {
                dim: d,
                n_batch: mid_cols,
                lines_fast: true,
                in_point: mid_cols * d,
                in_batch: d,
                out_point: mid_cols * d,
                out_batch: d,
            };
            let sum = LineTerms {
                masks: &us,
                sum: true,
                stride,
            };
            passes.push(line_pass(
                sum,
                sr,
                along_rows,
                PassIo::new(lv, (Slot::Mid, dst), &mut taps, caps),
            )?);
            src = dst;
        }
        Self::finish(dim, shapes, passes, taps.values, caps)
    }

    /// Bytes of the taps buffer: the tables plus a whole tap block past the
    /// last offset, since every pass binds a full block.
    pub fn taps_bytes(&self) -> u64 {
        let last = self.passes.iter().map(|p| p.tap_offset).max().unwrap_or(0);
        last + u64::from(TAP_BLOCK_VEC4) * 16
    }

    /// Dispatches of all passes (one parameter block each).
    pub fn run_count(&self) -> usize {
        self.passes.iter().map(|p| p.runs.len()).sum()
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.shapes.len() - 1
    }

    /// The levels a pass writes to a ping-pong slot (what can be downloaded
    /// besides the input), in order.
    pub fn written_levels(&self) -> Vec<usize> {
        self.passes
            .iter()
            .filter(|p| p.dst != Slot::Mid)
            .map(|p| p.level)
            .collect()
    }

    /// The slot holding the last level ([`Slot::Input`] when there are no passes).
    pub fn last_slot(&self) -> Slot {
        self.passes.last().map_or(Slot::Input, |p| p.dst)
    }

    /// Values (points × components) of level `k`.
    pub fn values(&self, k: usize) -> u64 {
        (self.shapes[k].points() * self.dim) as u64
    }
}
