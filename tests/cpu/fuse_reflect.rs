//! Reflect and fusion (the rule and its proof: src/fuse.rs module docs,
//! docs/contract.md "reflect in detail"). Groups of reflect levels whose
//! masks, all but the last, are whole-sample symmetric fuse, and the fused
//! passes equal the f64 reference level by level to 1e-12, run through the
//! reference's own one-step kernel and through the fast CPU backend. Masks
//! with a half-integer centre or no symmetry do not fuse, and the
//! counterexamples show that a naive composite (mirror once, one stencil)
//! would differ. The GPU schedule of fused reflect groups is checked
//! against the reference by tests/cpu/schedule_emulate.rs.

use crate::support::cpu_door;
use crate::support::fast_support;

use fast_support::*;
use rand::Rng;
use subdiv::boundary::{axis_steps, AxisMask};
use subdiv::cpu::CpuOptions;
use subdiv::fuse::{
    curve_group, fused_curve_passes, fused_grid_passes, grid_group, reflect_fuses,
    reflect_fuses_2d, scheme_factors,
};
use subdiv::mask::Mask1;
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::reference::{self, step_curve, step_grid};
use subdiv::scheme::{binary_mask, CustomMasks};
use subdiv::{Boundary, Scheme};

const TOL: f64 = 1e-12;
const B: Boundary = Boundary::Reflect;

/// Curve schemes whose levels are whole-sample symmetric (`τ` integer):
/// P(m, n, μ) has `τ = (m + 3n + 5)/2`, an integer when `m + n` is odd; the
/// ternary and four-point masks are symmetric about 0. The last one's final
/// level has `τ = 5/2`, which only the last level of a group may have.
fn symmetric_curve_schemes() -> Vec<(String, Scheme)> {
    vec![
        (
            "P(1,0,1/16)".into(),
            Scheme::binary(1, 0, 1.0 / 16.0).unwrap(),
        ),
        ("P(2,1,0.03)".into(), Scheme::binary(2, 1, 0.03).unwrap()),
        ("ternary β0=6".into(), Scheme::ternary(6.0).unwrap()),
        ("ternary β0=-1.5".into(), Scheme::ternary(-1.5).unwrap()),
        (
            "custom 4-point".into(),
            Scheme::Custom(CustomMasks::Curve(vec![four_point()])),
        ),
        (
            "custom 4-point then P(0,0,0)".into(),
            Scheme::Custom(CustomMasks::Curve(vec![
                four_point(),
                binary_mask(0, 0, 0.0),
            ])),
        ),
    ]
}

#[test]
fn symmetric_reflect_curve_levels_fuse_and_equal_level_by_level() {
    cases("reflect_fused_curves", 3, |mut rng| {
        for (name, s) in symmetric_curve_schemes() {
            // The last scheme fuses only its first two levels.
            let levels = if name.contains("then") { 2 } else { 3 };
            let min = min_curve(&s, levels, B);
            for n in [min, min + 1, min + 3 + rng.gen_range(0..9)] {
                let plan = plan_curve(n, 2, &s, levels, B).unwrap();
                let what = format!("{name}, {levels} levels, n={n}");
                assert!(reflect_fuses(&plan.masks), "{what}");
                let group = curve_group(&plan, 0..levels).expect("a fused group");
                assert_eq!(group.step.n_out, plan.steps[levels - 1].n_out, "{what}");
                let c = rand_curve(&mut rng, n, 2);
                let want = reference::refine_curve(&c, &s, levels, B).unwrap();
                let got = step_curve(&c.data, 2, &group.mask, &group.step);
                let e = rel_err(&got, &want.data);
                assert!(e <= TOL, "one composite pass: {e:e}, {what}");
                let passes = fused_curve_passes(&plan, 16);
                assert!(passes.len() < levels, "nothing fused: {what}");
                let fast = cpu_door::refine_curve_f64(&c, &s, levels, B, &CpuOptions::default());
                let e = rel_err(&fast.unwrap().data, &want.data);
                assert!(e <= TOL, "fast CPU, fused: {e:e}, {what}");
            }
        }
    });
}

#[test]
fn symmetric_reflect_grid_levels_fuse_and_equal_level_by_level() {
    // P(1,1,μ) has factors α·γ (τ = 3) and β·γ (τ = 4); the ternary tensor
    // product and ternary_2d (an average of two symmetric tensor products,
    // not separable) are symmetric about 0 along each axis.
    let schemes = vec![
        ("bivariate P(1,1,0.02)", Scheme::binary(1, 1, 0.02).unwrap()),
        ("ternary tensor β0=2.26", Scheme::ternary(2.26).unwrap()),
        ("custom ternary 2D (non-separable)", ternary_2d()),
    ];
    cases("reflect_fused_grids", 2, |mut rng| {
        for (name, s) in &schemes {
            let levels = 2;
            let (r0, c0) = min_grid(s, levels, B);
            let (rows, cols) = (r0 + rng.gen_range(0..3), c0 + rng.gen_range(0..3));
            let plan = plan_grid(rows, cols, 1, s, levels, B).unwrap();
            let what = format!("{name}, {rows}×{cols}");
            assert!(reflect_fuses_2d(&plan.masks), "{what}");
            let g = rand_grid(&mut rng, rows, cols, 1);
            let want = reference::refine_grid(&g, s, levels, B).unwrap();
            let factors = scheme_factors(s, levels);
            if factors.iter().all(Option::is_some) {
                // Separable composites always pay (src/fuse.rs cost model).
                let passes = fused_grid_passes(&plan, &factors, 16);
                assert_eq!(passes.len(), 1, "not fused: {what}");
            }
            // General composites are forced: the cost model may prefer levels.
            for factors in [factors, vec![None; levels]] {
                let p = &grid_group(&plan, &factors, 0..levels).expect("a fused group");
                let mask = p.stencil.composite();
                let got = step_grid(&g.data, cols, 1, &mask, &p.steps);
                let e = rel_err(&got, &want.data);
                assert!(e <= TOL, "one composite pass: {e:e}, {what}");
            }
            let fast = cpu_door::refine_grid_f64(&g, s, levels, B, &CpuOptions::default()).unwrap();
            let e = rel_err(&fast.data, &want.data);
            assert!(e <= TOL, "fast CPU, fused: {e:e}, {what}");
        }
    });
}

/// The naive composite of two levels of `m`: mirror the input once by the
/// composite's own reflect step, then one stencil.
fn naive_two_levels(m: &Mask1, data: &[f64], n: usize) -> Vec<f64> {
    let comp = m.then(m);
    let step = axis_steps(B, n, &[AxisMask::from(&comp)], "the curve").unwrap()[0];
    step_curve(data, 1, &comp, &step)
}

/// Why the rule refuses: a half-integer centre (P(0,0,0), `τ = 5/2`: the
/// refined sequence is half-sample symmetric about its kept ends, the next
/// level mirrors whole-sample) and an asymmetric mask both make a naive
/// composite differ from level by level, so neither fuses.
#[test]
fn half_sample_and_asymmetric_reflect_levels_do_not_fuse() {
    // Asymmetric, integer centre of mass: exponents −1..=3, Σ l·a_l / Σ a_l = 1.
    // Phases: a_{−1} + a_1 + a_3 = 1 and a_0 + a_2 = 1; Σ l·a_l = 2, τ = 2/2.
    let skew = Mask1::new(2, -1, vec![0.125, 0.75, 0.5, 0.25, 0.375]).unwrap();
    skew.check_sum_rules().unwrap();
    assert!((skew.centre() - 1.0).abs() < 1e-12, "{}", skew.centre());
    let cases_ = [
        ("P(0,0,0), τ = 5/2", binary_mask(0, 0, 0.0)),
        ("asymmetric, τ = 1", skew),
    ];
    cases("reflect_counterexamples", 3, |mut rng| {
        for (name, m) in &cases_ {
            let s = Scheme::Custom(CustomMasks::Curve(vec![m.clone()]));
            let n = min_curve(&s, 2, B).max(6) + rng.gen_range(0..5);
            let plan = plan_curve(n, 1, &s, 2, B).unwrap();
            assert!(!reflect_fuses(&plan.masks), "{name}");
            assert!(curve_group(&plan, 0..2).is_none(), "{name}: fused");
            assert_eq!(fused_curve_passes(&plan, 16).len(), 2, "{name}: fused");
            let c = rand_curve(&mut rng, n, 1);
            let want = reference::refine_curve(&c, &s, 2, B).unwrap();
            let naive = naive_two_levels(m, &c.data, n);
            let differs = naive.len() != want.data.len() || rel_err(&naive, &want.data) > 1e-6;
            assert!(differs, "{name}: the naive composite happened to match");
        }
    });
}
