//! Bad jobs on the GPU path are typed errors, never panics: jobs over the
//! device's limits ([`Error::DeviceLimit`], found before any buffer exists),
//! device loss, values outside f32, bad download requests.

use crate::support::gpu_common;

use gpu_common::*;
use subdiv::gpu::{DeviceCaps, Download, GpuContext, RunOptions, Schedule};
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::{Boundary, Curve, Error, Grid, Scheme};

fn small_caps() -> DeviceCaps {
    DeviceCaps {
        max_storage_binding: 1 << 20,
        max_buffer: 1 << 22,
        max_workgroups_per_dim: 65535,
        uniform_align: 256,
        workgroup_storage: 16_384,
        workgroup_tiles: false,
    }
}

/// Pure planning, no device: a grid whose output exceeds the binding limit.
fn schedule_refuses_a_grid_over_the_storage_binding() {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    // 600×600 f32 = 1.44 MB > 1 MiB.
    let plan = plan_grid(300, 300, 1, &s, 1, Boundary::Periodic).unwrap();
    match Schedule::for_grid(&plan, 300, 300, &small_caps()) {
        Err(Error::DeviceLimit {
            limit_name,
            requested,
            limit,
        }) => {
            assert_eq!(limit_name, "max_storage_buffer_binding_size");
            assert_eq!(requested, 600 * 600 * 4);
            assert_eq!(limit, 1 << 20);
        }
        other => panic!("expected DeviceLimit, got {other:?}"),
    }
}

fn schedule_names_max_buffer_size_when_that_is_the_smaller_limit() {
    let caps = DeviceCaps {
        max_storage_binding: 1 << 30,
        max_buffer: 200_000,
        ..small_caps()
    };
    let s = Scheme::ternary(2.0).unwrap();
    let plan = plan_curve(10_000, 3, &s, 1, Boundary::Periodic).unwrap();
    match Schedule::for_curve(&plan, 10_000, &caps) {
        Err(Error::DeviceLimit {
            limit_name,
            requested,
            ..
        }) => {
            assert_eq!(limit_name, "max_buffer_size");
            assert_eq!(requested, 10_000 * 4 * 3 * 3);
        }
        other => panic!("expected DeviceLimit, got {other:?}"),
    }
}

/// A grid over the storage binding limit, on the real device: refused with
/// the limit's name, the size asked for and the limit, before any buffer
/// exists, and the context still works after. The limit is forced small
/// (`max_tile_values`: the per-buffer binding limit of the run) so the test
/// runs on every device; one with a ~4 GiB binding could not be pushed over
/// its own limit by any affordable job.
fn grid_over_the_storage_binding_is_a_device_limit_error(ctx: &GpuContext) {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let side = 20usize;
    let levels = 2;
    let out = ((side << levels) as u64).pow(2);
    // The last level needs `out` values, every other buffer (the input,
    // level 1, a separable pass's half-refined level: at most out / 2) fits
    // under 5/8 of it, so the last level is the one refused.
    let max_values = out * 5 / 8;
    let opts = RunOptions {
        max_tile_values: Some(max_values),
        ..RunOptions::default()
    };
    let limit = (max_values * 4).min(ctx.caps().max_storage_binding);
    let grid = Grid::new(side, side, 1, vec![0.5; side * side]).unwrap();
    match ctx.refine_grid(&grid, &s, levels, Boundary::Periodic, &opts) {
        Err(Error::DeviceLimit {
            limit_name,
            requested,
            limit: l,
        }) => {
            assert_eq!(limit_name, "max_storage_buffer_binding_size");
            assert_eq!(requested, out * 4);
            assert_eq!(l, limit);
            let msg = Error::DeviceLimit {
                limit_name,
                requested,
                limit: l,
            }
            .to_string();
            assert!(
                msg.contains("max_storage_buffer_binding_size")
                    && msg.contains(&requested.to_string())
            );
        }
        other => panic!("expected DeviceLimit, got {other:?}"),
    }
    // One level less fits under the same limit.
    let small = ctx
        .refine_grid(&grid, &s, 1, Boundary::Periodic, &opts)
        .expect("the context works after a refused job");
    let (_, g) = &small.levels[0];
    assert!(
        g.data.iter().all(|v| (v - 0.5).abs() < 1e-6),
        "constant data stays constant"
    );
}

fn a_lost_device_is_a_typed_error(_ctx: &GpuContext) {
    let ctx = GpuContext::new().expect("a private context");
    ctx.device().destroy();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let c = Curve::scalar(vec![1.0, 2.0, 3.0, 4.0]).unwrap();
    match ctx.refine_curve(&c, &s, 2, Boundary::Periodic, &RunOptions::default()) {
        Err(Error::Gpu(m)) => assert!(m.contains("lost"), "{m}"),
        other => panic!("expected Error::Gpu, got {other:?}"),
    }
}

fn values_outside_f32_are_refused(ctx: &GpuContext) {
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let c = Curve::scalar(vec![1.0, 1e300, 3.0]).unwrap();
    match ctx.refine_curve(&c, &s, 1, Boundary::Periodic, &RunOptions::default()) {
        Err(Error::Shape(m)) => assert!(m.contains("point 1") && m.contains("f32"), "{m}"),
        other => panic!("expected Error::Shape, got {other:?}"),
    }
}

fn f32_overflow_during_refinement_is_reported(ctx: &GpuContext) {
    // A mask that doubles every level takes 3e38 past f32's range.
    let m = subdiv::Mask1::new(2, 0, vec![2.0, 2.0]).unwrap();
    let s = Scheme::Custom(subdiv::scheme::CustomMasks::Curve(vec![m]));
    let c = Curve::scalar(vec![3e38, 3e38]).unwrap();
    match ctx.refine_curve(&c, &s, 2, Boundary::Periodic, &RunOptions::default()) {
        Err(e @ Error::NonFiniteOutput { .. }) => {
            assert!(e.to_string().contains("overflow"), "{e}")
        }
        other => panic!("expected Error::NonFiniteOutput, got {other:?}"),
    }
}

fn bad_download_levels_and_mismatched_plans_are_refused(ctx: &GpuContext) {
    let s = Scheme::ternary(6.0).unwrap();
    let c = Curve::scalar((0..10).map(f64::from).collect()).unwrap();
    let opts = RunOptions {
        download: Download::Levels(vec![1, 4]),
        ..RunOptions::default()
    };
    assert!(matches!(
        ctx.refine_curve(&c, &s, 3, Boundary::Trim, &opts),
        Err(Error::InvalidParameter { .. })
    ));
    let plan = plan_curve(11, 1, &s, 2, Boundary::Trim).unwrap();
    assert!(matches!(
        ctx.run_curve_plan(&plan, &c, &RunOptions::default()),
        Err(Error::Shape(_))
    ));
    let g = Grid::new(4, 5, 2, vec![0.0; 40]).unwrap();
    let gp = plan_grid(
        5,
        4,
        2,
        &Scheme::binary(0, 0, 0.0).unwrap(),
        1,
        Boundary::Periodic,
    )
    .unwrap();
    assert!(matches!(
        ctx.run_grid_plan(&gp, &g, &RunOptions::default()),
        Err(Error::Shape(_))
    ));
    // Too few points: the plan's own error, unchanged on the GPU path.
    let short = Curve::scalar(vec![1.0, 2.0]).unwrap();
    assert!(matches!(
        ctx.refine_curve(&short, &s, 1, Boundary::Trim, &RunOptions::default()),
        Err(Error::TooFewPoints { min: 3, .. })
    ));
}

fn more_than_four_components_are_refused_before_the_gpu() {
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let plan = plan_curve(4, 5, &s, 1, Boundary::Periodic).unwrap();
    assert!(matches!(
        Schedule::for_curve(&plan, 4, &small_caps()),
        Err(Error::Shape(_))
    ));
}

/// A schedule planned for a bigger device is refused by this run before any
/// buffer exists. "This device" is made small by the run's own limit
/// (`max_tile_values`), so a modest job crosses it on any GPU.
fn a_schedule_for_bigger_caps_is_checked_against_this_run(ctx: &GpuContext) {
    let mut caps = ctx.caps();
    caps.max_storage_binding = u64::MAX;
    caps.max_buffer = u64::MAX;
    let n = 5000;
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let plan = plan_curve(n, 1, &s, 1, Boundary::Periodic).unwrap();
    let sched = Schedule::for_curve(&plan, n, &caps).expect("fits the pretend caps");
    let input = vec![0.0f32; n];
    let small = RunOptions {
        max_tile_values: Some(n as u64), // the output needs 2n
        ..RunOptions::default()
    };
    match ctx.run(&sched, &input, &small) {
        Err(Error::DeviceLimit {
            requested, limit, ..
        }) => {
            assert_eq!(requested, 2 * n as u64 * 4);
            assert_eq!(limit, n as u64 * 4);
        }
        other => panic!("expected DeviceLimit, got {other:?}"),
    }
    // Within the device's and the run's limits the same schedule runs.
    let run = ctx
        .run(&sched, &input, &RunOptions::default())
        .expect("the schedule fits this device");
    assert_eq!(run.levels[0].1.len(), 2 * n);
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu(
            "schedule_refuses_a_grid_over_the_storage_binding",
            schedule_refuses_a_grid_over_the_storage_binding,
        ),
        harness::cpu(
            "schedule_names_max_buffer_size_when_that_is_the_smaller_limit",
            schedule_names_max_buffer_size_when_that_is_the_smaller_limit,
        ),
        harness::gpu(
            "grid_over_the_storage_binding_is_a_device_limit_error",
            grid_over_the_storage_binding_is_a_device_limit_error,
        ),
        harness::gpu(
            "a_lost_device_is_a_typed_error",
            a_lost_device_is_a_typed_error,
        ),
        harness::gpu(
            "values_outside_f32_are_refused",
            values_outside_f32_are_refused,
        ),
        harness::gpu(
            "f32_overflow_during_refinement_is_reported",
            f32_overflow_during_refinement_is_reported,
        ),
        harness::gpu(
            "bad_download_levels_and_mismatched_plans_are_refused",
            bad_download_levels_and_mismatched_plans_are_refused,
        ),
        harness::cpu(
            "more_than_four_components_are_refused_before_the_gpu",
            more_than_four_components_are_refused_before_the_gpu,
        ),
        harness::gpu(
            "a_schedule_for_bigger_caps_is_checked_against_this_run",
            a_schedule_for_bigger_caps_is_checked_against_this_run,
        ),
    ];
    harness::module(module_path!(), tests)
}
