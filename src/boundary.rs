//! Boundary modes and the index bookkeeping of one refinement step along one axis.
//!
//! Every backend uses the same [`AxisStep`]: the input is first extended by
//! `ghost_lo`/`ghost_hi` ghost points (extrapolate and reflect), then outputs
//! `first ..= first + n_out − 1` of the extended array's refinement are computed
//! (in extended fine indices), reading inputs `(i − l)/r`.
//!
//! **Where an extended index lands** is decided in one place, [`land`] (with
//! [`reach`], its image over a window, for the tilers): the fast CPU
//! backend, the tilers of every backend, the streamer and the GPU host read
//! it, and `shaders/shared/boundary.wgsl` is its WGSL twin (same
//! [`Extension`] codes, generated into the shader prelude by
//! [`crate::gpu::prelude`]). Adding a boundary rule means a new
//! [`Boundary`] variant, its [`one_step`] arm and, if it fills ghosts a new
//! way, an [`Extension`] with its arm here and in the WGSL module. The f64
//! reference deliberately does *not* use this module's index arithmetic.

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
    /// Open, mirrored at the end samples (whole-sample symmetric extension:
    /// `f_{−j} = f_j`, `f_{N−1+j} = f_{N−1−j}`, period `2(N − 1)`), then the
    /// outputs whose parameter `(i − τ)/r` lies in `[0, N − 1]` are kept.
    Reflect,
}

impl Boundary {
    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Boundary::Periodic => "periodic",
            Boundary::Trim => "trim",
            Boundary::Extrapolate => "extrapolate",
            Boundary::Reflect => "reflect",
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
            "reflect" => Ok(Boundary::Reflect),
            _ => Err(Error::param(
                "boundary",
                s,
                "use periodic, trim, extrapolate or reflect",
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
    /// How extended indices outside the input are filled ([`land`]).
    pub ext: Extension,
}

impl AxisStep {
    /// Length of the extended input.
    pub fn n_ext(&self) -> usize {
        self.n_in + self.ghost_lo + self.ghost_hi
    }

    /// Whether input indices wrap modulo `n_in` (periodic).
    pub fn wraps(&self) -> bool {
        self.ext == Extension::Wrap
    }
}

/// How a step fills the extended indices outside its input: the rows of the
/// boundary table ([`land`]). Twin: the `EXT_*` constants of
/// `shaders/shared/boundary.wgsl`, generated from [`Extension::code`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Extension {
    /// Linear ghosts (`extrapolate`); `trim` has none, so it never reads one.
    Linear,
    /// Indices modulo `n_in` (`periodic`); no ghosts.
    Wrap,
    /// Whole-sample mirror about the end points (`reflect`), period `2(n_in − 1)`.
    Mirror,
}

impl Extension {
    /// Every variant, in code order.
    pub const ALL: [Extension; 3] = [Extension::Linear, Extension::Wrap, Extension::Mirror];

    /// The value the GPU kernels receive in their `mode` parameter.
    pub const fn code(self) -> u32 {
        match self {
            Extension::Linear => 0,
            Extension::Wrap => 1,
            Extension::Mirror => 2,
        }
    }

    /// The WGSL constant that names [`Extension::code`].
    pub const fn wgsl_name(self) -> &'static str {
        match self {
            Extension::Linear => "EXT_LINEAR",
            Extension::Wrap => "EXT_WRAP",
            Extension::Mirror => "EXT_MIRROR",
        }
    }
}

/// Where a point of a step's extended input comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Land {
    /// Outside the extended input: only zero taps read it.
    Zero,
    /// Input point `j`.
    Real(usize),
    /// A linear ghost `f_near + k·(f_near − f_far)`.
    Ghost {
        /// The end point.
        near: usize,
        /// Its neighbour.
        far: usize,
        /// How many spacings beyond the end.
        k: f64,
    },
}

/// `x` mirrored into `0..n` about `0` and `n − 1` (whole-sample symmetric
/// extension, period `2(n − 1)`); `0` when `n = 1`.
pub fn mirror(x: i64, n: i64) -> i64 {
    if (0..n).contains(&x) {
        return x;
    }
    let p = 2 * (n - 1);
    if p <= 0 {
        return 0;
    }
    let y = x.rem_euclid(p);
    if y >= n {
        p - y
    } else {
        y
    }
}

/// The boundary table: where extended index `j` of `step` lands.
pub fn land(step: &AxisStep, j: i64) -> Land {
    let n = step.n_in as i64;
    if step.ext == Extension::Wrap {
        return Land::Real(j.rem_euclid(n) as usize);
    }
    if j < 0 || j >= step.n_ext() as i64 {
        return Land::Zero;
    }
    let x = j - step.ghost_lo as i64;
    if (0..n).contains(&x) {
        return Land::Real(x as usize);
    }
    match step.ext {
        Extension::Mirror => Land::Real(mirror(x, n) as usize),
        _ if x < 0 => Land::Ghost {
            near: 0,
            far: 1.min(step.n_in - 1),
            k: -x as f64,
        },
        _ => Land::Ghost {
            near: step.n_in - 1,
            far: step.n_in.saturating_sub(2),
            k: (x - (n - 1)) as f64,
        },
    }
}

/// The input points (`a ..= b`, in input indices) that the extended points
/// `ja ..= jb` (input indices, i.e. extended index minus `ghost_lo`) of
/// `step` read: the halo a tile's window must hold so that a sub-step over
/// it (the tiler's `sub_step`) computes what the whole step computes. Periodic
/// windows stay unwrapped (the caller reads them modulo `n_in`); the others
/// are clamped to the input and widened to cover their ghosts' sources.
pub fn reach(step: &AxisStep, ja: i64, jb: i64) -> (i64, i64) {
    let n = step.n_in as i64;
    let (mut a, mut b) = (ja.max(0), jb.min(n - 1));
    match step.ext {
        Extension::Wrap => return (ja, jb),
        Extension::Linear => {
            // Linear ghosts read the end point and its neighbour.
            if a == 0 {
                b = b.max(1.min(n - 1));
            }
            if b == n - 1 {
                a = a.min((n - 2).max(0));
            }
        }
        Extension::Mirror => {
            // One fold lands on `−x` or `2(n − 1) − x`; a window that folds
            // more than once holds the whole input, and a sub-step over it
            // mirrors exactly as the whole step does.
            if ja < -(n - 1) || jb > 2 * (n - 1) {
                return (0, n - 1);
            }
            if ja < 0 {
                b = b.max(-ja);
            }
            if jb > n - 1 {
                a = a.min(2 * (n - 1) - jb);
            }
        }
    }
    (a, b)
}

/// One step of `n` points under `boundary`, or `None` when the input is too short.
pub fn one_step(boundary: Boundary, n: usize, m: AxisMask) -> Option<AxisStep> {
    let r = m.arity as i64;
    let n_i = n as i64;
    match boundary {
        Boundary::Periodic => Some(AxisStep {
            n_in: n,
            ghost_lo: 0,
            ghost_hi: 0,
            first: 0,
            n_out: m.arity * n,
            ext: Extension::Wrap,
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
                ext: Extension::Linear,
            })
        }
        Boundary::Extrapolate | Boundary::Reflect => {
            if n < 2 {
                return None;
            }
            // Keep i with (i − τ)/r ∈ [0, n − 1]; a small slack absorbs rounding in τ.
            // Reflect's ghosts may outnumber the input (the mirror repeats).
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
                ext: if boundary == Boundary::Reflect {
                    Extension::Mirror
                } else {
                    Extension::Linear
                },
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
    if matches!(boundary, Boundary::Extrapolate | Boundary::Reflect) {
        if let Some(m) = masks
            .iter()
            .find(|m| !(m.centre.is_finite() && m.centre >= m.lo as f64 && m.centre <= m.hi as f64))
        {
            return Err(Error::InvalidMask(format!(
                "{boundary} places outputs by the mask's centre τ = a'(1)/a(1), which is {} for a mask \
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

#[cfg(test)]
mod tests {
    use super::*;

    fn step(n: usize, ext: Extension, ghosts: usize) -> AxisStep {
        AxisStep {
            n_in: n,
            ghost_lo: ghosts,
            ghost_hi: ghosts,
            first: 0,
            n_out: 1,
            ext,
        }
    }

    #[test]
    fn mirror_folds_with_period_two_n_minus_one() {
        // n = 3: … f_2 f_1 | f_0 f_1 f_2 | f_1 f_0 f_1 f_2 …
        let got: Vec<i64> = (-5..=7).map(|x| mirror(x, 3)).collect();
        assert_eq!(got, [1, 0, 1, 2, 1, 0, 1, 2, 1, 0, 1, 2, 1]);
        assert_eq!(mirror(-7, 2), 1);
        assert_eq!(mirror(9, 1), 0);
    }

    #[test]
    fn land_follows_each_rule() {
        let m = step(3, Extension::Mirror, 4);
        // Extended 0..4 are input −4..−1, i.e. mirrored 0, 1, 2, 1.
        let got: Vec<Land> = (0..4).map(|j| land(&m, j)).collect();
        assert_eq!(got, [0, 1, 2, 1].map(Land::Real));
        assert_eq!(land(&m, 100), Land::Zero);
        let l = step(3, Extension::Linear, 2);
        assert_eq!(
            land(&l, 0),
            Land::Ghost {
                near: 0,
                far: 1,
                k: 2.0
            }
        );
        assert_eq!(
            land(&l, 6),
            Land::Ghost {
                near: 2,
                far: 1,
                k: 2.0
            }
        );
        let w = step(3, Extension::Wrap, 0);
        assert_eq!(land(&w, -1), Land::Real(2));
    }

    /// Every point a window's extended indices land on lies in its reach.
    #[test]
    fn reach_covers_every_landing() {
        for ext in [Extension::Linear, Extension::Mirror] {
            for n in 2..7usize {
                let s = step(n, ext, 2 * n + 3);
                let g = s.ghost_lo as i64;
                for ja in -(g)..(n as i64 + g) {
                    for jb in ja..(n as i64 + g) {
                        let (a, b) = reach(&s, ja, jb);
                        for j in ja..=jb {
                            match land(&s, j + g) {
                                Land::Real(x) => assert!((a..=b).contains(&(x as i64))),
                                Land::Ghost { near, far, .. } => {
                                    assert!((a..=b).contains(&(near as i64)));
                                    assert!((a..=b).contains(&(far as i64)));
                                }
                                Land::Zero => {}
                            }
                        }
                    }
                }
            }
        }
    }
}
