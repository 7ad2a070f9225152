//! The GPU API around the kernels: choosing levels to download, keeping the
//! result on the GPU, zero levels, and the backend facade.

mod gpu_common;

use gpu_common::*;
use subdiv::backend::{self, Backend, BackendUsed};
use subdiv::gpu::{Download, RunOptions, Shape};
use subdiv::plan::plan_curve;
use subdiv::{reference, Boundary, Curve, Data, Grid, Scheme};

#[test]
fn chosen_levels_and_the_kept_buffer_match_the_reference() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rng("chosen_levels");
    let s = Scheme::ternary(0.5).unwrap();
    let c = Curve::new(3, random_values(&mut rng, 3 * 40)).unwrap();
    let plan = plan_curve(40, 3, &s, 5, Boundary::Extrapolate).unwrap();
    let tol = curve_tolerance(&plan);
    let want = reference::refine_curve_levels(&c, &s, 5, Boundary::Extrapolate).unwrap();
    let opts = RunOptions {
        download: Download::Levels(vec![4, 0, 2, 2]),
        poison: true,
        ..RunOptions::default()
    };
    let run = ctx.run_curve_plan(&plan, &c, &opts).expect("run");
    let got: Vec<usize> = run.levels.iter().map(|(k, _)| *k).collect();
    assert_eq!(got, vec![0, 2, 4]);
    assert_close("level 0", &run.levels[0].1.data, &c.data, 1e-7);
    assert_close("level 2", &run.levels[1].1.data, &want[1].data, tol);
    assert_close("level 4", &run.levels[2].1.data, &want[3].data, tol);
    // The last level stays on the GPU and downloads on demand.
    assert_eq!(run.buffer.level(), 5);
    assert_eq!(run.buffer.shape(), Shape::Curve(want[4].len()));
    assert_eq!(run.buffer.byte_len(), (want[4].data.len() * 4) as u64);
    assert!(run.buffer.raw().size() >= run.buffer.byte_len());
    let last = run.buffer.to_curve(&ctx).expect("download");
    assert_close(
        "level 5 from the GPU buffer",
        &last.data,
        &want[4].data,
        tol,
    );
    assert!(
        run.buffer.to_grid(&ctx).is_err(),
        "a curve buffer is not a grid"
    );
}

#[test]
fn nothing_downloaded_keeps_a_grid_on_the_gpu() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rng("keep_grid");
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let g = Grid::new(6, 7, 2, random_values(&mut rng, 84)).unwrap();
    let opts = RunOptions {
        download: Download::Nothing,
        poison: true,
        ..RunOptions::default()
    };
    let run = ctx
        .refine_grid(&g, &s, 3, Boundary::Periodic, &opts)
        .expect("run");
    assert!(run.levels.is_empty());
    let want = reference::refine_grid(&g, &s, 3, Boundary::Periodic).unwrap();
    let got = run.buffer.to_grid(&ctx).expect("download");
    assert_eq!((got.rows, got.cols, got.dim), (48, 56, 2));
    let plan = subdiv::plan::plan_grid(6, 7, 2, &s, 3, Boundary::Periodic).unwrap();
    assert_close("kept grid", &got.data, &want.data, grid_tolerance(&plan));
}

#[test]
fn zero_levels_return_the_input() {
    let Some(ctx) = gpu_or_skip() else { return };
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let c = Curve::scalar(vec![0.25, -1.5, 3.0]).unwrap();
    let run = ctx
        .refine_curve(&c, &s, 0, Boundary::Trim, &RunOptions::default())
        .expect("run");
    assert_eq!(run.levels.len(), 1);
    assert_eq!(run.levels[0], (0, c.clone()));
    assert_eq!(run.buffer.level(), 0);
}

#[test]
fn backend_names_parse() {
    for (s, b) in [
        ("cpu", Backend::Cpu),
        ("gpu", Backend::Gpu),
        ("auto", Backend::Auto),
    ] {
        assert_eq!(s.parse::<Backend>().unwrap(), b);
        assert_eq!(b.to_string(), s);
    }
    assert_eq!(Backend::default(), Backend::Auto);
    assert!(matches!(
        "cuda".parse::<Backend>(),
        Err(subdiv::Error::InvalidParameter { .. })
    ));
}

#[test]
fn cpu_backends_match_the_reference() {
    let s = Scheme::ternary(6.0).unwrap();
    let c = Curve::scalar(vec![1.0, 2.0, 1.5, 3.0, 2.5, 4.0, 3.0]).unwrap();
    let want = reference::refine_curve(&c, &s, 3, Boundary::Trim).unwrap();
    // The reference backend is the oracle itself, bit for bit.
    let (got, used) = backend::refine_curve(&c, &s, 3, Boundary::Trim, Backend::Reference).unwrap();
    assert_eq!(used, BackendUsed::Reference);
    assert_eq!(got, want);
    // The fast CPU backend fuses levels, so it rounds differently: a few ulps.
    let (got, used) = backend::refine_curve(&c, &s, 3, Boundary::Trim, Backend::Cpu).unwrap();
    assert_eq!(used, BackendUsed::Cpu);
    assert_eq!(got.data.len(), want.data.len());
    for (a, b) in got.data.iter().zip(&want.data) {
        assert!((a - b).abs() <= 1e-14 * b.abs().max(1.0), "{a} vs {b}");
    }
}

#[test]
fn gpu_and_auto_backends_run_on_the_gpu() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rng("facade");
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    let g = Grid::new(9, 8, 1, random_values(&mut rng, 72)).unwrap();
    let want = reference::refine_grid_levels(&g, &s, 2, Boundary::Trim).unwrap();
    let plan = subdiv::plan::plan_grid(9, 8, 1, &s, 2, Boundary::Trim).unwrap();
    let tol = grid_tolerance(&plan);
    let adapter = ctx.adapter_info().name.clone();
    for b in [Backend::Gpu, Backend::Auto] {
        let (levels, used) = backend::refine_grid_levels(&g, &s, 2, Boundary::Trim, b).unwrap();
        assert_eq!(
            used,
            BackendUsed::Gpu {
                adapter: adapter.clone()
            }
        );
        assert_eq!(levels.len(), 2);
        for (k, (got, w)) in levels.iter().zip(&want).enumerate() {
            assert_close(&format!("{b} level {}", k + 1), &got.data, &w.data, tol);
        }
        let (last, _) = backend::refine(&Data::Grid(g.clone()), &s, 2, Boundary::Trim, b).unwrap();
        let Data::Grid(last) = last else {
            panic!("a grid in, a grid out")
        };
        assert_close(&format!("{b} last"), &last.data, &want[1].data, tol);
    }
    let c = Curve::new(2, random_values(&mut rng, 30)).unwrap();
    let (curve, used) =
        backend::refine_curve(&c, &s, 4, Boundary::Periodic, Backend::Auto).unwrap();
    assert!(matches!(used, BackendUsed::Gpu { .. }));
    let w = reference::refine_curve(&c, &s, 4, Boundary::Periodic).unwrap();
    let plan = plan_curve(15, 2, &s, 4, Boundary::Periodic).unwrap();
    assert_close("auto curve", &curve.data, &w.data, curve_tolerance(&plan));
    let (all, _) =
        backend::refine_curve_levels(&c, &s, 4, Boundary::Periodic, Backend::Gpu).unwrap();
    assert_eq!(all.len(), 4);
}

#[test]
fn jobs_over_the_gpus_limits_run_tile_by_tile() {
    let Some(ctx) = gpu_or_skip() else { return };
    let limit = ctx.caps().max_storage_binding;
    // A curve of D = 4 whose one level exceeds the binding but not the crate's output limit.
    let n = (limit / 16 / 2 + 1) as usize;
    if (2 * n * 4) as u128 > subdiv::MAX_OUTPUT_VALUES {
        eprintln!("SKIP: this device's binding limit is beyond the crate's output limit");
        return;
    }
    // P(0,0,0) reproduces constants exactly, in f32 too; the tiles' seams must as well.
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let c = Curve::new(4, vec![1.0; 4 * n]).unwrap();
    let (got, used) = backend::refine_curve(&c, &s, 1, Boundary::Periodic, Backend::Gpu).unwrap();
    assert!(matches!(used, BackendUsed::Gpu { .. }));
    assert_eq!(got.len(), 2 * n);
    assert!(got.data.iter().all(|&v| v == 1.0));
}

#[test]
fn gpu_info_names_the_adapter_and_limits() {
    let Some(ctx) = gpu_or_skip() else { return };
    let text = backend::gpu_info().expect("info");
    let info = ctx.info();
    assert!(text.contains(&info.name), "{text}");
    assert!(text.contains("max storage buffer binding"), "{text}");
    assert!(
        text.contains(&info.max_workgroups_per_dim.to_string()),
        "{text}"
    );
    let side = info.max_grid_side(1);
    assert!(
        side * side <= info.max_level_values && (side + 1) * (side + 1) > info.max_level_values
    );
    assert_eq!(info.max_curve_points(2), info.max_level_values / 2);
    assert!(info.max_level_values * 4 <= info.max_storage_binding.min(info.max_buffer));
}

/// A staged run downloads the same values whether it maps the last level's
/// own buffer (devices sharing the host's memory, lavapipe included) or
/// copies it into a readback buffer first (discrete GPUs), run after run.
#[test]
fn direct_and_copied_downloads_agree() {
    let Some(ctx) = gpu_or_skip() else { return };
    let mut rng = rng("direct_map");
    let s = Scheme::binary(1, 0, 0.0625).unwrap();
    let (rows, cols) = (21, 19);
    let g = Grid::new(rows, cols, 1, random_values(&mut rng, rows * cols)).unwrap();
    let plan = subdiv::plan::plan_grid(rows, cols, 1, &s, 2, Boundary::Periodic).unwrap();
    let want = reference::refine_grid(&g, &s, 2, Boundary::Periodic).unwrap();
    let sched =
        subdiv::gpu::grid_schedule(&plan, rows, cols, &ctx.caps(), &RunOptions::default()).unwrap();
    let mut st = ctx.stage(&sched, true).unwrap();
    let input: Vec<f32> = g.data.iter().map(|&x| x as f32).collect();
    let mut outs = Vec::new();
    for direct in [true, false, true] {
        st.set_direct_map(direct);
        ctx.upload_input(&st, &input).unwrap();
        ctx.run_passes(&st).unwrap();
        let v = ctx.download_last(&mut st).unwrap();
        let v: Vec<f64> = v.iter().map(|&x| f64::from(x)).collect();
        assert_close(
            &format!("direct = {direct}"),
            &v,
            &want.data,
            grid_tolerance(&plan),
        );
        outs.push(v);
    }
    assert_eq!(outs[0], outs[1]);
    assert_eq!(outs[1], outs[2]);
    eprintln!("unified memory: {}", ctx.unified_memory());
}
