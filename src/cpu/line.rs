//! The 1D polyphase kernel: one pass along one axis of a line of points.
//!
//! The input is first copied into a padded line whose entries already hold the
//! wrapped, ghost or zero values the window can touch ([`Src`]), so the inner
//! loops never test an index: output `R·q + p` is the dot product of phase
//! `p`'s row of the tap table with the `taps` padded points from `q − t_hi` on
//! (the [`Window`] convention), and all `R` phases of one `q` share the window.

use super::poly::Poly;
use super::simd;
use crate::boundary::AxisStep;
use crate::float::Float;
use crate::fuse::Window;
use crate::mask::Mask1;

/// Where a point of the extended input comes from: the boundary table's answer.
pub(crate) use crate::boundary::Land as Src;

/// The source of extended index `j` under `step` ([`crate::boundary::land`]).
pub(crate) fn source(step: &AxisStep, j: i64) -> Src {
    crate::boundary::land(step, j)
}

/// Writes the value of `src` (a point of `w` values, taken from `line`, whose
/// point `j` starts at `j·w`) into `out`.
pub(crate) fn fill<T: Float>(src: Src, line: &[T], w: usize, out: &mut [T]) {
    match src {
        Src::Zero => out.fill(T::ZERO),
        Src::Real(j) => out.copy_from_slice(&line[j * w..(j + 1) * w]),
        Src::Ghost { near, far, k } => {
            let k = T::from_f64(k);
            let a = &line[near * w..(near + 1) * w];
            let b = &line[far * w..(far + 1) * w];
            for ((o, &x), &y) in out.iter_mut().zip(a).zip(b) {
                *o = x + k * (x - y);
            }
        }
    }
}

/// The padding of one axis: which extended indices a pass reads, and where each comes from.
#[derive(Debug, Clone)]
pub(crate) struct Pad {
    /// The step.
    pub step: AxisStep,
    /// First extended index the outputs read.
    pub j_min: i64,
    /// Padded points (`j_min ..= j_max`).
    pub j_len: usize,
    /// The source of each padded point.
    pub srcs: Vec<Src>,
    /// `srcs` as runs: `(first padded point, first source point, count)` of
    /// consecutive real points (copied as one slice), or count 0 for a
    /// single non-real source.
    runs: Vec<(usize, usize, usize)>,
}

impl Pad {
    /// The padding `win` needs under `step`.
    pub fn new(win: &Window, step: &AxisStep) -> Self {
        let r = win.arity as i64;
        let q_min = step.first.div_euclid(r);
        let q_max = (step.first + step.n_out as i64 - 1).div_euclid(r);
        let j_min = q_min - win.t_hi;
        let j_max = q_max - win.t_hi + win.taps as i64 - 1;
        let srcs: Vec<Src> = (j_min..=j_max).map(|j| source(step, j)).collect();
        let mut runs: Vec<(usize, usize, usize)> = Vec::new();
        for (x, s) in srcs.iter().enumerate() {
            match (*s, runs.last_mut()) {
                (Src::Real(j), Some((x0, j0, n))) if *n > 0 && *x0 + *n == x && *j0 + *n == j => {
                    *n += 1
                }
                (Src::Real(j), _) => runs.push((x, j, 1)),
                _ => runs.push((x, 0, 0)),
            }
        }
        Pad {
            step: *step,
            j_min,
            j_len: (j_max - j_min + 1) as usize,
            srcs,
            runs,
        }
    }

    /// Pads one line of `n_in` points of `w` values each into `pad`.
    pub fn pad<T: Float>(&self, line: &[T], w: usize, pad: &mut Vec<T>) {
        pad.resize(self.j_len * w, T::ZERO);
        for &(x, j, n) in &self.runs {
            if n > 0 {
                pad[x * w..(x + n) * w].copy_from_slice(&line[j * w..(j + n) * w]);
            } else {
                fill(self.srcs[x], line, w, &mut pad[x * w..(x + 1) * w]);
            }
        }
    }
}

/// A prepared 1D pass: tap table and padding for one mask and step.
#[derive(Debug, Clone)]
pub(crate) struct LineTable<T> {
    /// The window (arity, `t_hi`, taps).
    pub win: Window,
    /// `arity × taps` taps, row per phase.
    pub w: Vec<T>,
    /// The same taps transposed (`taps × arity`), for [`simd::poly_d1`].
    wt: Vec<T>,
    /// The taps expanded to lanes for `dim` components ([`simd::lane_table`]),
    /// built on first use by a pass of that `dim` that [`simd::lanes`] runs.
    lane: std::sync::OnceLock<(usize, Vec<T>)>,
    /// The padding.
    pub pad: Pad,
}

impl<T: Float> LineTable<T> {
    /// The table of `mask` under `step`.
    pub fn new(mask: &Mask1, step: &AxisStep) -> Self {
        let win = Window::of(mask);
        let w: Vec<T> = win.table(mask).into_iter().map(T::from_f64).collect();
        let (r, t) = (win.arity, win.taps);
        let wt = (0..t * r).map(|k| w[(k % r) * t + k / r]).collect();
        LineTable {
            win,
            w,
            wt,
            lane: std::sync::OnceLock::new(),
            pad: Pad::new(&win, step),
        }
    }

    /// The step.
    pub fn step(&self) -> &AxisStep {
        &self.pad.step
    }

    /// The lane table for `dim` components when [`simd::lanes`] runs this
    /// pass: on CPUs with AVX2 and FMA, windows of at most
    /// [`simd::LANE_TAPS`] taps and at least 16 values per `q` (fewer leave
    /// most of each vector's tiled windows unused).
    fn lane_table(&self, dim: usize) -> Option<&[T]> {
        let (r, t) = (self.win.arity, self.win.taps);
        if !simd::has_lanes() || t > simd::LANE_TAPS || r * dim < 16 || !(1..=4).contains(&dim) {
            return None;
        }
        let (d, e) = self
            .lane
            .get_or_init(|| (dim, simd::lane_table(&self.w, r, t, dim)));
        (*d == dim).then_some(e.as_slice())
    }

    /// Outputs `k0 .. k0 + out.len()/dim` of the pass, from a padded line.
    pub fn run(&self, pad: &[T], dim: usize, k0: usize, out: &mut [T]) {
        let i0 = self.pad.step.first + k0 as i64;
        let base = self.win.t_hi + self.pad.j_min;
        let rows = [pad];
        let a = Poly {
            rows: &rows,
            w: &self.w,
            r: self.win.arity,
            t2: self.win.taps,
            base,
            i0,
        };
        if let Some(e) = self.lane_table(dim) {
            let l = simd::Lanes {
                x: pad,
                e,
                r: self.win.arity,
                t: self.win.taps,
                d: dim,
                base,
                i0,
            };
            return simd::lanes(&l, out);
        }
        match (dim, self.win.arity) {
            // Scalars with a common phase count: one vector per q (see `poly_d1_body`).
            // Scalars with two or three phases: vectors across q.
            (1, 2) => super::pairs::pairs(&a, out),
            (1, 3) => simd::poly_q::<T, 3>(&a, out),
            (1, 4) => simd::poly_d1::<T, 4>(&a, &self.wt, out),
            (1, 8) => simd::poly_d1::<T, 8>(&a, &self.wt, out),
            (1, 16) => simd::poly_d1::<T, 16>(&a, &self.wt, out),
            (1, 27) => simd::poly_d1::<T, 27>(&a, &self.wt, out),
            (1, _) => simd::poly::<T, 1>(&a, out),
            (2, _) => simd::poly::<T, 2>(&a, out),
            (3, _) => simd::poly::<T, 3>(&a, out),
            _ => simd::poly::<T, 4>(&a, out),
        }
    }
}
