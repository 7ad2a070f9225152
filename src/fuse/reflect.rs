//! Which groups of `reflect` levels fuse, and why (the rule behind
//! [`super::curve_group`] and [`super::grid_group`] for reflect plans).
//!
//! Reflect levels fuse exactly when every level of the group but the last
//! has a **whole-sample symmetric** mask: coefficients palindromic,
//! `a_{lo+k} = a_{hi−k}` (per axis on grids: the box reversed along each
//! axis alone), about an integer centre `τ = (lo + hi)/2`. Why: let `E`
//! be the whole-sample mirror of an `N`-point level (period `2(N − 1)`,
//! symmetric about `0` and `N − 1`) and `S` a step, `(Sf)_i = Σ_j
//! a_{i−rj} f_j`. If `a_{2τ−l} = a_l` then `(S Ef)_{2τ−i} = Σ_j
//! a_{i+rj} (Ef)_j = (S Ef)_i`: the refined extended sequence is itself
//! symmetric about `τ` and `τ + r(N − 1)`, with period `2r(N − 1)`. For
//! integer `τ` those are the kept ends `i = τ ..= τ + r(N − 1)`, so the
//! next level's mirror of its own end samples reproduces `S Ef` exactly:
//! mirroring once, before a composite stencil, is the same refinement.
//! The last level is not re-mirrored, so its mask is free; its kept
//! range, `(i − τ_C)/R ∈ [0, N − 1]` with the composite's centre `τ_C =
//! τ_K + r·τ_{K−1} + …`, is the level-by-level one (centres add under
//! composition). For a half-integer `τ` (e.g. `q_{0,0,μ}`, `τ = 5/2`)
//! `S Ef` is *half*-sample symmetric about the kept ends (`g_{τ−½} =
//! g_{τ+½}`), while the next level mirrors whole-sample (`h_{−1} = h_1`):
//! a composite would read `h_0` where the levels read `h_1`, so those
//! groups stay level by level, as do asymmetric custom masks
//! (tests/cpu/fuse_reflect.rs shows both differences). [`reflect_fuses`] and
//! [`reflect_fuses_2d`] are the rule; [`mirrored_step`] the group's step.

use crate::boundary::{one_step, AxisMask, AxisStep, Boundary};
use crate::mask::{Mask1, Mask2};

/// How far a mask may be from symmetric and still count as symmetric,
/// relative to its largest coefficient: rounding only. The scheme masks are
/// products of symmetric polynomials computed in f64, whose mirrored
/// coefficients can differ in the last bits; an asymmetry this small changes
/// a fused result by about as much, far below the 1e-12 the CPU tests ask.
pub const SYMMETRY_TOL: f64 = 1e-14;

/// A `rows × cols` coefficient box (row-major, exponents from `lo`) is the
/// same reversed along each axis alone (within [`SYMMETRY_TOL`]) about
/// integer centres, its zero border rows and columns dropped. A 1D mask is
/// one row, with any even `lo[0]`.
fn whole_sample_symmetric(lo: [i64; 2], rows: usize, cols: usize, c: &[f64]) -> bool {
    let at = |i: usize, j: usize| c[i * cols + j];
    let nz = |i: usize, j: usize| at(i, j) != 0.0;
    let Some(r0) = (0..rows).find(|&i| (0..cols).any(|j| nz(i, j))) else {
        return true;
    };
    let r1 = (0..rows)
        .rfind(|&i| (0..cols).any(|j| nz(i, j)))
        .unwrap_or(r0);
    let c0 = (0..cols)
        .find(|&j| (0..rows).any(|i| nz(i, j)))
        .unwrap_or(0);
    let c1 = (0..cols)
        .rfind(|&j| (0..rows).any(|i| nz(i, j)))
        .unwrap_or(c0);
    let tol = SYMMETRY_TOL * c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let even = |lo: i64, a: usize, b: usize| (2 * lo + (a + b) as i64) % 2 == 0;
    even(lo[0], r0, r1)
        && even(lo[1], c0, c1)
        && (r0..=r1).all(|i| {
            (c0..=c1).all(|j| {
                let x = at(i, j);
                (x - at(r0 + r1 - i, j)).abs() <= tol && (x - at(i, c0 + c1 - j)).abs() <= tol
            })
        })
}

/// Whether curve levels with these masks, in order, fuse under reflect:
/// every mask but the last whole-sample symmetric (module docs).
pub fn reflect_fuses(masks: &[Mask1]) -> bool {
    let inner = &masks[..masks.len().saturating_sub(1)];
    inner
        .iter()
        .all(|m| whole_sample_symmetric([0, m.lo], 1, m.coeffs.len(), &m.coeffs))
}

/// [`reflect_fuses`] for grid levels: every mask but the last symmetric
/// along each axis alone (the box reversed along rows, or along columns,
/// is the same box) about integer centres.
pub fn reflect_fuses_2d(masks: &[Mask2]) -> bool {
    let inner = &masks[..masks.len().saturating_sub(1)];
    inner
        .iter()
        .all(|m| whole_sample_symmetric(m.lo, m.rows, m.cols, &m.coeffs))
}

/// The step of a fused reflect group along one axis: the first level's
/// input mirrored once for the composite (arity `arity`, exponents
/// `lo..=hi`, centre `centre`), or `None` when its kept range is not the
/// last level's (which the module docs' rule excludes; checked, not
/// assumed).
pub fn mirrored_step(
    first: &AxisStep,
    last: &AxisStep,
    arity: usize,
    (lo, hi): (i64, i64),
    centre: f64,
) -> Option<AxisStep> {
    let m = AxisMask {
        arity,
        lo,
        hi,
        centre,
    };
    one_step(Boundary::Reflect, first.n_in, m).filter(|s| s.n_out == last.n_out)
}
