//! Fused level groups and the separable fast path on the GPU: fused vs level
//! by level vs the f64 reference for every scheme and boundary, composite
//! arities 4, 8, 9 and 27 (phase groups past `MAX_PHASES` in 2D), and
//! separable vs general 2D passes for rank-1 masks.

use crate::support::gpu_common;

use gpu_common::*;
use rand::rngs::StdRng;
use rand::Rng;
use subdiv::data::{Curve, Grid};
use subdiv::fuse::FuseLimits;
use subdiv::gpu::{Download, GpuContext, Kernel, RunOptions, Schedule};
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::reference;
use subdiv::scheme::CustomMasks;
use subdiv::{Boundary, Scheme};

/// Extra error allowed for a run in which at least one pass fused several
/// levels, over the level-by-level bound of `gpu_common::tolerance`.
///
/// Why: that bound adds one rounding budget (T_k + 2)·u·S_k per level, T_k
/// being the level's taps per output. A fused pass of g levels applies the
/// composite mask (arity r^g, its taps the level masks' products computed in
/// f64 and rounded once to f32) in one step: one rounding budget, but with
/// the composite's taps per output T' and norm S' ≤ Π S_k in place of the
/// levels' own, and T' is not bounded by Σ T_k in general. The factor 8 is a
/// margin for that, not a derived bound; measured over these tests, fused
/// runs stay under 0.03 of the slackened tolerance (about a fifth of the
/// plain bound), so it hides nothing near the size of a wrong tap or a wrong
/// border. Runs that did not fuse — `fuse: false`, extrapolate (never
/// fused) — get no slack: [`slack`] reads from each run's own schedule
/// whether fusion happened.
const FUSED_SLACK: f64 = 8.0;

/// [`FUSED_SLACK`] if any pass of `sched` covers more than one level, else 1.
fn slack(sched: &Schedule) -> f64 {
    if sched.passes.iter().any(|p| p.levels.len() > 1) {
        FUSED_SLACK
    } else {
        1.0
    }
}

fn opts(fuse: bool, separable: bool) -> RunOptions {
    RunOptions {
        download: Download::Last,
        poison: true,
        fuse,
        separable,
        ..RunOptions::default()
    }
}

fn curve_schemes(rng: &mut StdRng) -> Vec<(String, Scheme)> {
    vec![
        (
            "binary P(1,0,1/16)".into(),
            Scheme::binary(1, 0, 1.0 / 16.0).unwrap(),
        ),
        (
            "binary P(1,3,0.04)".into(),
            Scheme::binary(1, 3, 0.04).unwrap(),
        ),
        ("ternary β0=6".into(), Scheme::ternary(6.0).unwrap()),
        (
            "custom ternary".into(),
            Scheme::Custom(CustomMasks::Curve(vec![random_mask1(rng, 3, -4, 9)])),
        ),
    ]
}

fn grid_schemes(rng: &mut StdRng) -> Vec<(String, Scheme)> {
    vec![
        (
            "bivariate P(1,0,1/16)".into(),
            Scheme::binary(1, 0, 1.0 / 16.0).unwrap(),
        ),
        (
            "ternary tensor β0=2.26".into(),
            Scheme::ternary(2.26).unwrap(),
        ),
        (
            "custom 2D".into(),
            Scheme::Custom(CustomMasks::Grid(vec![random_mask2(
                rng,
                2,
                [-2, -1],
                5,
                6,
            )])),
        ),
    ]
}

const BOUNDS: [Boundary; 3] = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate];

fn run_curve(
    ctx: &GpuContext,
    c: &Curve,
    s: &Scheme,
    levels: usize,
    b: Boundary,
    o: &RunOptions,
) -> Vec<f64> {
    let run = ctx.refine_curve(c, s, levels, b, o).expect("gpu curve");
    run.levels.last().expect("last level").1.data.clone()
}

fn run_grid(
    ctx: &GpuContext,
    g: &Grid,
    s: &Scheme,
    levels: usize,
    b: Boundary,
    o: &RunOptions,
) -> Vec<f64> {
    let run = ctx.refine_grid(g, s, levels, b, o).expect("gpu grid");
    run.levels.last().expect("last level").1.data.clone()
}

fn fused_curves_match_level_by_level_and_reference(ctx: &GpuContext) {
    let mut rng = rng("gpu_fused_curves");
    for (name, s) in curve_schemes(&mut rng) {
        for b in BOUNDS {
            for levels in [2, 3] {
                let n = min_curve(&s, levels, b) + rng.gen_range(0..7);
                let dim = rng.gen_range(1..=3);
                let plan = plan_curve(n, dim, &s, levels, b).unwrap();
                let what = format!("{name}, {b}, {levels} levels, n={n}, D={dim}");
                let sched = curve_schedule(&plan, n, &ctx.caps(), &opts(true, true)).unwrap();
                let full = s.arity().pow(levels as u32);
                let max = FuseLimits::GPU.max_arity;
                if b != Boundary::Extrapolate && full <= max {
                    // All levels in one pass of arity r^levels (4, 8, 9).
                    assert_eq!(sched.passes.len(), 1, "not fused: {what}");
                    assert_eq!(sched.passes[0].arity as usize, full, "{what}");
                } else if b != Boundary::Extrapolate {
                    // 27: groups within the GPU kernels' limit (9 and 3).
                    assert!(sched.passes.len() < levels, "not fused: {what}");
                    assert!(
                        sched.passes.iter().all(|p| p.arity as usize <= max),
                        "{what}"
                    );
                } else {
                    assert_eq!(
                        sched.passes.len(),
                        levels,
                        "extrapolate must not fuse: {what}"
                    );
                }
                let c = Curve::new(dim, random_values(&mut rng, n * dim)).unwrap();
                let want = reference::refine_curve(&c, &s, levels, b).unwrap();
                let tol = curve_tolerance(&plan);
                let plain_sched =
                    curve_schedule(&plan, n, &ctx.caps(), &opts(false, true)).unwrap();
                assert_eq!(slack(&plain_sched), 1.0, "fuse: false fused: {what}");
                let (tol_fused, tol_plain) = (slack(&sched) * tol, tol);
                let fused = run_curve(ctx, &c, &s, levels, b, &opts(true, true));
                let plain = run_curve(ctx, &c, &s, levels, b, &opts(false, true));
                assert_close(
                    &format!("fused vs reference: {what}"),
                    &fused,
                    &want.data,
                    tol_fused,
                );
                assert_close(
                    &format!("level by level vs reference: {what}"),
                    &plain,
                    &want.data,
                    tol_plain,
                );
                // Both errors against the reference, added.
                assert_close(
                    &format!("fused vs level by level: {what}"),
                    &fused,
                    &plain,
                    tol_fused + tol_plain,
                );
            }
        }
    }
}

fn fused_grids_match_level_by_level_and_reference(ctx: &GpuContext) {
    let mut rng = rng("gpu_fused_grids");
    for (name, s) in grid_schemes(&mut rng) {
        for b in BOUNDS {
            for levels in [2, 3] {
                if s.arity() == 3 && levels == 3 {
                    continue; // 27² phase pairs: covered for curves, slow on lavapipe
                }
                let (r0, c0) = min_grid(&s, levels, b);
                let (rows, cols) = (r0 + rng.gen_range(0..4), c0 + rng.gen_range(0..4));
                let dim = rng.gen_range(1..=3);
                let plan = plan_grid(rows, cols, dim, &s, levels, b).unwrap();
                let what = format!("{name}, {b}, {levels} levels, {rows}×{cols}, D={dim}");
                let g =
                    Grid::new(rows, cols, dim, random_values(&mut rng, rows * cols * dim)).unwrap();
                let want = reference::refine_grid(&g, &s, levels, b).unwrap();
                let tol = grid_tolerance(&plan);
                for sep in [true, false] {
                    let w = format!("{what}, separable {sep}");
                    let schedule = |fuse| {
                        grid_schedule(&plan, rows, cols, &ctx.caps(), &opts(fuse, sep)).unwrap()
                    };
                    assert_eq!(slack(&schedule(false)), 1.0, "fuse: false fused: {w}");
                    let (tol_fused, tol_plain) = (slack(&schedule(true)) * tol, tol);
                    let fused = run_grid(ctx, &g, &s, levels, b, &opts(true, sep));
                    let plain = run_grid(ctx, &g, &s, levels, b, &opts(false, sep));
                    assert_close(
                        &format!("fused vs reference: {w}"),
                        &fused,
                        &want.data,
                        tol_fused,
                    );
                    assert_close(
                        &format!("level by level vs reference: {w}"),
                        &plain,
                        &want.data,
                        tol_plain,
                    );
                    assert_close(
                        &format!("fused vs level by level: {w}"),
                        &fused,
                        &plain,
                        tol_fused + tol_plain,
                    );
                }
            }
        }
    }
}

fn separable_passes_are_used_for_rank1_masks_only(ctx: &GpuContext) {
    let mut rng = rng("gpu_separable_choice");
    for (name, s) in grid_schemes(&mut rng) {
        let plan = plan_grid(9, 11, 1, &s, 2, Boundary::Periodic).unwrap();
        let sep = grid_schedule(&plan, 9, 11, &ctx.caps(), &opts(false, true)).unwrap();
        let gen = grid_schedule(&plan, 9, 11, &ctx.caps(), &opts(false, false)).unwrap();
        assert!(
            gen.passes.iter().all(|p| p.kernel == Kernel::Stencil2),
            "{name}"
        );
        let rank1 = !name.starts_with("custom");
        if rank1 {
            // A column pass and a row pass per level.
            assert_eq!(sep.passes.len(), 4, "{name}");
            assert!(
                sep.passes.iter().all(|p| p.kernel == Kernel::Stencil1),
                "{name}"
            );
        } else {
            assert_eq!(sep, gen, "{name}: a general mask must keep the 2D kernel");
        }
    }
}

fn separable_matches_general_on_rank1_masks(ctx: &GpuContext) {
    let mut rng = rng("gpu_separable_vs_general");
    let u = random_mask1(&mut rng, 2, -2, 6);
    let v = random_mask1(&mut rng, 2, -1, 5);
    let outer = subdiv::mask::Mask2::outer(&u, &v);
    let schemes = vec![
        (
            "bivariate P(1,1,0.05)".to_string(),
            Scheme::binary(1, 1, 0.05).unwrap(),
        ),
        (
            "ternary tensor β0=6".to_string(),
            Scheme::ternary(6.0).unwrap(),
        ),
        (
            "custom rank-1 2D".to_string(),
            Scheme::Custom(CustomMasks::Grid(vec![outer])),
        ),
    ];
    for (name, s) in schemes {
        for b in BOUNDS {
            let (r0, c0) = min_grid(&s, 1, b);
            let (rows, cols) = (r0 + rng.gen_range(0..6), c0 + rng.gen_range(0..6));
            let dim = rng.gen_range(1..=4);
            let plan = plan_grid(rows, cols, dim, &s, 1, b).unwrap();
            let what = format!("{name}, {b}, {rows}×{cols}, D={dim}");
            let g = Grid::new(rows, cols, dim, random_values(&mut rng, rows * cols * dim)).unwrap();
            let want = reference::refine_grid(&g, &s, 1, b).unwrap();
            let tol = grid_tolerance(&plan);
            let sep = run_grid(ctx, &g, &s, 1, b, &opts(false, true));
            let gen = run_grid(ctx, &g, &s, 1, b, &opts(false, false));
            assert_close(
                &format!("separable vs reference: {what}"),
                &sep,
                &want.data,
                tol,
            );
            assert_close(
                &format!("separable vs general: {what}"),
                &sep,
                &gen,
                2.0 * tol,
            );
        }
    }
}

fn intermediate_levels_are_never_fused_away(ctx: &GpuContext) {
    let mut rng = rng("gpu_fuse_all_levels");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let c = Curve::new(2, random_values(&mut rng, 2 * 13)).unwrap();
    let o = RunOptions {
        download: Download::All,
        ..opts(true, true)
    };
    let run = ctx.refine_curve(&c, &s, 3, Boundary::Periodic, &o).unwrap();
    let got: Vec<usize> = run.levels.iter().map(|(k, _)| *k).collect();
    assert_eq!(got, vec![1, 2, 3]);
    let want = reference::refine_curve_levels(&c, &s, 3, Boundary::Periodic).unwrap();
    for ((k, g), w) in run.levels.iter().zip(&want) {
        assert_close(&format!("level {k}"), &g.data, &w.data, 1e-5);
    }
}

/// Separable column passes of height fields whose width is a multiple of 4
/// run four columns per invocation as vec4s (and D = 4 points run as whole
/// vec4s); other widths one column at a time. All match the reference.
fn packed_vec4_passes_match_reference(ctx: &GpuContext) {
    let mut rng = rng("gpu_packed_vec4");
    let s = Scheme::binary(1, 0, 0.0625).unwrap();
    for b in BOUNDS {
        for (rows, cols) in [(9, 12), (10, 13), (7, 16)] {
            for dim in [1, 4] {
                let plan = plan_grid(rows, cols, dim, &s, 2, b).unwrap();
                let sched =
                    grid_schedule(&plan, rows, cols, &ctx.caps(), &opts(true, true)).unwrap();
                let what = format!("{b}, {rows}×{cols}, D={dim}");
                // The column pass of each group: packed when its width allows.
                for pair in sched.passes.chunks(2) {
                    let (row_pass, col_pass) = (&pair[0], &pair[1]);
                    let width = match sched.shapes[col_pass.level] {
                        subdiv::gpu::Shape::Grid(_, c) => c,
                        _ => unreachable!(),
                    };
                    let packed = dim == 4 || width % 4 == 0;
                    assert_eq!(col_pass.vec, packed, "{what}: column pass");
                    assert_eq!(col_pass.dim, if packed { 4 } else { 1 }, "{what}");
                    assert_eq!(row_pass.vec, dim == 4, "{what}: row pass");
                }
                let g =
                    Grid::new(rows, cols, dim, random_values(&mut rng, rows * cols * dim)).unwrap();
                let want = reference::refine_grid(&g, &s, 2, b).unwrap();
                let got = run_grid(ctx, &g, &s, 2, b, &opts(true, true));
                let tol = slack(&sched) * grid_tolerance(&plan);
                assert_close(&what, &got, &want.data, tol);
            }
        }
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "fused_curves_match_level_by_level_and_reference",
            fused_curves_match_level_by_level_and_reference,
        ),
        harness::gpu(
            "fused_grids_match_level_by_level_and_reference",
            fused_grids_match_level_by_level_and_reference,
        ),
        harness::gpu(
            "separable_passes_are_used_for_rank1_masks_only",
            separable_passes_are_used_for_rank1_masks_only,
        ),
        harness::gpu(
            "separable_matches_general_on_rank1_masks",
            separable_matches_general_on_rank1_masks,
        ),
        harness::gpu(
            "intermediate_levels_are_never_fused_away",
            intermediate_levels_are_never_fused_away,
        ),
        harness::gpu(
            "packed_vec4_passes_match_reference",
            packed_vec4_passes_match_reference,
        ),
    ];
    harness::module(module_path!(), tests)
}
