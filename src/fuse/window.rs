//! The window of a pass along one axis, and the 2D tap table
//! ([`super`]'s index conventions).

use crate::mask::{Mask1, Mask2};

/// The window of a mask along one axis, shared by all phases: output
/// `R·q + p` reads inputs `q − t_hi ..= q − t_hi + taps − 1`, and the tap for
/// input `q − t_hi + m` is the coefficient of exponent `p + R·(t_hi − m)`
/// (zero where the phase has no such exponent).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Window {
    /// Arity R.
    pub arity: usize,
    /// The largest `t` of any phase, `floor(hi/R)`.
    pub t_hi: i64,
    /// Window length: `t_hi − ceil((lo − R + 1)/R) + 1`.
    pub taps: usize,
}

impl Window {
    /// The window of a mask with exponents `lo..=hi` and arity `arity`.
    pub fn new(arity: usize, lo: i64, hi: i64) -> Window {
        let r = arity as i64;
        let t_hi = hi.div_euclid(r);
        let t_lo = -(-(lo - (r - 1))).div_euclid(r);
        Window {
            arity,
            t_hi,
            taps: (t_hi - t_lo + 1).max(1) as usize,
        }
    }

    /// The window of a 1D mask.
    pub fn of(mask: &Mask1) -> Window {
        Window::new(mask.arity, mask.lo, mask.hi())
    }

    /// The tap table, `arity × taps`, row `p` for phase `p` (see the type docs).
    pub fn table(&self, mask: &Mask1) -> Vec<f64> {
        let r = self.arity as i64;
        let mut t = Vec::with_capacity(self.arity * self.taps);
        for p in 0..r {
            for m in 0..self.taps as i64 {
                t.push(mask.coeff(p + r * (self.t_hi - m)));
            }
        }
        t
    }
}

/// The tap table of a 2D mask: for each phase pair `(p1, p2)` (row-major,
/// `p1·R + p2`) the `w1.taps × w2.taps` window taps, row-major, with
/// the conventions of [`Window`] along each axis.
pub fn table2(mask: &Mask2, w1: &Window, w2: &Window) -> Vec<f64> {
    let r = mask.arity as i64;
    let mut t = Vec::with_capacity(mask.arity * mask.arity * w1.taps * w2.taps);
    for p1 in 0..r {
        for p2 in 0..r {
            for m1 in 0..w1.taps as i64 {
                for m2 in 0..w2.taps as i64 {
                    t.push(mask.coeff(p1 + r * (w1.t_hi - m1), p2 + r * (w2.t_hi - m2)));
                }
            }
        }
    }
    t
}
