//! Properties of the f64 reference on fresh random data: each property runs
//! on the fixed regression seeds and then on fresh cases (25 for the costly
//! constants property, 100–300 for the others)
//! ([`common::cases`]; a failure prints the case's seed, `SUBDIV_SEED`
//! replays it, `SUBDIV_CASES` changes the count).
#![allow(clippy::needless_range_loop)] // index loops read like the formulas they check

use crate::support::common;

use rand::Rng;
use subdiv::reference::{refine_curve, refine_curve_levels, refine_grid, step_curve, step_grid};
use subdiv::scheme::{CustomMasks, Scheme};
use subdiv::{Boundary, Curve, Error, Grid, Mask1, Mask2};

const BOUNDARIES: [Boundary; 3] = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate];

fn schemes() -> Vec<Scheme> {
    vec![
        Scheme::binary(0, 0, 0.0).unwrap(),
        Scheme::binary(1, 0, 0.1).unwrap(),
        Scheme::binary(2, 1, 0.04).unwrap(),
        Scheme::binary(1, 2, 1.0 / 16.0).unwrap(),
        Scheme::ternary(6.0).unwrap(),
        Scheme::ternary(-2.0).unwrap(),
        Scheme::ternary(2.26).unwrap(),
        // A custom arity-3 mask (ternary B-spline-like: (1+z+z²)³/9 shifted).
        Scheme::Custom(CustomMasks::Curve(vec![Mask1::new(
            3,
            -3,
            [1.0, 3.0, 6.0, 7.0, 6.0, 3.0, 1.0]
                .map(|x| x / 9.0)
                .to_vec(),
        )
        .unwrap()])),
    ]
}

#[test]
fn constants_are_reproduced() {
    common::cases("constants_are_reproduced", 25, |mut rng| {
        for s in schemes() {
            for b in BOUNDARIES {
                let dim = rng.gen_range(1..=4);
                let val: Vec<f64> = common::random_vec(&mut rng, dim);
                let n = rng.gen_range(20..40);
                let data: Vec<f64> = (0..n).flat_map(|_| val.clone()).collect();
                let out = refine_curve(&Curve::new(dim, data).unwrap(), &s, 3, b).unwrap();
                for p in out.data.chunks(dim) {
                    for (x, v) in p.iter().zip(&val) {
                        assert!((x - v).abs() < 1e-13, "{} {b}: {x} vs {v}", s.describe());
                    }
                }
                let (rows, cols) = (rng.gen_range(9..15), rng.gen_range(11..17));
                let g = Grid::new(
                    rows,
                    cols,
                    dim,
                    (0..rows * cols).flat_map(|_| val.clone()).collect(),
                )
                .unwrap();
                let out = refine_grid(&g, &s, 2, b).unwrap();
                for p in out.data.chunks(dim) {
                    for (x, v) in p.iter().zip(&val) {
                        assert!((x - v).abs() < 1e-13, "grid {} {b}", s.describe());
                    }
                }
            }
        }
    });
}

#[test]
fn ternary_scheme_interpolates() {
    common::cases("ternary_scheme_interpolates", 300, |mut rng| {
        for beta0 in [-2.0, 0.5, 2.0, 6.0] {
            let s = Scheme::ternary(beta0).unwrap();
            let n = rng.gen_range(4..40);
            let f = Curve::new(2, common::random_vec(&mut rng, 2 * n)).unwrap();
            let periodic = refine_curve(&f, &s, 1, Boundary::Periodic).unwrap();
            for i in 0..n {
                assert_eq!(periodic.point(3 * i), f.point(i), "periodic g_3i = f_i");
            }
            let trim = refine_curve(&f, &s, 1, Boundary::Trim).unwrap();
            // Trim output[0] is fine index 3, i.e. f_1.
            for i in 1..n - 2 {
                assert_eq!(trim.point(3 * (i - 1)), f.point(i), "trim g_3i = f_i");
            }
            let ext = refine_curve(&f, &s, 1, Boundary::Extrapolate).unwrap();
            assert_eq!(ext.len(), 3 * (n - 1) + 1);
            for i in 0..n {
                assert_eq!(ext.point(3 * i), f.point(i), "extrapolate g_3i = f_i");
            }
        }
    });
}

#[test]
fn separable_2d_step_equals_rows_then_columns() {
    common::cases(
        "separable_2d_step_equals_rows_then_columns",
        100,
        |mut rng| {
            for s in [
                Scheme::binary(1, 1, 0.15).unwrap(),
                Scheme::ternary(6.0).unwrap(),
                Scheme::binary(0, 0, 0.3).unwrap(),
            ] {
                for b in BOUNDARIES {
                    let (rows, cols, dim) = (
                        rng.gen_range(7..13),
                        rng.gen_range(7..13),
                        rng.gen_range(1..=3),
                    );
                    let g = Grid::new(
                        rows,
                        cols,
                        dim,
                        common::random_vec(&mut rng, rows * cols * dim),
                    )
                    .unwrap();
                    let plan = subdiv::plan::plan_grid(rows, cols, dim, &s, 1, b).unwrap();
                    let [sr, sc] = plan.steps[0];
                    let (u, v) = s.grid_factors(0).unwrap();
                    let full = step_grid(&g.data, cols, dim, &plan.masks[0], &plan.steps[0]);
                    // Rows: refine each row along axis 1 with v, then each column along axis 0 with u.
                    let mut mid = Vec::with_capacity(rows * sc.n_out * dim);
                    for row in g.data.chunks(cols * dim) {
                        mid.extend(step_curve(row, dim, &v, &sc));
                    }
                    let w = sc.n_out;
                    let mut out = vec![0.0; sr.n_out * w * dim];
                    for c in 0..w {
                        let col: Vec<f64> = (0..rows)
                            .flat_map(|r| mid[(r * w + c) * dim..(r * w + c + 1) * dim].to_vec())
                            .collect();
                        let rc = step_curve(&col, dim, &u, &sr);
                        for r in 0..sr.n_out {
                            out[(r * w + c) * dim..(r * w + c + 1) * dim]
                                .copy_from_slice(&rc[r * dim..(r + 1) * dim]);
                        }
                    }
                    assert!(common::rel_err(&out, &full) < 1e-13, "{} {b}", s.describe());
                }
            }
        },
    );
}

#[test]
fn trim_lengths_follow_spec() {
    common::cases("trim_lengths_follow_spec", 100, |mut rng| {
        for _ in 0..30 {
            let (m, n) = (rng.gen_range(0..4u32), rng.gen_range(0..3u32));
            let s = Scheme::binary(m, n, 0.1).unwrap();
            let l = (m + 3 * n + 6) as usize;
            let size = rng.gen_range(l..l + 30);
            let out = refine_curve(
                &Curve::scalar(common::random_vec(&mut rng, size)).unwrap(),
                &s,
                1,
                Boundary::Trim,
            )
            .unwrap();
            assert_eq!(out.len(), 2 * size - l + 2, "binary L={l} N={size}");
        }
        let t = Scheme::ternary(6.0).unwrap();
        for size in 3..40 {
            let out = refine_curve(
                &Curve::scalar(common::random_vec(&mut rng, size)).unwrap(),
                &t,
                1,
                Boundary::Trim,
            )
            .unwrap();
            assert_eq!(out.len(), 3 * size - 8);
        }
        // Grids: per axis.
        let g = Grid::new(9, 12, 1, common::random_vec(&mut rng, 108)).unwrap();
        let out = refine_grid(&g, &Scheme::binary(1, 1, 0.15).unwrap(), 1, Boundary::Trim).unwrap();
        assert_eq!((out.rows, out.cols), (2 * 9 - 7 + 2, 2 * 12 - 9 + 2));
    });
}

#[test]
fn too_few_points_names_the_minimum() {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    // One level with L = 7 needs 2N − 5 ≥ 1, i.e. N ≥ 3.
    let e = refine_curve(
        &Curve::scalar(vec![1.0, 2.0]).unwrap(),
        &s,
        1,
        Boundary::Trim,
    )
    .unwrap_err();
    assert!(
        matches!(e, Error::TooFewPoints { min: 3, got: 2, .. }),
        "{e}"
    );
    assert!(refine_curve(
        &Curve::scalar(vec![1.0, 2.0, 3.0]).unwrap(),
        &s,
        1,
        Boundary::Trim
    )
    .is_ok());
    // Two levels: the first level's output must itself have ≥ 3 points: 2N − 5 ≥ 3.
    let e = refine_curve(&Curve::scalar(vec![1.0; 3]).unwrap(), &s, 2, Boundary::Trim).unwrap_err();
    assert!(matches!(e, Error::TooFewPoints { min: 4, .. }), "{e}");
    assert!(e.to_string().contains("at least 4"), "{e}");
    // Ternary: 3N − 8 ≥ 1 → N ≥ 3.
    let t = Scheme::ternary(6.0).unwrap();
    assert!(matches!(
        refine_curve(&Curve::scalar(vec![1.0; 2]).unwrap(), &t, 1, Boundary::Trim),
        Err(Error::TooFewPoints { min: 3, .. })
    ));
    // Extrapolate needs two points to extrapolate from.
    assert!(matches!(
        refine_curve(
            &Curve::scalar(vec![1.0]).unwrap(),
            &t,
            1,
            Boundary::Extrapolate
        ),
        Err(Error::TooFewPoints { min: 2, .. })
    ));
}

#[test]
fn extrapolate_keeps_extent_and_reproduces_linear_data() {
    common::cases(
        "extrapolate_keeps_extent_and_reproduces_linear_data",
        200,
        |mut rng| {
            // Schemes with an integer centre τ and linear reproduction.
            for s in [
                Scheme::binary(1, 0, 0.1).unwrap(),
                Scheme::binary(1, 1, 0.15).unwrap(),
                Scheme::binary(3, 0, 0.0).unwrap(),
                Scheme::ternary(6.0).unwrap(),
                Scheme::ternary(-2.0).unwrap(),
            ] {
                let n = rng.gen_range(2..15);
                let (a, b) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
                let (c, d) = (rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0));
                // Point i = (a + b i, c + d i).
                let data: Vec<f64> = (0..n)
                    .flat_map(|i| [a + b * i as f64, c + d * i as f64])
                    .collect();
                let levels = 3;
                let curve = Curve::new(2, data).unwrap();
                let out = refine_curve_levels(&curve, &s, levels, Boundary::Extrapolate).unwrap();
                let plan =
                    subdiv::plan::plan_curve(n, 2, &s, levels, Boundary::Extrapolate).unwrap();
                let r = s.arity();
                let mut pos: Vec<f64> = (0..n).map(|i| i as f64).collect();
                for (k, lv) in out.iter().enumerate() {
                    let (m, st) = (&plan.masks[k], plan.steps[k]);
                    let first = (st.first - (r * st.ghost_lo) as i64) as f64;
                    let h = pos[1] - pos[0];
                    pos = (0..st.n_out)
                        .map(|q| pos[0] + h * (first + q as f64 - m.centre()) / r as f64)
                        .collect();
                    assert_eq!(lv.len(), pos.len());
                    if (m.centre() - m.centre().round()).abs() < 1e-9 {
                        // Integer centre: the extent is kept exactly, from f_0 to f_{N−1}.
                        assert_eq!(
                            lv.len(),
                            (n - 1) * r.pow(k as u32 + 1) + 1,
                            "{}",
                            s.describe()
                        );
                        assert!(
                            pos[0].abs() < 1e-12
                                && (pos[pos.len() - 1] - (n - 1) as f64).abs() < 1e-12
                        );
                    }
                    assert!(
                        pos[0] >= -1e-12
                            && pos[0] <= 0.5
                            && pos[pos.len() - 1] <= (n - 1) as f64 + 1e-12
                    );
                    for (i, p) in lv.data.chunks(2).enumerate() {
                        let t = pos[i];
                        assert!(
                            (p[0] - (a + b * t)).abs() < 1e-11,
                            "{} level {} point {i}",
                            s.describe(),
                            k + 1
                        );
                        assert!((p[1] - (c + d * t)).abs() < 1e-11);
                    }
                }
                // Grids: linear data a + b·x + c·y is reproduced at the parameters SPEC §3
                // and the crate docs define: output k of a step sits at previous-level
                // coordinate (first − r·ghost_lo + k − τ)/r.
                let (rows, cols) = (rng.gen_range(2..8), rng.gen_range(2..8));
                let f = |x: f64, y: f64| a + b * x + c * y;
                let g = Grid::new(
                    rows,
                    cols,
                    1,
                    (0..rows * cols)
                        .map(|k| f((k / cols) as f64, (k % cols) as f64))
                        .collect(),
                )
                .unwrap();
                let out = refine_grid(&g, &s, 2, Boundary::Extrapolate).unwrap();
                let plan =
                    subdiv::plan::plan_grid(rows, cols, 1, &s, 2, Boundary::Extrapolate).unwrap();
                let positions = |axis: usize, n: usize| {
                    let mut pos: Vec<f64> = (0..n).map(|i| i as f64).collect();
                    for (m, st) in plan.masks.iter().zip(&plan.steps) {
                        let st = st[axis];
                        let tau = m.centre()[axis];
                        let first = (st.first - (r * st.ghost_lo) as i64) as f64;
                        let h = pos[1] - pos[0];
                        pos = (0..st.n_out)
                            .map(|k| pos[0] + h * (first + k as f64 - tau) / r as f64)
                            .collect();
                    }
                    pos
                };
                let (px, py) = (positions(0, rows), positions(1, cols));
                assert_eq!((out.rows, out.cols), (px.len(), py.len()));
                // The extent is kept up to the documented inward drift (half a coarse spacing at most).
                assert!(
                    px[0] >= -1e-12
                        && px[0] <= 0.5
                        && *px.last().unwrap() <= rows as f64 - 1.0 + 1e-12
                );
                assert!(
                    py[0] >= -1e-12 && py[0] <= 0.5 && *py.last().unwrap() >= cols as f64 - 1.5
                );
                for i in 0..out.rows {
                    for j in 0..out.cols {
                        let v = out.data[i * out.cols + j];
                        assert!((v - f(px[i], py[j])).abs() < 1e-11, "grid {}", s.describe());
                    }
                }
                // Integer centres on both axes keep the extent exactly.
                if m_is_integer(&plan.masks[0]) {
                    assert_eq!(
                        (out.rows, out.cols),
                        ((rows - 1) * r * r + 1, (cols - 1) * r * r + 1)
                    );
                }
            }
        },
    );
}

fn m_is_integer(m: &Mask2) -> bool {
    m.centre().iter().all(|c| (c - c.round()).abs() < 1e-9)
}

#[test]
fn general_2d_mask_matches_direct_sum() {
    // An independent evaluation of SPEC §1 (2D, periodic) for a non-separable mask.
    common::cases("general_2d_mask_matches_direct_sum", 100, |mut rng| {
        let (r1, c1) = (rng.gen_range(2..7), rng.gen_range(2..7));
        let lo = [rng.gen_range(-3..=1), rng.gen_range(-3..=1)];
        let coeffs: Vec<f64> = common::random_vec(&mut rng, r1 * c1);
        let mask = Mask2::new(2, lo, r1, c1, coeffs).unwrap();
        let (rows, cols) = (rng.gen_range(3..8), rng.gen_range(3..8));
        let g = Grid::new(rows, cols, 1, common::random_vec(&mut rng, rows * cols)).unwrap();
        let s = Scheme::Custom(CustomMasks::Grid(vec![mask.clone()]));
        let plan = subdiv::plan::plan_grid(rows, cols, 1, &s, 1, Boundary::Periodic).unwrap();
        let got = step_grid(&g.data, cols, 1, &mask, &plan.steps[0]);
        for i1 in 0..2 * rows as i64 {
            for i2 in 0..2 * cols as i64 {
                let mut want = 0.0;
                for j1 in 0..rows as i64 {
                    for j2 in 0..cols as i64 {
                        // All periodic images of f_j contribute.
                        for w1 in -3..=3i64 {
                            for w2 in -3..=3i64 {
                                let (l1, l2) = (
                                    i1 - 2 * (j1 + w1 * rows as i64),
                                    i2 - 2 * (j2 + w2 * cols as i64),
                                );
                                want +=
                                    mask.coeff(l1, l2) * g.data[(j1 * cols as i64 + j2) as usize];
                            }
                        }
                    }
                }
                let k = (i1 * 2 * cols as i64 + i2) as usize;
                assert!((got[k] - want).abs() < 1e-13, "({i1},{i2})");
            }
        }
    });
}

#[test]
fn non_finite_data_is_rejected() {
    assert!(matches!(
        Curve::scalar(vec![1.0, f64::NAN]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        Grid::new(1, 2, 1, vec![f64::INFINITY, 0.0]),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(Curve::scalar(vec![]), Err(Error::Empty(_))));
}

#[test]
fn huge_level_counts_are_refused_before_work() {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let c = Curve::scalar(vec![1.0; 100]).unwrap();
    assert!(matches!(
        refine_curve(&c, &s, 40, Boundary::Periodic),
        Err(Error::TooLarge { .. })
    ));
    assert!(matches!(
        refine_curve(&c, &s, 100000, Boundary::Periodic),
        Err(Error::TooLarge { .. })
    ));
    let g = Grid::new(10, 10, 1, vec![1.0; 100]).unwrap();
    assert!(matches!(
        refine_grid(&g, &s, 20, Boundary::Periodic),
        Err(Error::TooLarge { .. })
    ));
}
