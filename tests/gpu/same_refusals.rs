//! The same bad jobs are refused by the reference, the fast CPU backend and
//! the GPU with the same typed error and the same message: taps
//! beyond what every backend computes in (`--mu 1e300`, a ternary β0 next to
//! −1), exponents beyond the 32-bit index range, inputs too short for the
//! boundary, non-finite results. Values are never silently NaN.

use crate::support::cpu_door;
use crate::support::gpu_common;

use gpu_common::{all_same, harness, ViaDoor};

use subdiv::cpu::CpuOptions;
use subdiv::custom::parse_custom;
use subdiv::gpu::{GpuContext, RunOptions};
use subdiv::{reference, Boundary, Curve, Error, Grid, Scheme};

fn table3() -> Curve {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/table3.csv")).unwrap();
    let v: Vec<f64> = text
        .lines()
        .skip(1)
        .flat_map(|l| {
            l.split(',')
                .map(|x| x.trim().parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .collect();
    Curve::new(2, v).unwrap()
}

/// Every backend's answer to one curve job, as error messages (Ok is a failure).
fn curve_errors(
    ctx: &GpuContext,
    c: &Curve,
    s: &Scheme,
    levels: usize,
    b: Boundary,
) -> Vec<(String, Error)> {
    let mut v = vec![
        (
            "reference".to_string(),
            reference::refine_curve(c, s, levels, b)
                .map(|_| ())
                .unwrap_err(),
        ),
        (
            "cpu".to_string(),
            cpu_door::refine_curve_f64(c, s, levels, b, &CpuOptions::default())
                .map(|_| ())
                .unwrap_err(),
        ),
    ];
    let e = ctx
        .refine_curve_last(c, s, levels, b, &RunOptions::default())
        .map(|_| ())
        .expect_err("gpu accepted a bad job");
    v.push(("gpu".to_string(), e));
    v
}

fn grid_errors(
    ctx: &GpuContext,
    g: &Grid,
    s: &Scheme,
    levels: usize,
    b: Boundary,
) -> Vec<(String, Error)> {
    let mut v = vec![
        (
            "reference".to_string(),
            reference::refine_grid(g, s, levels, b)
                .map(|_| ())
                .unwrap_err(),
        ),
        (
            "cpu".to_string(),
            cpu_door::refine_grid_f64(g, s, levels, b, &CpuOptions::default())
                .map(|_| ())
                .unwrap_err(),
        ),
    ];
    let e = ctx
        .refine_grid_last(g, s, levels, b, &RunOptions::default())
        .map(|_| ())
        .expect_err("gpu accepted a bad job");
    v.push(("gpu".to_string(), e));
    v
}

fn huge_tension_is_refused_everywhere_alike(ctx: &GpuContext) {
    let s = Scheme::binary(1, 0, 1e300).unwrap();
    let errs = curve_errors(ctx, &table3(), &s, 2, Boundary::Periodic);
    all_same("μ = 1e300", &errs, |e| {
        matches!(e, Error::TapOutOfRange { level: 1, .. })
    });
    assert!(
        errs[0].1.to_string().contains("smaller |μ|"),
        "{}",
        errs[0].1
    );
}

fn ternary_tension_next_to_minus_one_is_refused_everywhere_alike(ctx: &GpuContext) {
    // β1 = sqrt(2 + β0) rounds to exactly 1, so γ1 = −1/0: an infinite tap.
    let s = Scheme::ternary(-0.9999999999999999).unwrap();
    let errs = curve_errors(ctx, &table3(), &s, 2, Boundary::Trim);
    all_same("β0 = −0.9999999999999999", &errs, |e| {
        matches!(e, Error::TapOutOfRange { level: 1, .. })
    });
    assert!(errs[0].1.to_string().contains("β0"), "{}", errs[0].1);
    let g = Grid::new(5, 5, 1, vec![1.0; 25]).unwrap();
    let errs = grid_errors(ctx, &g, &s, 1, Boundary::Periodic);
    all_same("β0 on a grid", &errs, |e| {
        matches!(e, Error::TapOutOfRange { .. })
    });
}

fn exponents_beyond_the_index_range_are_refused_when_the_mask_is_read() {
    let json =
        r#"{"arity": 2, "masks": [{"lo": 9223372036854775807, "coeffs": ["1/2", "1", "1/2"]}]}"#;
    let e = parse_custom(json, std::path::Path::new("lo.json"), false).unwrap_err();
    assert!(e.to_string().contains("2^20"), "{e}");
    let e = subdiv::Mask1::new(2, -(1 << 21), vec![1.0, 1.0]).unwrap_err();
    assert!(matches!(e, Error::InvalidMask(_)), "{e}");
}

fn short_inputs_are_refused_everywhere_alike(ctx: &GpuContext) {
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    for b in [Boundary::Reflect, Boundary::Extrapolate, Boundary::Trim] {
        let c = Curve::new(2, vec![1.0, 2.0]).unwrap();
        let errs = curve_errors(ctx, &c, &s, 1, b);
        all_same(&format!("{b}, one point"), &errs, |e| {
            matches!(e, Error::TooFewPoints { .. })
        });
        let g = Grid::new(1, 6, 1, vec![1.0; 6]).unwrap();
        let errs = grid_errors(ctx, &g, &s, 1, b);
        all_same(&format!("{b}, one row"), &errs, |e| {
            matches!(e, Error::TooFewPoints { .. })
        });
    }
}

fn non_finite_results_are_a_typed_error_on_the_cpu_backends() {
    // Finite taps (×2 per level) and finite f64 data that overflow at level 2.
    let m = subdiv::Mask1::new(2, 0, vec![2.0, 2.0]).unwrap();
    let s = Scheme::Custom(subdiv::scheme::CustomMasks::Curve(vec![m]));
    let c = Curve::new(1, vec![1e308, 1e308]).unwrap();
    for e in [
        reference::refine_curve(&c, &s, 2, Boundary::Periodic).unwrap_err(),
        cpu_door::refine_curve_f64(&c, &s, 2, Boundary::Periodic, &CpuOptions::default())
            .unwrap_err(),
    ] {
        assert!(matches!(e, Error::NonFiniteOutput { .. }), "{e:?}");
        assert!(e.to_string().contains("overflowed"), "{e}");
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "huge_tension_is_refused_everywhere_alike",
            huge_tension_is_refused_everywhere_alike,
        ),
        harness::gpu(
            "ternary_tension_next_to_minus_one_is_refused_everywhere_alike",
            ternary_tension_next_to_minus_one_is_refused_everywhere_alike,
        ),
        harness::cpu(
            "exponents_beyond_the_index_range_are_refused_when_the_mask_is_read",
            exponents_beyond_the_index_range_are_refused_when_the_mask_is_read,
        ),
        harness::gpu(
            "short_inputs_are_refused_everywhere_alike",
            short_inputs_are_refused_everywhere_alike,
        ),
        harness::cpu(
            "non_finite_results_are_a_typed_error_on_the_cpu_backends",
            non_finite_results_are_a_typed_error_on_the_cpu_backends,
        ),
    ];
    harness::module(module_path!(), tests)
}
