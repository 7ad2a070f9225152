//! The plan of a GPU refinement, as data: passes, buffers, sizes, dispatches.
//!
//! Built from a [`CurvePlan`]/[`GridPlan`] (which own the index bookkeeping)
//! and the device's [`DeviceCaps`], and checked against them before any GPU
//! resource exists, so a job the device cannot hold is an
//! [`Error::DeviceLimit`] rather than a wgpu validation failure.
//!
//! Level `k` (1-based) is written to ping-pong slot [`Slot::A`] when `k` is
//! odd and [`Slot::B`] when even; pass 1 reads [`Slot::Input`]. Every level's
//! taps sit in one buffer, uploaded once; each pass reads its own range.

use super::kernels::Kernel;
use super::params::{Stencil1Params, Stencil2Params};
use super::WORKGROUP_SIZE;
use crate::boundary::AxisStep;
use crate::data::MAX_DIM;
use crate::error::{Error, Result};
use crate::fuse::{self, Pass1, Pass2, Stencil2};
use crate::mask::{Mask1, Mask2};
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
}

impl DeviceCaps {
    /// The caps of a device with these limits.
    pub fn from_limits(l: &wgpu::Limits) -> Self {
        DeviceCaps {
            max_storage_binding: l.max_storage_buffer_binding_size,
            max_buffer: l.max_buffer_size,
            max_workgroups_per_dim: l.max_compute_workgroups_per_dimension,
            uniform_align: l.min_uniform_buffer_offset_alignment,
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

/// A dispatch's workgroup counts. Jobs over the per-dimension limit use
/// rows of `x` workgroups (`y > 1`); the kernels linearise `(x, y)` and
/// idle the invocations past the last cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dispatch {
    /// Workgroups along x.
    pub x: u32,
    /// Workgroups along y.
    pub y: u32,
}

impl Dispatch {
    /// Workgroups for `cells` invocations of [`WORKGROUP_SIZE`], at most
    /// `max_per_dim` per dimension.
    pub fn for_cells(cells: u64, max_per_dim: u32) -> Result<Dispatch> {
        let groups = cells.div_ceil(u64::from(WORKGROUP_SIZE)).max(1);
        let max = u64::from(max_per_dim.max(1));
        let x = groups.min(max);
        let y = groups.div_ceil(x);
        if y > max {
            return Err(Error::Gpu(format!(
                "{cells} cells need {groups} workgroups, more than {max}×{max} \
                 (max_compute_workgroups_per_dimension); use --backend cpu or a smaller job"
            )));
        }
        Ok(Dispatch {
            x: x as u32,
            y: y as u32,
        })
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

/// One dispatch: one level, a fused group of levels, or one half (column
/// or row pass) of a separable group.
#[derive(Debug, Clone, PartialEq)]
pub struct Pass {
    /// The kernel it runs.
    pub kernel: Kernel,
    /// The level this pass produces (1-based): the last level of its group.
    /// The column half of a separable group writes [`Slot::Mid`], not a level.
    pub level: usize,
    /// The plan levels the pass covers (more than one when fused).
    pub levels: std::ops::Range<usize>,
    /// The mask's arity (selects the specialised pipeline).
    pub arity: u32,
    /// The uniform parameters.
    pub params: PassParams,
    /// Coarse cells, one invocation each.
    pub cells: u64,
    /// Workgroup counts.
    pub dispatch: Dispatch,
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
    /// Every pass's tap table, concatenated (f32).
    pub taps: Vec<f32>,
    /// Values (f32) that slots [`Slot::A`], [`Slot::B`] and [`Slot::Mid`]
    /// must hold (0: unused).
    pub slot_values: [u64; 3],
    /// Byte stride of the per-pass parameter blocks in the uniform buffer.
    pub params_stride: u64,
}

fn floor_div(a: i64, b: i64) -> i64 {
    a.div_euclid(b)
}

fn small(v: i64, what: &str) -> Result<i32> {
    i32::try_from(v).map_err(|_| Error::Gpu(format!("{what} = {v} does not fit the kernel's i32")))
}

fn small_u(v: u64, what: &str) -> Result<u32> {
    u32::try_from(v).map_err(|_| Error::Gpu(format!("{what} = {v} does not fit the kernel's u32")))
}

/// The coarse cells an axis step covers: `(q0, cells)`.
fn cells_of(step: &AxisStep, r: i64) -> (i64, u64) {
    let q0 = floor_div(step.first, r);
    let q1 = floor_div(step.first + step.n_out as i64 - 1, r);
    (q0, (q1 - q0 + 1) as u64)
}

/// `(t_min, n_t)`: the tap offsets `t` with `p + r·t ∈ lo..=hi` for some phase `p`.
fn tap_window(lo: i64, hi: i64, r: i64) -> (i64, usize) {
    let t_min = floor_div(lo, r);
    let t_max = floor_div(hi, r);
    (t_min, (t_max - t_min + 1) as usize)
}

/// Phase-major tap table of a 1D mask: `[p · n_t + k] = a_{p + r·(t_min + k)}`.
pub fn taps_1d(m: &Mask1) -> (i64, usize, Vec<f32>) {
    let r = m.arity as i64;
    let (t_min, n_t) = tap_window(m.lo, m.hi(), r);
    let mut out = Vec::with_capacity(m.arity * n_t);
    for p in 0..r {
        for k in 0..n_t as i64 {
            out.push(m.coeff(p + r * (t_min + k)) as f32);
        }
    }
    (t_min, n_t, out)
}

/// Tap table of a 2D mask:
/// `[((p1·r + p2)·n_t_r + k1)·n_t_c + k2] = a_{p1 + r·(t_min_r + k1), p2 + r·(t_min_c + k2)}`.
pub fn taps_2d(m: &Mask2) -> ([i64; 2], [usize; 2], Vec<f32>) {
    let r = m.arity as i64;
    let hi = m.hi();
    let (tr, nr) = tap_window(m.lo[0], hi[0], r);
    let (tc, nc) = tap_window(m.lo[1], hi[1], r);
    let mut out = Vec::with_capacity(m.arity * m.arity * nr * nc);
    for p1 in 0..r {
        for p2 in 0..r {
            for k1 in 0..nr as i64 {
                for k2 in 0..nc as i64 {
                    out.push(m.coeff(p1 + r * (tr + k1), p2 + r * (tc + k2)) as f32);
                }
            }
        }
    }
    ([tr, tc], [nr, nc], out)
}

fn check(limit_name: &str, requested: u64, limit: u64) -> Result<()> {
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
fn check_storage(values: u64, caps: &DeviceCaps) -> Result<()> {
    let bytes = values * 4;
    check(
        "max_storage_buffer_binding_size",
        bytes,
        caps.max_storage_binding,
    )?;
    check("max_buffer_size", bytes, caps.max_buffer)
}

/// How a 1D pass lays out its lines (see [`Stencil1Params`]).
#[derive(Debug, Clone, Copy)]
struct Lines {
    n_batch: u64,
    lines_fast: bool,
    in_point: u64,
    in_batch: u64,
    out_point: u64,
    out_batch: u64,
}

/// One [`Kernel::Stencil1`] dispatch of `mask` along `step` over `lines`.
fn line_pass(
    mask: &Mask1,
    step: &AxisStep,
    lines: Lines,
    levels: std::ops::Range<usize>,
    (src, dst): (Slot, Slot),
    taps: &mut Vec<f32>,
    caps: &DeviceCaps,
) -> Result<Pass> {
    let r = mask.arity as i64;
    let (t_min, n_t, table) = taps_1d(mask);
    let (q0, cells) = cells_of(step, r);
    let total = cells * lines.n_batch;
    let params = Stencil1Params {
        n_in: small_u(step.n_in as u64, "input points")?,
        n_batch: small_u(lines.n_batch, "lines")?,
        n_out: small_u(step.n_out as u64, "output points")?,
        n_cells: small_u(cells, "cells")?,
        first: small(step.first, "first output index")?,
        q0: small(q0, "first cell")?,
        ghost_lo: small(step.ghost_lo as i64, "ghost points")?,
        wrap: u32::from(step.wrap),
        t_min: small(t_min, "tap offset")?,
        n_t: small_u(n_t as u64, "taps per phase")?,
        tap_offset: small_u(taps.len() as u64, "tap offset")?,
        lines_fast: u32::from(lines.lines_fast),
        in_point: small_u(lines.in_point, "input point stride")?,
        in_batch: small_u(lines.in_batch, "input line stride")?,
        out_point: small_u(lines.out_point, "output point stride")?,
        out_batch: small_u(lines.out_batch, "output line stride")?,
    };
    small_u(total, "cells of all lines")?;
    taps.extend(table);
    let out_values = if lines.n_batch == 1 {
        step.n_out as u64 * lines.out_point
    } else {
        // Strided lines fill a dense block: lines × points × components.
        step.n_out as u64 * lines.n_batch * lines.out_point.min(lines.out_batch)
    };
    Ok(Pass {
        kernel: Kernel::Stencil1,
        level: levels.end,
        levels,
        arity: mask.arity as u32,
        params: PassParams::Curve(params),
        cells: total,
        dispatch: Dispatch::for_cells(total, caps.max_workgroups_per_dim)?,
        src,
        dst,
        out_values,
    })
}

/// One [`Kernel::Stencil2`] dispatch of `mask` along `[rows, cols]` steps.
fn grid_pass(
    mask: &Mask2,
    dim: u64,
    [sr, sc]: [&AxisStep; 2],
    levels: std::ops::Range<usize>,
    (src, dst): (Slot, Slot),
    taps: &mut Vec<f32>,
    caps: &DeviceCaps,
) -> Result<Pass> {
    let r = mask.arity as i64;
    let ([tr, tc], [nr, nc], table) = taps_2d(mask);
    let (q0r, cr) = cells_of(sr, r);
    let (q0c, cc) = cells_of(sc, r);
    let cells = cr * cc;
    let params = Stencil2Params {
        rows_in: small_u(sr.n_in as u64, "input rows")?,
        cols_in: small_u(sc.n_in as u64, "input columns")?,
        _pad0: 0,
        n_cells: small_u(cells, "cells")?,
        rows_out: small_u(sr.n_out as u64, "output rows")?,
        cols_out: small_u(sc.n_out as u64, "output columns")?,
        cell_cols: small_u(cc, "cell columns")?,
        tap_offset: small_u(taps.len() as u64, "tap offset")?,
        first_r: small(sr.first, "first output row")?,
        first_c: small(sc.first, "first output column")?,
        q0_r: small(q0r, "first cell row")?,
        q0_c: small(q0c, "first cell column")?,
        ghost_lo_r: small(sr.ghost_lo as i64, "ghost rows")?,
        ghost_lo_c: small(sc.ghost_lo as i64, "ghost columns")?,
        wrap_r: u32::from(sr.wrap),
        wrap_c: u32::from(sc.wrap),
        t_min_r: small(tr, "row tap offset")?,
        t_min_c: small(tc, "column tap offset")?,
        n_t_r: small_u(nr as u64, "row taps")?,
        n_t_c: small_u(nc as u64, "column taps")?,
    };
    taps.extend(table);
    Ok(Pass {
        kernel: Kernel::Stencil2,
        level: levels.end,
        levels,
        arity: mask.arity as u32,
        params: PassParams::Grid(params),
        cells,
        dispatch: Dispatch::for_cells(cells, caps.max_workgroups_per_dim)?,
        src,
        dst,
        out_values: (sr.n_out * sc.n_out) as u64 * dim,
    })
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
        check_storage(self.taps.len().max(1) as u64, caps)?;
        check(
            "max_buffer_size",
            self.params_stride * self.passes.len() as u64,
            caps.max_buffer,
        )?;
        if self.params_stride % u64::from(caps.uniform_align.max(1)) != 0 {
            return Err(Error::Gpu(format!(
                "parameter stride {} is not a multiple of the device's uniform offset alignment {}",
                self.params_stride, caps.uniform_align
            )));
        }
        let max = caps.max_workgroups_per_dim;
        if let Some(p) = self
            .passes
            .iter()
            .find(|p| p.dispatch.x > max || p.dispatch.y > max)
        {
            return Err(Error::Gpu(format!(
                "level {} dispatches {}×{} workgroups, over max_compute_workgroups_per_dimension = {max}",
                p.level, p.dispatch.x, p.dispatch.y
            )));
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
        let mut taps = Vec::new();
        let mut src = Slot::Input;
        for (g, group) in groups.iter().enumerate() {
            let dst = Slot::of_group(g);
            let d = dim as u64;
            let lines = Lines {
                n_batch: 1,
                lines_fast: false,
                in_point: d,
                in_batch: 0,
                out_point: d,
                out_batch: 0,
            };
            passes.push(line_pass(
                &group.mask,
                &group.step,
                lines,
                group.levels.clone(),
                (src, dst),
                &mut taps,
                caps,
            )?);
            src = dst;
        }
        Self::finish(dim, shapes, passes, taps, caps)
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
    /// ones as a column pass into [`Slot::Mid`] and a row pass out of it.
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
        let mut taps = Vec::new();
        let mut src = Slot::Input;
        for (g, group) in groups.iter().enumerate() {
            let dst = Slot::of_group(g);
            let [sr, sc] = &group.steps;
            match &group.stencil {
                Stencil2::General(mask) => passes.push(grid_pass(
                    mask,
                    d,
                    [sr, sc],
                    group.levels.clone(),
                    (src, dst),
                    &mut taps,
                    caps,
                )?),
                Stencil2::Separable { rows: u, cols: v } => {
                    let (n_in, mid_cols) = (sr.n_in as u64, sc.n_out as u64);
                    // Along axis 1: every input row is a line of contiguous points.
                    let along_cols = Lines {
                        n_batch: n_in,
                        lines_fast: false,
                        in_point: d,
                        in_batch: sc.n_in as u64 * d,
                        out_point: d,
                        out_batch: mid_cols * d,
                    };
                    passes.push(line_pass(
                        v,
                        sc,
                        along_cols,
                        group.levels.clone(),
                        (src, Slot::Mid),
                        &mut taps,
                        caps,
                    )?);
                    // Along axis 0: every column of the intermediate is a line
                    // of points one row apart; neighbouring invocations take
                    // neighbouring columns so their accesses are contiguous.
                    let along_rows = Lines {
                        n_batch: mid_cols,
                        lines_fast: true,
                        in_point: mid_cols * d,
                        in_batch: d,
                        out_point: mid_cols * d,
                        out_batch: d,
                    };
                    passes.push(line_pass(
                        u,
                        sr,
                        along_rows,
                        group.levels.clone(),
                        (Slot::Mid, dst),
                        &mut taps,
                        caps,
                    )?);
                }
            }
            src = dst;
        }
        Self::finish(dim, shapes, passes, taps, caps)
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
