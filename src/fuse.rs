//! Fused levels as plan data: groups of consecutive levels run as one pass.
//!
//! Two steps `G(z) = b(z)F(z^r)` and `H(z) = a(z)G(z^r)` are one step
//! `H(z) = a(z)b(z^r)F(z^{r²})` of arity `r²` ([`Mask1::compose`]); k levels
//! (non-stationary included) compose to one mask of arity `r^k`, so the
//! intermediate levels never touch memory. A [`Pass1`] / [`Pass2`] is such a
//! group: the composite stencil plus the [`AxisStep`] of the whole group, in
//! the same index conventions as one level, so every backend runs a pass
//! exactly as it runs a level.
//!
//! ## Which boundaries fuse
//! - **periodic** composes exactly: wrapping modulo N at every level is
//!   wrapping modulo N once (circular convolutions compose).
//! - **trim** composes exactly too. With `C = b(z)a(z^r)` (arity `r²`,
//!   exponents `lo_b + r·lo_a ..= hi_b + r·hi_a`), the composite trim keeps
//!   `i ∈ [hi_C − r² + 1, r²N + lo_C − 1]`, and level-by-level trim keeps
//!   level-1 indices `[hi_a − r + 1, rN + lo_a − 1]`, then those level-2
//!   indices whose every level-1 source lies in that range: solving the two
//!   inequalities gives the same interval, and on it every source is fully
//!   determined, so the values agree too (tests/cpu/fuse.rs checks it on every
//!   scheme). Groups of trim levels therefore fuse like periodic ones.
//! - **extrapolate** does not fuse: each level adds linear ghosts
//!   extrapolated from *that level's* end points, which are refined values,
//!   not a linear function of the coarse ghosts. The outputs near the ends
//!   differ from any single composite stencil on non-linear data
//!   (tests/cpu/fuse.rs shows the difference), so extrapolate plans keep one pass
//!   per level.
//! - **reflect** fuses exactly when every level of the group but the last
//!   has a whole-sample symmetric mask (palindromic about an integer
//!   centre, per axis on grids): each level's mirror of its own ends then
//!   reproduces the refined mirrored sequence. Half-integer centres (e.g.
//!   `q_{0,0,μ}`) and asymmetric masks do not fuse. The proof, the rule
//!   ([`reflect_fuses`], [`reflect_fuses_2d`]) and the group's step
//!   ([`mirrored_step`]) are in [`reflect`]; tests/cpu/fuse_reflect.rs checks
//!   fused against level by level and shows both counterexamples.
//!
//! ## Cost model (how the group size is picked)
//! The unit is one multiply-add on one component. A pass that computes
//! `P` output points from `Q` input points with a `T`-tap window costs
//! `P·T` taps plus [`MEM_WEIGHT`]` · (P + Q)` for moving its input and output
//! through memory (all times the components D). A separable pass costs its
//! row pass plus its column pass and the memory of the intermediate; a
//! low-rank pass of k terms ([`Stencil2::LowRank`], [`lowrank`]) costs k
//! column passes and one row pass over the k intermediates' rows
//! (`k · taps` per output, written once); on the GPU each column pass reads
//! the input and writes its intermediate, while the CPU's banded pass keeps
//! the intermediates in the cache ([`FuseLimits::banded`]), so only its
//! input and output move. A tap of the general 2D kernel counts
//! [`GENERAL_TAP_WEIGHT`] multiply-adds: its polyphase gather runs several
//! times slower per tap than the row pass's streaming loop over whole rows
//! (W6 on the general kernel, 63 ms for 572 M model units, against W2's
//! separable pass, 8.7 ms for 283 M: 3.6× per unit; their per-level masks
//! share the 7×7 box). Without it the model would keep W6 general. Low-rank
//! taps are weighted per target ([`FuseLimits::low_rank_tap_pct`]). Grouping
//! is a shortest path over the level boundaries (dynamic programming), so the
//! plan is the cheapest split into groups of at most `max_group` levels
//! whose tables stay small ([`MAX_FUSED_ARITY`], [`MAX_WINDOW_TAPS`],
//! [`MAX_TABLE`]).
//!
//! What the model implies: in 1D a composite of arity `R = r^k` has about
//! `(L − 1)(R − 1)/(r − 1) + 1` coefficients, i.e. fewer than
//! `(L − 1)/(r − 1) + 1` taps per output, while level by level costs about
//! `L/(r − 1)` per output plus the intermediate memory, so 1D and separable
//! plans fuse as far as the table limits allow. A general (non-separable) 2D
//! composite costs `~((L − 1)/(r − 1))²` taps per output against
//! `(L/r)² · r²/(r² − 1)` level by level, so general 2D masks fuse only when
//! the memory saved outweighs the extra taps (for a 7×7 binary mask they do
//! not). A low-rank group of g levels has up to `Π k_l` terms (W6: 2, 4, 8
//! for 1, 2, 3 levels), so its fused row pass's `k · taps` grow with g, and
//! the k intermediates' memory with k.

use crate::boundary::{AxisStep, Boundary};
use crate::mask::{Mask1, Mask2};
use crate::plan::{CurvePlan, GridPlan};
use std::ops::Range;

pub mod lowrank;
pub mod reflect;
mod window;
pub use lowrank::{rank1_levels, scheme_factors};
pub use reflect::{mirrored_step, reflect_fuses, reflect_fuses_2d, SYMMETRY_TOL};
pub use window::{table2, Window};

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

    fn window_ok(&self, w: &Window) -> bool {
        w.arity <= self.max_arity && w.taps <= self.max_window && w.arity * w.taps <= self.max_table
    }
}

/// Whether every group of levels under `boundary` may be fused (periodic and
/// trim; see the module docs). Extrapolate re-extends every level's ends, so
/// its levels run one by one; reflect fuses only the groups that
/// [`reflect_fuses`] / [`reflect_fuses_2d`] accept.
pub fn fusable(boundary: Boundary) -> bool {
    !matches!(boundary, Boundary::Extrapolate | Boundary::Reflect)
}

/// Whether some groups of levels under `boundary` may be fused.
fn may_fuse(boundary: Boundary) -> bool {
    fusable(boundary) || boundary == Boundary::Reflect
}

/// The most levels a group may cover under `boundary`: `max_group` (at
/// least 1) where some groups fuse, else 1.
fn group_limit(boundary: Boundary, max_group: usize) -> usize {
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

/// Cheapest split of `levels` levels into groups of at most `max_group`
/// (shortest path over level boundaries). `candidate(i, j)` is the pass for
/// levels `i..j` and its cost, or `None` if that group is not allowed; groups
/// of one level are always allowed.
fn best_split<P: Clone>(
    levels: usize,
    max_group: usize,
    mut candidate: impl FnMut(usize, usize) -> Option<(P, f64)>,
) -> Vec<P> {
    let mut best: Vec<Option<(usize, P)>> = vec![None; levels + 1];
    let mut cost_at = vec![f64::INFINITY; levels + 1];
    cost_at[0] = 0.0;
    for i in 0..levels {
        for j in i + 1..=(i + max_group.max(1)).min(levels) {
            let Some((pass, c)) = candidate(i, j) else {
                if j == i + 1 {
                    unreachable!("single levels are always a valid pass");
                }
                break;
            };
            if cost_at[i] + c < cost_at[j] {
                cost_at[j] = cost_at[i] + c;
                best[j] = Some((i, pass));
            }
        }
    }
    let mut out = Vec::new();
    let mut j = levels;
    while j > 0 {
        let (i, p) = best[j].take().expect("every level boundary is reachable");
        out.push(p);
        j = i;
    }
    out.reverse();
    out
}

/// The pass for levels `levels` of a curve plan as one composite stencil, or
/// `None` when they may not be fused (extrapolate, an empty range, or a
/// composite over the table limits). A single level is always its own pass.
pub fn curve_group(plan: &CurvePlan, levels: Range<usize>) -> Option<Pass1> {
    curve_group_within(plan, levels, &FuseLimits::CPU)
}

/// [`curve_group`] under `limits`.
pub fn curve_group_within(
    plan: &CurvePlan,
    levels: Range<usize>,
    limits: &FuseLimits,
) -> Option<Pass1> {
    let (i, j) = (levels.start, levels.end);
    if i >= j || j > plan.masks.len() {
        return None;
    }
    if j == i + 1 {
        return Some(Pass1 {
            levels,
            mask: plan.masks[i].clone(),
            step: plan.steps[i],
        });
    }
    let reflect = plan.boundary == Boundary::Reflect;
    let fuses = fusable(plan.boundary) || (reflect && reflect_fuses(&plan.masks[i..j]));
    if !fuses {
        return None;
    }
    let mask = plan.masks[i + 1..j]
        .iter()
        .fold(plan.masks[i].clone(), |acc, m| acc.then(m));
    if !limits.window_ok(&Window::of(&mask)) {
        return None;
    }
    let (first, last) = (&plan.steps[i], &plan.steps[j - 1]);
    let step = if reflect {
        mirrored_step(first, last, mask.arity, (mask.lo, mask.hi()), mask.centre())?
    } else {
        fused_step(first, last, mask.arity, mask.lo, mask.hi())
    };
    Some(Pass1 { levels, mask, step })
}

/// The passes of a curve plan: groups of at most `max_group` levels fused
/// where the boundary allows ([`fusable`]) and the cost model says so;
/// `max_group = 1` gives one pass per level.
pub fn fused_curve_passes(plan: &CurvePlan, max_group: usize) -> Vec<Pass1> {
    fused_curve_passes_within(plan, max_group, &FuseLimits::CPU)
}

/// [`fused_curve_passes`] under `limits`.
pub fn fused_curve_passes_within(
    plan: &CurvePlan,
    max_group: usize,
    limits: &FuseLimits,
) -> Vec<Pass1> {
    let max_group = group_limit(plan.boundary, max_group);
    best_split(plan.masks.len(), max_group, |i, j| {
        curve_group_within(plan, i..j, limits).map(|p| {
            let c = curve_pass_cost(&p);
            (p, c)
        })
    })
}

/// One pass per level (no fusion).
pub fn level_curve_passes(plan: &CurvePlan) -> Vec<Pass1> {
    fused_curve_passes(plan, 1)
}

/// The pass for levels `levels` of a grid plan as one composite stencil
/// (separable when every level has factors in `factors`, which must
/// reproduce the level masks; general otherwise), or `None` when they may
/// not be fused (see [`curve_group`]).
pub fn grid_group(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    levels: Range<usize>,
) -> Option<Pass2> {
    grid_group_within(plan, factors, levels, &FuseLimits::CPU)
}

/// [`grid_group`] under `limits`.
pub fn grid_group_within(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    levels: Range<usize>,
    limits: &FuseLimits,
) -> Option<Pass2> {
    group_with(plan, factors, levels, limits, false)
}

/// [`grid_group_within`], trying a [`Stencil2::LowRank`] stencil for
/// groups without factors when `low_rank` ([`lowrank::low_rank_stencil`]).
fn group_with(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    levels: Range<usize>,
    limits: &FuseLimits,
    low_rank: bool,
) -> Option<Pass2> {
    let (i, j) = (levels.start, levels.end);
    if i >= j || j > plan.masks.len() {
        return None;
    }
    let reflect = plan.boundary == Boundary::Reflect;
    let fuses = fusable(plan.boundary) || (reflect && reflect_fuses_2d(&plan.masks[i..j]));
    if j > i + 1 && !fuses {
        return None;
    }
    let fac: Option<Vec<&(Mask1, Mask1)>> = (i..j)
        .map(|l| {
            factors
                .get(l)
                .and_then(Option::as_ref)
                .filter(|f| crate::lowrank::terms_match(&plan.masks[l], std::slice::from_ref(*f)))
        })
        .collect();
    let stencil = if let Some(fs) = fac {
        let (u, v) = fs[1..]
            .iter()
            .fold(fs[0].clone(), |(a, b), (u, v)| (a.then(u), b.then(v)));
        Stencil2::Separable { rows: u, cols: v }
    } else {
        let m = plan.masks[i + 1..j]
            .iter()
            .fold(plan.masks[i].clone(), |acc, m| acc.then(m));
        let low = low_rank.then(|| lowrank::low_rank_stencil(&plan.masks[i..j], &m, limits));
        low.flatten().unwrap_or(Stencil2::General(m))
    };
    if j == i + 1 {
        return Some(Pass2 {
            levels,
            stencil,
            steps: plan.steps[i],
        });
    }
    let [w1, w2] = stencil.windows();
    let ok = match stencil {
        // Low-rank stencils were checked by `low_rank_stencil`.
        Stencil2::LowRank { .. } => true,
        Stencil2::Separable { .. } => limits.window_ok(&w1) && limits.window_ok(&w2),
        Stencil2::General(_) => {
            w1.arity <= limits.max_arity
                && w1.arity * w1.arity <= limits.max_phases_2d
                && w1.taps * w2.taps <= limits.max_window
                && w1.arity * w1.arity * w1.taps * w2.taps <= limits.max_table
        }
    };
    if !ok {
        return None;
    }
    let [(lo1, hi1), (lo2, hi2)] = stencil.extents();
    let r = stencil.arity();
    let (first, last) = (&plan.steps[i], &plan.steps[j - 1]);
    let steps = if reflect {
        let [c1, c2] = stencil.centre();
        [
            mirrored_step(&first[0], &last[0], r, (lo1, hi1), c1)?,
            mirrored_step(&first[1], &last[1], r, (lo2, hi2), c2)?,
        ]
    } else {
        [
            fused_step(&first[0], &last[0], r, lo1, hi1),
            fused_step(&first[1], &last[1], r, lo2, hi2),
        ]
    };
    Some(Pass2 {
        levels,
        stencil,
        steps,
    })
}

/// The passes of a grid plan. `factors[k]`, when `Some`, are the separable
/// factors of level `k` (checked against the level's mask; factors that do
/// not reproduce it are ignored); groups whose levels all have factors run
/// separably, the others as general 2D passes. Pass all `None` to force the
/// general kernel. Groups of at most `max_group` levels are fused as for
/// curves.
pub fn fused_grid_passes(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    max_group: usize,
) -> Vec<Pass2> {
    fused_grid_passes_within(plan, factors, max_group, &FuseLimits::CPU)
}

/// [`fused_grid_passes`] under `limits` (no low-rank stencils: see
/// [`lowrank::grid_passes`]).
pub fn fused_grid_passes_within(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    max_group: usize,
    limits: &FuseLimits,
) -> Vec<Pass2> {
    lowrank::grid_passes(plan, factors, false, max_group, limits)
}
