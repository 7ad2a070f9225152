//! Bad jobs on the GPU path are typed errors, never panics: jobs over the
//! device's limits ([`Error::DeviceLimit`], found before any buffer exists),
//! device loss, values outside f32, bad download requests.

mod gpu_common;

use gpu_common::*;
use subdiv::gpu::{DeviceCaps, Download, GpuContext, RunOptions, Schedule};
use subdiv::plan::{plan_curve, plan_grid, MAX_OUTPUT_VALUES};
use subdiv::{Boundary, Curve, Error, Grid, Scheme};

fn small_caps() -> DeviceCaps {
    DeviceCaps {
        max_storage_binding: 1 << 20,
        max_buffer: 1 << 22,
        max_workgroups_per_dim: 65535,
        uniform_align: 256,
    }
}

/// Pure planning, no device: a grid whose output exceeds the binding limit.
#[test]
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

#[test]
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

/// A grid over the real device's max storage binding: refused with the
/// limit's name and the size asked for, and the context still works after.
#[test]
fn grid_over_the_devices_storage_binding_is_a_device_limit_error() {
    let Some(ctx) = gpu_or_skip() else { return };
    let limit = ctx.caps().max_storage_binding;
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let side = 200usize;
    let Some(levels) = (1..12).find(|&l| ((side << l) as u64).pow(2) * 4 > limit) else {
        eprintln!("SKIP: the device's binding limit ({limit} bytes) is beyond any allowed job");
        return;
    };
    let out = ((side << levels) as u64).pow(2);
    if u128::from(out) > MAX_OUTPUT_VALUES {
        eprintln!("SKIP: the device's binding limit ({limit} bytes) is beyond the output limit");
        return;
    }
    let grid = Grid::new(side, side, 1, vec![0.5; side * side]).unwrap();
    match ctx.refine_grid(
        &grid,
        &s,
        levels,
        Boundary::Periodic,
        &RunOptions::default(),
    ) {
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
    let small = ctx
        .refine_grid(&grid, &s, 1, Boundary::Periodic, &RunOptions::default())
        .expect("the context works after a refused job");
    let (_, g) = &small.levels[0];
    assert!(
        g.data.iter().all(|v| (v - 0.5).abs() < 1e-6),
        "constant data stays constant"
    );
}

#[test]
fn a_lost_device_is_a_typed_error() {
    let Some(_) = gpu_or_skip() else { return };
    let ctx = GpuContext::new().expect("a private context");
    ctx.device().destroy();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let c = Curve::scalar(vec![1.0, 2.0, 3.0, 4.0]).unwrap();
    match ctx.refine_curve(&c, &s, 2, Boundary::Periodic, &RunOptions::default()) {
        Err(Error::Gpu(m)) => assert!(m.contains("lost"), "{m}"),
        other => panic!("expected Error::Gpu, got {other:?}"),
    }
}

#[test]
fn values_outside_f32_are_refused() {
    let Some(ctx) = gpu_or_skip() else { return };
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let c = Curve::scalar(vec![1.0, 1e300, 3.0]).unwrap();
    match ctx.refine_curve(&c, &s, 1, Boundary::Periodic, &RunOptions::default()) {
        Err(Error::Shape(m)) => assert!(m.contains("point 1") && m.contains("f32"), "{m}"),
        other => panic!("expected Error::Shape, got {other:?}"),
    }
}

#[test]
fn f32_overflow_during_refinement_is_reported() {
    let Some(ctx) = gpu_or_skip() else { return };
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

#[test]
fn bad_download_levels_and_mismatched_plans_are_refused() {
    let Some(ctx) = gpu_or_skip() else { return };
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

#[test]
fn more_than_four_components_are_refused_before_the_gpu() {
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let plan = plan_curve(4, 5, &s, 1, Boundary::Periodic).unwrap();
    assert!(matches!(
        Schedule::for_curve(&plan, 4, &small_caps()),
        Err(Error::Shape(_))
    ));
}

/// A schedule planned for a bigger device is refused by this one before any buffer exists.
#[test]
fn a_schedule_for_bigger_caps_is_checked_against_this_device() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut caps = ctx.caps();
    caps.max_storage_binding = u64::MAX;
    caps.max_buffer = u64::MAX;
    let limit = ctx.caps().max_storage_binding.min(ctx.caps().max_buffer);
    let n = (limit / 4 / 2 + 1) as usize;
    if n as u128 * 2 > MAX_OUTPUT_VALUES {
        eprintln!("SKIP: this device's limits are beyond the crate's output limit");
        return;
    }
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let plan = plan_curve(n, 1, &s, 1, Boundary::Periodic).unwrap();
    let sched = Schedule::for_curve(&plan, n, &caps).expect("fits the pretend caps");
    let input = vec![0.0f32; n];
    assert!(matches!(
        ctx.run(&sched, &input, &RunOptions::default()),
        Err(Error::DeviceLimit { .. })
    ));
}
