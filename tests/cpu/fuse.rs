//! Fused levels: the composite passes of `subdiv::fuse`, run through the
//! reference's own one-step kernels, equal the reference level by level
//! (periodic and trim, every scheme, non-stationary included); extrapolate is
//! not fused and must not be; the cost model fuses what it should; and the
//! CPU backend agrees fused vs level by level and separable vs general.

use crate::support::cpu_door;
use crate::support::fast_support;

use fast_support::*;
use rand::Rng;
use subdiv::boundary::{axis_steps, AxisMask};
use subdiv::cpu::{self, CpuOptions, GridProgram, Scratch};
use subdiv::fuse::{
    curve_group, fused_curve_passes, fused_grid_passes, grid_group, rank1_levels, scheme_factors,
    Stencil2,
};
use subdiv::mask::Mask2;
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::reference::{self, step_curve, step_grid};
use subdiv::{Boundary, Scheme};

const TOL: f64 = 1e-12;

#[test]
fn fused_curve_passes_equal_level_by_level() {
    let mut rng = rng("fused_curve_passes_equal_level_by_level");
    for (name, s) in curve_schemes() {
        for b in [Boundary::Periodic, Boundary::Trim] {
            for levels in 2..=4 {
                let min = min_curve(&s, levels, b);
                for n in [min, min + 1, min + 5 + rng.gen_range(0..9)] {
                    let plan = plan_curve(n, 2, &s, levels, b).unwrap();
                    assert!(curve_group(&plan, 0..levels).is_some());
                    let c = rand_curve(&mut rng, n, 2);
                    let want = reference::refine_curve(&c, &s, levels, b).unwrap();
                    for g in [2, 3, 16] {
                        let passes = fused_curve_passes(&plan, g);
                        let ctx = format!("{name}, {b}, {levels} levels, n={n}, max_group={g}");
                        // The passes tile the levels in order, each at most g long.
                        let mut next = 0;
                        for p in &passes {
                            assert_eq!(p.levels.start, next, "{ctx}");
                            assert!(p.levels.len() <= g, "{ctx}");
                            assert_eq!(p.step.n_out, plan.steps[p.levels.end - 1].n_out, "{ctx}");
                            assert_eq!(p.step.n_in, plan.steps[p.levels.start].n_in, "{ctx}");
                            next = p.levels.end;
                        }
                        assert_eq!(next, levels, "{ctx}");
                        assert!(passes.len() < levels, "nothing fused: {ctx}");
                        let mut cur = c.data.clone();
                        for p in &passes {
                            cur = step_curve(&cur, 2, &p.mask, &p.step);
                        }
                        let e = rel_err(&cur, &want.data);
                        assert!(e <= TOL, "error {e:e}: {ctx}");
                    }
                }
            }
        }
    }
}

fn as_mask2(s: &Stencil2) -> Mask2 {
    s.composite()
}

#[test]
fn fused_grid_passes_equal_level_by_level() {
    let mut rng = rng("fused_grid_passes_equal_level_by_level");
    for (name, s) in grid_schemes() {
        for b in [Boundary::Periodic, Boundary::Trim] {
            let levels = 2;
            let (r0, c0) = min_grid(&s, levels, b);
            for (rows, cols) in [(r0, c0 + 1), (r0 + 2, c0 + rng.gen_range(0..3))] {
                let g = rand_grid(&mut rng, rows, cols, 1);
                let want = reference::refine_grid(&g, &s, levels, b).unwrap();
                let plan = plan_grid(rows, cols, 1, &s, levels, b).unwrap();
                for factors in [scheme_factors(&s, levels), vec![None; levels]] {
                    let forced = vec![grid_group(&plan, &factors, 0..levels).expect("fusable")];
                    for passes in [fused_grid_passes(&plan, &factors, 2), forced] {
                        let ctx = format!("{name}, {b}, {rows}×{cols}, {} passes", passes.len());
                        let mut cur = g.data.clone();
                        let mut ncols = cols;
                        for p in &passes {
                            cur = step_grid(&cur, ncols, 1, &as_mask2(&p.stencil), &p.steps);
                            ncols = p.steps[1].n_out;
                        }
                        assert_eq!(ncols, want.cols, "{ctx}");
                        let e = rel_err(&cur, &want.data);
                        assert!(e <= TOL, "error {e:e}: {ctx}");
                        // The CPU backend runs the same passes to the same values.
                        let prog = GridProgram::<f64>::from_passes(1, &passes).unwrap();
                        let mut out = Vec::new();
                        prog.run(&g.data, &mut out, &mut Scratch::default())
                            .unwrap();
                        let e = rel_err(&out, &want.data);
                        assert!(e <= TOL, "cpu error {e:e}: {ctx}");
                    }
                }
            }
        }
    }
}

#[test]
fn extrapolate_is_not_fused() {
    let mut rng = rng("extrapolate_is_not_fused");
    for (name, s) in curve_schemes() {
        let plan = plan_curve(40, 1, &s, 3, Boundary::Extrapolate).unwrap();
        let passes = fused_curve_passes(&plan, 16);
        assert_eq!(passes.len(), 3, "{name}");
        for (k, p) in passes.iter().enumerate() {
            assert_eq!(p.levels, k..k + 1, "{name}");
            assert_eq!(p.step, plan.steps[k], "{name}");
        }
    }
    // Why: composing the masks and extrapolating ghosts once, up front, is not
    // the same refinement as extrapolating at every level.
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let c = rand_curve(&mut rng, 12, 1);
    let want = reference::refine_curve(&c, &s, 2, Boundary::Extrapolate).unwrap();
    let m = s.curve_mask(0).unwrap();
    let comp = m.then(&m);
    let step = axis_steps(
        Boundary::Extrapolate,
        12,
        &[AxisMask::from(&comp)],
        "the curve",
    )
    .unwrap()[0];
    let naive = step_curve(&c.data, 1, &comp, &step);
    let differs = naive.len() != want.data.len() || rel_err(&naive, &want.data) > 1e-6;
    assert!(differs, "naive fused extrapolation happened to match");
}

#[test]
fn cost_model_choices() {
    // 1D and separable plans fuse completely within the table limits.
    let w1 = plan_curve(
        1024,
        3,
        &Scheme::binary(1, 0, 1.0 / 16.0).unwrap(),
        10,
        Boundary::Periodic,
    )
    .unwrap();
    assert_eq!(fused_curve_passes(&w1, 16).len(), 1);
    let w3 = plan_curve(
        1024,
        2,
        &Scheme::ternary(6.0).unwrap(),
        6,
        Boundary::Periodic,
    )
    .unwrap();
    assert_eq!(fused_curve_passes(&w3, 16).len(), 1);
    let s2 = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let w2 = plan_grid(64, 64, 1, &s2, 3, Boundary::Periodic).unwrap();
    let p = fused_grid_passes(&w2, &scheme_factors(&s2, 3), 16);
    assert_eq!(p.len(), 1);
    assert!(matches!(p[0].stencil, Stencil2::Separable { .. }));
    assert_eq!(p[0].stencil.arity(), 8);
    // Rank-1 detection finds the same factors as the scheme.
    let p = fused_grid_passes(&w2, &rank1_levels(&w2), 16);
    assert!(matches!(p[0].stencil, Stencil2::Separable { .. }));
    // A general 7×7 mask costs more taps fused than level by level.
    let w6 = w6_scheme();
    let plan = plan_grid(64, 64, 1, &w6, 3, Boundary::Periodic).unwrap();
    let p = fused_grid_passes(&plan, &rank1_levels(&plan), 16);
    assert_eq!(p.len(), 3);
    assert!(p.iter().all(|p| matches!(p.stencil, Stencil2::General(_))));
}

#[test]
fn cpu_fused_vs_level_by_level() {
    let mut rng = rng("cpu_fused_vs_level_by_level");
    let fused = CpuOptions::default();
    let level = CpuOptions {
        fuse: false,
        ..CpuOptions::default()
    };
    for (name, s) in curve_schemes() {
        for b in BOUNDARIES {
            let n = min_curve(&s, 4, b) + rng.gen_range(0..6);
            let c = rand_curve(&mut rng, n, 3);
            let a = cpu_door::refine_curve_f64(&c, &s, 4, b, &fused).unwrap();
            let z = cpu_door::refine_curve_f64(&c, &s, 4, b, &level).unwrap();
            let e = rel_err(&a.data, &z.data);
            assert!(e <= TOL, "{name}, {b}, n={n}: {e:e}");
            let a = cpu_door::refine_curve_f32(&c, &s, 4, b, &fused).unwrap();
            let z = cpu_door::refine_curve_f32(&c, &s, 4, b, &level).unwrap();
            let (a, z): (Vec<f64>, Vec<f64>) = a
                .data
                .iter()
                .zip(&z.data)
                .map(|(&x, &y)| (x as f64, y as f64))
                .unzip();
            let e = rel_err(&a, &z);
            assert!(e <= 1e-5, "f32 {name}, {b}, n={n}: {e:e}");
        }
    }
    for (name, s) in grid_schemes() {
        for b in BOUNDARIES {
            let (r0, c0) = min_grid(&s, 2, b);
            let g = rand_grid(&mut rng, r0 + 1, c0 + 2, 2);
            let a = cpu_door::refine_grid_f64(&g, &s, 2, b, &fused).unwrap();
            let z = cpu_door::refine_grid_f64(&g, &s, 2, b, &level).unwrap();
            let e = rel_err(&a.data, &z.data);
            assert!(e <= TOL, "{name}, {b}: {e:e}");
        }
    }
}

/// The fast CPU backend's program of a job, planned as every backend plans it.
fn cpu_program(
    rows: usize,
    cols: usize,
    s: &Scheme,
    k: usize,
    b: Boundary,
    o: &CpuOptions,
) -> GridProgram<f64> {
    let g = subdiv::Grid::new(rows, cols, 1, vec![0.0; rows * cols]).unwrap();
    let options = cpu::Cpu::new(o.clone()).unwrap().job_options();
    let job = subdiv::Job::new(g, s.clone(), k, b).with_options(options);
    match subdiv::Plan::new(&job, subdiv::Target::Cpu).unwrap().passes {
        subdiv::plan::Passes::Grid(p) => GridProgram::<f64>::from_passes(1, &p).unwrap(),
        subdiv::plan::Passes::Curve(_) => panic!("a grid job planned as a curve"),
    }
}

#[test]
fn cpu_separable_vs_general() {
    let mut rng = rng("cpu_separable_vs_general");
    let sep = CpuOptions::default();
    let gen = CpuOptions {
        separable: false,
        ..CpuOptions::default()
    };
    for (name, s) in grid_schemes() {
        let rank1 = s.grid_factors(0).is_some();
        for b in BOUNDARIES {
            let levels = 2;
            let (r0, c0) = min_grid(&s, levels, b);
            let (rows, cols) = (r0 + rng.gen_range(0..3), c0 + 1);
            let ps = cpu_program(rows, cols, &s, levels, b, &sep);
            let pg = cpu_program(rows, cols, &s, levels, b, &gen);
            assert_eq!(
                ps.separable_passes() > 0,
                rank1,
                "{name}: separable path detection"
            );
            assert_eq!(pg.separable_passes(), 0, "{name}");
            let g = rand_grid(&mut rng, rows, cols, 1);
            let a = cpu_door::refine_grid_f64(&g, &s, levels, b, &sep).unwrap();
            let z = cpu_door::refine_grid_f64(&g, &s, levels, b, &gen).unwrap();
            let e = rel_err(&a.data, &z.data);
            assert!(e <= TOL, "{name}, {b}: {e:e}");
            let a = cpu_door::refine_grid_f32(&g, &s, levels, b, &sep).unwrap();
            let z = cpu_door::refine_grid_f32(&g, &s, levels, b, &gen).unwrap();
            let (a, z): (Vec<f64>, Vec<f64>) = a
                .data
                .iter()
                .zip(&z.data)
                .map(|(&x, &y)| (x as f64, y as f64))
                .unzip();
            let e = rel_err(&a, &z);
            assert!(e <= 1e-5, "f32 {name}, {b}: {e:e}");
        }
    }
}

/// A custom mask of 100k taps is run level by level: the planner refuses
/// groups by their windows before composing them (composing two such
/// masks is 10^10 multiply-adds), so planning is fast and the fast CPU
/// backend takes the direct path, with the reference's values.
#[test]
fn a_mask_of_100k_taps_is_planned_level_by_level_without_composing() {
    use subdiv::custom::parse_custom;
    use subdiv::plan::{Passes, Plan, Target};
    use subdiv::{refine, Backend, Curve, Job};
    let n = 100_000;
    let coeffs: Vec<String> = (0..n)
        .map(|k| format!("{}", 2.0 / n as f64 * (1.0 + (k % 3) as f64) / 2.0))
        .collect();
    let json = format!(
        r#"{{"arity": 2, "mask": {{"lo": 0, "coeffs": [{}]}}}}"#,
        coeffs.join(",")
    );
    let scheme = parse_custom(&json, std::path::Path::new("<100k>"), true).unwrap();
    let values: Vec<f64> = (0..40).map(|i| ((i * 7) % 5) as f64).collect();
    let curve = Curve::new(1, values).unwrap();
    let job = Job::new(curve, scheme, 3, subdiv::Boundary::Periodic);
    let start = std::time::Instant::now();
    let plan = Plan::new(&job, Target::Cpu).unwrap();
    let planned = start.elapsed();
    assert!(
        matches!(&plan.passes, Passes::Curve(p) if p.len() == 3),
        "{:?}",
        plan.passes.len()
    );
    assert!(planned.as_secs_f64() < 1.0, "planning took {planned:?}");
    let cpu = refine(&job, Backend::Cpu).unwrap().into_last().unwrap();
    let want = refine(&job, Backend::Reference)
        .unwrap()
        .into_last()
        .unwrap();
    let scale = want.values().iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (a, b) in cpu.values().iter().zip(want.values()) {
        assert!((a - b).abs() <= 1e-12 * scale, "{a} vs {b}");
    }
}
