//! Building the passes of a [`Schedule`](super::schedule::Schedule): tap tables, the interior and
//! border ranges of cells, packed lines, and each pass's dispatches.

use super::caps::{check, DeviceCaps, TAP_BLOCK_VEC4, TILE_VALUES, WORKGROUP_SIZE};
use super::params::{Stencil1Params, Stencil2Params};
use super::pass::{Dispatch, Kernel, Pass, PassParams, Run, Slot};
use crate::boundary::AxisStep;
use crate::error::{Error, Result};
use crate::mask::{Mask1, Mask2};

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

/// How a 1D pass lays out its lines (see [`Stencil1Params`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct Lines {
    pub(super) dim: u64,
    pub(super) n_batch: u64,
    pub(super) lines_fast: bool,
    pub(super) in_point: u64,
    pub(super) in_batch: u64,
    pub(super) out_point: u64,
    pub(super) out_batch: u64,
}

/// The tap tables of all passes in one buffer, each starting at a multiple
/// of the uniform offset alignment so a pass binds its own block.
pub(super) struct TapTables {
    pub(super) values: Vec<f32>,
    align: usize,
}

impl TapTables {
    pub(super) fn new(caps: &DeviceCaps) -> Self {
        TapTables {
            values: Vec::new(),
            align: (caps.uniform_align.max(16) / 4) as usize,
        }
    }

    /// Appends `table`, returning its byte offset.
    fn push(&mut self, table: &[f32]) -> Result<u64> {
        let max = TAP_BLOCK_VEC4 as u64 * 4;
        check(
            "the kernels' tap block (f32 values)",
            table.len() as u64,
            max,
        )?;
        let at = self.values.len().div_ceil(self.align) * self.align;
        self.values.resize(at, 0.0);
        self.values.extend_from_slice(table);
        Ok(at as u64 * 4)
    }
}

/// A range of cells along one axis as a dispatch runs it: run index `k` is
/// cell `base + k`, plus `jump` once `k ≥ split`.
#[derive(Debug, Clone, Copy)]
struct AxisRun {
    base: u64,
    count: u64,
    split: u64,
    jump: u64,
}

impl AxisRun {
    fn all(cells: u64) -> AxisRun {
        AxisRun {
            base: 0,
            count: cells,
            split: u64::from(u32::MAX),
            jump: 0,
        }
    }
}

/// The interior run and the border run of `cells` cells along `step` (cell
/// `c` is coarse index `q0 + c`): interior cells read the extended inputs
/// `q − t`, `t ∈ t_min ..< t_min + n_t`, all inside the input, so they need
/// no wrapping, ghosts or clamping.
fn axis_runs(
    step: &AxisStep,
    q0: i64,
    cells: u64,
    t_min: i64,
    n_t: usize,
) -> (Option<AxisRun>, Option<AxisRun>) {
    let g = step.ghost_lo as i64;
    let q_lo = g + t_min + n_t as i64 - 1;
    let q_hi = step.n_in as i64 - 1 + g + t_min;
    let a = (q_lo - q0).clamp(0, cells as i64) as u64;
    let b = (q_hi - q0 + 1).clamp(a as i64, cells as i64) as u64;
    let interior = (b > a).then_some(AxisRun {
        base: a,
        count: b - a,
        split: u64::from(u32::MAX),
        jump: 0,
    });
    let border = (cells > b - a).then_some(AxisRun {
        base: 0,
        count: cells - (b - a),
        split: a,
        jump: b - a,
    });
    (interior, border)
}

/// Whether every point of `lines` is one aligned vec4 (4 components, every
/// stride a multiple of 4 values): the kernel then loads and stores whole
/// vec4s, which llvmpipe does at about twice the speed of four scalars.
fn whole_vec4(l: &Lines) -> bool {
    l.dim == 4
        && [l.in_point, l.in_batch, l.out_point, l.out_batch]
            .iter()
            .all(|s| s % 4 == 0)
}

/// Strided lines of one component, four neighbours at a time: lines
/// `4k ..< 4k + 4` are the components of packed line `k` (the column pass
/// of a height field), so the kernel moves whole vec4s.
fn packed(l: Lines) -> Lines {
    let ok = l.dim == 1
        && l.lines_fast
        && l.n_batch % 4 == 0
        && l.in_batch == 1
        && l.out_batch == 1
        && l.in_point % 4 == 0
        && l.out_point % 4 == 0;
    if !ok {
        return l;
    }
    Lines {
        dim: 4,
        n_batch: l.n_batch / 4,
        in_batch: 4,
        out_batch: 4,
        ..l
    }
}

/// Appends the dispatches of one range of cells (`(cells, border, block)`:
/// the interior or the border, and the cells per invocation of a tiled
/// run, see [`Tile`]) over
/// `fast × slow` items: [`Dispatch::split`] under the device's
/// per-dimension limit, each dispatch's first fast and slow item written
/// into its parameters by `with_bases`.
fn push_runs(
    runs: &mut Vec<Run>,
    (fast, slow): (u64, u64),
    (cells, border, tile): (u64, bool, Tile),
    caps: &DeviceCaps,
    with_bases: impl Fn(u32, u32) -> PassParams,
) -> Result<()> {
    for d in Dispatch::split(fast, slow, caps.max_workgroups_per_dim) {
        let params = with_bases(
            small_u(d.fast_base, "first fast item")?,
            small_u(d.slow_base, "first slow item")?,
        );
        runs.push(Run {
            params,
            dispatch: d,
            border,
            cells,
            tiled: tile != Tile::None,
            block: match tile {
                Tile::Cells(n) => n,
                _ => 1,
            },
        });
    }
    Ok(())
}

/// What a pass is built with besides its stencil: the levels it covers,
/// the slots it reads and writes, the schedule's tap tables and the device.
pub(super) struct PassIo<'a> {
    pub(super) levels: std::ops::Range<usize>,
    pub(super) slots: (Slot, Slot),
    pub(super) taps: &'a mut TapTables,
    pub(super) caps: &'a DeviceCaps,
}

impl<'a> PassIo<'a> {
    pub(super) fn new(
        levels: &std::ops::Range<usize>,
        slots: (Slot, Slot),
        taps: &'a mut TapTables,
        caps: &'a DeviceCaps,
    ) -> Self {
        PassIo {
            levels: levels.clone(),
            slots,
            taps,
            caps,
        }
    }
}

/// The fields every pass of `kernel` fills alike; the caller sets its
/// taps, components, runs, cells and output size.
fn new_pass(kernel: Kernel, arity: usize, io: PassIo<'_>, tap_offset: u64) -> Pass {
    let (src, dst) = io.slots;
    Pass {
        kernel,
        level: io.levels.end,
        levels: io.levels,
        arity: arity as u32,
        n_t: [1, 1],
        dim: 1,
        vec: false,
        terms: 1,
        sum: false,
        runs: Vec::new(),
        cells: 0,
        tap_offset,
        src,
        dst,
        out_values: 0,
    }
}

/// The 1D masks one [`Kernel::Stencil1`] pass applies: one, or the terms
/// of a low-rank pass (the `TERMS` and `SUM` overrides, see
/// [`Stencil1Params::term_stride`]), which share one box.
#[derive(Debug, Clone, Copy)]
pub(super) struct LineTerms<'a> {
    pub(super) masks: &'a [Mask1],
    /// The terms add into one output (the row pass).
    pub(super) sum: bool,
    /// Values between the terms' copies of the lines.
    pub(super) stride: u64,
}

impl<'a> LineTerms<'a> {
    /// A plain pass of one mask.
    pub(super) fn one(mask: &'a Mask1) -> Self {
        LineTerms {
            masks: std::slice::from_ref(mask),
            sum: false,
            stride: 0,
        }
    }
}

/// One [`Kernel::Stencil1`] pass of `terms` along `step` over `lines`.
pub(super) fn line_pass(
    terms: LineTerms<'_>,
    step: &AxisStep,
    lines: Lines,
    io: PassIo<'_>,
) -> Result<Pass> {
    let mask = &terms.masks[0];
    let r = mask.arity as i64;
    let (t_min, n_t, mut table) = taps_1d(mask);
    for m in &terms.masks[1..] {
        let (t, n, more) = taps_1d(m);
        if (t, n, m.arity) != (t_min, n_t, mask.arity) {
            return Err(Error::Gpu(
                "the terms of a low-rank pass differ in shape".into(),
            ));
        }
        table.extend(more);
    }
    let k = terms.masks.len() as u64;
    check(
        "terms of a low-rank pass",
        k,
        crate::lowrank::MAX_TERMS as u64,
    )?;
    let (q0, cells) = cells_of(step, r);
    let out_values = if lines.n_batch == 1 {
        step.n_out as u64 * lines.out_point
    } else {
        // Strided lines fill a dense block: lines × points × components.
        step.n_out as u64 * lines.n_batch * lines.out_point.min(lines.out_batch)
    };
    // Without SUM every term writes its own copy of the output lines.
    let out_values = if terms.sum {
        out_values
    } else {
        out_values + (k - 1) * terms.stride
    };
    let lines = packed(lines);
    small_u(cells * lines.n_batch, "cells of all lines")?;
    let tap_offset = io.taps.push(&table)?;
    let (interior, border) = axis_runs(step, q0, cells, t_min, n_t);
    let mut runs = Vec::new();
    for (run, is_border) in [(interior, false), (border, true)] {
        let Some(run) = run else { continue };
        let params = Stencil1Params {
            n_in: small_u(step.n_in as u64, "input points")?,
            n_batch: small_u(lines.n_batch, "lines")?,
            n_out: small_u(step.n_out as u64, "output points")?,
            n_run: small_u(run.count, "cells")?,
            first: small(step.first, "first output index")?,
            q0: small(q0, "first cell")?,
            ghost_lo: small(step.ghost_lo as i64, "ghost points")?,
            mode: step.ext.code(),
            t_min: small(t_min, "tap offset")?,
            cell_base: small_u(run.base, "cell")?,
            split: small_u(run.split, "cell")?,
            jump: small_u(run.jump, "cell")?,
            lines_fast: u32::from(lines.lines_fast),
            in_point: small_u(lines.in_point, "input point stride")?,
            in_batch: small_u(lines.in_batch, "input line stride")?,
            out_point: small_u(lines.out_point, "output point stride")?,
            out_batch: small_u(lines.out_batch, "output line stride")?,
            fast_base: 0,
            slow_base: 0,
            term_stride: small_u(terms.stride, "term stride")?,
        };
        let tile = match column_tile(io.caps, n_t, &terms, &lines) {
            Some(cells) if !is_border && run.count > 1 => Tile::Cells(cells),
            _ => Tile::None,
        };
        let (fast, slow) = match (lines.lines_fast, tile) {
            (true, Tile::Cells(n)) => (lines.n_batch, run.count.div_ceil(u64::from(n))),
            (true, _) => (lines.n_batch, run.count),
            (false, _) => (run.count, lines.n_batch),
        };
        let range = (run.count * lines.n_batch, is_border, tile);
        push_runs(
            &mut runs,
            (fast, slow),
            range,
            io.caps,
            |fast_base, slow_base| {
                PassParams::Curve(Stencil1Params {
                    fast_base,
                    slow_base,
                    ..params
                })
            },
        )?;
    }
    Ok(Pass {
        n_t: [small_u(n_t as u64, "taps per phase")?, 1],
        dim: lines.dim as u32,
        vec: whole_vec4(&lines) && terms.stride % 4 == 0,
        terms: k as u32,
        sum: terms.sum,
        runs,
        cells: cells * lines.n_batch,
        out_values,
        ..new_pass(Kernel::Stencil1, mask.arity, io, tap_offset)
    })
}

/// How a run uses workgroup tiles (`main_tiled` of its kernel).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tile {
    /// The plain kernel (`main`).
    None,
    /// The 2D kernel's workgroup window.
    Window,
    /// The 1D kernel along grid columns, this many cells per invocation.
    Cells(u32),
}

/// Whether the caps ask for workgroup tiles and the device's workgroup
/// memory holds a [`TILE_VALUES`]-value tile (both kernels' first test).
fn tiles_allowed(caps: &DeviceCaps) -> bool {
    caps.workgroup_tiles && u64::from(caps.workgroup_storage) >= u64::from(TILE_VALUES) * 4
}

/// The cells per invocation of a tiled interior run of a 1D pass, if it
/// is tiled: [`tiles_allowed`], the lines are a grid's columns (neighbouring invocations take
/// neighbouring lines), and the tile holds at least two cells' windows of
/// `n_t` taps per term read: `CELLS + n_t − 1` vec4s per term and line.
fn column_tile(caps: &DeviceCaps, n_t: usize, terms: &LineTerms<'_>, lines: &Lines) -> Option<u32> {
    let read_terms = if terms.sum { terms.masks.len() } else { 1 } as u64;
    let rows = u64::from(TILE_VALUES / 4) / (u64::from(WORKGROUP_SIZE) * read_terms);
    let cells = rows.checked_sub(n_t as u64 - 1)?;
    (tiles_allowed(caps) && lines.lines_fast && cells >= 2).then_some(cells as u32)
}

/// Whether the interior of a general 2D pass with `[rows, cols]` taps per
/// phase runs through workgroup tiles (`main_tiled` of
/// `shaders/stencil2d.wgsl`): [`tiles_allowed`], and the workgroup's
/// window (`rows` rows of `WORKGROUP_SIZE + cols − 1` points of `dim`
/// values) fits in the tile.
fn tiles(caps: &DeviceCaps, [rows, cols]: [usize; 2], dim: u64) -> bool {
    let window = rows as u64 * (u64::from(WORKGROUP_SIZE) + cols as u64 - 1) * dim;
    tiles_allowed(caps) && window <= u64::from(TILE_VALUES)
}

/// One [`Kernel::Stencil2`] pass of `mask` along `[rows, cols]` steps.
pub(super) fn grid_pass(
    mask: &Mask2,
    dim: u64,
    [sr, sc]: [&AxisStep; 2],
    io: PassIo<'_>,
) -> Result<Pass> {
    let r = mask.arity as i64;
    let ([tr, tc], [nr, nc], table) = taps_2d(mask);
    let (q0r, cr) = cells_of(sr, r);
    let (q0c, cc) = cells_of(sc, r);
    let cells = cr * cc;
    small_u(cells, "cells")?;
    let tap_offset = io.taps.push(&table)?;
    let (in_r, border_r) = axis_runs(sr, q0r, cr, tr, nr);
    let (in_c, border_c) = axis_runs(sc, q0c, cc, tc, nc);
    // The interior block, the border rows (all columns), and the border
    // columns of the interior rows: together every cell once.
    let blocks = [
        (in_r.zip(in_c), false),
        (border_r.map(|b| (b, AxisRun::all(cc))), true),
        (in_r.zip(border_c), true),
    ];
    let tile = tiles(io.caps, [nr, nc], dim);
    let mut runs = Vec::new();
    for (block, is_border) in blocks {
        let Some((rr, rc)) = block else { continue };
        let params = Stencil2Params {
            rows_in: small_u(sr.n_in as u64, "input rows")?,
            cols_in: small_u(sc.n_in as u64, "input columns")?,
            rows_out: small_u(sr.n_out as u64, "output rows")?,
            cols_out: small_u(sc.n_out as u64, "output columns")?,
            first_r: small(sr.first, "first output row")?,
            first_c: small(sc.first, "first output column")?,
            q0_r: small(q0r, "first cell row")?,
            q0_c: small(q0c, "first cell column")?,
            ghost_lo_r: small(sr.ghost_lo as i64, "ghost rows")?,
            ghost_lo_c: small(sc.ghost_lo as i64, "ghost columns")?,
            mode_r: sr.ext.code(),
            mode_c: sc.ext.code(),
            t_min_r: small(tr, "row tap offset")?,
            t_min_c: small(tc, "column tap offset")?,
            run_r: small_u(rr.count, "cell rows")?,
            run_c: small_u(rc.count, "cell columns")?,
            base_r: small_u(rr.base, "cell row")?,
            base_c: small_u(rc.base, "cell column")?,
            split_r: small_u(rr.split, "cell row")?,
            split_c: small_u(rc.split, "cell column")?,
            jump_r: small_u(rr.jump, "cell rows")?,
            jump_c: small_u(rc.jump, "cell columns")?,
            base_x: 0,
            base_y: 0,
        };
        let tile = if tile && !is_border {
            Tile::Window
        } else {
            Tile::None
        };
        let range = (rr.count * rc.count, is_border, tile);
        push_runs(
            &mut runs,
            (rc.count, rr.count),
            range,
            io.caps,
            |base_x, base_y| {
                PassParams::Grid(Stencil2Params {
                    base_x,
                    base_y,
                    ..params
                })
            },
        )?;
    }
    Ok(Pass {
        n_t: [
            small_u(nr as u64, "row taps")?,
            small_u(nc as u64, "column taps")?,
        ],
        dim: dim as u32,
        runs,
        cells,
        out_values: (sr.n_out * sc.n_out) as u64 * dim,
        ..new_pass(Kernel::Stencil2, mask.arity, io, tap_offset)
    })
}
