//! Subdivision schemes: each yields the mask of every level and knows its arity.
//!
//! - [`Scheme::Binary`]: the family P(m, n, μ) of paper 000 (SPEC §2.1) on curves,
//!   and its bivariate form `α(z1)^m γ_μ(z1) · β(z2)^n γ_μ(z2)` on grids (SPEC §2.2).
//! - [`Scheme::Ternary`]: the 4-point non-stationary interpolating scheme of
//!   paper 002 from β0 (SPEC §2.3), tensor product on grids.
//! - [`Scheme::Custom`]: masks from a JSON file ([`crate::custom`]).

use crate::boundary::AxisMask;
use crate::error::{Error, Result};
use crate::mask::{Mask1, Mask2};

/// Largest `m` accepted for P(m, n, μ): keeps masks short enough for one GPU pass.
pub const MAX_M: u32 = 32;
/// Largest `n` accepted for P(m, n, μ).
pub const MAX_N: u32 = 16;

/// A subdivision scheme.
#[derive(Debug, Clone, PartialEq)]
pub enum Scheme {
    /// P(m, n, μ) (binary, stationary).
    Binary {
        /// Power of α.
        m: u32,
        /// Power of β.
        n: u32,
        /// Tension μ.
        mu: f64,
    },
    /// Ternary 4-point non-stationary interpolating scheme.
    Ternary {
        /// Initial tension β0 ∈ [−2, ∞) \ {−1}.
        beta0: f64,
    },
    /// User masks, one per level with the last one repeating.
    Custom(CustomMasks),
}

/// Custom masks: all 1D or all 2D, of one arity.
#[derive(Debug, Clone, PartialEq)]
pub enum CustomMasks {
    /// Univariate masks (curves; tensor product on grids).
    Curve(Vec<Mask1>),
    /// Bivariate masks (grids only).
    Grid(Vec<Mask2>),
}

/// The parameters of one ternary level (step `k → k+1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TernaryLevel {
    /// β_{k+1}.
    pub beta: f64,
    /// γ_{k+1}.
    pub gamma: f64,
    /// (α0, α1, α2, α3).
    pub weights: [f64; 4],
}

fn lin(c: &[f64]) -> Mask1 {
    Mask1 {
        arity: 2,
        lo: 0,
        coeffs: c.to_vec(),
    }
}

/// α(z) = (1+z)/2.
pub fn alpha() -> Mask1 {
    lin(&[0.5, 0.5])
}

/// β(z) = ((1+z)/2)·(−z²/8 + 10z/8 − 1/8).
pub fn beta() -> Mask1 {
    alpha().mul(&lin(&[-1.0 / 8.0, 10.0 / 8.0, -1.0 / 8.0]))
}

/// γ_μ(z) = ((1+z)/2)³·(8μz² + (2 − 16μ)z + 8μ).
pub fn gamma(mu: f64) -> Mask1 {
    alpha()
        .pow(3)
        .mul(&lin(&[8.0 * mu, 2.0 - 16.0 * mu, 8.0 * mu]))
}

/// Checks P(m, n, μ)'s parameters.
pub fn check_binary(m: u32, n: u32, mu: f64) -> Result<()> {
    if !mu.is_finite() {
        return Err(Error::param("mu", mu, "μ must be a finite real number"));
    }
    if m > MAX_M {
        return Err(Error::param("m", m, format!("m must be at most {MAX_M}")));
    }
    if n > MAX_N {
        return Err(Error::param("n", n, format!("n must be at most {MAX_N}")));
    }
    Ok(())
}

/// q_{m,n,μ}(z) = α^m β^n γ_μ: `m + 3n + 6` coefficients, exponents `0 ..= m + 3n + 5`.
pub fn binary_mask(m: u32, n: u32, mu: f64) -> Mask1 {
    alpha().pow(m).mul(&beta().pow(n)).mul(&gamma(mu))
}

/// The two factors of the bivariate q_{m,n,μ}(z1, z2): `(α^m γ_μ)(z1)` and `(β^n γ_μ)(z2)`.
pub fn bivariate_factors(m: u32, n: u32, mu: f64) -> (Mask1, Mask1) {
    (
        alpha().pow(m).mul(&gamma(mu)),
        beta().pow(n).mul(&gamma(mu)),
    )
}

/// The bivariate mask of SPEC §2.2 (paper 000 eq. 10).
pub fn bivariate_mask(m: u32, n: u32, mu: f64) -> Mask2 {
    let (u, v) = bivariate_factors(m, n, mu);
    Mask2::outer(&u, &v)
}

/// Checks β0 ∈ [−2, ∞) \ {−1}.
pub fn check_beta0(beta0: f64) -> Result<()> {
    if !beta0.is_finite() {
        return Err(Error::param("beta0", beta0, "β0 must be finite"));
    }
    if beta0 < -2.0 {
        return Err(Error::param(
            "beta0",
            crate::error::echo_number(beta0),
            "β0 must be at least −2 (β1 = sqrt(2 + β0) must be real)",
        ));
    }
    if beta0 == -1.0 {
        return Err(Error::param(
            "beta0",
            crate::error::echo_number(beta0),
            "β0 = −1 is singular (β1 = 1 makes γ1 = −1/(3(1 − β1²)(1 + β1)) infinite)",
        ));
    }
    Ok(())
}

/// The parameters of the first `levels` ternary steps from β0, evaluated in f64
/// exactly as SPEC §2.3 writes them.
pub fn ternary_levels(beta0: f64, levels: usize) -> Vec<TernaryLevel> {
    let mut b = beta0;
    (0..levels)
        .map(|_| {
            b = (2.0 + b).sqrt();
            let g = -1.0 / (3.0 * (1.0 - b * b) * (1.0 + b));
            TernaryLevel {
                beta: b,
                gamma: g,
                weights: ternary_weights(g),
            }
        })
        .collect()
}

/// (α0, α1, α2, α3) for a given γ.
pub fn ternary_weights(g: f64) -> [f64; 4] {
    [
        (-90.0 * g - 1.0) / 60.0,
        (90.0 * g + 43.0) / 60.0,
        (90.0 * g + 17.0) / 60.0,
        (-90.0 * g + 1.0) / 60.0,
    ]
}

/// The ternary mask for γ: symmetric, exponents −5..=5 (SPEC §2.3).
pub fn ternary_mask(g: f64) -> Mask1 {
    let [a0, a1, a2, a3] = ternary_weights(g);
    Mask1 {
        arity: 3,
        lo: -5,
        coeffs: vec![a3, a0, 0.0, a2, a1, 1.0, a1, a2, 0.0, a0, a3],
    }
}

impl Scheme {
    /// P(m, n, μ), validated.
    pub fn binary(m: u32, n: u32, mu: f64) -> Result<Self> {
        check_binary(m, n, mu)?;
        Ok(Scheme::Binary { m, n, mu })
    }

    /// The ternary scheme from β0, validated.
    pub fn ternary(beta0: f64) -> Result<Self> {
        check_beta0(beta0)?;
        Ok(Scheme::Ternary { beta0 })
    }

    /// The refinement factor.
    pub fn arity(&self) -> usize {
        match self {
            Scheme::Binary { .. } => 2,
            Scheme::Ternary { .. } => 3,
            Scheme::Custom(CustomMasks::Curve(v)) => v[0].arity,
            Scheme::Custom(CustomMasks::Grid(v)) => v[0].arity,
        }
    }

    /// Whether every level uses the same mask.
    pub fn is_stationary(&self) -> bool {
        match self {
            Scheme::Binary { .. } => true,
            Scheme::Ternary { beta0 } => *beta0 == 2.0,
            Scheme::Custom(CustomMasks::Curve(v)) => v.len() == 1,
            Scheme::Custom(CustomMasks::Grid(v)) => v.len() == 1,
        }
    }

    /// Whether the scheme can refine curves (custom 2D masks cannot).
    pub fn supports_curves(&self) -> bool {
        !matches!(self, Scheme::Custom(CustomMasks::Grid(_)))
    }

    /// The mask of the step from level `level` to `level + 1` on curves.
    pub fn curve_mask(&self, level: usize) -> Result<Mask1> {
        match self {
            Scheme::Binary { m, n, mu } => Ok(binary_mask(*m, *n, *mu)),
            Scheme::Ternary { beta0 } => {
                let p = ternary_levels(*beta0, level + 1);
                Ok(ternary_mask(p[level].gamma))
            }
            Scheme::Custom(CustomMasks::Curve(v)) => Ok(v[level.min(v.len() - 1)].clone()),
            Scheme::Custom(CustomMasks::Grid(_)) => Err(Error::Shape(
                "this custom mask is 2D: use it with --grid".into(),
            )),
        }
    }

    /// The masks of the first `levels` curve steps.
    pub fn curve_masks(&self, levels: usize) -> Result<Vec<Mask1>> {
        if let Scheme::Ternary { beta0 } = self {
            return Ok(ternary_levels(*beta0, levels)
                .iter()
                .map(|p| ternary_mask(p.gamma))
                .collect());
        }
        (0..levels).map(|k| self.curve_mask(k)).collect()
    }

    /// If the grid mask of this level is a tensor/outer product, its two factors
    /// (axis 0 with `z1`, axis 1 with `z2`).
    pub fn grid_factors(&self, level: usize) -> Option<(Mask1, Mask1)> {
        match self {
            Scheme::Binary { m, n, mu } => Some(bivariate_factors(*m, *n, *mu)),
            Scheme::Ternary { .. } | Scheme::Custom(CustomMasks::Curve(_)) => {
                let a = self.curve_mask(level).ok()?;
                Some((a.clone(), a))
            }
            Scheme::Custom(CustomMasks::Grid(v)) => v[level.min(v.len() - 1)].rank1_factors(),
        }
    }

    /// The mask of the step from level `level` to `level + 1` on grids.
    pub fn grid_mask(&self, level: usize) -> Result<Mask2> {
        match self {
            Scheme::Custom(CustomMasks::Grid(v)) => Ok(v[level.min(v.len() - 1)].clone()),
            _ => {
                let (u, v) = self
                    .grid_factors(level)
                    .expect("univariate schemes have factors");
                Ok(Mask2::outer(&u, &v))
            }
        }
    }

    /// The masks of the first `levels` grid steps. The ternary tensions are
    /// computed once for the whole job ([`Scheme::grid_factors_all`]), not
    /// from β0 again at every level.
    pub fn grid_masks(&self, levels: usize) -> Result<Vec<Mask2>> {
        match self {
            Scheme::Custom(CustomMasks::Grid(_)) => {
                (0..levels).map(|k| self.grid_mask(k)).collect()
            }
            _ => Ok(self
                .grid_factors_all(levels)
                .iter()
                .map(|f| {
                    let (u, v) = f.as_ref().expect("univariate schemes have factors");
                    Mask2::outer(u, v)
                })
                .collect()),
        }
    }

    /// [`Scheme::grid_factors`] of the first `levels` levels, with the
    /// ternary β, γ sequence run once (O(levels), not O(levels²)).
    pub fn grid_factors_all(&self, levels: usize) -> Vec<Option<(Mask1, Mask1)>> {
        match self {
            Scheme::Ternary { .. } | Scheme::Custom(CustomMasks::Curve(_)) => self
                .curve_masks(levels)
                .map(|v| v.into_iter().map(|a| Some((a.clone(), a))).collect())
                .unwrap_or_else(|_| vec![None; levels]),
            _ => (0..levels).map(|k| self.grid_factors(k)).collect(),
        }
    }

    /// A one-line description for logs, captions and legends.
    pub fn describe(&self) -> String {
        match self {
            Scheme::Binary { m, n, mu } => {
                format!("binary P({m},{n},{})", crate::error::echo_number(*mu))
            }
            Scheme::Ternary { beta0 } => {
                format!("ternary 4-point, β0={}", crate::error::echo_number(*beta0))
            }
            Scheme::Custom(CustomMasks::Curve(v)) => format!(
                "custom 1D arity-{} ({} level mask{})",
                v[0].arity,
                v.len(),
                if v.len() == 1 { "" } else { "s" }
            ),
            Scheme::Custom(CustomMasks::Grid(v)) => format!(
                "custom 2D arity-{} ({} level mask{})",
                v[0].arity,
                v.len(),
                if v.len() == 1 { "" } else { "s" }
            ),
        }
    }
}

impl Scheme {
    /// The likely cause of huge or non-finite values under this scheme, and
    /// what to do ([`Error::TapOutOfRange`], [`Error::NonFiniteOutput`]).
    pub fn overflow_hint(&self) -> String {
        match self {
            Scheme::Binary { mu, .. } => format!(
                "the values overflowed: the tension μ = {} makes the mask's taps about 8|μ|; use a smaller |μ|",
                crate::error::echo_number(*mu)
            ),
            Scheme::Ternary { beta0 } => format!(
                "the tension is out of range: β0 = {} drives β_k towards ±1, where γ = −1/(3(1 − β²)(1 + β)) blows up; choose β0 further from −1",
                crate::error::echo_number(*beta0)
            ),
            Scheme::Custom(_) => "the values overflowed: the mask's taps or the data are too large".into(),
        }
    }
}

impl From<&Mask1> for AxisMask {
    fn from(m: &Mask1) -> Self {
        AxisMask {
            arity: m.arity,
            lo: m.lo,
            hi: m.hi(),
            centre: m.centre(),
        }
    }
}

impl Mask2 {
    /// The per-axis shapes `[axis 0, axis 1]` for [`crate::boundary::axis_steps`].
    pub fn axis_masks(&self) -> [AxisMask; 2] {
        let c = self.centre();
        let hi = self.hi();
        [
            AxisMask {
                arity: self.arity,
                lo: self.lo[0],
                hi: hi[0],
                centre: c[0],
            },
            AxisMask {
                arity: self.arity,
                lo: self.lo[1],
                hi: hi[1],
                centre: c[1],
            },
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The once-per-job ternary sequence gives exactly the masks the
    /// per-level definition does (β_{k+1} = sqrt(2 + β_k) from β0 each time).
    #[test]
    fn grid_masks_run_the_ternary_sequence_once_with_the_same_result() {
        let s = Scheme::ternary(-1.7).unwrap();
        let all = s.grid_masks(9).unwrap();
        let factors = s.grid_factors_all(9);
        let mut b = -1.7f64;
        for (k, (m, f)) in all.iter().zip(&factors).enumerate() {
            b = (2.0 + b).sqrt();
            let g = -1.0 / (3.0 * (1.0 - b * b) * (1.0 + b));
            let u = ternary_mask(g);
            assert_eq!(*m, Mask2::outer(&u, &u), "level {k}");
            assert_eq!(f.as_ref().unwrap().0, u, "level {k}");
            assert_eq!(*m, s.grid_mask(k).unwrap(), "level {k}");
        }
    }
}
