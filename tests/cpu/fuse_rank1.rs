//! Recognising a separable (rank-1) mask must cost about
//! one pass over its taps. A 501×501 mask took ~50 s on the fast CPU
//! backend when `fuse::factors_match` recomputed the largest tap per tap;
//! these tests run it in well under a second (nothing is timed: a
//! regression shows as a test that takes minutes). Also: rank 1 is
//! detected and a rank-2 mask is not taken for separable.

use crate::support::cli_support;
use cli_support::*;
use subdiv::boundary::Boundary;
use subdiv::fuse::{grid_group, Stencil2};
use subdiv::mask::{Mask1, Mask2};
use subdiv::plan::plan_grid;
use subdiv::scheme::{CustomMasks, Scheme};

/// A 1D arity-2 mask of `len` taps satisfying the sum rules: each phase
/// (even and odd exponents) sums to 1, with unequal taps so the factors
/// are not trivially constant.
fn factor(len: usize, tilt: f64) -> Vec<f64> {
    let mut c: Vec<f64> = (0..len).map(|i| 1.0 + tilt * i as f64).collect();
    for phase in 0..2 {
        let s: f64 = c.iter().skip(phase).step_by(2).sum();
        for x in c.iter_mut().skip(phase).step_by(2) {
            *x /= s;
        }
    }
    c
}

fn outer(u: &[f64], v: &[f64]) -> Vec<Vec<f64>> {
    u.iter()
        .map(|a| v.iter().map(|b| a * b).collect())
        .collect()
}

fn stencil_of(m: &Mask2, rows: usize, cols: usize) -> Stencil2 {
    let scheme = Scheme::Custom(CustomMasks::Grid(vec![m.clone()]));
    let plan = plan_grid(rows, cols, 1, &scheme, 1, Boundary::Periodic).unwrap();
    let factors = vec![m.rank1_factors()];
    grid_group(&plan, &factors, 0..1).unwrap().stencil
}

#[test]
fn a_501_by_501_rank1_mask_is_separable() {
    let (u, v) = (factor(501, 0.01), factor(501, -0.001));
    let m = Mask2::from_rows(2, [-250, -250], &outer(&u, &v)).unwrap();
    m.check_sum_rules().unwrap();
    match stencil_of(&m, 8, 8) {
        Stencil2::Separable { rows, cols } => {
            // the factors reproduce the mask (scaled so that each sums to 2)
            assert_eq!((rows.coeffs.len(), cols.coeffs.len()), (501, 501));
            for (i, ui) in rows.coeffs.iter().enumerate().step_by(37) {
                for (j, vj) in cols.coeffs.iter().enumerate().step_by(41) {
                    let a = m.coeffs[i * 501 + j];
                    assert!((ui * vj - a).abs() <= 1e-15, "tap ({i}, {j})");
                }
            }
        }
        _ => panic!("a rank-1 mask was not recognised"),
    }
}

#[test]
fn a_rank2_mask_is_not_separable() {
    // u⊗v + ε·w⊗x: rank 2, with the second term well above the tolerance.
    let (u, v) = (factor(9, 0.3), factor(7, -0.05));
    let mut rows = outer(&u, &v);
    rows[0][0] += 1e-3;
    rows[2][0] -= 1e-3; // same phase (even, even): the sums rules still hold
    let m = Mask2::from_rows(2, [0, 0], &rows).unwrap();
    m.check_sum_rules().unwrap();
    assert!(m.rank1_factors().is_none());
    assert!(matches!(stencil_of(&m, 12, 12), Stencil2::General(_)));
    // Factors that do not reproduce the mask are refused as well.
    let s = Scheme::Custom(CustomMasks::Grid(vec![m.clone()]));
    let plan = plan_grid(12, 12, 1, &s, 1, Boundary::Periodic).unwrap();
    let wrong = Some((
        Mask1::new(2, 0, u.clone()).unwrap(),
        Mask1::new(2, 0, v.clone()).unwrap(),
    ));
    let p = grid_group(&plan, &[wrong], 0..1).unwrap();
    assert!(matches!(p.stencil, Stencil2::General(_)));
    // while the true factors of a rank-1 mask are taken
    let m1 = Mask2::from_rows(2, [0, 0], &outer(&u, &v)).unwrap();
    let s1 = Scheme::Custom(CustomMasks::Grid(vec![m1]));
    let plan1 = plan_grid(12, 12, 1, &s1, 1, Boundary::Periodic).unwrap();
    let right = Some((Mask1::new(2, 0, u).unwrap(), Mask1::new(2, 0, v).unwrap()));
    let p = grid_group(&plan1, &[right], 0..1).unwrap();
    assert!(matches!(p.stencil, Stencil2::Separable { .. }));
}

#[test]
fn the_cli_refines_with_a_501_by_501_rank1_mask_on_cpu() {
    let d = tempdir();
    let (u, v) = (factor(501, 0.01), factor(501, 0.002));
    let rows = outer(&u, &v);
    let json = serde_json::json!({"arity": 2, "mask": {"lo": [-250, -250], "coeffs": rows}});
    std::fs::write(d.path().join("m.json"), json.to_string()).unwrap();
    let g = put(d.path(), "g.csv", &grid_csv(6, 5));
    ok(
        d.path(),
        &[
            "refine",
            "--grid",
            "--scheme",
            "custom",
            "--mask",
            "m.json",
            "--input",
            &g,
            "--output",
            "o.npy",
            "--backend",
            "cpu",
        ],
    );
    let (shape, vals) = get_npy(&d.path().join("o.npy"));
    assert_eq!(shape, [12, 10]);
    assert!(vals.iter().all(|x| x.is_finite()));
}
