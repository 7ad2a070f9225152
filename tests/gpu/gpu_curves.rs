//! GPU curve refinement against the f64 reference on fresh random inputs:
//! every scheme family, all three boundaries, D = 1..=4, 8 levels, sizes at the
//! minimum, minimum + 1 and an odd size, split dispatches, and one job of more
//! than 65535 workgroups. Output buffers are NaN-poisoned before every run.

use crate::support::gpu_common;

use gpu_common::*;
use rand::rngs::StdRng;
use subdiv::gpu::{GpuContext, RunOptions, Schedule};
use subdiv::plan::plan_curve;
use subdiv::scheme::CustomMasks;
use subdiv::{reference, Boundary, Curve, Scheme};

const LEVELS: usize = 8;
const BOUNDARIES: [Boundary; 3] = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate];

#[allow(clippy::too_many_arguments)]
fn check(
    ctx: &GpuContext,
    rng: &mut StdRng,
    what: &str,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    n: usize,
    dim: usize,
    opts: &RunOptions,
) {
    let what = format!("{what}, {boundary}, n = {n}, D = {dim}");
    let curve = Curve::new(dim, random_values(rng, n * dim)).expect("curve");
    let plan = plan_curve(n, dim, scheme, levels, boundary).expect("plan");
    let tol = curve_tolerance(&plan);
    let run = ctx
        .run_curve_plan(&plan, &curve, opts)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let mut want =
        reference::refine_curve_levels(&curve, scheme, levels, boundary).expect("reference");
    if opts.download == subdiv::gpu::Download::Last {
        // Fused runs download the last level only.
        want.drain(..levels - 1);
    }
    assert_eq!(run.levels.len(), want.len(), "{what}: levels downloaded");
    for ((k, got), r) in run.levels.iter().zip(&want) {
        assert_eq!(got.dim, dim);
        assert_eq!(got.len(), r.len(), "{what}, level {k}: points");
        assert_close(&format!("{what}, level {k}"), &got.data, &r.data, tol);
    }
}

/// Every boundary × {minimum, minimum + 1, an odd size}, D cycling through 1..=4.
fn matrix(ctx: &GpuContext, test: &str, schemes: &[(&str, Scheme)]) {
    let opts = poisoned_all();
    let mut rng = rng(test);
    for (name, scheme) in schemes {
        for (bi, b) in BOUNDARIES.into_iter().enumerate() {
            let min = min_curve(scheme, LEVELS, b);
            // An odd size (never a multiple of the workgroup size), capped so the
            // last level stays near 10^6 points whatever the arity.
            let growth = (scheme.arity() as f64).powi(LEVELS as i32);
            let odd = ((1e6 / growth) as usize).min(67).max(min + 2) | 1;
            for (si, n) in [min, min + 1, odd].into_iter().enumerate() {
                let dim = 1 + (3 * bi + si) % 4;
                check(ctx, &mut rng, name, scheme, LEVELS, b, n, dim, &opts);
            }
        }
    }
}

fn binary_family() -> Vec<(&'static str, Scheme)> {
    let s = |m, n, mu| Scheme::binary(m, n, mu).expect("scheme");
    vec![
        ("P(0,0,0) (Chaikin)", s(0, 0, 0.0)),
        ("P(1,0,0)", s(1, 0, 0.0)),
        ("P(1,0,1/10)", s(1, 0, 0.1)),
        ("P(0,2,1/25)", s(0, 2, 0.04)),
        ("P(2,1,-1/20)", s(2, 1, -0.05)),
        ("P(3,2,1/16)", s(3, 2, 1.0 / 16.0)),
    ]
}

fn binary_family_matches_reference(ctx: &GpuContext) {
    matrix(ctx, "binary_family", &binary_family());
}

fn ternary_matches_reference(ctx: &GpuContext) {
    let s = |b| Scheme::ternary(b).expect("scheme");
    matrix(
        ctx,
        "ternary",
        &[
            ("ternary β0=-2", s(-2.0)),
            ("ternary β0=0.5", s(0.5)),
            ("ternary β0=2", s(2.0)),
            ("ternary β0=6", s(6.0)),
        ],
    );
}

fn custom_masks_match_reference(ctx: &GpuContext) {
    let mut r = rng("custom_masks (masks)");
    let binary = random_mask1(&mut r, 2, -2, 7);
    // Non-stationary: level 0 has its own mask, the second repeats.
    let ternary = vec![
        random_mask1(&mut r, 3, -4, 9),
        random_mask1(&mut r, 3, -5, 11),
    ];
    let quaternary = random_mask1(&mut r, 4, -1, 10);
    matrix(
        ctx,
        "custom_masks",
        &[
            (
                "custom arity 2",
                Scheme::Custom(CustomMasks::Curve(vec![binary])),
            ),
            (
                "custom arity 3, 2 level masks",
                Scheme::Custom(CustomMasks::Curve(ternary)),
            ),
            (
                "custom arity 4",
                Scheme::Custom(CustomMasks::Curve(vec![quaternary])),
            ),
        ],
    );
}

/// 17 phases, past MAX_PHASES: the kernel runs two phase groups per cell.
fn arity_past_max_phases_matches_reference(ctx: &GpuContext) {
    let mut rng = rng("arity_17");
    let scheme = Scheme::Custom(CustomMasks::Curve(vec![random_mask1(
        &mut rng, 17, -20, 45,
    )]));
    for b in BOUNDARIES {
        let min = min_curve(&scheme, 2, b);
        for (n, dim) in [(min, 1), (min + 6, 3)] {
            check(
                ctx,
                &mut rng,
                "custom arity 17",
                &scheme,
                2,
                b,
                n,
                dim,
                &poisoned_all(),
            );
        }
    }
}

/// Forcing a tiny per-dimension limit splits small dispatches into rows of
/// workgroups, with a partly idle last row.
fn split_dispatches_match_reference(ctx: &GpuContext) {
    let mut rng = rng("split_dispatches");
    let opts = RunOptions {
        max_workgroups_per_dim: Some(8),
        ..poisoned_all()
    };
    for scheme in [
        Scheme::binary(1, 0, 0.1).unwrap(),
        Scheme::ternary(0.5).unwrap(),
    ] {
        for b in BOUNDARIES {
            let plan = plan_curve(600, 2, &scheme, 2, b).expect("plan");
            let mut caps = ctx.caps();
            caps.max_workgroups_per_dim = 8;
            let sched = Schedule::for_curve(&plan, 600, &caps).expect("schedule");
            // Every dispatch within the limit, and the interior of every
            // pass split into several dispatches.
            assert!(sched.passes.iter().all(|p| p
                .runs
                .iter()
                .all(|r| r.dispatch.x <= 8 && r.dispatch.y <= 8)
                && p.runs.iter().filter(|r| !r.border).count() > 1));
            check(
                ctx,
                &mut rng,
                &scheme.describe(),
                &scheme,
                2,
                b,
                600,
                2,
                &opts,
            );
        }
    }
}

/// One job needing more than 65535 workgroups in one dispatch.
fn job_over_65535_workgroups_matches_reference(ctx: &GpuContext) {
    let mut rng = rng("over_65535_workgroups");
    let n = 64 * 65535 + 4097;
    let scheme = Scheme::binary(1, 0, 0.1).unwrap();
    let plan = plan_curve(n, 1, &scheme, 1, Boundary::Periodic).expect("plan");
    let sched = Schedule::for_curve(&plan, n, &ctx.caps()).expect("schedule");
    let runs = &sched.passes[0].runs;
    let max = ctx.caps().max_workgroups_per_dim;
    assert!(runs.iter().all(|r| r.dispatch.x <= max), "{runs:?}");
    let groups: u64 = runs.iter().map(|r| r.dispatch.workgroups()).sum();
    assert!(groups > 65535 && runs.len() > 2, "{runs:?}");
    let opts = RunOptions {
        download: subdiv::gpu::Download::Last,
        ..poisoned_all()
    };
    let curve = Curve::new(1, random_values(&mut rng, n)).expect("curve");
    let run = ctx.run_curve_plan(&plan, &curve, &opts).expect("GPU run");
    let want = reference::refine_curve(&curve, &scheme, 1, Boundary::Periodic).expect("reference");
    assert_close(
        "2^22-point curve",
        &run.levels[0].1.data,
        &want.data,
        curve_tolerance(&plan),
    );
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "binary_family_matches_reference",
            binary_family_matches_reference,
        ),
        harness::gpu("ternary_matches_reference", ternary_matches_reference),
        harness::gpu("custom_masks_match_reference", custom_masks_match_reference),
        harness::gpu(
            "arity_past_max_phases_matches_reference",
            arity_past_max_phases_matches_reference,
        ),
        harness::gpu(
            "split_dispatches_match_reference",
            split_dispatches_match_reference,
        ),
        harness::gpu(
            "job_over_65535_workgroups_matches_reference",
            job_over_65535_workgroups_matches_reference,
        ),
    ];
    harness::module(module_path!(), tests)
}
