//! Fused levels as plan data: groups of consecutive levels run as one pass.
//!
//! Two steps `G(z) = b(z)F(z^r)` and `H(z) = a(z)G(z^r)` are one step
//! `H(z) = a(z)b(z^r)F(z^{r²})` of arity `r²` ([`Mask1::compose`]); k levels
//! (non-stationary included) compose to one mask of arity `r^k`, so the
//! intermediate levels never touch memory. A [`Pass1`] / [`Pass2`] is such a
//! group: the composite stencil plus the [`AxisStep`](crate::boundary::AxisStep) of the
//! whole group, in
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

use crate::boundary::Boundary;
use crate::levels::{CurvePlan, GridPlan};
use crate::mask::Mask1;
use std::ops::Range;

pub mod lowrank;
mod pass;
pub mod reflect;
mod window;
pub use lowrank::{rank1_levels, scheme_factors};
use pass::group_limit;
pub use pass::{
    curve_pass_cost, fusable, fused_step, grid_pass_cost, grid_pass_cost_within, FuseLimits, Pass1,
    Pass2, Stencil2, GENERAL_TAP_WEIGHT, MAX_FUSED_ARITY, MAX_TABLE, MAX_WINDOW_TAPS, MEM_WEIGHT,
};
pub use reflect::{mirrored_step, reflect_fuses, reflect_fuses_2d, SYMMETRY_TOL};
pub use window::{table2, Window};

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
    // The composite's extent first, from the exponent ranges alone: a
    // product of masks costs their taps multiplied, so a group whose
    // window the limits refuse is never composed (a mask of 100k taps
    // would take seconds to square, and then be refused).
    let (r, lo, hi) = plan.masks[i + 1..j].iter().fold(
        (plan.masks[i].arity, plan.masks[i].lo, plan.masks[i].hi()),
        |(r, lo, hi), m| {
            (
                r * m.arity,
                m.lo + m.arity as i64 * lo,
                m.hi() + m.arity as i64 * hi,
            )
        },
    );
    if !limits.window_ok(&Window::new(r, lo, hi)) {
        return None;
    }
    let mask = plan.masks[i + 1..j]
        .iter()
        .fold(plan.masks[i].clone(), |acc, m| acc.then(m));
    debug_assert_eq!(Window::of(&mask), Window::new(r, lo, hi));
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
    // As for curves: a group whose composite window along either axis the
    // limits refuse, whatever its stencil, is never composed.
    if j > i + 1 {
        for a in 0..2 {
            let m0 = &plan.masks[i];
            let axis_hi = |m: &crate::mask::Mask2| m.lo[a] + [m.rows, m.cols][a] as i64 - 1;
            let (r, lo, hi) = plan.masks[i + 1..j].iter().fold(
                (m0.arity, m0.lo[a], axis_hi(m0)),
                |(r, lo, hi), m| {
                    let k = m.arity as i64;
                    (r * m.arity, m.lo[a] + k * lo, axis_hi(m) + k * hi)
                },
            );
            if !limits.window_ok(&Window::new(r, lo, hi)) {
                return None;
            }
        }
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
/// [`grid_passes`]).
pub fn fused_grid_passes_within(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    max_group: usize,
    limits: &FuseLimits,
) -> Vec<Pass2> {
    grid_passes(plan, factors, false, max_group, limits)
}

/// The passes of a grid plan ([`fused_grid_passes_within`]), with
/// groups that have no separable factors tried as low-rank stencils when
/// `low_rank` ([`lowrank::low_rank_stencil`]); the plan passes its `separable`
/// option here, so `--no-separable` turns off both.
pub fn grid_passes(
    plan: &GridPlan,
    factors: &[Option<(Mask1, Mask1)>],
    low_rank: bool,
    max_group: usize,
    limits: &FuseLimits,
) -> Vec<Pass2> {
    best_split(
        plan.masks.len(),
        group_limit(plan.boundary, max_group),
        |i, j| {
            group_with(plan, factors, i..j, limits, low_rank).map(|p| {
                let c = grid_pass_cost_within(&p, limits);
                (p, c)
            })
        },
    )
}
