//! GPU grid refinement (general 2D kernel) against the f64 reference on fresh
//! random inputs: the bivariate family, the ternary tensor product, custom
//! non-separable 2D masks (arity 2, 3 non-stationary, and 5 to exercise phase
//! groups), all three boundaries, D = 1..=4, 4 levels, sizes at the minimum,
//! minimum + 1 and odd non-square sizes. Outputs are NaN-poisoned before every run.

mod gpu_common;

use gpu_common::*;
use rand::rngs::StdRng;
use subdiv::gpu::{GpuContext, RunOptions, Schedule};
use subdiv::plan::plan_grid;
use subdiv::scheme::CustomMasks;
use subdiv::{reference, Boundary, Grid, Scheme};

const LEVELS: usize = 4;
const BOUNDARIES: [Boundary; 3] = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate];

#[allow(clippy::too_many_arguments)]
fn check(
    ctx: &GpuContext,
    rng: &mut StdRng,
    what: &str,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    (rows, cols): (usize, usize),
    dim: usize,
    opts: &RunOptions,
) {
    let what = format!("{what}, {boundary}, {rows}×{cols}, D = {dim}");
    let grid = Grid::new(rows, cols, dim, random_values(rng, rows * cols * dim)).expect("grid");
    let plan = plan_grid(rows, cols, dim, scheme, levels, boundary).expect("plan");
    let tol = grid_tolerance(&plan);
    let run = ctx
        .run_grid_plan(&plan, &grid, opts)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let want = reference::refine_grid_levels(&grid, scheme, levels, boundary).expect("reference");
    assert_eq!(run.levels.len(), levels, "{what}: levels downloaded");
    for ((k, got), r) in run.levels.iter().zip(&want) {
        assert_eq!(
            (got.rows, got.cols, got.dim),
            (r.rows, r.cols, dim),
            "{what}, level {k}: shape"
        );
        assert_close(&format!("{what}, level {k}"), &got.data, &r.data, tol);
    }
}

/// Every boundary × {minimum, minimum + 1, odd non-square}, D cycling through 1..=4.
fn matrix(test: &str, levels: usize, schemes: &[(&str, Scheme)]) {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rng(test);
    for (name, scheme) in schemes {
        for (bi, b) in BOUNDARIES.into_iter().enumerate() {
            let (mr, mc) = min_grid(scheme, levels, b);
            // Cap the odd size so the last level stays near 3·10^5 points.
            let growth = (scheme.arity() as f64).powi(2 * levels as i32);
            let side = ((3e5 / growth).sqrt() as usize).min(13);
            let odd = (side.max(mr + 2) | 1, (side + 2).max(mc + 2) | 1);
            for (si, shape) in [(mr, mc), (mr + 1, mc + 1), odd].into_iter().enumerate() {
                let dim = 1 + (3 * bi + si) % 4;
                check(
                    &ctx,
                    &mut rng,
                    name,
                    scheme,
                    levels,
                    b,
                    shape,
                    dim,
                    &poisoned_all(),
                );
            }
        }
    }
}

#[test]
fn bivariate_family_matches_reference() {
    let s = |m, n, mu| Scheme::binary(m, n, mu).expect("scheme");
    matrix(
        "bivariate_family",
        LEVELS,
        &[
            ("bivariate P(0,0,0)", s(0, 0, 0.0)),
            ("bivariate P(1,0,1/10)", s(1, 0, 0.1)),
            ("bivariate P(1,1,1/20)", s(1, 1, 0.05)),
            ("bivariate P(0,2,-1/25)", s(0, 2, -0.04)),
        ],
    );
}

#[test]
fn ternary_tensor_product_matches_reference() {
    let s = |b| Scheme::ternary(b).expect("scheme");
    matrix(
        "ternary_grid",
        LEVELS,
        &[
            ("ternary β0=-2", s(-2.0)),
            ("ternary β0=0.5", s(0.5)),
            ("ternary β0=2", s(2.0)),
            ("ternary β0=6", s(6.0)),
        ],
    );
}

#[test]
fn custom_masks_match_reference() {
    let mut r = rng("custom_grid (masks)");
    let two = random_mask2(&mut r, 2, [-2, -1], 5, 6);
    let three = vec![
        random_mask2(&mut r, 3, [-3, -2], 7, 6),
        random_mask2(&mut r, 3, [-4, -4], 8, 9),
    ];
    let tensor = random_mask1(&mut r, 2, -1, 6);
    matrix(
        "custom_grid",
        LEVELS,
        &[
            (
                "custom 2D arity 2",
                Scheme::Custom(CustomMasks::Grid(vec![two])),
            ),
            (
                "custom 2D arity 3, 2 level masks",
                Scheme::Custom(CustomMasks::Grid(three)),
            ),
            (
                "custom 1D arity 2 as tensor product",
                Scheme::Custom(CustomMasks::Curve(vec![tensor])),
            ),
        ],
    );
}

/// 25 phase pairs: more than one thread's accumulators, so the kernel runs
/// phase groups.
#[test]
fn arity_five_uses_phase_groups_and_matches_reference() {
    let mut r = rng("arity_5 (mask)");
    let five = random_mask2(&mut r, 5, [-2, -3], 6, 7);
    matrix(
        "arity_5",
        2,
        &[(
            "custom 2D arity 5",
            Scheme::Custom(CustomMasks::Grid(vec![five])),
        )],
    );
}

/// A tiny per-dimension limit splits the 2D kernel's dispatches too.
#[test]
fn split_dispatches_match_reference() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rng("split_dispatches_2d");
    let opts = RunOptions {
        max_workgroups_per_dim: Some(8),
        // The general 2D kernel's dispatches (the separable passes have more cells).
        separable: false,
        ..poisoned_all()
    };
    let scheme = Scheme::binary(1, 1, 0.05).unwrap();
    for b in BOUNDARIES {
        let plan = plan_grid(23, 29, 3, &scheme, 2, b).expect("plan");
        let mut caps = ctx.caps();
        caps.max_workgroups_per_dim = 8;
        let sched = Schedule::for_grid(&plan, 23, 29, &caps).expect("schedule");
        assert!(sched.passes.iter().all(|p| p
            .runs
            .iter()
            .all(|r| r.dispatch.x <= 8 && r.dispatch.y <= 8)
            && p.runs.iter().filter(|r| !r.border).count() > 1));
        check(
            &ctx,
            &mut rng,
            &scheme.describe(),
            &scheme,
            2,
            b,
            (23, 29),
            3,
            &opts,
        );
    }
}
