//! The kernels' `main_tiled`, ported line by line like [`super::invoke`]:
//! `shaders/stencil2d.wgsl`'s one workgroup at a time (the workgroup's
//! invocations fill the tile, each its share of the loads, then, after the
//! barrier, each computes its cell from the tile), and
//! `shaders/stencil1d.wgsl`'s one invocation at a time (it reads back only
//! its own column of the tile). Tiles are bounds-checked against
//! [`TILE_VALUES`], and a value read from a tile that nothing wrote is an
//! error, so a window too small for the taps cannot pass.

use super::invoke::{fail, Dst, Inputs, Stencil1, Stencil2};
use crate::error::Result;
use crate::gpu::caps::{MAX_PHASES, TILE_VALUES, WORKGROUP_SIZE};

impl Stencil1<'_> {
    /// Invocation `lid` of workgroup `wid` of a tiled interior dispatch of
    /// a lines-fast pass; returns the cells it ran.
    pub(super) fn main_tiled(&mut self, dst: &mut Dst, wid: [u32; 2], lid: u32) -> Result<u64> {
        let q = self.q;
        if q.split < q.n_run || self.o.border || q.lines_fast == 0 {
            return Err(fail(
                "a tiled 1D run must be an interior run of a lines-fast pass without jumps".into(),
            ));
        }
        let line = q
            .fast_base
            .wrapping_add(wid[0].wrapping_mul(WORKGROUP_SIZE))
            .wrapping_add(lid);
        if line >= q.n_batch {
            return Ok(0);
        }
        let (cells, n_t) = (self.o.cells, self.o.n_t[0]);
        let read_terms = if self.o.sum { self.o.terms } else { 1 };
        let rows = cells + n_t - 1;
        if read_terms * rows * WORKGROUP_SIZE > TILE_VALUES / 4 {
            return Err(fail(format!(
                "a tile of {read_terms} × {rows} rows of {WORKGROUP_SIZE} vec4s is past the tile ({} vec4s)",
                TILE_VALUES / 4
            )));
        }
        let run0 = q.slow_base.wrapping_add(wid[1]).wrapping_mul(cells);
        if run0 >= q.n_run {
            return Err(fail(format!(
                "tiled block {} starts at run index {run0}, past {}",
                wid[1], q.n_run
            )));
        }
        let n = cells.min(q.n_run - run0);
        let q0 = q.q0.wrapping_add(q.cell_base.wrapping_add(run0) as i32);
        let j0 = q0.wrapping_sub(q.t_min).wrapping_sub((n_t - 1) as i32);
        // This invocation's column of the tile, term after term.
        let mut window = vec![None; (read_terms * rows) as usize];
        for s in 0..read_terms {
            self.line_in = line
                .wrapping_mul(q.in_batch)
                .wrapping_add(s.wrapping_mul(q.term_stride));
            for k in 0..rows {
                if k < n + n_t - 1 {
                    window[(s * rows + k) as usize] = Some(self.load(j0.wrapping_add(k as i32))?);
                }
            }
        }
        for c in 0..n {
            let inputs = Inputs::Tile {
                window: &window,
                rows,
                c,
            };
            self.cell(dst, line, q0.wrapping_add(c as i32), inputs)?;
        }
        Ok(u64::from(n))
    }
}

impl Stencil2<'_> {
    /// One workgroup `wid` of a tiled interior dispatch; returns the cells
    /// it ran.
    pub(super) fn main_tiled(&self, dst: &mut Dst, wid: [u32; 2]) -> Result<u64> {
        let q = &self.q;
        if !(q.split_c >= q.run_c && q.split_r >= q.run_r) || self.o.border {
            return Err(fail(
                "a tiled run must be an interior run without jumps".into(),
            ));
        }
        let [n_t_r, n_t_c] = self.o.n_t;
        let dim = self.o.dim;
        let wg = WORKGROUP_SIZE;
        let tw = wg + n_t_c - 1;
        let loads = (n_t_r * tw).div_ceil(wg);
        let c0 = q.base_x.wrapping_add(wid[0].wrapping_mul(wg));
        if c0 >= q.run_c {
            return Err(fail(format!(
                "tiled workgroup {wid:?} starts at run column {c0}, past {}",
                q.run_c
            )));
        }
        let n = wg.min(q.run_c - c0);
        let row = q.base_y.wrapping_add(wid[1]);
        let q1 = q.q0_r.wrapping_add(q.base_r.wrapping_add(row) as i32);
        let q2_0 = q.q0_c.wrapping_add(q.base_c.wrapping_add(c0) as i32);
        let j2_lo = q2_0
            .wrapping_sub(q.t_min_c)
            .wrapping_sub((n_t_c - 1) as i32)
            .wrapping_sub(q.ghost_lo_c);
        let width = n + n_t_c - 1;
        // NaN marks a tile value no invocation wrote.
        let mut tile = vec![f32::NAN; TILE_VALUES as usize];
        let mut written = vec![false; TILE_VALUES as usize];
        for lid in 0..wg {
            for m in 0..loads {
                let i = lid + m * wg;
                if i < n_t_r * width {
                    let (k1, x) = (i / width, i % width);
                    let j1 = q1
                        .wrapping_sub(q.t_min_r.wrapping_add(k1 as i32))
                        .wrapping_sub(q.ghost_lo_r);
                    let b = (j1 as u32)
                        .wrapping_mul(q.cols_in)
                        .wrapping_add(j2_lo.wrapping_add(x as i32) as u32)
                        .wrapping_mul(dim);
                    let t = (k1 * tw + x) * dim;
                    for c in 0..dim {
                        let at = (t + c) as usize;
                        if at >= tile.len() {
                            return Err(fail(format!(
                                "tile value {at} is past the tile ({TILE_VALUES} values)"
                            )));
                        }
                        tile[at] = self.src.get(b.wrapping_add(c))?;
                        written[at] = true;
                    }
                }
            }
        }
        // workgroupBarrier()
        let nph = self.o.arity * self.o.arity;
        for lid in 0..n {
            let q2 = q2_0.wrapping_add(lid as i32);
            let mut g = 0;
            while g < nph {
                let mut acc = [[0.0f32; 4]; MAX_PHASES as usize];
                for k1 in 0..n_t_r {
                    for k2 in 0..n_t_c {
                        let tb = (k1 * tw + lid + n_t_c - 1 - k2) * dim;
                        let mut f = [0.0f32; 4];
                        for c in 0..dim {
                            let at = (tb + c) as usize;
                            if !written.get(at).copied().unwrap_or(false) {
                                return Err(fail(format!(
                                    "cell column {lid} of tiled workgroup {wid:?} reads tile value {at}, which no invocation wrote"
                                )));
                            }
                            f[c as usize] = tile[at];
                        }
                        self.add_tap(&mut acc, g, k1 * n_t_c + k2, &f)?;
                    }
                }
                self.store_pairs(dst, q1, q2, g, &acc)?;
                g += nph.min(MAX_PHASES);
            }
        }
        Ok(u64::from(n))
    }
}
