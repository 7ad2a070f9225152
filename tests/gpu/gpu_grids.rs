//! GPU grid refinement against the f64 reference on fresh random inputs, on
//! both grid paths, each by name: the general 2D kernel (`separable: false`,
//! every pass `Stencil2`) and, for rank-1 masks, the separable column and row
//! passes (`separable: true`, every pass `Stencil1`); each run checks from its
//! schedule that the path it names is the one that ran. Schemes: the
//! bivariate family, the ternary tensor product, custom non-separable 2D
//! masks (arity 2, 3 non-stationary, and 5 to exercise phase groups), all
//! three boundaries, D = 1..=4, 4 levels, sizes at the minimum, minimum + 1
//! and odd non-square sizes, and rows of cells wider than a workgroup (2
//! levels, dispatches whole and split along x). The general kernel runs
//! both ways: plain (`main`), and with its interior through workgroup tiles
//! (`gpu_tiles: true`, `main_tiled`; each such test checks that tiled runs
//! ran). Outputs are NaN-poisoned before every run.

use crate::support::gpu_common;

use gpu_common::*;
use rand::rngs::StdRng;
use subdiv::gpu::{GpuContext, Kernel, RunOptions, Schedule};
use subdiv::plan::plan_grid;
use subdiv::scheme::CustomMasks;
use subdiv::{reference, Boundary, Grid, Scheme};

const LEVELS: usize = 4;
const BOUNDARIES: [Boundary; 3] = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate];

/// Which grid path a run must take.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Path {
    /// The general 2D kernel, whatever the mask.
    General,
    /// The general 2D kernel, its interior through workgroup tiles.
    Tiled,
    /// A column pass and a row pass of the 1D kernel (rank-1 masks only).
    Separable,
    /// The same, the column pass's interior through workgroup tiles.
    SeparableTiled,
}

impl Path {
    fn options(self) -> RunOptions {
        RunOptions {
            separable: matches!(self, Path::Separable | Path::SeparableTiled),
            gpu_tiles: matches!(self, Path::Tiled | Path::SeparableTiled),
            ..poisoned_all()
        }
    }

    fn kernel(self) -> Kernel {
        match self {
            Path::General | Path::Tiled => Kernel::Stencil2,
            Path::Separable | Path::SeparableTiled => Kernel::Stencil1,
        }
    }
}

/// The tiled runs of a test's checks: a test of the tiled path must have
/// run some, or it tested the plain kernel twice.
fn assert_tiled(test: &str, path: Path, tiled_runs: usize) {
    match path {
        Path::Tiled | Path::SeparableTiled => {
            assert!(tiled_runs > 0, "{test}: no run went through main_tiled")
        }
        _ => assert_eq!(tiled_runs, 0, "{test}: {path:?} ran main_tiled"),
    }
}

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
) -> usize {
    let what = format!("{what}, {boundary}, {rows}×{cols}, D = {dim}");
    let grid = Grid::new(rows, cols, dim, random_values(rng, rows * cols * dim)).expect("grid");
    let plan = plan_grid(rows, cols, dim, scheme, levels, boundary).expect("plan");
    let tol = grid_tolerance(&plan);
    // The schedule `run_grid_plan` builds from these options: its kernels
    // say which path runs.
    let sched = grid_schedule(&plan, rows, cols, &ctx.caps_for(opts), opts).expect("schedule");
    let path = match (opts.separable, opts.gpu_tiles) {
        (true, false) => Path::Separable,
        (true, true) => Path::SeparableTiled,
        (false, true) => Path::Tiled,
        (false, false) => Path::General,
    };
    assert!(
        sched.passes.iter().all(|p| p.kernel == path.kernel()),
        "{what}: the {path:?} path must run only {:?} passes, got {:?}",
        path.kernel(),
        sched.passes.iter().map(|p| p.kernel).collect::<Vec<_>>()
    );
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
    sched
        .passes
        .iter()
        .flat_map(|p| &p.runs)
        .filter(|r| r.tiled)
        .count()
}

/// Every boundary × {minimum, minimum + 1, odd non-square}, D cycling through 1..=4.
fn matrix(ctx: &GpuContext, test: &str, levels: usize, path: Path, schemes: &[(&str, Scheme)]) {
    let mut rng = rng(test);
    let mut tiled = 0;
    for (name, scheme) in schemes {
        for (bi, b) in BOUNDARIES.into_iter().enumerate() {
            let (mr, mc) = min_grid(scheme, levels, b);
            // Cap the odd size so the last level stays near 3·10^5 points.
            let growth = (scheme.arity() as f64).powi(2 * levels as i32);
            let side = ((3e5 / growth).sqrt() as usize).min(13);
            let odd = (side.max(mr + 2) | 1, (side + 2).max(mc + 2) | 1);
            for (si, shape) in [(mr, mc), (mr + 1, mc + 1), odd].into_iter().enumerate() {
                let dim = 1 + (3 * bi + si) % 4;
                tiled += check(
                    ctx,
                    &mut rng,
                    name,
                    scheme,
                    levels,
                    b,
                    shape,
                    dim,
                    &path.options(),
                );
            }
        }
    }
    assert_tiled(test, path, tiled);
}

fn bivariate_family() -> Vec<(&'static str, Scheme)> {
    let s = |m, n, mu| Scheme::binary(m, n, mu).expect("scheme");
    vec![
        ("bivariate P(0,0,0)", s(0, 0, 0.0)),
        ("bivariate P(1,0,1/10)", s(1, 0, 0.1)),
        ("bivariate P(1,1,1/20)", s(1, 1, 0.05)),
        ("bivariate P(0,2,-1/25)", s(0, 2, -0.04)),
    ]
}

fn bivariate_family_general_2d_kernel(ctx: &GpuContext) {
    matrix(
        ctx,
        "bivariate_general",
        LEVELS,
        Path::General,
        &bivariate_family(),
    );
}

fn bivariate_family_tiled_2d_kernel(ctx: &GpuContext) {
    matrix(
        ctx,
        "bivariate_tiled",
        LEVELS,
        Path::Tiled,
        &bivariate_family(),
    );
}

fn bivariate_family_separable_passes(ctx: &GpuContext) {
    matrix(
        ctx,
        "bivariate_separable",
        LEVELS,
        Path::Separable,
        &bivariate_family(),
    );
}

fn bivariate_family_tiled_separable_passes(ctx: &GpuContext) {
    matrix(
        ctx,
        "bivariate_separable_tiled",
        LEVELS,
        Path::SeparableTiled,
        &bivariate_family(),
    );
}

fn ternary_family() -> Vec<(&'static str, Scheme)> {
    let s = |b| Scheme::ternary(b).expect("scheme");
    vec![
        ("ternary β0=-2", s(-2.0)),
        ("ternary β0=0.5", s(0.5)),
        ("ternary β0=2", s(2.0)),
        ("ternary β0=6", s(6.0)),
    ]
}

fn ternary_tensor_product_general_2d_kernel(ctx: &GpuContext) {
    matrix(
        ctx,
        "ternary_general",
        LEVELS,
        Path::General,
        &ternary_family(),
    );
}

fn ternary_tensor_product_separable_passes(ctx: &GpuContext) {
    matrix(
        ctx,
        "ternary_separable",
        LEVELS,
        Path::Separable,
        &ternary_family(),
    );
}

/// Non-separable 2D masks (which only the general kernel can run) and a
/// random 1D mask as a tensor product.
fn custom_masks_general_2d_kernel(ctx: &GpuContext) {
    custom_masks(ctx, Path::General);
}

/// The same masks through workgroup tiles.
fn custom_masks_tiled_2d_kernel(ctx: &GpuContext) {
    custom_masks(ctx, Path::Tiled);
}

fn custom_masks(ctx: &GpuContext, path: Path) {
    let mut r = rng("custom_grid (masks)");
    let two = random_mask2(&mut r, 2, [-2, -1], 5, 6);
    let three = vec![
        random_mask2(&mut r, 3, [-3, -2], 7, 6),
        random_mask2(&mut r, 3, [-4, -4], 8, 9),
    ];
    let tensor = random_mask1(&mut r, 2, -1, 6);
    matrix(
        ctx,
        &format!("custom_grid {path:?}"),
        LEVELS,
        path,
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

/// Random custom rank-1 masks (a 1D mask as a tensor product, and a 2D mask
/// given as an outer product) on the separable passes.
fn custom_rank1_masks_separable_passes(ctx: &GpuContext) {
    custom_rank1(ctx, Path::Separable);
}

/// The same masks, the column passes through workgroup tiles.
fn custom_rank1_masks_tiled_separable_passes(ctx: &GpuContext) {
    custom_rank1(ctx, Path::SeparableTiled);
}

fn custom_rank1(ctx: &GpuContext, path: Path) {
    let mut r = rng("custom_rank1 (masks)");
    let tensor = random_mask1(&mut r, 3, -2, 7);
    let (u, v) = (
        random_mask1(&mut r, 2, -2, 6),
        random_mask1(&mut r, 2, -1, 5),
    );
    let outer = subdiv::mask::Mask2::outer(&u, &v);
    matrix(
        ctx,
        &format!("custom_rank1 {path:?}"),
        LEVELS,
        path,
        &[
            (
                "custom 1D arity 3 as tensor product",
                Scheme::Custom(CustomMasks::Curve(vec![tensor])),
            ),
            (
                "custom 2D rank-1 arity 2",
                Scheme::Custom(CustomMasks::Grid(vec![outer])),
            ),
        ],
    );
}

/// 25 phase pairs: more than one thread's accumulators, so the kernel runs
/// phase groups.
fn arity_five_uses_phase_groups_and_matches_reference(ctx: &GpuContext) {
    let mut r = rng("arity_5 (mask)");
    let five = random_mask2(&mut r, 5, [-2, -3], 6, 7);
    for path in [Path::General, Path::Tiled] {
        matrix(
            ctx,
            &format!("arity_5 {path:?}"),
            2,
            path,
            &[(
                "custom 2D arity 5",
                Scheme::Custom(CustomMasks::Grid(vec![five.clone()])),
            )],
        );
    }
}

/// A tiny per-dimension limit splits the 2D kernel's dispatches too.
fn split_dispatches_match_reference(ctx: &GpuContext) {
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
            ctx,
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

/// Rows of cells wider than a workgroup from the first level on, so the
/// general kernel's interior workgroups start at cell columns other than the
/// first (what a kernel that stages each workgroup's window in workgroup
/// memory gets wrong first), also behind dispatches split along x; masks
/// with narrow and wide windows (8 taps per axis and phase, 8 · (64 + 7) · 4
/// values per workgroup window at D = 4). Odd widths leave a part-filled last
/// workgroup in every row. Plain and through workgroup tiles.
fn wide_rows_span_several_workgroups(ctx: &GpuContext) {
    let mut r = rng("wide_rows (masks)");
    let narrow = random_mask2(&mut r, 2, [-2, -3], 5, 6);
    let wide = random_mask2(&mut r, 2, [-7, -8], 15, 16);
    let three = random_mask2(&mut r, 3, [-3, -2], 7, 6);
    let cases = [
        (
            "arity 2",
            Scheme::Custom(CustomMasks::Grid(vec![narrow])),
            (5, 157),
        ),
        (
            "arity 2, wide window",
            Scheme::Custom(CustomMasks::Grid(vec![wide])),
            (9, 151),
        ),
        (
            "arity 3",
            Scheme::Custom(CustomMasks::Grid(vec![three])),
            (4, 203),
        ),
    ];
    for path in [Path::General, Path::Tiled] {
        let mut tiled = 0;
        for (ci, (name, scheme, shape)) in cases.iter().enumerate() {
            for (bi, b) in BOUNDARIES.into_iter().enumerate() {
                for (split, max_wg) in [(false, None), (true, Some(2))] {
                    let dim = 1 + (ci + 2 * bi + usize::from(split)) % 4;
                    let dim = if ci == 1 { 4 } else { dim };
                    let opts = RunOptions {
                        max_workgroups_per_dim: max_wg,
                        ..path.options()
                    };
                    let what = format!("{name}, {path:?}, x split {split}");
                    // Rows: as few as the boundary allows (the columns are what matters).
                    let rows = shape.0.max(min_grid(scheme, 2, b).0);
                    tiled += check(
                        ctx,
                        &mut r,
                        &what,
                        scheme,
                        2,
                        b,
                        (rows, shape.1),
                        dim,
                        &opts,
                    );
                }
            }
        }
        assert_tiled("wide_rows", path, tiled);
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "bivariate_family_general_2d_kernel",
            bivariate_family_general_2d_kernel,
        ),
        harness::gpu(
            "bivariate_family_tiled_2d_kernel",
            bivariate_family_tiled_2d_kernel,
        ),
        harness::gpu(
            "bivariate_family_separable_passes",
            bivariate_family_separable_passes,
        ),
        harness::gpu(
            "bivariate_family_tiled_separable_passes",
            bivariate_family_tiled_separable_passes,
        ),
        harness::gpu(
            "ternary_tensor_product_general_2d_kernel",
            ternary_tensor_product_general_2d_kernel,
        ),
        harness::gpu(
            "ternary_tensor_product_separable_passes",
            ternary_tensor_product_separable_passes,
        ),
        harness::gpu(
            "custom_masks_general_2d_kernel",
            custom_masks_general_2d_kernel,
        ),
        harness::gpu("custom_masks_tiled_2d_kernel", custom_masks_tiled_2d_kernel),
        harness::gpu(
            "custom_rank1_masks_separable_passes",
            custom_rank1_masks_separable_passes,
        ),
        harness::gpu(
            "custom_rank1_masks_tiled_separable_passes",
            custom_rank1_masks_tiled_separable_passes,
        ),
        harness::gpu(
            "arity_five_uses_phase_groups_and_matches_reference",
            arity_five_uses_phase_groups_and_matches_reference,
        ),
        harness::gpu(
            "split_dispatches_match_reference",
            split_dispatches_match_reference,
        ),
        harness::gpu(
            "wide_rows_span_several_workgroups",
            wide_rows_span_several_workgroups,
        ),
    ];
    harness::module(module_path!(), tests)
}
