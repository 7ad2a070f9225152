//! Boundary modes and the index bookkeeping of one refinement step along one axis.
//!
//! Every backend uses the same [`AxisStep`]: the input is first extended by
//! `ghost_lo`/`ghost_hi` ghost points (extrapolate only), then outputs
//! `first ..= first + n_out − 1` of the extended array's refinement are computed
//! (in extended fine indices), reading inputs `(i − l)/r` — wrapped modulo the
//! length for `periodic`, always in range for `trim` and `extrapolate`.

use crate::error::{Error, Result};
use std::fmt;

/// How the ends of a curve or the edges of a grid are treated (SPEC §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Boundary {
    /// Closed curve / torus: indices taken modulo N; N points → r·N points.
    #[default]
    Periodic,
    /// Open: keep only the fully determined outputs.
    Trim,
    /// Open, extent kept: linear ghost points are added at each end, then the
    /// outputs whose parameter `(i − τ)/r` lies in `[0, N − 1]` are kept.
    Extrapolate,
}

impl Boundary {
    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Periodic => "periodic",
            Boundary::Trim => "trim",
            Boundary::Extrapolate => "extrapolate",
        }
    }
}

impl fmt::Display for Boundary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Boundary {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "periodic" => Ok(Boundary::Periodic),
            "trim" | "open" => Ok(Boundary::Trim),
            "extrapolate" => Ok(Boundary::Extrapolate),
            _ => Err(Error::param(
                "boundary",
                s,
                "use periodic, trim or extrapolate",
            )),
        }
    }
}

/// The shape of a mask along one axis: what [`AxisStep`] needs to know.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMask {
    /// Refinement factor.
    pub arity: usize,
    /// Lowest exponent.
    pub lo: i64,
    /// Highest exponent.
    pub hi: i64,
    /// Centre τ (fine index i sits at coarse coordinate (i − τ)/r).
    pub centre: f64,
}

/// One step along one axis, as data.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AxisStep {
    /// Input points along this axis.
    pub n_in: usize,
    /// Ghost points prepended (extrapolate).
    pub ghost_lo: usize,
    /// Ghost points appended (extrapolate).
    pub ghost_hi: usize,
    /// Fine index (of the extended input) of the first output.
    pub first: i64,
    /// Output points along this axis.
    pub n_out: usize,
    /// Whether input indices wrap modulo `n_in` (periodic).
    pub wrap: bool,
}

impl AxisStep {
    /// Length of the extended input.
    pub fn n_ext(&self) -> usize {
        self.n_in + self.ghost_lo + self.ghost_hi
    }
}

/// Smallest input that `boundary` accepts for one step, or `None` if any does.
fn one_step(boundary: Boundary, n: usize, m: AxisMask) -> Option<AxisStep> {
    let r = m.arity as i64;
    let n_i = n as i64;
    match boundary {
        Boundary::Periodic => Some(AxisStep {
            n_in: n,
            ghost_lo: 0,
            ghost_hi: 0,
            first: 0,
            n_out: m.arity * n,
            wrap: true,
        }),
        Boundary::Trim => {
            // Output i needs j in [ceil((i−hi)/r), floor((i−lo)/r)] ⊂ [0, n): i ∈ [hi−r+1, r·n+lo−1].
            let first = m.hi - r + 1;
            let last = r * n_i + m.lo - 1;
            (last >= first).then(|| AxisStep {
                n_in: n,
                ghost_lo: 0,
                ghost_hi: 0,
                first,
                n_out: (last - first + 1) as usize,
                wrap: false,
            })
        }
        Boundary::Extrapolate => {
            if n < 2 {
                return None;
            }
            // Keep i with (i − τ)/r ∈ [0, n − 1]; a small slack absorbs rounding in τ.
            let eps = 1e-9;
            let i0 = (m.centre - eps).ceil() as i64;
            let i1 = ((r * (n_i - 1)) as f64 + m.centre + eps).floor() as i64;
            if i1 < i0 {
                return None;
            }
            // i0 needs inputs from ceil((i0 − hi)/r) = −floor((hi − i0)/r) on.
            let gl = (m.hi - i0).div_euclid(r).max(0);
            let gh = ((i1 - m.lo).div_euclid(r) - (n_i - 1)).max(0);
            Some(AxisStep {
                n_in: n,
                ghost_lo: gl as usize,
                ghost_hi: gh as usize,
                first: i0 + r * gl,
                n_out: (i1 - i0 + 1) as usize,
                wrap: false,
            })
        }
    }
}

/// The per-level steps along one axis for `levels` levels, or
/// [`Error::TooFewPoints`] naming the smallest input that works.
pub fn axis_steps(
    boundary: Boundary,
    n: usize,
    masks: &[AxisMask],
    axis: &str,
) -> Result<Vec<AxisStep>> {
    if boundary == Boundary::Extrapolate {
        if let Some(m) = masks
            .iter()
            .find(|m| !(m.centre.is_finite() && m.centre >= m.lo as f64 && m.centre <= m.hi as f64))
        {
            return Err(Error::InvalidMask(format!(
                "extrapolate places outputs by the mask's centre τ = a'(1)/a(1), which is {} for a mask \
                 with exponents {}..={} (its coefficients sum to 0 or it is centred outside its support); \
                 use --boundary trim or periodic",
                m.centre, m.lo, m.hi
            )));
        }
    }
    let run = |n0: usize| -> Option<Vec<AxisStep>> {
        let mut steps = Vec::with_capacity(masks.len());
        let mut cur = n0;
        for m in masks {
            let s = one_step(boundary, cur, *m)?;
            cur = s.n_out;
            steps.push(s);
        }
        Some(steps)
    };
    if n > 0 {
        if let Some(s) = run(n) {
            return Ok(s);
        }
    }
    // Output length grows with input length, so the first n that works is the minimum.
    let Some(min) = (1..=1 << 20).find(|&k| run(k).is_some()) else {
        return Err(Error::InvalidMask(format!(
            "no input of up to 2^20 points survives {} {boundary} level(s) of this mask",
            masks.len()
        )));
    };
    Err(Error::TooFewPoints {
        axis: axis.to_string(),
        got: n,
        min,
        boundary: boundary.name().to_string(),
        levels: masks.len(),
    })
}

/// Appends linear ghost points to a strided sequence of `n ≥ 2` points of `dim`
/// components: `f_{−k} = f_0 − k(f_1 − f_0)`, `f_{n−1+k} = f_{n−1} + k(f_{n−1} − f_{n−2})`.
pub fn extend_linear(src: &[f64], dim: usize, ghost_lo: usize, ghost_hi: usize) -> Vec<f64> {
    let n = src.len() / dim;
    let mut out = Vec::with_capacity((n + ghost_lo + ghost_hi) * dim);
    for k in (1..=ghost_lo).rev() {
        for c in 0..dim {
            let f0 = src[c];
            let f1 = src[dim + c];
            out.push(f0 - k as f64 * (f1 - f0));
        }
    }
    out.extend_from_slice(src);
    for k in 1..=ghost_hi {
        for c in 0..dim {
            let a = src[(n - 1) * dim + c];
            let b = src[(n - 2) * dim + c];
            out.push(a + k as f64 * (a - b));
        }
    }
    out
}
