//! Shared helpers of the fast-path tests: seeded random data, the schemes
//! under test, minimum sizes, and relative errors.
#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::Rng;
use std::path::Path;
use subdiv::custom::parse_custom;
use subdiv::mask::{Mask1, Mask2};
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::scheme::CustomMasks;
use subdiv::{Boundary, Curve, Error, Grid, Scheme};

#[allow(unused_imports)] // each test binary uses its own subset
pub use super::seeds::{cases, rel_err, rng, FIXED_SEEDS};

pub fn rand_curve(rng: &mut StdRng, n: usize, dim: usize) -> Curve {
    Curve::new(
        dim,
        (0..n * dim).map(|_| rng.gen_range(-1.0..1.0)).collect(),
    )
    .unwrap()
}

pub fn rand_grid(rng: &mut StdRng, rows: usize, cols: usize, dim: usize) -> Grid {
    let data = (0..rows * cols * dim)
        .map(|_| rng.gen_range(-1.0..1.0))
        .collect();
    Grid::new(rows, cols, dim, data).unwrap()
}

pub const BOUNDARIES: [Boundary; 4] = [
    Boundary::Periodic,
    Boundary::Trim,
    Boundary::Extrapolate,
    Boundary::Reflect,
];

/// The four-point scheme as a custom arity-2 mask (exponents −3..=3).
pub fn four_point() -> Mask1 {
    Mask1::new(
        2,
        -3,
        vec![
            -1.0 / 16.0,
            0.0,
            9.0 / 16.0,
            1.0,
            9.0 / 16.0,
            0.0,
            -1.0 / 16.0,
        ],
    )
    .unwrap()
}

/// A ternary quadratic B-spline `(1 + z + z²)³/9`, exponents −3..=3.
pub fn ternary_spline() -> Mask1 {
    let a = Mask1::new(3, -1, vec![1.0, 1.0, 1.0]).unwrap();
    a.pow(3).scale(1.0 / 9.0)
}

/// The W6 mask of `assets/` (non-separable 7×7, arity 2).
pub fn w6_scheme() -> Scheme {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/w6_mask.json");
    let text = std::fs::read_to_string(&path).unwrap();
    parse_custom(&text, &path, false).unwrap()
}

/// A non-separable arity-3 mask: the average of two different tensor products.
pub fn ternary_2d() -> Scheme {
    let a = ternary_spline();
    let b = subdiv::scheme::ternary_mask(1.0 / 27.0);
    let m = Mask2::outer(&a, &a);
    let mut n = Mask2::outer(&b, &b);
    // Same box: pad a (−3..=3) to b's −5..=5.
    let big = Mask2::new(3, [-5, -5], 11, 11, {
        let mut c = vec![0.0; 121];
        for i in 0..7 {
            for j in 0..7 {
                c[(i + 2) * 11 + j + 2] = m.coeffs[i * 7 + j];
            }
        }
        c
    })
    .unwrap();
    for (x, y) in n.coeffs.iter_mut().zip(&big.coeffs) {
        *x = 0.5 * (*x + y);
    }
    n.check_sum_rules().unwrap();
    assert!(n.rank1_factors().is_none());
    Scheme::Custom(CustomMasks::Grid(vec![n]))
}

/// Curve schemes under test, by name.
pub fn curve_schemes() -> Vec<(String, Scheme)> {
    let mut v = vec![];
    for (m, n, mu) in [
        (0, 0, 0.0),
        (1, 0, 1.0 / 16.0),
        (2, 1, 0.03),
        (0, 2, -0.01),
        (1, 3, 0.04),
    ] {
        v.push((
            format!("binary P({m},{n},{mu})"),
            Scheme::binary(m, n, mu).unwrap(),
        ));
    }
    for b in [2.0, 6.0, 2.26, -1.5] {
        v.push((format!("ternary β0={b}"), Scheme::ternary(b).unwrap()));
    }
    v.push((
        "custom 4-point".into(),
        Scheme::Custom(CustomMasks::Curve(vec![four_point()])),
    ));
    v.push((
        "custom ternary spline".into(),
        Scheme::Custom(CustomMasks::Curve(vec![ternary_spline()])),
    ));
    v.push((
        "custom non-stationary".into(),
        Scheme::Custom(CustomMasks::Curve(vec![
            four_point(),
            subdiv::scheme::binary_mask(1, 0, 1.0 / 16.0),
        ])),
    ));
    v
}

/// Grid schemes under test, by name.
pub fn grid_schemes() -> Vec<(String, Scheme)> {
    let mut v = vec![];
    for (m, n, mu) in [(0, 0, 0.0), (1, 0, 1.0 / 16.0), (2, 1, 0.03)] {
        v.push((
            format!("bivariate P({m},{n},{mu})"),
            Scheme::binary(m, n, mu).unwrap(),
        ));
    }
    for b in [6.0, 2.26] {
        v.push((format!("ternary β0={b}"), Scheme::ternary(b).unwrap()));
    }
    v.push((
        "custom 4-point ⊗".into(),
        Scheme::Custom(CustomMasks::Curve(vec![four_point()])),
    ));
    v.push(("custom W6 (non-separable)".into(), w6_scheme()));
    v.push(("custom ternary 2D (non-separable)".into(), ternary_2d()));
    v
}

fn min_from(e: Error) -> usize {
    match e {
        Error::TooFewPoints { min, .. } => min,
        e => panic!("unexpected error {e}"),
    }
}

/// The smallest curve the plan accepts.
pub fn min_curve(s: &Scheme, levels: usize, b: Boundary) -> usize {
    plan_curve(0, 1, s, levels, b)
        .map(|_| 1)
        .unwrap_or_else(min_from)
}

/// The smallest square-ish grid sides the plan accepts (rows, cols).
pub fn min_grid(s: &Scheme, levels: usize, b: Boundary) -> (usize, usize) {
    let r = match plan_grid(0, 1000, 1, s, levels, b) {
        Ok(_) => 1,
        Err(e) => min_from(e),
    };
    let c = match plan_grid(1000, 0, 1, s, levels, b) {
        Ok(_) => 1,
        Err(e) => min_from(e),
    };
    (r, c)
}
