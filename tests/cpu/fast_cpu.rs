//! The fast CPU backend (f64 and f32) against the f64 reference on fresh
//! random inputs: every scheme family, every boundary, D = 1..=4, the
//! smallest accepted sizes and one more, and a larger odd size.
//!
//! Tolerances, relative to the reference output's largest magnitude:
//! f64 `1e-12` (only the summation order differs), f32 `2e-6` per level
//! (taps rounded once, one rounding per tap and pass).

use crate::support::cpu_door;
use crate::support::fast_support;
use crate::support::gpu_common::norm2;

use fast_support::*;
use rand::Rng;
use subdiv::cpu::{self, CpuOptions};
use subdiv::plan::plan_grid;
use subdiv::reference;
use subdiv::{Boundary, Grid, Scheme};

const F64_TOL: f64 = 1e-12;

fn f32_tol(levels: usize) -> f64 {
    2e-6 * levels.max(1) as f64
}

fn option_sets() -> Vec<CpuOptions> {
    vec![
        CpuOptions::default(),
        CpuOptions {
            fuse: false,
            separable: false,
            threads: Some(1),
            ..CpuOptions::default()
        },
    ]
}

fn check_curve(
    rng: &mut rand::rngs::StdRng,
    name: &str,
    s: &Scheme,
    b: Boundary,
    levels: usize,
    n: usize,
    dim: usize,
) {
    let c = rand_curve(rng, n, dim);
    let want = reference::refine_curve(&c, s, levels, b).unwrap();
    for opts in option_sets() {
        let ctx = format!("{name}, {b}, {levels} levels, n={n}, D={dim}, {opts:?}");
        let got = cpu_door::refine_curve_f64(&c, s, levels, b, &opts).unwrap();
        assert_eq!(got.dim, dim, "{ctx}");
        let e = rel_err(&got.data, &want.data);
        assert!(e <= F64_TOL, "f64 error {e:e}: {ctx}");
        let got = cpu_door::refine_curve_f32(&c, s, levels, b, &opts).unwrap();
        let g: Vec<f64> = got.data.iter().map(|&x| x as f64).collect();
        let e = rel_err(&g, &want.data);
        assert!(e <= f32_tol(levels), "f32 error {e:e}: {ctx}");
    }
}

#[test]
fn curves_match_reference() {
    let mut rng = rng("curves_match_reference");
    for (name, s) in curve_schemes() {
        for b in BOUNDARIES {
            for levels in [1, 2, 3, 4] {
                let min = min_curve(&s, levels, b);
                for (k, n) in [min, min + 1, min + 7 + rng.gen_range(0..20)]
                    .into_iter()
                    .enumerate()
                {
                    let dim = 1 + (k + levels) % 4;
                    check_curve(&mut rng, &name, &s, b, levels, n, dim);
                }
            }
        }
    }
}

#[test]
fn curves_every_dimension() {
    let mut rng = rng("curves_every_dimension");
    let s = Scheme::binary(2, 1, 0.03).unwrap();
    for b in BOUNDARIES {
        for dim in 1..=4 {
            let n = min_curve(&s, 3, b) + rng.gen_range(0..5);
            check_curve(&mut rng, "binary P(2,1,0.03)", &s, b, 3, n, dim);
        }
    }
}

#[test]
fn zero_levels_copy_the_input() {
    let mut rng = rng("zero_levels_copy_the_input");
    let c = rand_curve(&mut rng, 5, 2);
    let s = Scheme::binary(1, 0, 0.0).unwrap();
    let got =
        cpu_door::refine_curve_f64(&c, &s, 0, Boundary::Trim, &CpuOptions::default()).unwrap();
    assert_eq!(got, c);
    let g = rand_grid(&mut rng, 3, 4, 2);
    let got =
        cpu_door::refine_grid_f64(&g, &s, 0, Boundary::Periodic, &CpuOptions::default()).unwrap();
    assert_eq!(got, g);
}

fn check_grid(
    rng: &mut rand::rngs::StdRng,
    name: &str,
    s: &Scheme,
    b: Boundary,
    levels: usize,
    (rows, cols): (usize, usize),
    dim: usize,
) {
    let g = rand_grid(rng, rows, cols, dim);
    let want = reference::refine_grid(&g, s, levels, b).unwrap();
    for opts in option_sets() {
        let ctx = format!("{name}, {b}, {levels} levels, {rows}×{cols}, D={dim}, {opts:?}");
        let got = cpu_door::refine_grid_f64(&g, s, levels, b, &opts).unwrap();
        assert_eq!(
            (got.rows, got.cols, got.dim),
            (want.rows, want.cols, dim),
            "{ctx}"
        );
        let e = rel_err(&got.data, &want.data);
        assert!(e <= F64_TOL, "f64 error {e:e}: {ctx}");
        let got = cpu_door::refine_grid_f32(&g, s, levels, b, &opts).unwrap();
        assert_eq!((got.rows, got.cols), (want.rows, want.cols), "{ctx}");
        let v: Vec<f64> = got.data.iter().map(|&x| x as f64).collect();
        let e = rel_err(&v, &want.data);
        assert!(e <= f32_tol(levels), "f32 error {e:e}: {ctx}");
    }
}

#[test]
fn grids_match_reference() {
    let mut rng = rng("grids_match_reference");
    for (name, s) in grid_schemes() {
        for b in BOUNDARIES {
            for levels in [1, 2] {
                let (r0, c0) = min_grid(&s, levels, b);
                let sizes = [
                    (r0, c0),
                    (r0 + 1, c0),
                    (r0, c0 + 1),
                    (r0 + 2 + rng.gen_range(0..3), c0 + 3),
                ];
                for (k, sz) in sizes.into_iter().enumerate() {
                    let dim = 1 + (k + levels) % 4;
                    check_grid(&mut rng, &name, &s, b, levels, sz, dim);
                }
            }
        }
    }
}

#[test]
fn grids_three_levels_every_dimension() {
    let mut rng = rng("grids_three_levels_every_dimension");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    for b in BOUNDARIES {
        let (r0, c0) = min_grid(&s, 3, b);
        for dim in 1..=4 {
            check_grid(
                &mut rng,
                "bivariate P(1,0,1/16)",
                &s,
                b,
                3,
                (r0 + dim, c0 + 1),
                dim,
            );
        }
    }
}

#[test]
fn bad_input_is_a_typed_error() {
    let mut rng = rng("bad_input_is_a_typed_error");
    let s = Scheme::ternary(6.0).unwrap();
    let c = rand_curve(&mut rng, 2, 1);
    let e =
        cpu_door::refine_curve_f32(&c, &s, 1, Boundary::Trim, &CpuOptions::default()).unwrap_err();
    assert!(
        matches!(e, subdiv::Error::TooFewPoints { min: 3, .. }),
        "{e}"
    );
    let opts = CpuOptions {
        threads: Some(0),
        ..CpuOptions::default()
    };
    let e = cpu_door::refine_curve_f64(
        &rand_curve(&mut rng, 8, 1),
        &s,
        1,
        Boundary::Periodic,
        &opts,
    )
    .unwrap_err();
    assert!(e.to_string().contains("threads"), "{e}");
}

/// The smallest input length whose `levels`-level refinement has exactly
/// `n_out` points, if one has.
fn input_for(s: &Scheme, levels: usize, b: Boundary, n_out: usize) -> Option<usize> {
    smallest(n_out, |n| {
        subdiv::plan::plan_curve(n, 1, s, levels, b)
            .map(|p| p.output_len(n))
            .unwrap_or(0)
    })
}

/// The smallest `n` with `out(n) == n_out`, if any, by bisection (output
/// length grows with input length; rejected inputs count as 0).
fn smallest(n_out: usize, out: impl Fn(usize) -> usize) -> Option<usize> {
    let (mut lo, mut hi) = (1, n_out + 1);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if out(mid) < n_out {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    (out(lo) == n_out).then_some(lo)
}

/// Schemes whose output lengths together hit every parity: 7 taps
/// (trim keeps 2N − 5), 6 taps (2N − 4), ternary (3N − 8); on grids the
/// columns take the `z2` factor, which is odd-length (9 taps, 2N − 7 under
/// trim) only for n ≥ 1 (`P(0,1,μ)`).
fn threshold_schemes() -> Vec<(&'static str, Scheme)> {
    vec![
        ("P(1,0,1/16)", Scheme::binary(1, 0, 1.0 / 16.0).unwrap()),
        ("P(0,1,0.02)", Scheme::binary(0, 1, 0.02).unwrap()),
        ("P(0,0,0.03)", Scheme::binary(0, 0, 0.03).unwrap()),
        ("ternary β0=6", Scheme::ternary(6.0).unwrap()),
    ]
}

/// Curves whose last pass is split into chunks of
/// `CURVE_CHUNK_VALUES / D` points: one point under one chunk, exactly one,
/// one over, and two chunks and a point, for every D, one and two (fused)
/// levels, every value compared with the reference.
#[test]
fn curve_chunks_at_every_threshold_full_density() {
    let mut rng = rng("curve_chunks_at_every_threshold_full_density");
    for dim in 1..=4 {
        let c = cpu::CURVE_CHUNK_VALUES / dim;
        for target in [c - 1, c, c + 1, 2 * c + 1] {
            let mut hits = 0;
            for (name, s) in threshold_schemes() {
                for b in BOUNDARIES {
                    for levels in [1, 2] {
                        if let Some(n) = input_for(&s, levels, b, target) {
                            check_curve(&mut rng, name, &s, b, levels, n, dim);
                            hits += 1;
                        }
                    }
                }
            }
            assert!(hits > 0, "no case makes {target} points (D={dim})");
        }
    }
}

/// Grids whose output rows are `TILE − 1`, `TILE`, `TILE + 1` and
/// `2·TILE + 1` values wide (or the nearest widths D allows), so the
/// axis-0 pass cuts its rows into one tile, one and a bit, and three.
#[test]
fn grid_column_tiles_at_every_threshold_full_density() {
    let mut rng = rng("grid_column_tiles_at_every_threshold_full_density");
    let t = cpu::GRID_TILE_VALUES;
    for dim in 1..=4 {
        for width in [t - 1, t, t + 1, 2 * t + 1] {
            let mut targets = vec![width / dim];
            if width % dim != 0 {
                targets.push(width / dim + 1);
            }
            for cols_out in targets {
                let mut hits = 0;
                for (name, s) in threshold_schemes() {
                    for b in BOUNDARIES {
                        // Columns: the scheme's axis-1 factor; find the input width.
                        let Some(c) = smallest(cols_out, |c| {
                            subdiv::plan::plan_grid(12, c, 1, &s, 1, b)
                                .map(|p| p.output_shape(12, c).1)
                                .unwrap_or(0)
                        }) else {
                            continue;
                        };
                        let r = min_grid(&s, 1, b).0 + 2;
                        check_grid(&mut rng, name, &s, b, 1, (r, c), dim);
                        hits += 1;
                    }
                }
                assert!(hits > 0, "no case makes {cols_out} columns (D={dim})");
            }
        }
    }
}

/// Separable outputs of just under, exactly and one row over 8 MiB (where
/// the axis-0 pass once switched to non-temporal stores): in f32 (2^21
/// values) and in f64 (2^20 values); every value compared with the
/// reference.
#[test]
fn eight_mib_outputs_full_density() {
    let mut rng = rng("eight_mib_outputs_full_density");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    // Rows keep 2N − 5 under trim (7 taps), columns 2N − 4 (6 taps).
    for (cols_in, bytes) in [(1026usize, 4usize), (514, 8)] {
        for (rows_in, b, rel) in [
            (512, Boundary::Periodic, std::cmp::Ordering::Equal),
            (514, Boundary::Trim, std::cmp::Ordering::Less),
            (515, Boundary::Trim, std::cmp::Ordering::Greater),
        ] {
            // Periodic doubles: 2·(cols_in − 2) = the trimmed 2·cols_in − 4.
            let cols_in = if b == Boundary::Periodic {
                cols_in - 2
            } else {
                cols_in
            };
            let p = subdiv::plan::plan_grid(rows_in, cols_in, 1, &s, 1, b).unwrap();
            let (r, c) = p.output_shape(rows_in, cols_in);
            assert_eq!(
                (r * c * bytes).cmp(&(8 << 20)),
                rel,
                "{r}×{c} of {bytes}-byte values against the threshold"
            );
            let g = rand_grid(&mut rng, rows_in, cols_in, 1);
            let want = reference::refine_grid(&g, &s, 1, b).unwrap();
            let opts = CpuOptions::default();
            let e = if bytes == 8 {
                let got = cpu_door::refine_grid_f64(&g, &s, 1, b, &opts).unwrap();
                let e = rel_err(&got.data, &want.data);
                assert!(e <= F64_TOL, "f64 {r}×{c}, {b}: {e:e}");
                e
            } else {
                let got = cpu_door::refine_grid_f32(&g, &s, 1, b, &opts).unwrap();
                let v: Vec<f64> = got.data.iter().map(|&x| f64::from(x)).collect();
                let e = rel_err(&v, &want.data);
                assert!(e <= f32_tol(1), "f32 {r}×{c}, {b}: {e:e}");
                e
            };
            eprintln!("{r}×{c} × {bytes} B ({rel:?} 8 MiB), {b}: error {e:.1e}");
        }
    }
}

/// Separable (binary and ternary: the two- and three-phase column kernels)
/// and low-rank (W6, ternary 2D) grid schemes, for the banded-pass tests.
fn banded_schemes() -> [(&'static str, Scheme); 4] {
    [
        (
            "bivariate P(1,0,1/16)",
            Scheme::binary(1, 0, 1.0 / 16.0).unwrap(),
        ),
        ("ternary β0=6", Scheme::ternary(6.0).unwrap()),
        ("custom W6 (non-separable)", w6_scheme()),
        ("custom ternary 2D (non-separable)", ternary_2d()),
    ]
}

/// The banded row/column pass splits each output into runs of coarse rows,
/// one per task, each re-computing its first window of intermediate rows;
/// the run length depends on the pool size. Grids from the smallest to
/// over a hundred rows, under 1, 2, 3 and 5 threads, for separable (binary
/// and ternary: the two- and three-phase scalar column kernels) and
/// low-rank masks (W6, ternary 2D), every boundary, and output rows on
/// either side of the scalar kernel's 16-`q` blocks; every value compared
/// with the reference.
#[test]
fn banded_runs_at_every_seam() {
    let mut rng = rng("banded_runs_at_every_seam");
    let schemes = banded_schemes();
    for (name, s) in &schemes {
        for b in BOUNDARIES {
            let (r0, c0) = min_grid(s, 1, b);
            for (rows, dc) in [(r0, 0), (r0 + 1, 15), (37, 16), (67, 17), (130, 33)] {
                let rows = rows.max(r0);
                let cols = c0 + dc;
                let dim = 1 + rows % 2;
                let g = rand_grid(&mut rng, rows, cols, dim);
                let want = reference::refine_grid(&g, s, 1, b).unwrap();
                for threads in [1, 2, 3, 5] {
                    let opts = CpuOptions {
                        threads: Some(threads),
                        ..CpuOptions::default()
                    };
                    let ctx = format!("{name}, {b}, {rows}×{cols}, D={dim}, {threads} threads");
                    let got = cpu_door::refine_grid_f64(&g, s, 1, b, &opts).unwrap();
                    let e = rel_err(&got.data, &want.data);
                    assert!(e <= F64_TOL, "f64 error {e:e}: {ctx}");
                    let got = cpu_door::refine_grid_f32(&g, s, 1, b, &opts).unwrap();
                    let v: Vec<f64> = got.data.iter().map(|&x| x as f64).collect();
                    let e = rel_err(&v, &want.data);
                    assert!(e <= f32_tol(1), "f32 error {e:e}: {ctx}");
                }
            }
        }
    }
}

/// Levels that are not fused run as one chain of banded passes, each task
/// computing the rows of the levels between that its window reads (wrapped,
/// mirrored and ghost rows included). Two and three levels, not fused and
/// fused, separable and low-rank masks, every boundary, sizes from the
/// smallest to over a hundred rows, 1 and 3 threads; every value compared
/// with the reference.
#[test]
fn chained_levels_match_reference() {
    let mut rng = rng("chained_levels_match_reference");
    let schemes = banded_schemes();
    for (name, s) in &schemes {
        for b in BOUNDARIES {
            for levels in [2, 3] {
                if levels == 3 && name.contains("ternary") {
                    continue; // 27× per axis: large outputs, same code paths
                }
                let (r0, c0) = min_grid(s, levels, b);
                for (rows, cols) in [(r0, c0), (r0 + 1, c0 + 2), (r0.max(60) + 3, c0 + 1)] {
                    let dim = 1 + (rows + levels) % 3;
                    let g = rand_grid(&mut rng, rows, cols, dim);
                    let want = reference::refine_grid(&g, s, levels, b).unwrap();
                    for (fuse, threads) in [(false, 1), (false, 3), (true, 3)] {
                        let opts = CpuOptions {
                            fuse,
                            threads: Some(threads),
                            ..CpuOptions::default()
                        };
                        let ctx = format!(
                            "{name}, {b}, {levels} levels, {rows}×{cols}, D={dim}, fuse={fuse}, {threads} threads"
                        );
                        let got = cpu_door::refine_grid_f64(&g, s, levels, b, &opts).unwrap();
                        assert_eq!((got.rows, got.cols), (want.rows, want.cols), "{ctx}");
                        let e = rel_err(&got.data, &want.data);
                        assert!(e <= F64_TOL, "f64 error {e:e}: {ctx}");
                        let got = cpu_door::refine_grid_f32(&g, s, levels, b, &opts).unwrap();
                        let v: Vec<f64> = got.data.iter().map(|&x| x as f64).collect();
                        let e = f32_err(&g, s, levels, b, &v, &want.data);
                        assert!(e <= f32_tol(levels), "f32 error {e:e}: {ctx}");
                    }
                }
            }
        }
    }
}

/// The f32 result's largest error relative to the largest magnitude the
/// levels can reach: the input's largest times each level's operator norm
/// (the most any phase's taps sum to in absolute value), or the output's
/// largest if that is more. The rounding error of a level is bounded by
/// the sums it computes, not by their result: on a small trimmed grid a
/// mask with negative taps can cancel the output far below the values it
/// was computed from.
fn f32_err(g: &Grid, s: &Scheme, levels: usize, b: Boundary, got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    assert!(got.iter().all(|x| x.is_finite()), "a non-finite f32 value");
    let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let plan = plan_grid(g.rows, g.cols, g.dim, s, levels, b).unwrap();
    let growth: f64 = plan.masks.iter().map(norm2).product();
    let peak = max_abs(want).max(max_abs(&g.data) * growth);
    let diff = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    diff / peak
}

/// `Options::precision = F32` through the door: the fast CPU backend
/// computes in f32 (every value an f32, widened exactly — an f64 run gives
/// values f32 cannot hold), within the f32 bound of the reference, for the
/// last level and every level, and the result says so; the reference
/// ignores the option (it is the f64 oracle).
#[test]
fn the_door_computes_in_f32_when_asked() {
    use subdiv::{Backend, Data, Grid, Job, Precision};
    let mut rng = rng("door_f32");
    let (rows, cols) = (rng.gen_range(5..9), rng.gen_range(5..9));
    let values: Vec<f64> = (0..rows * cols)
        .map(|_| rng.gen_range(-1.0f64..1.0) as f32 as f64)
        .collect();
    let g = Grid::new(rows, cols, 1, values).unwrap();
    let s = Scheme::binary(1, 1, 1.0 / 32.0).unwrap();
    let levels = 3;
    let want = reference::refine_grid(&g, &s, levels, Boundary::Reflect).unwrap();
    let scale = want.data.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for every in [false, true] {
        let mut job = Job::new(g.clone(), s.clone(), levels, Boundary::Reflect);
        if every {
            job = job.every_level();
        }
        let f64_run = subdiv::refine(&job, Backend::Cpu).unwrap();
        assert_eq!(f64_run.precision, Precision::F64);
        let last64 = f64_run.levels().last().unwrap().values().to_vec();
        assert!(
            last64.iter().any(|&v| v as f32 as f64 != v),
            "f64 run gave only f32 values"
        );
        job.options.precision = Precision::F32;
        let r = subdiv::refine(&job, Backend::Cpu).unwrap();
        assert_eq!(r.precision, Precision::F32);
        assert_eq!(r.levels().len(), if every { levels } else { 1 });
        let Some(Data::Grid(last)) = r.levels().last() else {
            panic!("no grid")
        };
        assert_eq!(last.data.len(), want.data.len());
        for (&v, &w) in last.data.iter().zip(&want.data) {
            assert_eq!(v as f32 as f64, v, "a value not computed in f32");
            assert!((v - w).abs() <= f32_tol(levels) * scale, "{v} vs {w}");
        }
        let reference = subdiv::refine(&job, Backend::Reference).unwrap();
        assert_eq!(reference.precision, Precision::F64);
        assert_eq!(reference.levels().last().unwrap().values(), &want.data[..]);
    }
}
