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
//! block. A pass is up to three dispatches ([`Run`](super::Run), built in `passes.rs`):
//! the interior cells with the kernel specialised without boundary logic,
//! and the border cells.

use super::caps::{check, check_storage, DeviceCaps, TAP_BLOCK_VEC4, TILE_VALUES};
use super::pass::{Kernel, Pass, Shape, Slot};
use super::passes::{grid_pass, line_pass, LineTerms, Lines, PassIo, TapTables};
use crate::data::MAX_DIM;
use crate::error::{Error, Result};
use crate::fuse::{self, Pass1, Pass2, Stencil2};
use crate::mask::Mask1;
use crate::plan::{CurvePlan, GridPlan};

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
                u64::from(TILE_VALUES) * 4,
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
