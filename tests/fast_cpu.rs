//! The fast CPU backend (f64 and f32) against the f64 reference on fresh
//! random inputs: every scheme family, every boundary, D = 1..=4, the
//! smallest accepted sizes and one more, and a larger odd size.
//!
//! Tolerances, relative to the reference output's largest magnitude:
//! f64 `1e-12` (only the summation order differs), f32 `2e-6` per level
//! (taps rounded once, one rounding per tap and pass).

mod fast_support;

use fast_support::*;
use rand::Rng;
use subdiv::cpu::{self, CpuOptions};
use subdiv::reference;
use subdiv::{Boundary, Scheme};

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
        let got = cpu::refine_curve_f64(&c, s, levels, b, &opts).unwrap();
        assert_eq!(got.dim, dim, "{ctx}");
        let e = rel_err(&got.data, &want.data);
        assert!(e <= F64_TOL, "f64 error {e:e}: {ctx}");
        let got = cpu::refine_curve_f32(&c, s, levels, b, &opts).unwrap();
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
    let got = cpu::refine_curve_f64(&c, &s, 0, Boundary::Trim, &CpuOptions::default()).unwrap();
    assert_eq!(got, c);
    let g = rand_grid(&mut rng, 3, 4, 2);
    let got = cpu::refine_grid_f64(&g, &s, 0, Boundary::Periodic, &CpuOptions::default()).unwrap();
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
        let got = cpu::refine_grid_f64(&g, s, levels, b, &opts).unwrap();
        assert_eq!(
            (got.rows, got.cols, got.dim),
            (want.rows, want.cols, dim),
            "{ctx}"
        );
        let e = rel_err(&got.data, &want.data);
        assert!(e <= F64_TOL, "f64 error {e:e}: {ctx}");
        let got = cpu::refine_grid_f32(&g, s, levels, b, &opts).unwrap();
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
    let e = cpu::refine_curve_f32(&c, &s, 1, Boundary::Trim, &CpuOptions::default()).unwrap_err();
    assert!(
        matches!(e, subdiv::Error::TooFewPoints { min: 3, .. }),
        "{e}"
    );
    let opts = CpuOptions {
        threads: Some(0),
        ..CpuOptions::default()
    };
    let e = cpu::refine_curve_f64(
        &rand_curve(&mut rng, 8, 1),
        &s,
        1,
        Boundary::Periodic,
        &opts,
    )
    .unwrap_err();
    assert!(e.to_string().contains("threads"), "{e}");
}
