//! The GPU API around the kernels: choosing levels to download, keeping the
//! result on the GPU, zero levels, and the backend facade.

use crate::support::gpu_common;

use gpu_common::*;
use subdiv::backend::{self, Backend, BackendUsed};
use subdiv::gpu::GpuContext;
use subdiv::gpu::{Download, RunOptions, Shape};
use subdiv::plan::plan_curve;
use subdiv::Job;
use subdiv::{reference, Boundary, Curve, Data, Grid, Scheme};

fn chosen_levels_and_the_kept_buffer_match_the_reference(ctx: &GpuContext) {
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
    let last = run.buffer.to_curve(ctx).expect("download");
    assert_close(
        "level 5 from the GPU buffer",
        &last.data,
        &want[4].data,
        tol,
    );
    assert!(
        run.buffer.to_grid(ctx).is_err(),
        "a curve buffer is not a grid"
    );
}

fn nothing_downloaded_keeps_a_grid_on_the_gpu(ctx: &GpuContext) {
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
    let got = run.buffer.to_grid(ctx).expect("download");
    assert_eq!((got.rows, got.cols, got.dim), (48, 56, 2));
    let plan = subdiv::plan::plan_grid(6, 7, 2, &s, 3, Boundary::Periodic).unwrap();
    assert_close("kept grid", &got.data, &want.data, grid_tolerance(&plan));
}

fn zero_levels_return_the_input(ctx: &GpuContext) {
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    let c = Curve::scalar(vec![0.25, -1.5, 3.0]).unwrap();
    let run = ctx
        .refine_curve(&c, &s, 0, Boundary::Trim, &RunOptions::default())
        .expect("run");
    assert_eq!(run.levels.len(), 1);
    assert_eq!(run.levels[0], (0, c.clone()));
    assert_eq!(run.buffer.level(), 0);
}

/// The job through the one door: the last level (or every level) and who ran.
fn door(
    data: impl Into<Data>,
    s: &Scheme,
    k: usize,
    b: Boundary,
    with: Backend,
    every: bool,
) -> (Vec<Data>, BackendUsed) {
    let mut job = Job::new(data, s.clone(), k, b);
    if every {
        job = job.every_level();
    }
    let r = subdiv::refine(&job, with).unwrap();
    let used = r.used.clone();
    (r.into_levels(), used)
}

fn curve_of(mut v: Vec<Data>) -> Curve {
    match v.pop() {
        Some(Data::Curve(c)) => c,
        d => panic!("a curve in, {d:?} out"),
    }
}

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

fn cpu_backends_match_the_reference() {
    let s = Scheme::ternary(6.0).unwrap();
    let c = Curve::scalar(vec![1.0, 2.0, 1.5, 3.0, 2.5, 4.0, 3.0]).unwrap();
    let want = reference::refine_curve(&c, &s, 3, Boundary::Trim).unwrap();
    // The reference backend is the oracle itself, bit for bit.
    let (got, used) = door(c.clone(), &s, 3, Boundary::Trim, Backend::Reference, false);
    assert_eq!(used, BackendUsed::Reference);
    assert_eq!(curve_of(got), want);
    // The fast CPU backend fuses levels, so it rounds differently: a few ulps.
    let (got, used) = door(c.clone(), &s, 3, Boundary::Trim, Backend::Cpu, false);
    let got = curve_of(got);
    assert_eq!(used, BackendUsed::Cpu);
    assert_eq!(got.data.len(), want.data.len());
    for (a, b) in got.data.iter().zip(&want.data) {
        assert!((a - b).abs() <= 1e-14 * b.abs().max(1.0), "{a} vs {b}");
    }
}

/// `auto` on a software adapter (lavapipe, a CPU device) is the fast CPU
/// backend in f64: the same values bit for bit as `cpu`, reported as
/// `Cpu` with f64 precision, and `levels = 0` gives the input back exactly
/// (f32 would turn 0.3 into 0.30000001). On a hardware adapter it is the GPU.
/// `auto`'s fallback rule with the real GPU as the GPU
/// ([`backend::refine_auto_on`]) runs input beyond f32 and an f32 overflow
/// (μ = 1e20, 12 levels) on the CPU, where `gpu` refuses both.
fn auto_is_the_cpu_on_a_software_adapter(ctx: &GpuContext) {
    let mut rng = rng("auto_software");
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    let g = Grid::new(9, 8, 2, random_values(&mut rng, 144)).unwrap();
    let (auto, used) = door(g.clone(), &s, 3, Boundary::Reflect, Backend::Auto, false);
    if ctx.adapter_info().device_type == wgpu::DeviceType::Cpu {
        assert!(ctx.is_software());
        assert_eq!(used, BackendUsed::Cpu);
        let r = subdiv::refine(
            &Job::new(g.clone(), s.clone(), 3, Boundary::Reflect),
            Backend::Auto,
        );
        assert_eq!(r.unwrap().precision, subdiv::Precision::F64);
        let (cpu, _) = door(g.clone(), &s, 3, Boundary::Reflect, Backend::Cpu, false);
        assert_eq!(
            auto, cpu,
            "auto on a software adapter is not the CPU's result"
        );
        let c = Curve::scalar(vec![0.1, 0.2, 0.3, 0.4]).unwrap();
        let (zero, _) = door(c, &s, 0, Boundary::Periodic, Backend::Auto, false);
        assert_eq!(zero[0].values(), &[0.1, 0.2, 0.3, 0.4]);
    } else {
        assert!(!ctx.is_software());
        assert!(matches!(used, BackendUsed::Gpu { .. }));
        let r = subdiv::refine(
            &Job::new(g.clone(), s.clone(), 3, Boundary::Reflect),
            Backend::Auto,
        );
        assert_eq!(r.unwrap().precision, subdiv::Precision::F32);
    }
    let big = Curve::scalar(vec![0.0, 1e308, -1e308, 1.7e308]).unwrap();
    let huge = Curve::scalar(random_values(&mut rng, 8)).unwrap();
    for (c, mu, k) in [(big, 0.1, 1), (huge, 1e20, 12)] {
        let job = Job::new(c, Scheme::binary(1, 0, mu).unwrap(), k, Boundary::Periodic);
        assert!(ctx.refine(&job).is_err(), "the f32 GPU held mu = {mu}");
        let r = backend::refine_auto_on(&job, ctx).unwrap();
        assert_eq!(r.used, BackendUsed::Cpu);
        let want = subdiv::refine(&job, Backend::Cpu).unwrap().into_levels();
        assert_eq!(r.into_levels(), want);
    }
}

fn gpu_and_auto_backends_run_on_the_gpu(ctx: &GpuContext) {
    let mut rng = rng("facade");
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    let g = Grid::new(9, 8, 1, random_values(&mut rng, 72)).unwrap();
    let want = reference::refine_grid_levels(&g, &s, 2, Boundary::Trim).unwrap();
    let plan = subdiv::plan::plan_grid(9, 8, 1, &s, 2, Boundary::Trim).unwrap();
    let tol = grid_tolerance(&plan);
    let adapter = ctx.adapter_info().name.clone();
    // `auto` runs on the GPU only when the adapter is hardware.
    let backends: &[Backend] = if ctx.is_software() {
        &[Backend::Gpu]
    } else {
        &[Backend::Gpu, Backend::Auto]
    };
    for &b in backends {
        let (levels, used) = door(g.clone(), &s, 2, Boundary::Trim, b, true);
        assert_eq!(
            used,
            BackendUsed::Gpu {
                adapter: adapter.clone()
            }
        );
        assert_eq!(levels.len(), 2);
        for (k, (got, w)) in levels.iter().zip(&want).enumerate() {
            assert_close(&format!("{b} level {}", k + 1), got.values(), &w.data, tol);
        }
        let (mut last, _) = door(g.clone(), &s, 2, Boundary::Trim, b, false);
        let Some(Data::Grid(last)) = last.pop() else {
            panic!("a grid in, a grid out")
        };
        assert_close(&format!("{b} last"), &last.data, &want[1].data, tol);
    }
    let c = Curve::new(2, random_values(&mut rng, 30)).unwrap();
    let (curve, used) = door(c.clone(), &s, 4, Boundary::Periodic, Backend::Gpu, false);
    let curve = curve_of(curve);
    assert!(matches!(used, BackendUsed::Gpu { .. }));
    let w = reference::refine_curve(&c, &s, 4, Boundary::Periodic).unwrap();
    let plan = plan_curve(15, 2, &s, 4, Boundary::Periodic).unwrap();
    assert_close("gpu curve", &curve.data, &w.data, curve_tolerance(&plan));
    let (all, _) = door(c.clone(), &s, 4, Boundary::Periodic, Backend::Gpu, true);
    assert_eq!(all.len(), 4);
}

/// A job over the per-buffer limit runs tile by tile through the backend
/// facade. The limit is forced small (`max_tile_values`) instead of relying
/// on the device's own, which on a real GPU is beyond any job a test can
/// afford; the data are random, so a tile placed at the wrong offset, swapped
/// with another or duplicated shows against the reference.
fn jobs_over_the_gpus_limits_run_tile_by_tile(ctx: &GpuContext) {
    let mut rng = rng("facade_tiles");
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    let n = 157;
    let c = Curve::new(4, random_values(&mut rng, 4 * n)).unwrap();
    let b = Boundary::Periodic;
    let plan = plan_curve(n, 4, &s, 2, b).unwrap();
    let out_values = (plan.output_len(n) * 4) as u64;
    // About a fifth of the output per buffer: several tiles, each with its halo.
    let opts = RunOptions {
        max_tile_values: Some(out_values / 5),
        poison: true,
        ..RunOptions::default()
    };
    let r = subdiv::refine(&job_of(c.clone(), &s, 2, b, &opts), Backend::Gpu).unwrap();
    assert!(matches!(r.used, BackendUsed::Gpu { .. }));
    let got = curve_of(r.into_levels());
    let want = reference::refine_curve(&c, &s, 2, b).unwrap();
    assert_eq!(got.len(), want.len());
    let tol = curve_tolerance(&plan);
    assert_close("facade, tiled", &got.data, &want.data, tol);
    // The same options through the counted call: it was tiled, and equal.
    let (counted, tiles) = ctx.refine_curve_last_counted(&c, &s, 2, b, &opts).unwrap();
    assert!(tiles >= 5, "{tiles} tiles: the job was not cut as asked");
    assert_eq!(counted.data, got.data, "the facade ran the same tiles");
    // Without the limit it runs whole: one tile.
    let (_, whole) = ctx
        .refine_curve_last_counted(&c, &s, 2, b, &RunOptions::default())
        .unwrap();
    assert_eq!(whole, 1);
}

fn gpu_info_names_the_adapter_and_limits(ctx: &GpuContext) {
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
/// The run reports the path it takes (`StagedRun::direct_map`), and each
/// comparison checks it; where the device offers only the copied path the
/// test is reported as ignored, since there is nothing to compare.
fn direct_and_copied_downloads_agree(ctx: &GpuContext) -> Result<(), harness::Skip> {
    let mut rng = rng("direct_map");
    let s = Scheme::binary(1, 0, 0.0625).unwrap();
    let (rows, cols) = (21, 19);
    let g = Grid::new(rows, cols, 1, random_values(&mut rng, rows * cols)).unwrap();
    let plan = subdiv::plan::plan_grid(rows, cols, 1, &s, 2, Boundary::Periodic).unwrap();
    let want = reference::refine_grid(&g, &s, 2, Boundary::Periodic).unwrap();
    let sched = grid_schedule(&plan, rows, cols, &ctx.caps(), &RunOptions::default()).unwrap();
    let mut st = ctx.stage(&sched, true).unwrap();
    // Direct mapping needs mappable storage, which exists exactly where
    // the device shares the host's memory.
    assert_eq!(
        st.direct_map(),
        st.can_direct_map(),
        "a fresh run maps directly exactly where memory is shared"
    );
    if !st.can_direct_map() {
        // Asking for it is ignored, visibly.
        st.set_direct_map(true);
        assert!(!st.direct_map());
        return Err(harness::Skip(format!(
            "{} has no direct-mapped download (no shared memory): only the copied path exists",
            ctx.adapter_info().name
        )));
    }
    let input: Vec<f32> = g.data.iter().map(|&x| x as f32).collect();
    let mut outs = Vec::new();
    for direct in [true, false, true] {
        st.set_direct_map(direct);
        assert_eq!(
            st.direct_map(),
            direct,
            "the path asked for is the path taken"
        );
        st.upload_input(&input).unwrap();
        st.run_passes().unwrap();
        let v = st.download_last().unwrap();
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
    Ok(())
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "chosen_levels_and_the_kept_buffer_match_the_reference",
            chosen_levels_and_the_kept_buffer_match_the_reference,
        ),
        harness::gpu(
            "nothing_downloaded_keeps_a_grid_on_the_gpu",
            nothing_downloaded_keeps_a_grid_on_the_gpu,
        ),
        harness::gpu("zero_levels_return_the_input", zero_levels_return_the_input),
        harness::cpu("backend_names_parse", backend_names_parse),
        harness::cpu(
            "cpu_backends_match_the_reference",
            cpu_backends_match_the_reference,
        ),
        harness::gpu(
            "auto_is_the_cpu_on_a_software_adapter",
            auto_is_the_cpu_on_a_software_adapter,
        ),
        harness::gpu(
            "gpu_and_auto_backends_run_on_the_gpu",
            gpu_and_auto_backends_run_on_the_gpu,
        ),
        harness::gpu(
            "jobs_over_the_gpus_limits_run_tile_by_tile",
            jobs_over_the_gpus_limits_run_tile_by_tile,
        ),
        harness::gpu(
            "gpu_info_names_the_adapter_and_limits",
            gpu_info_names_the_adapter_and_limits,
        ),
        harness::gpu_may_skip(
            "direct_and_copied_downloads_agree",
            direct_and_copied_downloads_agree,
        ),
    ];
    harness::module(module_path!(), tests)
}
