//! `subdiv::block`: any split of the output into boxes, each refined from
//! its own input window, reassembles into the whole-array result (and so
//! into the f64 reference), for every boundary, curves and grids.

use crate::support::common;

use rand::Rng;
use subdiv::block::BlockPlan;
use subdiv::cpu::CpuOptions;
use subdiv::{reference, Boundary, Curve, Grid, Scheme};

const BOUNDARIES: [Boundary; 4] = [
    Boundary::Periodic,
    Boundary::Trim,
    Boundary::Extrapolate,
    Boundary::Reflect,
];

fn schemes() -> Vec<Scheme> {
    vec![
        Scheme::binary(1, 0, 0.1).unwrap(),
        Scheme::binary(0, 1, 1.0 / 16.0).unwrap(),
        Scheme::ternary(6.0).unwrap(),
    ]
}

/// Random cut points of `0..n` (inclusive ranges), some one point wide.
fn cuts(rng: &mut impl Rng, n: usize) -> Vec<(i64, i64)> {
    let mut out = Vec::new();
    let mut a = 0;
    while a < n {
        let w = [1, 2, 3, 7, 19][rng.gen_range(0..5)].min(n - a);
        out.push((a as i64, (a + w - 1) as i64));
        a += w;
    }
    out
}

#[test]
fn curve_blocks_reassemble() {
    let mut rng = common::rng("curve_blocks_reassemble");
    for _ in 0..40 {
        for scheme in schemes() {
            for b in BOUNDARIES {
                let dim = rng.gen_range(1..=4);
                let n = rng.gen_range(12..60);
                let levels = rng.gen_range(0..4);
                let data: Vec<f64> = (0..n * dim).map(|_| rng.gen_range(-1.0..1.0)).collect();
                let curve = Curve::new(dim, data.clone()).unwrap();
                let want = reference::refine_curve(&curve, &scheme, levels, b).unwrap();
                let plan =
                    BlockPlan::new(&[n], dim, &scheme, levels, b, &CpuOptions::default()).unwrap();
                assert_eq!(plan.output_shape(), &[want.len()]);
                let mut got = Vec::new();
                for c in cuts(&mut rng, want.len()) {
                    let v = plan.refine_block_from(&[c], &data).unwrap();
                    assert_eq!(v.len(), (c.1 - c.0 + 1) as usize * dim);
                    got.extend(v);
                }
                assert!(
                    common::rel_err(&got, &want.data) <= 1e-12,
                    "{} {b} levels {levels} n {n} dim {dim}",
                    scheme.describe()
                );
            }
        }
    }
}

#[test]
fn grid_blocks_reassemble() {
    let mut rng = common::rng("grid_blocks_reassemble");
    for _ in 0..6 {
        for scheme in schemes() {
            for b in BOUNDARIES {
                let dim = rng.gen_range(1..=2);
                let (rows, cols) = (rng.gen_range(10..24), rng.gen_range(10..24));
                let levels = rng.gen_range(0..3);
                let data: Vec<f64> = (0..rows * cols * dim)
                    .map(|_| rng.gen_range(-1.0..1.0))
                    .collect();
                let grid = Grid::new(rows, cols, dim, data.clone()).unwrap();
                let want = reference::refine_grid(&grid, &scheme, levels, b).unwrap();
                let plan = BlockPlan::new(
                    &[rows, cols],
                    dim,
                    &scheme,
                    levels,
                    b,
                    &CpuOptions::default(),
                )
                .unwrap();
                assert_eq!(plan.output_shape(), &[want.rows, want.cols]);
                let mut got = vec![f64::NAN; want.data.len()];
                for cr in cuts(&mut rng, want.rows) {
                    for cc in cuts(&mut rng, want.cols) {
                        let v = plan.refine_block_from(&[cr, cc], &data).unwrap();
                        let w = (cc.1 - cc.0 + 1) as usize * dim;
                        for (k, i) in (cr.0..=cr.1).enumerate() {
                            let at = (i as usize * want.cols + cc.0 as usize) * dim;
                            got[at..at + w].copy_from_slice(&v[k * w..(k + 1) * w]);
                        }
                    }
                }
                assert!(got.iter().all(|x| x.is_finite()), "a block left a hole");
                assert!(
                    common::rel_err(&got, &want.data) <= 1e-12,
                    "{} {b} levels {levels} {rows}x{cols}",
                    scheme.describe()
                );
            }
        }
    }
}

#[test]
fn windows_are_the_stencils_reach() {
    // P(1,0,μ) periodic, one level: exponents 0..=6, arity 2, so outputs
    // i = 10..=19 read inputs j with 0 ≤ i − 2j ≤ 6: j = 2..=9; outputs
    // 0..=9 read j = −3..=4 (wrapping below 0).
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let plan = BlockPlan::new(&[20], 1, &s, 1, Boundary::Periodic, &CpuOptions::default()).unwrap();
    assert_eq!(plan.input_window(&[(10, 19)]).unwrap(), vec![(2, 9)]);
    assert_eq!(plan.input_window(&[(0, 9)]).unwrap(), vec![(-3, 4)]);
    assert!(plan.wraps());
    // Trim: windows never leave the data.
    let t = BlockPlan::new(&[20], 1, &s, 1, Boundary::Trim, &CpuOptions::default()).unwrap();
    let w = t.input_window(&[(0, 0)]).unwrap()[0];
    assert!(w.0 >= 0 && w.1 < 20);
}

#[test]
fn bad_boxes_are_errors() {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let plan = BlockPlan::new(&[20], 2, &s, 1, Boundary::Periodic, &CpuOptions::default()).unwrap();
    assert!(plan.input_window(&[(0, 40)]).is_err());
    assert!(plan.input_window(&[(5, 4)]).is_err());
    assert!(plan.input_window(&[(0, 1), (0, 1)]).is_err());
    // The window's values must be all there.
    assert!(plan.refine_block::<f64>(&[(0, 3)], &[0.0; 3]).is_err());
}

#[test]
fn non_finite_input_and_output_are_errors() {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let plan = BlockPlan::new(&[8], 1, &s, 1, Boundary::Periodic, &CpuOptions::default()).unwrap();
    let mut whole = vec![1.0f64; 8];
    whole[3] = f64::NAN;
    let e = plan.refine_block_from(&[(4, 9)], &whole).unwrap_err();
    assert!(e.to_string().contains("non-finite"), "{e}");
    // Finite input whose refinement overflows f32: the ternary weights'
    // |w| sum to about 1.075 at β0 = 6, so −M, M, M, −M reaches 1.075·M.
    let t = Scheme::ternary(6.0).unwrap();
    let plan = BlockPlan::new(&[8], 1, &t, 1, Boundary::Periodic, &CpuOptions::default()).unwrap();
    let m = 3.3e38f32;
    let big = [-m, m, m, -m, -m, m, m, -m];
    let e = plan.refine_block_from(&[(0, 23)], &big).unwrap_err();
    assert!(matches!(e, subdiv::Error::NonFiniteOutput { .. }), "{e}");
}
