//! One fused pass as data ([`Pass1`], [`Pass2`], [`Stencil2`]), the table
//! limits a pass must keep ([`FuseLimits`]), which boundaries fuse, the
//! step of a fused group and the cost model that [`super`] groups levels by
//! (the module docs there).

use super::window::Window;
use crate::boundary::{AxisStep, Boundary};
use crate::mask::{Mask1, Mask2};
use std::ops::Range;

/// Cost of moving one value through memory, in multiply-adds (see the module docs).
pub const MEM_WEIGHT: f64 = 8.0;
/// Cost of one tap of the general 2D kernel relative to one of the
/// row/column passes (see the module docs).
pub const GENERAL_TAP_WEIGHT: f64 = 4.0;
/// Largest composite arity (phases per axis) a fused pass may have.
pub const MAX_FUSED_ARITY: usize = 4096;
/// Largest window (taps per phase) along one axis, and of a general 2D pass
/// (rows × cols of the window).
pub const MAX_WINDOW_TAPS: usize = 256;
/// Largest tap table (phases × window) a pass may need, per axis for
/// separable passes, all phase pairs for general 2D ones.
pub const MAX_TABLE: usize = 1 << 16;

/// The tables a fused pass may need, per backend: the CPU loops over any
/// table; the GPU kernels unroll theirs, so they keep them small.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FuseLimits {
    /// Largest composite arity along one axis.
    pub max_arity: usize,
    /// Largest number of phase pairs (arity²) of a general 2D pass.
    pub max_phases_2d: usize,
    /// Largest window along one axis, and of a general 2D pass.
    pub max_window: usize,
    /// Largest tap table (phases × window).
    pub max_table: usize,
    /// What one tap of a low-rank pass (more than one term) costs in the
    /// model, in percent of a multiply-add (see the module docs).
    pub low_rank_tap_pct: u32,
    /// Whether a row/column pass keeps its intermediate rows in the cache
    /// (the CPU's banded pass), so they cost no memory traffic in the model
    /// and the terms' column passes read each input row once.
    pub banded: bool,
}

impl FuseLimits {
    /// The CPU backend's limits ([`MAX_FUSED_ARITY`], [`MAX_WINDOW_TAPS`], [`MAX_TABLE`]).
    pub const CPU: FuseLimits = FuseLimits {
        max_arity: MAX_FUSED_ARITY,
        max_phases_2d: MAX_FUSED_ARITY * MAX_FUSED_ARITY,
        max_window: MAX_WINDOW_TAPS,
        max_table: MAX_TABLE,
        // Banded passes (intermediates in the cache) make every tap count
        // as one: W6 measured 19–20 ms level by level (2 terms) against
        // 25–29 ms fused (8 terms), as the plain model says (before the
        // levels were chained, which made level by level 10 ms).
        low_rank_tap_pct: 100,
        banded: true,
    };
    /// The GPU kernels' limits: one group of phase accumulators
    /// (`MAX_PHASES` = 16) and tables that unroll into a few thousand
    /// multiply-adds.
    pub const GPU: FuseLimits = FuseLimits {
        max_arity: 16,
        max_phases_2d: 16,
        max_window: 64,
        max_table: 2048,
        // Every tap is a lane-by-lane load on lavapipe: W6 measured 548 ms
        // level by level against 713 ms fused (kernels, before the column
        // pass loaded each input once for all terms), as the plain model says.
        low_rank_tap_pct: 100,
        banded: false,
    };

    pub(super) fn window_ok(&self, w: &Window) -> bool {
        w.arity <= self.max_arity && w.taps <= self.max_window && w.arity * w.taps <= self.max_table
    }
}

/// Whether every group of levels under `boundary` may be fused (periodic and
/// trim; see the module docs). Extrapolate re-extends every level's ends, so
/// its levels run one by one; reflect fuses only the groups that
/// [`super::reflect_fuses`] / [`super::reflect_fuses_2d`] accept.
pub fn fusable(boundary: Boundary) -> bool {
    !matches!(boundary, Boundary::Extrapolate | Boundary::Reflect)
}

/// Whether some groups of levels under `boundary` may be fused.
pub(super) fn may_fuse(boundary: Boundary) -> bool {
    fusable(boundary) || boundary == Boundary::Reflect
}

/// The most levels a group may cover under `boundary`: `max_group` (at
/// least 1) where some groups fuse, else 1.
pub(super) fn group_limit(boundary: Boundary, max_group: usize) -> usize {
    if may_fuse(boundary) {
        max_group.max(1)
    } else {
        1
    }
}

/// The step of a fused group along one axis: from the first level's input
/// to the last level's output, for a composite with exponents `lo..=hi` of
/// arity `arity`. Only for [`fusable`] boundaries (no ghosts).
pub fn fused_step(first: &AxisStep, last: &AxisStep, arity: usize, lo: i64, hi: i64) -> AxisStep {
    debug_assert!(
        first.ghost_lo + first.ghost_hi == 0,
        "extrapolate steps do not fuse"
    );
    let r = arity as i64;
    let n = first.n_in as i64;
    let (start, n_out) = if first.wraps() {
        (0, arity * first.n_in)
    } else {
        let f = hi - r + 1;
        (f, (r * n + lo - 1 - f + 1).max(0) as usize)
    };
    debug_assert_eq!(
        n_out, last.n_out,
        "fused trim must keep the level-by-level outputs"
    );
    AxisStep {
        n_in: first.n_in,
        ghost_lo: 0,
        ghost_hi: 0,
        first: start,
        n_out,
        ext: first.ext,
    }
}

/// One pass over a curve: levels `levels` fused into `mask` (arity `r^k`).
#[derive(Debug, Clone, PartialEq)]
pub struct Pass1 {
    /// The plan levels this pass covers.
    pub levels: Range<usize>,
    /// The composite mask.
    pub mask: Mask1,
    /// The index bookkeeping of the whole group.
    pub step: AxisStep,
}

/// The stencil of one grid pass.
#[derive(Debug, Clone, PartialEq)]
pub enum Stencil2 {
    /// `u(z1)·v(z2)`: a pass along the columns (axis 1, `v`) of every input
    /// row, then one along the rows (axis 0, `u`).
    Separable {
        /// The factor along axis 0 (`z1`).
        rows: Mask1,
        /// The factor along axis 1 (`z2`).
        cols: Mask1,
    },
    /// `Σ_k u_k(z1)·v_k(z2)`, a low-rank mask ([`crate::lowrank`]): each
    /// term `(u_k, v_k)` runs as a [`Stencil2::Separable`] column pass, and
    /// one row pass sums the terms. All terms share one box (arity, `lo`,
    /// length per axis), so they share windows, padding and steps.
    LowRank {
        /// The terms `(u_k, v_k)`, at most [`crate::lowrank::MAX_TERMS`].
        terms: Vec<(Mask1, Mask1)>,
    },
    /// A general 2D mask.
    General(Mask2),
}

impl Stencil2 {
    /// The arity of the pass.
    pub fn arity(&self) -> usize {
        match self {
            Stencil2::Separable { rows, .. } => rows.arity,
            Stencil2::LowRank { terms } => terms[0].0.arity,
            Stencil2::General(m) => m.arity,
        }
    }

    /// Exponent ranges `[(lo1, hi1), (lo2, hi2)]`.
    pub fn extents(&self) -> [(i64, i64); 2] {
        match self {
            Stencil2::Separable { rows, cols } => [(rows.lo, rows.hi()), (cols.lo, cols.hi())],
            Stencil2::LowRank { terms } => {
                let (u, v) = &terms[0];
                [(u.lo, u.hi()), (v.lo, v.hi())]
            }
            Stencil2::General(m) => {
                let hi = m.hi();
                [(m.lo[0], hi[0]), (m.lo[1], hi[1])]
            }
        }
    }

    /// The centre `τ` along each axis ([`Mask1::centre`], [`Mask2::centre`]).
    pub fn centre(&self) -> [f64; 2] {
        match self {
            Stencil2::Separable { rows, cols } => [rows.centre(), cols.centre()],
            Stencil2::LowRank { .. } | Stencil2::General(_) => self.composite().centre(),
        }
    }

    /// The whole 2D mask the pass applies (the outer product, or the sum of
    /// the terms, for the factored stencils).
    pub fn composite(&self) -> Mask2 {
        match self {
            Stencil2::Separable { rows, cols } => Mask2::outer(rows, cols),
            Stencil2::LowRank { terms } => crate::lowrank::compose_terms(terms),
            Stencil2::General(m) => m.clone(),
        }
    }

    /// The windows along each axis.
    pub fn windows(&self) -> [Window; 2] {
        let r = self.arity();
        let [(a, b), (c, d)] = self.extents();
        [Window::new(r, a, b), Window::new(r, c, d)]
    }
}

/// One pass over a grid: levels `levels` fused into `stencil`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pass2 {
    /// The plan levels this pass covers.
    pub levels: Range<usize>,
    /// The composite stencil.
    pub stencil: Stencil2,
    /// The index bookkeeping of the whole group, `[rows, cols]`.
    pub steps: [AxisStep; 2],
}

/// Estimated cost of a curve pass, in multiply-adds per component (module docs).
pub fn curve_pass_cost(pass: &Pass1) -> f64 {
    let w = Window::of(&pass.mask);
    let (p, q) = (pass.step.n_out as f64, pass.step.n_ext() as f64);
    p * w.taps as f64 + MEM_WEIGHT * (p + q)
}

/// Estimated cost of a grid pass, in multiply-adds per component (module
/// docs), for the CPU ([`grid_pass_cost_within`] with [`FuseLimits::CPU`]).
pub fn grid_pass_cost(pass: &Pass2) -> f64 {
    grid_pass_cost_within(pass, &FuseLimits::CPU)
}

/// [`grid_pass_cost`] on the target of `limits`
/// ([`FuseLimits::low_rank_tap_pct`]).
pub fn grid_pass_cost_within(pass: &Pass2, limits: &FuseLimits) -> f64 {
    let [sr, sc] = &pass.steps;
    let [w1, w2] = pass.stencil.windows();
    let out = sr.n_out as f64 * sc.n_out as f64;
    let input = sr.n_ext() as f64 * sc.n_ext() as f64;
    let mid = sr.n_in as f64 * sc.n_out as f64;
    // k column passes (each reading the input and writing its intermediate)
    // and one row pass reading the k intermediates and writing the output once.
    // Banded (the CPU): the intermediates stay in the cache and the terms
    // share each input row, so only the input and the output move.
    let factored = |k: f64, tap: f64| {
        let moved = if limits.banded {
            input + out
        } else {
            k * input + 2.0 * k * mid + out
        };
        tap * k * (mid * w2.taps as f64 + out * w1.taps as f64) + MEM_WEIGHT * moved
    };
    match &pass.stencil {
        Stencil2::Separable { .. } => factored(1.0, 1.0),
        Stencil2::LowRank { terms } => factored(
            terms.len() as f64,
            f64::from(limits.low_rank_tap_pct) / 100.0,
        ),
        Stencil2::General(_) => {
            GENERAL_TAP_WEIGHT * out * (w1.taps * w2.taps) as f64 + MEM_WEIGHT * (input + out)
        }
    }
}
