//! Mask algebra: 1D and 2D Laurent polynomials with an exponent offset and an arity.
//!
//! A mask `a(z) = Σ_l a_l z^l`, `l = lo..=hi`, is stored as its coefficients plus
//! `lo` (SPEC §1). The arity `r` says how the mask refines: output `i` receives
//! `a_{i − r·j} f_j`. Zero end coefficients are kept: they are part of the mask's
//! shape and decide which outputs a trimmed step keeps (SPEC §3).

use crate::error::{Error, Result};

/// Tolerance for the sum rules, relative to the mask's largest coefficient.
/// Masks built from doubles carry rounding of a few ulps.
pub const SUM_RULE_TOL: f64 = 1e-9;

/// Tolerance of a factorisation into separable terms ([`Mask2::rank1_factors`],
/// [`crate::lowrank::terms_match`]), relative to the mask's largest
/// coefficient: the precision the f64 backends promise (1e-12), so a mask
/// run through its factors gives what the general 2D path gives to that
/// precision. An exact outer product built in doubles is within a few ulps;
/// a mask 1e-10 away from rank 1 is not rank 1.
pub const FACTOR_TOL: f64 = 1e-12;

/// A univariate mask of arity `arity` with coefficients for exponents `lo..=hi`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mask1 {
    /// The refinement factor r ≥ 2.
    pub arity: usize,
    /// Exponent of `coeffs[0]`.
    pub lo: i64,
    /// Coefficients `a_lo, a_{lo+1}, …, a_hi`.
    pub coeffs: Vec<f64>,
}

/// The taps of one phase of a 1D mask: output `r·q + p` is
/// `Σ_k taps[k] · f_{q − (t_lo + k)}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase1 {
    /// The phase p in `0..r`.
    pub p: usize,
    /// The first `t` (so `taps[0] = a_{p + r·t_lo}`).
    pub t_lo: i64,
    /// `a_{p + r·t}` for `t = t_lo, t_lo + 1, …`.
    pub taps: Vec<f64>,
}

fn check_arity(arity: usize) -> Result<()> {
    if arity < 2 {
        return Err(Error::InvalidMask(format!(
            "arity must be at least 2, got {arity}"
        )));
    }
    Ok(())
}

fn check_coeffs(c: &[f64]) -> Result<()> {
    if c.is_empty() {
        return Err(Error::InvalidMask(
            "a mask needs at least one coefficient".into(),
        ));
    }
    if let Some(k) = c.iter().position(|v| !v.is_finite()) {
        return Err(Error::InvalidMask(format!(
            "coefficient {k} is not finite ({})",
            c[k]
        )));
    }
    Ok(())
}

/// The largest `|exponent|` a mask may have: `2^20`. Every backend indexes
/// in (at most) 32 bits — the GPU kernels in `i32` — and fine indices are
/// exponents plus `r·j`, so the exponents are bounded once, here, for all of
/// them (a custom mask with `"lo": 9223372036854775807` is refused instead of
/// overflowing).
pub const MAX_EXPONENT: i64 = 1 << 20;

fn check_exponents(lo: i64, len: usize) -> Result<()> {
    let hi = (len as i64).checked_sub(1).and_then(|l| lo.checked_add(l));
    if lo.abs() > MAX_EXPONENT || hi.is_none_or(|h| h.abs() > MAX_EXPONENT) {
        return Err(Error::InvalidMask(format!(
            "exponents from lo = {lo} over {len} coefficient(s) leave the supported range \
             −2^20 ..= 2^20 (every backend indexes in 32 bits); shift \"lo\" towards 0"
        )));
    }
    Ok(())
}

fn floor_div(a: i64, b: i64) -> i64 {
    a.div_euclid(b)
}

impl Mask1 {
    /// A mask from its arity, first exponent and coefficients.
    pub fn new(arity: usize, lo: i64, coeffs: Vec<f64>) -> Result<Self> {
        check_arity(arity)?;
        check_coeffs(&coeffs)?;
        check_exponents(lo, coeffs.len())?;
        Ok(Mask1 { arity, lo, coeffs })
    }

    /// The highest exponent.
    pub fn hi(&self) -> i64 {
        self.lo + self.coeffs.len() as i64 - 1
    }

    /// Number of coefficients (`hi − lo + 1`).
    pub fn len(&self) -> usize {
        self.coeffs.len()
    }

    /// Always false: a mask has at least one coefficient.
    pub fn is_empty(&self) -> bool {
        self.coeffs.is_empty()
    }

    /// `a_l`, zero outside `lo..=hi`.
    pub fn coeff(&self, l: i64) -> f64 {
        let k = l - self.lo;
        if k < 0 || k >= self.coeffs.len() as i64 {
            0.0
        } else {
            self.coeffs[k as usize]
        }
    }

    /// The polynomial's value at a real `z` (Horner on the coefficients, times `z^lo`).
    pub fn eval(&self, z: f64) -> f64 {
        let p = self.coeffs.iter().rev().fold(0.0, |acc, &c| acc * z + c);
        p * z.powi(self.lo as i32)
    }

    /// The product `a(z)·b(z)`; the result keeps `self`'s arity.
    pub fn mul(&self, other: &Mask1) -> Mask1 {
        let mut c = vec![0.0; self.len() + other.len() - 1];
        for (i, &a) in self.coeffs.iter().enumerate() {
            for (j, &b) in other.coeffs.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Mask1 {
            arity: self.arity,
            lo: self.lo + other.lo,
            coeffs: c,
        }
    }

    /// The integer power `a(z)^k` (`k = 0` gives the constant 1).
    pub fn pow(&self, k: u32) -> Mask1 {
        let mut out = Mask1 {
            arity: self.arity,
            lo: 0,
            coeffs: vec![1.0],
        };
        for _ in 0..k {
            out = out.mul(self);
        }
        out
    }

    /// Scales every coefficient by `s`.
    pub fn scale(&self, s: f64) -> Mask1 {
        Mask1 {
            arity: self.arity,
            lo: self.lo,
            coeffs: self.coeffs.iter().map(|c| c * s).collect(),
        }
    }

    /// `a(z^s)`: every exponent multiplied by `s`, zeros in between.
    pub fn upsample(&self, s: usize) -> Mask1 {
        let s = s.max(1);
        let mut c = vec![0.0; (self.len() - 1) * s + 1];
        for (k, &v) in self.coeffs.iter().enumerate() {
            c[k * s] = v;
        }
        Mask1 {
            arity: self.arity,
            lo: self.lo * s as i64,
            coeffs: c,
        }
    }

    /// The composition `a(z)·b(z^r)` with `a = self`, `r = self.arity`: one mask of
    /// arity `r·r_b` that does the step of `b` *followed by* the step of `a`.
    ///
    /// Two steps `G(z) = b(z)F(z^{r_b})`, `H(z) = a(z)G(z^r)` give
    /// `H(z) = a(z)b(z^r)F(z^{r·r_b})`.
    pub fn compose(&self, first: &Mask1) -> Mask1 {
        let mut m = self.mul(&first.upsample(self.arity));
        m.arity = self.arity * first.arity;
        m
    }

    /// The fused mask of doing `self` first and then `next`: `next.compose(self)`.
    pub fn then(&self, next: &Mask1) -> Mask1 {
        next.compose(self)
    }

    /// The taps of phase `p` (`0..arity`): `a_{p + r·t}` for every `t` that hits `lo..=hi`.
    pub fn phase(&self, p: usize) -> Phase1 {
        let r = self.arity as i64;
        let p_i = p as i64;
        let t_lo = -floor_div(-(self.lo - p_i), r); // ceil((lo − p)/r)
        let t_hi = floor_div(self.hi() - p_i, r);
        let taps = (t_lo..=t_hi).map(|t| self.coeff(p_i + r * t)).collect();
        Phase1 { p, t_lo, taps }
    }

    /// All phases, `0..arity`.
    pub fn phases(&self) -> Vec<Phase1> {
        (0..self.arity).map(|p| self.phase(p)).collect()
    }

    /// `Σ_t a_{p + r·t}` for each phase `p`.
    pub fn phase_sums(&self) -> Vec<f64> {
        let mut s = vec![0.0; self.arity];
        for (k, &c) in self.coeffs.iter().enumerate() {
            let l = self.lo + k as i64;
            s[l.rem_euclid(self.arity as i64) as usize] += c;
        }
        s
    }

    /// Ok when every phase sums to 1 (within [`SUM_RULE_TOL`]).
    pub fn check_sum_rules(&self) -> Result<()> {
        for (p, s) in self.phase_sums().into_iter().enumerate() {
            if (s - 1.0).abs() > SUM_RULE_TOL {
                return Err(Error::SumRules {
                    detail: format!("phase {p} of the arity-{} mask sums to {s}", self.arity),
                });
            }
        }
        Ok(())
    }

    /// The centre `τ = a'(1)/r`: fine index `i` sits at coarse coordinate `(i − τ)/r`
    /// (for masks that satisfy the sum rules; SPEC §3, golden README §1).
    pub fn centre(&self) -> f64 {
        let num: f64 = self
            .coeffs
            .iter()
            .enumerate()
            .map(|(k, &c)| (self.lo + k as i64) as f64 * c)
            .sum();
        let den: f64 = self.coeffs.iter().sum();
        num / den
    }

    /// The largest absolute coefficient.
    pub fn max_abs(&self) -> f64 {
        self.coeffs.iter().fold(0.0, |m, c| m.max(c.abs()))
    }
}

/// A bivariate mask `a(z1, z2) = Σ a_{l1,l2} z1^{l1} z2^{l2}`; axis 0 (rows) goes with `z1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mask2 {
    /// The refinement factor r ≥ 2, the same along both axes.
    pub arity: usize,
    /// Exponents of `coeffs[0]`: `[lo1, lo2]`.
    pub lo: [i64; 2],
    /// Extent along `z1` (rows of the coefficient array).
    pub rows: usize,
    /// Extent along `z2`.
    pub cols: usize,
    /// Row-major: `coeffs[k1 * cols + k2] = a_{lo1 + k1, lo2 + k2}`.
    pub coeffs: Vec<f64>,
}

/// The taps of one phase pair of a 2D mask: output `(r·q1 + p1, r·q2 + p2)` is
/// `Σ taps[k1][k2] · f_{q1 − (t_lo[0] + k1), q2 − (t_lo[1] + k2)}`.
#[derive(Debug, Clone, PartialEq)]
pub struct Phase2 {
    /// The phases `[p1, p2]`.
    pub p: [usize; 2],
    /// The first `t` per axis.
    pub t_lo: [i64; 2],
    /// Extent of `taps` along axis 0.
    pub rows: usize,
    /// Extent of `taps` along axis 1.
    pub cols: usize,
    /// Row-major taps.
    pub taps: Vec<f64>,
}

impl Mask2 {
    /// A mask from its arity, first exponents and row-major coefficients.
    pub fn new(
        arity: usize,
        lo: [i64; 2],
        rows: usize,
        cols: usize,
        coeffs: Vec<f64>,
    ) -> Result<Self> {
        check_arity(arity)?;
        check_coeffs(&coeffs)?;
        check_exponents(lo[0], rows)?;
        check_exponents(lo[1], cols)?;
        if coeffs.len() != rows * cols {
            return Err(Error::InvalidMask(format!(
                "a {rows}×{cols} mask needs {} coefficients, got {}",
                rows * cols,
                coeffs.len()
            )));
        }
        Ok(Mask2 {
            arity,
            lo,
            rows,
            cols,
            coeffs,
        })
    }

    /// From nested rows (`rows[k1][k2]`); all rows must have the same length.
    pub fn from_rows(arity: usize, lo: [i64; 2], rows: &[Vec<f64>]) -> Result<Self> {
        let cols = rows.first().map_or(0, |r| r.len());
        if rows.iter().any(|r| r.len() != cols) {
            return Err(Error::InvalidMask(
                "2D mask rows have different lengths".into(),
            ));
        }
        Self::new(arity, lo, rows.len(), cols, rows.concat())
    }

    /// The outer product `u(z1)·v(z2)`, arity of `u`.
    pub fn outer(u: &Mask1, v: &Mask1) -> Mask2 {
        let mut c = Vec::with_capacity(u.len() * v.len());
        for &a in &u.coeffs {
            for &b in &v.coeffs {
                c.push(a * b);
            }
        }
        Mask2 {
            arity: u.arity,
            lo: [u.lo, v.lo],
            rows: u.len(),
            cols: v.len(),
            coeffs: c,
        }
    }

    /// Highest exponents `[hi1, hi2]`.
    pub fn hi(&self) -> [i64; 2] {
        [
            self.lo[0] + self.rows as i64 - 1,
            self.lo[1] + self.cols as i64 - 1,
        ]
    }

    /// `a_{l1,l2}`, zero outside the stored box.
    pub fn coeff(&self, l1: i64, l2: i64) -> f64 {
        let k1 = l1 - self.lo[0];
        let k2 = l2 - self.lo[1];
        if k1 < 0 || k2 < 0 || k1 >= self.rows as i64 || k2 >= self.cols as i64 {
            0.0
        } else {
            self.coeffs[k1 as usize * self.cols + k2 as usize]
        }
    }

    /// The product `a·b`; the result keeps `self`'s arity.
    pub fn mul(&self, other: &Mask2) -> Mask2 {
        let rows = self.rows + other.rows - 1;
        let cols = self.cols + other.cols - 1;
        let mut c = vec![0.0; rows * cols];
        for i1 in 0..self.rows {
            for i2 in 0..self.cols {
                let a = self.coeffs[i1 * self.cols + i2];
                for j1 in 0..other.rows {
                    for j2 in 0..other.cols {
                        c[(i1 + j1) * cols + i2 + j2] += a * other.coeffs[j1 * other.cols + j2];
                    }
                }
            }
        }
        Mask2 {
            arity: self.arity,
            lo: [self.lo[0] + other.lo[0], self.lo[1] + other.lo[1]],
            rows,
            cols,
            coeffs: c,
        }
    }

    /// The integer power `a^k`.
    pub fn pow(&self, k: u32) -> Mask2 {
        let mut out = Mask2 {
            arity: self.arity,
            lo: [0, 0],
            rows: 1,
            cols: 1,
            coeffs: vec![1.0],
        };
        for _ in 0..k {
            out = out.mul(self);
        }
        out
    }

    /// `a(z1^s, z2^s)`.
    pub fn upsample(&self, s: usize) -> Mask2 {
        let s = s.max(1);
        let rows = (self.rows - 1) * s + 1;
        let cols = (self.cols - 1) * s + 1;
        let mut c = vec![0.0; rows * cols];
        for k1 in 0..self.rows {
            for k2 in 0..self.cols {
                c[k1 * s * cols + k2 * s] = self.coeffs[k1 * self.cols + k2];
            }
        }
        Mask2 {
            arity: self.arity,
            lo: [self.lo[0] * s as i64, self.lo[1] * s as i64],
            rows,
            cols,
            coeffs: c,
        }
    }

    /// `a(z1,z2)·b(z1^r, z2^r)`: the step of `first` followed by the step of `self`,
    /// as one mask of arity `r·r_b` (see [`Mask1::compose`]).
    pub fn compose(&self, first: &Mask2) -> Mask2 {
        let mut m = self.mul(&first.upsample(self.arity));
        m.arity = self.arity * first.arity;
        m
    }

    /// The fused mask of doing `self` first and then `next`.
    pub fn then(&self, next: &Mask2) -> Mask2 {
        next.compose(self)
    }

    /// The taps of the phase pair `(p1, p2)`.
    pub fn phase(&self, p1: usize, p2: usize) -> Phase2 {
        let r = self.arity as i64;
        let hi = self.hi();
        let t_lo1 = -floor_div(-(self.lo[0] - p1 as i64), r);
        let t_hi1 = floor_div(hi[0] - p1 as i64, r);
        let t_lo2 = -floor_div(-(self.lo[1] - p2 as i64), r);
        let t_hi2 = floor_div(hi[1] - p2 as i64, r);
        let rows = (t_hi1 - t_lo1 + 1).max(0) as usize;
        let cols = (t_hi2 - t_lo2 + 1).max(0) as usize;
        let mut taps = Vec::with_capacity(rows * cols);
        for t1 in t_lo1..=t_hi1 {
            for t2 in t_lo2..=t_hi2 {
                taps.push(self.coeff(p1 as i64 + r * t1, p2 as i64 + r * t2));
            }
        }
        Phase2 {
            p: [p1, p2],
            t_lo: [t_lo1, t_lo2],
            rows,
            cols,
            taps,
        }
    }

    /// Sum of each phase pair, indexed `[p1 * r + p2]`.
    pub fn phase_sums(&self) -> Vec<f64> {
        let r = self.arity;
        let mut s = vec![0.0; r * r];
        for k1 in 0..self.rows {
            let p1 = (self.lo[0] + k1 as i64).rem_euclid(r as i64) as usize;
            for k2 in 0..self.cols {
                let p2 = (self.lo[1] + k2 as i64).rem_euclid(r as i64) as usize;
                s[p1 * r + p2] += self.coeffs[k1 * self.cols + k2];
            }
        }
        s
    }

    /// Ok when every phase pair sums to 1 (within [`SUM_RULE_TOL`]).
    pub fn check_sum_rules(&self) -> Result<()> {
        let r = self.arity;
        for (k, s) in self.phase_sums().into_iter().enumerate() {
            if (s - 1.0).abs() > SUM_RULE_TOL {
                return Err(Error::SumRules {
                    detail: format!(
                        "phase pair ({}, {}) of the arity-{r} 2D mask sums to {s}",
                        k / r,
                        k % r
                    ),
                });
            }
        }
        Ok(())
    }

    /// The centre along each axis (`τ` of the marginal masks; see [`Mask1::centre`]).
    pub fn centre(&self) -> [f64; 2] {
        let (u, v) = self.marginals();
        [u.centre(), v.centre()]
    }

    /// The marginal masks `a(z1, 1)` and `a(1, z2)` (each divided by r so a
    /// sum-rule mask gives sum-rule marginals).
    pub fn marginals(&self) -> (Mask1, Mask1) {
        let r = self.arity as f64;
        let mut u = vec![0.0; self.rows];
        let mut v = vec![0.0; self.cols];
        for (k1, row) in self.coeffs.chunks(self.cols).enumerate() {
            for (k2, &c) in row.iter().enumerate() {
                u[k1] += c / r;
                v[k2] += c / r;
            }
        }
        (
            Mask1 {
                arity: self.arity,
                lo: self.lo[0],
                coeffs: u,
            },
            Mask1 {
                arity: self.arity,
                lo: self.lo[1],
                coeffs: v,
            },
        )
    }

    /// The largest absolute coefficient.
    pub fn max_abs(&self) -> f64 {
        self.coeffs.iter().fold(0.0, |m, c| m.max(c.abs()))
    }

    /// If the mask is rank 1 (`a = u(z1)·v(z2)`, within [`FACTOR_TOL`] of its
    /// largest entry), its factors, scaled so that each sums to `r` (both satisfy
    /// the sum rules when `self` does).
    pub fn rank1_factors(&self) -> Option<(Mask1, Mask1)> {
        let max = self.max_abs();
        if max == 0.0 {
            return None;
        }
        let piv = self
            .coeffs
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))?
            .0;
        let (pi, pj) = (piv / self.cols, piv % self.cols);
        let pv = self.coeffs[piv];
        let u: Vec<f64> = (0..self.rows)
            .map(|i| self.coeffs[i * self.cols + pj])
            .collect();
        let v: Vec<f64> = (0..self.cols)
            .map(|j| self.coeffs[pi * self.cols + j] / pv)
            .collect();
        for (row, ui) in self.coeffs.chunks(self.cols).zip(&u) {
            for (a, vj) in row.iter().zip(&v) {
                if (a - ui * vj).abs() > FACTOR_TOL * max {
                    return None;
                }
            }
        }
        let su: f64 = u.iter().sum();
        let r = self.arity as f64;
        if su.abs() < SUM_RULE_TOL {
            return None;
        }
        let s = r / su;
        Some((
            Mask1 {
                arity: self.arity,
                lo: self.lo[0],
                coeffs: u.iter().map(|x| x * s).collect(),
            },
            Mask1 {
                arity: self.arity,
                lo: self.lo[1],
                coeffs: v.iter().map(|x| x / s).collect(),
            },
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{refine, Backend, Boundary, Grid, Job, Scheme};

    /// A mask 1e-10 away from rank 1 is not run through rank-1 factors: the
    /// fast CPU backend then matches the f64 reference to 1e-12 (through
    /// the factors it was 1e-10 off), while exact outer products built in
    /// doubles still factor.
    #[test]
    fn near_rank1_masks_are_not_separable() {
        let rows = vec![
            vec![0.2500000001, 0.5, 0.25],
            vec![0.5, 1.0, 0.5],
            vec![0.2499999999, 0.5, 0.25],
        ];
        let near = Mask2::from_rows(2, [0, 0], &rows).expect("mask");
        assert!(near.rank1_factors().is_none());
        let u = [0.1, 0.7, 1.1, 0.1];
        let v = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0, 1.0 / 3.0];
        let outer: Vec<Vec<f64>> = u
            .iter()
            .map(|a| v.iter().map(|b| a * b).collect())
            .collect();
        let exact = Mask2::from_rows(2, [0, 0], &outer).expect("mask");
        assert!(exact.rank1_factors().is_some());
        let mut values = vec![0.0; 81];
        values[40] = 1e6;
        let grid = Grid::new(9, 9, 1, values).expect("grid");
        let scheme = Scheme::Custom(crate::scheme::CustomMasks::Grid(vec![near]));
        let job = Job::new(grid, scheme, 1, Boundary::Periodic);
        let got = refine(&job, Backend::Cpu).expect("cpu");
        let want = refine(&job, Backend::Reference).expect("reference");
        let (g, w) = (got.levels()[0].values(), want.levels()[0].values());
        let err = g
            .iter()
            .zip(w)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-12 * 1e6, "cpu vs reference: {err}");
    }
}
