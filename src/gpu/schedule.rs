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
}

impl Slot {
    /// The slot level `level` is written to (level 0 is the input).
    pub fn of_level(level: usize) -> Slot {
        match level {
            0 => Slot::Input,
            k if k % 2 == 1 => Slot::A,
            _ => Slot::B,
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

/// One refinement step: one dispatch.
#[derive(Debug, Clone, PartialEq)]
pub struct Pass {
    /// The level this pass produces (1-based).
    pub level: usize,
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
    /// The kernel every pass runs.
    pub kernel: Kernel,
    /// Components per point.
    pub dim: usize,
    /// The extent of every level, `0..=K` (level 0 is the input).
    pub shapes: Vec<Shape>,
    /// One per level.
    pub passes: Vec<Pass>,
    /// Every level's tap table, concatenated (f32).
    pub taps: Vec<f32>,
    /// Values (f32) that slots [`Slot::A`] and [`Slot::B`] must hold (0: unused).
    pub slot_values: [u64; 2],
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

impl Schedule {
    fn finish(
        kernel: Kernel,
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
        let mut slot_values = [0u64; 2];
        for (k, s) in shapes.iter().enumerate().skip(1) {
            let i = if Slot::of_level(k) == Slot::A { 0 } else { 1 };
            slot_values[i] = slot_values[i].max((s.points() * dim) as u64);
        }
        let align = u64::from(caps.uniform_align.max(1));
        let params_stride = kernel.params_size().div_ceil(align) * align;
        let schedule = Schedule {
            kernel,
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

    /// The schedule of `plan` on a curve of `n_in` points.
    pub fn for_curve(plan: &CurvePlan, n_in: usize, caps: &DeviceCaps) -> Result<Schedule> {
        let dim = plan.dim;
        let mut shapes = vec![Shape::Curve(n_in)];
        let mut passes = Vec::with_capacity(plan.steps.len());
        let mut taps = Vec::new();
        for (k, (mask, step)) in plan.masks.iter().zip(&plan.steps).enumerate() {
            let r = mask.arity as i64;
            let (t_min, n_t, table) = taps_1d(mask);
            let (q0, cells) = cells_of(step, r);
            let params = Stencil1Params {
                n_in: small_u(step.n_in as u64, "input points")?,
                _pad0: 0,
                n_out: small_u(step.n_out as u64, "output points")?,
                n_cells: small_u(cells, "cells")?,
                first: small(step.first, "first output index")?,
                q0: small(q0, "first cell")?,
                ghost_lo: small(step.ghost_lo as i64, "ghost points")?,
                wrap: u32::from(step.wrap),
                t_min: small(t_min, "tap offset")?,
                n_t: small_u(n_t as u64, "taps per phase")?,
                tap_offset: small_u(taps.len() as u64, "tap offset")?,
                _pad: 0,
            };
            taps.extend(table);
            passes.push(Pass {
                level: k + 1,
                arity: mask.arity as u32,
                params: PassParams::Curve(params),
                cells,
                dispatch: Dispatch::for_cells(cells, caps.max_workgroups_per_dim)?,
                src: Slot::of_level(k),
                dst: Slot::of_level(k + 1),
            });
            shapes.push(Shape::Curve(step.n_out));
        }
        Self::finish(Kernel::Stencil1, dim, shapes, passes, taps, caps)
    }

    /// The schedule of `plan` on a `rows × cols` grid.
    pub fn for_grid(
        plan: &GridPlan,
        rows: usize,
        cols: usize,
        caps: &DeviceCaps,
    ) -> Result<Schedule> {
        let dim = plan.dim;
        let mut shapes = vec![Shape::Grid(rows, cols)];
        let mut passes = Vec::with_capacity(plan.steps.len());
        let mut taps = Vec::new();
        for (k, (mask, [sr, sc])) in plan.masks.iter().zip(&plan.steps).enumerate() {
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
            passes.push(Pass {
                level: k + 1,
                arity: mask.arity as u32,
                params: PassParams::Grid(params),
                cells,
                dispatch: Dispatch::for_cells(cells, caps.max_workgroups_per_dim)?,
                src: Slot::of_level(k),
                dst: Slot::of_level(k + 1),
            });
            shapes.push(Shape::Grid(sr.n_out, sc.n_out));
        }
        Self::finish(Kernel::Stencil2, dim, shapes, passes, taps, caps)
    }

    /// Number of levels.
    pub fn levels(&self) -> usize {
        self.passes.len()
    }

    /// Values (points × components) of level `k`.
    pub fn values(&self, k: usize) -> u64 {
        (self.shapes[k].points() * self.dim) as u64
    }
}
