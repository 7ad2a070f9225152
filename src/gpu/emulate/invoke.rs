//! The kernels' invocations, ported from the WGSL line by line (the
//! functions carry the WGSL names): `shaders/stencil1d.wgsl`,
//! `shaders/stencil2d.wgsl`, `shaders/shared/boundary.wgsl` and the entry
//! point `shaders/shared/dispatch.wgsl`, over bounds-checked buffers. See
//! the parent module for what is mirrored and why.

use crate::boundary::Extension;
use crate::error::{Error, Result};
use crate::gpu::caps::{MAX_PHASES, TAP_BLOCK_VEC4, WORKGROUP_SIZE};
use crate::gpu::params::{Stencil1Params, Stencil2Params};
use crate::gpu::pass::Spec;
use crate::lowrank::MAX_TERMS;

/// An emulation failure: a schedule bug, named as such.
pub(super) fn fail(msg: String) -> Error {
    Error::Gpu(format!("schedule emulation: {msg}"))
}

/// One storage buffer, as f32 values (a vec4 array is four of them).
pub(super) struct Buf {
    pub(super) name: &'static str,
    pub(super) data: Vec<f32>,
}

impl Buf {
    pub(super) fn new(name: &'static str, values: u64) -> Buf {
        // Sizes in whole vec4s, as the executor allocates them.
        let n = (values.max(1) as usize).next_multiple_of(4);
        Buf {
            name,
            data: vec![f32::NAN; n],
        }
    }

    pub(super) fn get(&self, i: u32) -> Result<f32> {
        self.data.get(i as usize).copied().ok_or_else(|| {
            fail(format!(
                "read of value {i} past the end of {} ({} values)",
                self.name,
                self.data.len()
            ))
        })
    }
}

/// The destination of a pass, with a write count per value.
pub(super) struct Dst<'a> {
    pub(super) buf: &'a mut Buf,
    pub(super) writes: Vec<u8>,
}

impl Dst<'_> {
    pub(super) fn set(&mut self, i: u32, v: f32) -> Result<()> {
        let len = self.buf.data.len();
        let slot = self.buf.data.get_mut(i as usize).ok_or_else(|| {
            fail(format!(
                "write of value {i} past the end of {} ({len} values)",
                self.buf.name
            ))
        })?;
        *slot = v;
        self.writes[i as usize] = self.writes[i as usize].saturating_add(1);
        Ok(())
    }
}

/// The tap block a pass binds: `TAP_BLOCK_VEC4` vec4s from its offset.
pub(super) struct Taps<'a> {
    pub(super) values: &'a [f32],
    pub(super) start: usize,
}

impl Taps<'_> {
    /// `tap(i)` of `shaders/shared/taps.wgsl`.
    pub(super) fn tap(&self, i: u32) -> Result<f32> {
        if i >= TAP_BLOCK_VEC4 * 4 {
            return Err(fail(format!("tap {i} is outside the bound tap block")));
        }
        self.values
            .get(self.start + i as usize)
            .copied()
            .ok_or_else(|| fail(format!("tap {i} is past the end of the taps buffer")))
    }
}

/// `Landing` of `shaders/shared/boundary.wgsl`.
#[derive(Debug, Clone, Copy)]
pub(super) struct Landing {
    a: i32,
    b: i32,
    k: f32,
}

/// `modulo` of `boundary.wgsl`: only non-negative operands meet `%`.
fn modulo(j: i32, n: i32) -> i32 {
    if j >= 0 && j < n {
        return j;
    }
    let mut k = j;
    if k < 0 {
        k = k.wrapping_add(n.wrapping_mul((n - 1 - k) / n));
    }
    ((k as u32) % (n as u32)) as i32
}

/// `mirror` of `boundary.wgsl`.
fn mirror(x: i32, n: i32) -> i32 {
    if x >= 0 && x < n {
        return x;
    }
    if n < 2 {
        return 0;
    }
    let p = 2 * (n - 1);
    let y = modulo(x, p);
    if y >= n {
        p - y
    } else {
        y
    }
}

/// `land` of `boundary.wgsl`.
fn land(j_ext: i32, n: i32, ghost_lo: i32, mode: u32) -> Landing {
    if mode == Extension::Wrap.code() {
        let j = modulo(j_ext, n);
        return Landing { a: j, b: j, k: 0.0 };
    }
    let j = j_ext.wrapping_sub(ghost_lo);
    if j >= 0 && j < n {
        return Landing { a: j, b: j, k: 0.0 };
    }
    if mode == Extension::Mirror.code() {
        let m = mirror(j, n);
        return Landing { a: m, b: m, k: 0.0 };
    }
    if j < 0 {
        return Landing {
            a: 0,
            b: 1.min(n - 1),
            k: (-j) as f32,
        };
    }
    Landing {
        a: n - 1,
        b: (n - 2).max(0),
        k: (j - n + 1) as f32,
    }
}

pub(super) type V4 = [f32; 4];

pub(super) fn axpy(acc: &mut V4, t: f32, f: &V4) {
    for c in 0..4 {
        acc[c] += t * f[c];
    }
}

/// `x − k·(y − x)`, per component, as the kernels write it.
fn ghost(x: V4, y: V4, k: f32) -> V4 {
    std::array::from_fn(|c| x[c] - k * (y[c] - x[c]))
}

/// Where a 1D cell's inputs come from: loaded per tap (`main`), or the
/// invocation's window in the workgroup tile (`main_tiled`: `tile_in`).
#[derive(Clone, Copy)]
pub(super) enum Inputs<'w> {
    Load,
    Tile {
        /// The invocation's column of the tile, term after term (`None`:
        /// never written).
        window: &'w [Option<V4>],
        /// `TROWS`, window rows per term.
        rows: u32,
        /// The cell's place in the invocation's block.
        c: u32,
    },
}

/// One invocation's view of a 1D dispatch (`stencil1d.wgsl`).
pub(super) struct Stencil1<'a> {
    pub(super) o: Spec,
    pub(super) q: Stencil1Params,
    pub(super) src: &'a Buf,
    pub(super) taps: Taps<'a>,
    pub(super) line_in: u32,
    pub(super) line_out: u32,
}

impl Stencil1<'_> {
    fn fetch(&self, j: i32) -> Result<V4> {
        let b = self
            .line_in
            .wrapping_add((j as u32).wrapping_mul(self.q.in_point));
        let mut v = [0.0; 4];
        if self.o.vec {
            let at = (b / 4).wrapping_mul(4);
            for (c, x) in v.iter_mut().enumerate() {
                *x = self.src.get(at.wrapping_add(c as u32))?;
            }
            return Ok(v);
        }
        for (c, x) in v.iter_mut().enumerate().take(self.o.dim as usize) {
            *x = self.src.get(b.wrapping_add(c as u32))?;
        }
        Ok(v)
    }

    pub(super) fn load(&self, j_ext: i32) -> Result<V4> {
        if !self.o.border {
            return self.fetch(j_ext.wrapping_sub(self.q.ghost_lo));
        }
        let at = land(j_ext, self.q.n_in as i32, self.q.ghost_lo, self.q.mode);
        let x = self.fetch(at.a)?;
        if at.k == 0.0 {
            return Ok(x);
        }
        Ok(ghost(x, self.fetch(at.b)?, at.k))
    }

    fn store(&self, dst: &mut Dst, o: u32, v: V4) -> Result<()> {
        let b = self.line_out.wrapping_add(o.wrapping_mul(self.q.out_point));
        if self.o.vec {
            let at = (b / 4).wrapping_mul(4);
            for (c, x) in v.iter().enumerate() {
                dst.set(at.wrapping_add(c as u32), *x)?;
            }
            return Ok(());
        }
        for (c, x) in v.iter().enumerate().take(self.o.dim as usize) {
            dst.set(b.wrapping_add(c as u32), *x)?;
        }
        Ok(())
    }

    fn run_cell(&mut self, dst: &mut Dst, line: u32, run: u32) -> Result<()> {
        let q = self.q;
        let jump = if run >= q.split { q.jump } else { 0 };
        let cell = q.cell_base.wrapping_add(run).wrapping_add(jump);
        let qq = q.q0.wrapping_add(cell as i32);
        self.cell(dst, line, qq, Inputs::Load)
    }

    /// Every phase group of cell `qq` of `line` (`run_cell` from the cell
    /// index on, or `tiled_cell`).
    pub(super) fn cell(&mut self, dst: &mut Dst, line: u32, qq: i32, inputs: Inputs) -> Result<()> {
        let q = self.q;
        self.line_in = line.wrapping_mul(q.in_batch);
        self.line_out = line.wrapping_mul(q.out_batch);
        let (arity, np) = (self.o.arity, self.o.arity.min(MAX_PHASES));
        let mut g = 0;
        while g < arity {
            self.phase_group(dst, line, qq, g, inputs)?;
            g += np;
        }
        Ok(())
    }

    /// Tap `k`'s input of cell `qq` in term `s`'s lines (`line_in` when loaded).
    fn input(&self, inputs: Inputs, s: u32, qq: i32, k: u32) -> Result<V4> {
        match inputs {
            Inputs::Load => self.load(qq.wrapping_sub(self.q.t_min.wrapping_add(k as i32))),
            Inputs::Tile { window, rows, c } => {
                let at = (s * rows + c + self.o.n_t[0] - 1 - k) as usize;
                window.get(at).copied().flatten().ok_or_else(|| {
                    fail(format!(
                        "cell {c} of a tiled block reads window entry {at}, which was never written"
                    ))
                })
            }
        }
    }

    /// Output `g + p` of cell `qq` at offset `o`, if inside the line.
    fn out_index(&self, qq: i32, g: u32, p: u32) -> Option<u32> {
        let o = (self.o.arity as i32)
            .wrapping_mul(qq)
            .wrapping_add((g + p) as i32)
            .wrapping_sub(self.q.first);
        (g + p < self.o.arity && o >= 0 && o < self.q.n_out as i32).then_some(o as u32)
    }

    /// Phase group `g` of cell `qq`: the plain stencil and the summing row
    /// pass (`run_cell`'s loop), or the split terms (`split_terms`).
    fn phase_group(
        &mut self,
        dst: &mut Dst,
        line: u32,
        qq: i32,
        g: u32,
        inputs: Inputs,
    ) -> Result<()> {
        let q = self.q;
        let (arity, n_t, terms) = (self.o.arity, self.o.n_t[0], self.o.terms);
        let np = arity.min(MAX_PHASES);
        if !self.o.sum && terms > 1 {
            return self.split_terms(dst, (line, qq, g), inputs);
        }
        let mut acc = [[0.0f32; 4]; MAX_PHASES as usize];
        for s in 0..self.o.terms {
            self.line_in = line
                .wrapping_mul(q.in_batch)
                .wrapping_add(s.wrapping_mul(q.term_stride));
            for k in 0..n_t {
                let f = self.input(inputs, if self.o.sum { s } else { 0 }, qq, k)?;
                for p in 0..np {
                    if g + p < arity {
                        let t = self.taps.tap((s * arity + g + p) * n_t + k)?;
                        axpy(&mut acc[p as usize], t, &f);
                    }
                }
            }
        }
        for p in 0..np {
            if let Some(o) = self.out_index(qq, g, p) {
                self.store(dst, o, acc[p as usize])?;
            }
        }
        Ok(())
    }

    fn split_terms(&mut self, dst: &mut Dst, at: (u32, i32, u32), inputs: Inputs) -> Result<()> {
        let (q, (line, qq, g)) = (self.q, at);
        let (arity, n_t, terms) = (self.o.arity, self.o.n_t[0], self.o.terms);
        let np = arity.min(MAX_PHASES);
        if terms as usize > MAX_TERMS {
            return Err(fail(format!("{terms} terms, over MAX_TERMS = {MAX_TERMS}")));
        }
        let mut acc = [[0.0f32; 4]; MAX_TERMS * MAX_PHASES as usize];
        for k in 0..n_t {
            let f = self.input(inputs, 0, qq, k)?;
            for s in 0..terms {
                for p in 0..np {
                    if g + p < arity {
                        let t = self.taps.tap((s * arity + g + p) * n_t + k)?;
                        axpy(&mut acc[(s * np + p) as usize], t, &f);
                    }
                }
            }
        }
        for s in 0..terms {
            self.line_out = line
                .wrapping_mul(q.out_batch)
                .wrapping_add(s.wrapping_mul(q.term_stride));
            for p in 0..np {
                if let Some(o) = self.out_index(qq, g, p) {
                    self.store(dst, o, acc[(s * np + p) as usize])?;
                }
            }
        }
        Ok(())
    }

    /// `main`: returns whether the invocation ran a cell.
    pub(super) fn main(&mut self, dst: &mut Dst, wid: [u32; 2], lid: u32) -> Result<bool> {
        let q = self.q;
        let f = q
            .fast_base
            .wrapping_add(wid[0].wrapping_mul(WORKGROUP_SIZE))
            .wrapping_add(lid);
        let s = q.slow_base.wrapping_add(wid[1]);
        let fast_lines = q.lines_fast != 0;
        if f >= if fast_lines { q.n_batch } else { q.n_run } {
            return Ok(false);
        }
        let (line, run) = if fast_lines { (f, s) } else { (s, f) };
        self.run_cell(dst, line, run)?;
        Ok(true)
    }
}

/// One invocation's view of a 2D dispatch (`stencil2d.wgsl`).
pub(super) struct Stencil2<'a> {
    pub(super) o: Spec,
    pub(super) q: Stencil2Params,
    pub(super) src: &'a Buf,
    pub(super) taps: Taps<'a>,
}

impl Stencil2<'_> {
    fn fetch(&self, row: i32, col: i32) -> Result<V4> {
        let b = (row as u32)
            .wrapping_mul(self.q.cols_in)
            .wrapping_add(col as u32)
            .wrapping_mul(self.o.dim);
        let mut v = [0.0; 4];
        for (c, x) in v.iter_mut().enumerate().take(self.o.dim as usize) {
            *x = self.src.get(b.wrapping_add(c as u32))?;
        }
        Ok(v)
    }

    fn along_cols(&self, row: i32, c: Landing) -> Result<V4> {
        let x = self.fetch(row, c.a)?;
        if c.k == 0.0 {
            return Ok(x);
        }
        Ok(ghost(x, self.fetch(row, c.b)?, c.k))
    }

    fn load(&self, j1: i32, j2: i32) -> Result<V4> {
        let q = &self.q;
        if !self.o.border {
            return self.fetch(j1.wrapping_sub(q.ghost_lo_r), j2.wrapping_sub(q.ghost_lo_c));
        }
        let r = land(j1, q.rows_in as i32, q.ghost_lo_r, q.mode_r);
        let c = land(j2, q.cols_in as i32, q.ghost_lo_c, q.mode_c);
        let x = self.along_cols(r.a, c)?;
        if r.k == 0.0 {
            return Ok(x);
        }
        Ok(ghost(x, self.along_cols(r.b, c)?, r.k))
    }

    pub(super) fn store(&self, dst: &mut Dst, o: u32, v: V4) -> Result<()> {
        let b = o.wrapping_mul(self.o.dim);
        for (c, x) in v.iter().enumerate().take(self.o.dim as usize) {
            dst.set(b.wrapping_add(c as u32), *x)?;
        }
        Ok(())
    }

    fn run_cell(&self, dst: &mut Dst, run_r: u32, run_c: u32) -> Result<()> {
        let q = &self.q;
        let jr = if run_r >= q.split_r { q.jump_r } else { 0 };
        let jc = if run_c >= q.split_c { q.jump_c } else { 0 };
        let q1 = q
            .q0_r
            .wrapping_add(q.base_r.wrapping_add(run_r).wrapping_add(jr) as i32);
        let q2 = q
            .q0_c
            .wrapping_add(q.base_c.wrapping_add(run_c).wrapping_add(jc) as i32);
        let [n_t_r, n_t_c] = self.o.n_t;
        let nph = self.o.arity * self.o.arity;
        let mut g = 0;
        while g < nph {
            let mut acc = [[0.0f32; 4]; MAX_PHASES as usize];
            for k1 in 0..n_t_r {
                let j1 = q1.wrapping_sub(q.t_min_r.wrapping_add(k1 as i32));
                for k2 in 0..n_t_c {
                    let f = self.load(j1, q2.wrapping_sub(q.t_min_c.wrapping_add(k2 as i32)))?;
                    self.add_tap(&mut acc, g, k1 * n_t_c + k2, &f)?;
                }
            }
            self.store_pairs(dst, q1, q2, g, &acc)?;
            g += nph.min(MAX_PHASES);
        }
        Ok(())
    }

    /// `add_tap`: input `f` of tap `t` into every phase pair of group `g`.
    pub(super) fn add_tap(&self, acc: &mut [V4], g: u32, t: u32, f: &V4) -> Result<()> {
        let nph = self.o.arity * self.o.arity;
        let block = self.o.n_t[0] * self.o.n_t[1];
        for p in 0..nph.min(MAX_PHASES) {
            if g + p < nph {
                axpy(&mut acc[p as usize], self.taps.tap(t + (g + p) * block)?, f);
            }
        }
        Ok(())
    }

    /// `store_pairs`: the phase pairs of group `g` of cell `(q1, q2)` that
    /// fall in the output.
    pub(super) fn store_pairs(
        &self,
        dst: &mut Dst,
        q1: i32,
        q2: i32,
        g: u32,
        acc: &[V4],
    ) -> Result<()> {
        let q = &self.q;
        let arity = self.o.arity;
        let (r, nph) = (arity as i32, arity * arity);
        for p in 0..nph.min(MAX_PHASES) {
            let pp = g + p;
            let o1 = r
                .wrapping_mul(q1)
                .wrapping_add((pp / arity) as i32)
                .wrapping_sub(q.first_r);
            let o2 = r
                .wrapping_mul(q2)
                .wrapping_add((pp % arity) as i32)
                .wrapping_sub(q.first_c);
            if pp < nph && o1 >= 0 && o1 < q.rows_out as i32 && o2 >= 0 && o2 < q.cols_out as i32 {
                let o = (o1 as u32).wrapping_mul(q.cols_out).wrapping_add(o2 as u32);
                self.store(dst, o, acc[p as usize])?;
            }
        }
        Ok(())
    }

    pub(super) fn main(&self, dst: &mut Dst, wid: [u32; 2], lid: u32) -> Result<bool> {
        let f = self
            .q
            .base_x
            .wrapping_add(wid[0].wrapping_mul(WORKGROUP_SIZE))
            .wrapping_add(lid);
        if f >= self.q.run_c {
            return Ok(false);
        }
        self.run_cell(dst, self.q.base_y.wrapping_add(wid[1]), f)?;
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The WGSL `land` port against the Rust boundary table it twins.
    #[test]
    fn land_matches_the_boundary_table() {
        use crate::boundary::{land as table, mirror as mirror64, AxisStep, Land};
        for n in 1..6i32 {
            for j in -20..26i32 {
                assert_eq!(mirror(j, n) as i64, mirror64(j as i64, n as i64), "{j} {n}");
                assert_eq!(modulo(j, n), j.rem_euclid(n), "{j} {n}");
            }
            for ext in Extension::ALL {
                let step = AxisStep {
                    n_in: n as usize,
                    ghost_lo: 3,
                    ghost_hi: 3,
                    first: 0,
                    n_out: 1,
                    ext,
                };
                for j in 0..(n + 6) {
                    let l = land(j, n, 3, ext.code());
                    match table(&step, j as i64) {
                        Land::Real(a) => assert_eq!((l.a as usize, l.k), (a, 0.0)),
                        Land::Ghost { near, far, k } => {
                            assert_eq!((l.a as usize, l.b as usize, l.k as f64), (near, far, k))
                        }
                        Land::Zero => unreachable!("inside the extended input"),
                    }
                }
            }
        }
    }
}
