//! The general 2D pass: every output a weighted sum over the mask's window
//! of padded input rows and columns (masks that are neither separable nor
//! a few separable terms; those run in [`super::banded`]).

use super::line::Pad;
use super::poly::prefix;
use super::poly::Poly;
use super::simd;
use crate::boundary::AxisStep;
use crate::float::Float;
use crate::fuse::{table2, Window};
use crate::mask::Mask2;
use rayon::prelude::*;

/// A prepared general 2D pass.
#[derive(Debug, Clone)]
pub(crate) struct GenPass<T> {
    wins: [Window; 2],
    pads: [Pad; 2],
    table: Vec<T>,
}

impl<T: Float> GenPass<T> {
    pub fn new(mask: &Mask2, steps: &[AxisStep; 2]) -> Self {
        let hi = mask.hi();
        let wins = [
            Window::new(mask.arity, mask.lo[0], hi[0]),
            Window::new(mask.arity, mask.lo[1], hi[1]),
        ];
        GenPass {
            wins,
            pads: [Pad::new(&wins[0], &steps[0]), Pad::new(&wins[1], &steps[1])],
            table: table2(mask, &wins[0], &wins[1])
                .into_iter()
                .map(T::from_f64)
                .collect(),
        }
    }

    /// Runs the pass on a grid of `dim` components; `padbuf` is scratch.
    pub fn run(&self, src: &[T], dim: usize, padbuf: &mut Vec<T>, out: &mut Vec<T>) -> usize {
        let [p1, p2] = &self.pads;
        let [w1, w2] = &self.wins;
        let (s1, s2) = (&p1.step, &p2.step);
        let stride = p2.j_len * dim;
        // Pad along the columns (each input row), then along the rows.
        let mut colpad = vec![T::ZERO; s1.n_in * stride];
        colpad
            .par_chunks_mut(stride)
            .zip(src.par_chunks(s2.n_in * dim))
            .for_each_init(Vec::new, |tmp, (o, s)| {
                p2.pad(s, dim, tmp);
                o.copy_from_slice(tmp);
            });
        p1.pad(&colpad, stride, padbuf);
        let pad: &[T] = padbuf;

        let r = w1.arity;
        let phase_len = r * w1.taps * w2.taps;
        let base1 = w1.t_hi + p1.j_min;
        let base2 = w2.t_hi + p2.j_min;
        let w_out = s2.n_out * dim;
        let len = s1.n_out * w_out;
        prefix(out, len)
            .par_chunks_mut(w_out)
            .enumerate()
            .for_each_init(Vec::new, |rows: &mut Vec<&[T]>, (k1, o)| {
                let i = s1.first + k1 as i64;
                let q = i.div_euclid(r as i64);
                let p = (i - q * r as i64) as usize;
                let start = (q - base1) as usize;
                rows.clear();
                rows.extend(
                    (0..w1.taps).map(|m| &pad[(start + m) * stride..(start + m + 1) * stride]),
                );
                let a = Poly {
                    rows,
                    w: &self.table[p * phase_len..(p + 1) * phase_len],
                    r,
                    t2: w2.taps,
                    base: base2,
                    i0: s2.first,
                };
                match dim {
                    1 => simd::poly::<T, 1>(&a, o),
                    2 => simd::poly::<T, 2>(&a, o),
                    3 => simd::poly::<T, 3>(&a, o),
                    _ => simd::poly::<T, 4>(&a, o),
                }
            });
        len
    }
}
