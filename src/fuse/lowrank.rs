//! Which grid passes run factored: the separable factors of each level, and
//! the low-rank stencils ([`Stencil2::LowRank`]) the planner may pick.
//!
//! A group of levels without separable factors is tried as a low-rank
//! stencil when every level's mask is low-rank (at most
//! [`MAX_TERMS`] separable terms, [`crate::lowrank`]): the group's
//! composite — the general 2D mask it applies — is decomposed again, since
//! the rank of a product of masks may grow up to the product of their ranks
//! (three levels of the rank-2 W6 mask compose to rank ≤ 8). A composite of
//! more than [`MAX_TERMS`] terms, or whose per-axis windows or k-term tap
//! tables break the target's [`FuseLimits`], runs on the general kernel; a
//! composite of one term runs as a plain separable pass. The cost model
//! ([`super::grid_pass_cost_within`], whose low-rank taps cost what the
//! target's [`FuseLimits::low_rank_tap_pct`] says) then chooses among separable, low-rank, fused and
//! general groups by the same shortest path as every plan.

use super::pass::{FuseLimits, Stencil2};
use super::window::Window;
use crate::levels::GridPlan;
use crate::lowrank::{low_rank_terms, MAX_TERMS};
use crate::mask::{Mask1, Mask2};
use crate::scheme::Scheme;

/// The separable factors of each level's mask by rank-1 detection
/// ([`Mask2::rank1_factors`]).
pub fn rank1_levels(plan: &GridPlan) -> Vec<Option<(Mask1, Mask1)>> {
    plan.masks.iter().map(Mask2::rank1_factors).collect()
}

/// The separable factors the scheme itself knows ([`Scheme::grid_factors`]),
/// exact for the bivariate and tensor-product schemes.
pub fn scheme_factors(scheme: &Scheme, levels: usize) -> Vec<Option<(Mask1, Mask1)>> {
    scheme.grid_factors_all(levels)
}

/// The factored stencil of a group of levels `levels` whose composite mask
/// is `composite`, or `None` when it must run on the general kernel (a
/// level or the composite is high-rank, or the terms' tables break
/// `limits`; see the module docs). One term gives [`Stencil2::Separable`].
pub fn low_rank_stencil(
    levels: &[Mask2],
    composite: &Mask2,
    limits: &FuseLimits,
) -> Option<Stencil2> {
    // Cheap test first: a group with a high-rank level is almost never
    // low-rank, and the composite's SVD is the expensive part.
    if levels.len() > 1
        && !levels
            .iter()
            .all(|m| low_rank_terms(m, MAX_TERMS).is_some())
    {
        return None;
    }
    let (r, hi) = (composite.arity, composite.hi());
    let wins = [
        Window::new(r, composite.lo[0], hi[0]),
        Window::new(r, composite.lo[1], hi[1]),
    ];
    if !wins.iter().all(|w| limits.window_ok(w)) {
        return None;
    }
    let mut terms = low_rank_terms(composite, MAX_TERMS)?;
    // The GPU keeps every term's table in one tap block of one pass.
    if wins
        .iter()
        .any(|w| terms.len() * w.arity * w.taps > limits.max_table)
    {
        return None;
    }
    Some(if terms.len() == 1 {
        let (rows, cols) = terms.remove(0);
        Stencil2::Separable { rows, cols }
    } else {
        Stencil2::LowRank { terms }
    })
}
