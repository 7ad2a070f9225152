//! Tiling on the GPU: forced small tiles (`max_tile_values`, `memory_budget`)
//! on small random inputs equal the untiled run and the f64 reference, seams
//! included (random data, so a misplaced or swapped tile shows), each run
//! checked to have been cut into more than one tile (the `_counted` calls), for every boundary, fused or not, separable or not; a job whose
//! one-point tile cannot fit is a clear error naming both sizes.

use crate::support::gpu_common;

use gpu_common::*;
use rand::Rng;
use subdiv::data::{Curve, Grid};
use subdiv::gpu::GpuContext;
use subdiv::gpu::RunOptions;
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::reference;
use subdiv::stream::Precision;
use subdiv::{Boundary, Scheme};

const BOUNDS: [Boundary; 3] = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate];

fn opts(fuse: bool, separable: bool, max_tile_values: Option<u64>) -> RunOptions {
    RunOptions {
        poison: true,
        fuse,
        separable,
        max_tile_values,
        ..RunOptions::default()
    }
}

/// Runs `job` with tiles of at most `limit` values. Random sizes can ask for
/// tiles smaller than one point's halo; the limit then grows until a tile
/// fits, staying below the whole output `out` so the job is still tiled.
fn tiled_run<T>(out: u64, mut limit: u64, what: &str, job: impl Fn(u64) -> subdiv::Result<T>) -> T {
    loop {
        match job(limit) {
            Ok(t) => return t,
            Err(e) if e.to_string().contains("one-point tile") && limit * 2 < out => limit *= 2,
            Err(e) => panic!("{what}: {e}"),
        }
    }
}

fn tiled_curves_equal_untiled_and_reference(ctx: &GpuContext) {
    let mut rng = rng("gpu_tiled_curves");
    let schemes = [
        Scheme::binary(1, 1, 0.05).unwrap(),
        Scheme::ternary(6.0).unwrap(),
    ];
    for s in &schemes {
        for b in BOUNDS {
            for fuse in [true, false] {
                let levels = 3;
                let n = min_curve(s, levels, b) + rng.gen_range(3..20);
                let dim = rng.gen_range(1..=3);
                let c = Curve::new(dim, random_values(&mut rng, n * dim)).unwrap();
                let plan = plan_curve(n, dim, s, levels, b).unwrap();
                let out = (plan.output_len(n) * dim) as u64;
                let limit = (out / 5).max(dim as u64 * 8);
                assert!(out > limit, "the output must not fit one tile");
                let what = format!(
                    "{}, {b}, fuse {fuse}, n={n}, D={dim}, tile ≤ {limit} values",
                    s.describe()
                );
                let want = reference::refine_curve(&c, s, levels, b).unwrap();
                let whole = ctx
                    .refine_curve_last(&c, s, levels, b, &opts(fuse, true, None))
                    .unwrap();
                let (tiled, tiles) = tiled_run(out, limit, &what, |l| {
                    ctx.refine_curve_last_counted(&c, s, levels, b, &opts(fuse, true, Some(l)))
                });
                assert!(tiles > 1, "{what}: ran as {tiles} tile(s)");
                let tol = 8.0 * curve_tolerance(&plan);
                assert_close(
                    &format!("tiled vs reference: {what}"),
                    &tiled.data,
                    &want.data,
                    tol,
                );
                assert_close(
                    &format!("tiled vs untiled: {what}"),
                    &tiled.data,
                    &whole.data,
                    tol,
                );
            }
        }
    }
}

fn tiled_grids_equal_untiled_and_reference(ctx: &GpuContext) {
    let mut rng = rng("gpu_tiled_grids");
    let schemes = [
        Scheme::binary(1, 0, 1.0 / 16.0).unwrap(),
        Scheme::ternary(2.26).unwrap(),
    ];
    for s in &schemes {
        for b in BOUNDS {
            for (fuse, sep) in [(true, true), (false, true), (true, false)] {
                let levels = 2;
                let (r0, c0) = min_grid(s, levels, b);
                let (rows, cols) = (r0 + rng.gen_range(2..7), c0 + rng.gen_range(2..7));
                let dim = rng.gen_range(1..=3);
                let g =
                    Grid::new(rows, cols, dim, random_values(&mut rng, rows * cols * dim)).unwrap();
                let plan = plan_grid(rows, cols, dim, s, levels, b).unwrap();
                let (or, oc) = plan.output_shape(rows, cols);
                let out = (or * oc * dim) as u64;
                let limit = out / 7;
                let what = format!(
                    "{}, {b}, fuse {fuse}, separable {sep}, {rows}×{cols}, D={dim}, tile ≤ {limit} values",
                    s.describe()
                );
                let want = reference::refine_grid(&g, s, levels, b).unwrap();
                let whole = ctx
                    .refine_grid_last(&g, s, levels, b, &opts(fuse, sep, None))
                    .unwrap();
                let (tiled, tiles) = tiled_run(out, limit, &what, |l| {
                    ctx.refine_grid_last_counted(&g, s, levels, b, &opts(fuse, sep, Some(l)))
                });
                assert!(tiles > 1, "{what}: ran as {tiles} tile(s)");
                assert_eq!((tiled.rows, tiled.cols), (or, oc), "{what}");
                let tol = 8.0 * grid_tolerance(&plan);
                assert_close(
                    &format!("tiled vs reference: {what}"),
                    &tiled.data,
                    &want.data,
                    tol,
                );
                assert_close(
                    &format!("tiled vs untiled: {what}"),
                    &tiled.data,
                    &whole.data,
                    tol,
                );
            }
        }
    }
}

fn a_memory_budget_tiles_too(ctx: &GpuContext) {
    let mut rng = rng("gpu_budget_tiles");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let g = Grid::new(20, 17, 1, random_values(&mut rng, 20 * 17)).unwrap();
    let b = Boundary::Periodic;
    let want = reference::refine_grid(&g, &s, 3, b).unwrap();
    // The whole job needs ~(340 + 21760 + 2·10880)·4 bytes; allow a sixth.
    let o = RunOptions {
        memory_budget: Some(30_000),
        ..RunOptions::default()
    };
    let (got, tiles) = ctx.refine_grid_last_counted(&g, &s, 3, b, &o).unwrap();
    assert!(
        tiles > 1,
        "a budget under the job's memory ran as {tiles} tile(s)"
    );
    let plan = plan_grid(20, 17, 1, &s, 3, b).unwrap();
    assert_close(
        "budget-tiled vs reference",
        &got.data,
        &want.data,
        8.0 * grid_tolerance(&plan),
    );
}

fn a_tile_that_cannot_fit_names_both_sizes(ctx: &GpuContext) {
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let g = Grid::new(12, 12, 2, vec![0.5; 12 * 12 * 2]).unwrap();
    let e = ctx
        .refine_grid_last(&g, &s, 3, Boundary::Periodic, &opts(true, true, Some(4)))
        .expect_err("a 16-byte buffer limit cannot hold a tile's halo");
    let msg = e.to_string();
    assert!(msg.contains("16 bytes"), "the limit is missing: {msg}");
    assert!(msg.contains("needs"), "the requirement is missing: {msg}");
    let c = Curve::new(1, vec![1.0; 40]).unwrap();
    let o = RunOptions {
        memory_budget: Some(8),
        ..RunOptions::default()
    };
    let msg = ctx
        .refine_curve_last(&c, &s, 2, Boundary::Trim, &o)
        .expect_err("8 bytes hold no tile")
        .to_string();
    assert!(
        msg.contains("memory budget") && msg.contains("8 bytes"),
        "{msg}"
    );
}

/// `refine_grid_to_npy` on the GPU: under a budget smaller than the output,
/// bands of full rows stream to the file and equal the reference, in f32
/// and f64 files; a budget no band fits is a budget error that leaves no file.
fn gpu_streams_npy_bands_and_fails_cleanly(ctx: &GpuContext) {
    let mut rng = rng("gpu_stream_npy");
    let dir = tempfile::tempdir().unwrap();
    let scheme = Scheme::binary(1, 0, 0.0625).unwrap();
    for b in BOUNDS {
        for (dim, precision) in [(1, Precision::F64), (3, Precision::F32)] {
            let (rows, cols) = (13 + rng.gen_range(0..4), 11 + rng.gen_range(0..4));
            let g = Grid::new(rows, cols, dim, random_values(&mut rng, rows * cols * dim)).unwrap();
            let plan = plan_grid(rows, cols, dim, &scheme, 2, b).unwrap();
            let (ro, co) = plan.output_shape(rows, cols);
            let path = dir.path().join(format!("{b}-{dim}.npy"));
            let what = format!("{b}, {rows}×{cols}, D={dim}");
            // The job's floor, one for every backend (the CPU's and the
            // reference's streamers included), from the refusal of 1 byte.
            let o = RunOptions {
                memory_budget: Some(1),
                ..opts(true, true, None)
            };
            let floor =
                match ctx.refine_grid_to_npy_counted(&g, &scheme, 2, b, &o, &path, precision) {
                    Err(subdiv::Error::MemoryBudget { needed, .. }) => needed,
                    other => panic!("{what}: 1 byte must be refused, got {other:?}"),
                };
            // Under the output's own size: one band cannot hold it all.
            let budget = ((ro * co * dim * 4) as u64 * 3 / 4).max(floor);
            let o = RunOptions {
                memory_budget: Some(budget),
                ..opts(true, true, None)
            };
            let (shape, bands) = ctx
                .refine_grid_to_npy_counted(&g, &scheme, 2, b, &o, &path, precision)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_eq!(shape, (ro, co), "{what}");
            assert!(bands > 1, "{what}: streamed as {bands} band(s)");
            let got = match subdiv::io::read(&path, true).unwrap() {
                subdiv::Data::Grid(g) => g,
                d => panic!("{what}: read back {d:?}"),
            };
            assert_eq!((got.rows, got.cols, got.dim), (ro, co, dim), "{what}");
            let want = reference::refine_grid(&g, &scheme, 2, b).unwrap();
            assert_close(&what, &got.data, &want.data, grid_tolerance(&plan));
        }
    }
    let g = Grid::new(9, 9, 1, random_values(&mut rng, 81)).unwrap();
    let path = dir.path().join("too-small.npy");
    let o = RunOptions {
        memory_budget: Some(64),
        ..opts(true, true, None)
    };
    let before: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    match ctx.refine_grid_to_npy(
        &g,
        &scheme,
        2,
        Boundary::Periodic,
        &o,
        &path,
        Precision::F64,
    ) {
        Err(subdiv::Error::MemoryBudget { budget, needed, .. }) => {
            assert_eq!(budget, 64);
            assert!(needed > 64);
        }
        other => panic!("a 64-byte budget must be refused, got {other:?}"),
    }
    assert!(!path.exists(), "a failed stream left {}", path.display());
    let after: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
    assert_eq!(
        before.len(),
        after.len(),
        "a failed stream left a temporary file"
    );
}

/// `refine_curve_to_npy` on the GPU: tiles under a budget smaller than the
/// output stream in order and equal the reference, for every boundary.
fn gpu_streams_curves_to_npy(ctx: &GpuContext) {
    let mut rng = rng("gpu_stream_curve");
    let dir = tempfile::tempdir().unwrap();
    let scheme = Scheme::ternary(2.26).unwrap();
    for b in BOUNDS {
        let (n, dim) = (21 + rng.gen_range(0..5), 2);
        let c = Curve::new(dim, random_values(&mut rng, n * dim)).unwrap();
        let plan = plan_curve(n, dim, &scheme, 3, b).unwrap();
        let n_out = plan.output_len(n);
        let o = RunOptions {
            memory_budget: Some((n_out * dim * 4) as u64 / 2),
            ..opts(true, true, None)
        };
        let path = dir.path().join(format!("{b}.npy"));
        let what = format!("{b}, n={n}");
        let (points, tiles) = ctx
            .refine_curve_to_npy_counted(&c, &scheme, 3, b, &o, &path, Precision::F64)
            .unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_eq!(points, n_out, "{what}");
        assert!(tiles > 1, "{what}: streamed as {tiles} tile(s)");
        let got = match subdiv::io::read(&path, false).unwrap() {
            subdiv::Data::Curve(c) => c,
            d => panic!("{what}: read back {d:?}"),
        };
        let want = reference::refine_curve(&c, &scheme, 3, b).unwrap();
        assert_close(&what, &got.data, &want.data, curve_tolerance(&plan));
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "tiled_curves_equal_untiled_and_reference",
            tiled_curves_equal_untiled_and_reference,
        ),
        harness::gpu(
            "tiled_grids_equal_untiled_and_reference",
            tiled_grids_equal_untiled_and_reference,
        ),
        harness::gpu("a_memory_budget_tiles_too", a_memory_budget_tiles_too),
        harness::gpu(
            "a_tile_that_cannot_fit_names_both_sizes",
            a_tile_that_cannot_fit_names_both_sizes,
        ),
        harness::gpu(
            "gpu_streams_npy_bands_and_fails_cleanly",
            gpu_streams_npy_bands_and_fails_cleanly,
        ),
        harness::gpu("gpu_streams_curves_to_npy", gpu_streams_curves_to_npy),
    ];
    harness::module(module_path!(), tests)
}
