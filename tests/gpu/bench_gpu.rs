//! The GPU bench backend: every run, tiled or not, is poisoned and checked,
//! and a GPU run that skips its work is caught.

use crate::support::bench_support;
use crate::support::harness;

use bench_support::*;
use subdiv::bench::{run_workload, workload, BenchBackend, BenchResult, Shape, Workload};
use subdiv::gpu::{ContextOptions, GpuContext};

/// Tiny workloads of the same kinds as docs/benchmarks.md's (a trimmed curve, a
/// periodic ternary surface), small enough for lavapipe in a test.
fn tiny_workloads() -> Vec<Workload> {
    let w7 = workload("W7", true).unwrap();
    let w5 = workload("W5", true).unwrap();
    vec![
        Workload {
            shape: Shape::Curve { n: 120 },
            levels: 3,
            ..w7
        },
        Workload {
            shape: Shape::Grid { rows: 12, cols: 10 },
            levels: 2,
            ..w5
        },
    ]
}

/// `w` through the runner on the GPU bench backend of `ctx`, tiled by
/// `tile` values per buffer where given, with `runs` timed runs.
fn bench_on(ctx: &GpuContext, w: &Workload, tile: Option<u64>, runs: usize) -> BenchResult {
    let o = subdiv::gpu::RunOptions {
        max_tile_values: tile,
        ..Default::default()
    };
    let g = subdiv::bench::GpuBench::new(ctx.clone(), o);
    let mut b: Vec<Box<dyn BenchBackend>> = vec![Box::new(g)];
    run_workload(w, &mut b, &opts(runs)).unwrap().remove(0)
}

fn gpu_bench_backend_checks_every_run_tiled_or_not(ctx: &GpuContext) {
    use subdiv::bench::GpuBench;
    use subdiv::gpu::RunOptions;
    for w in tiny_workloads() {
        // Whole, and tiled by a small tile limit (the path W4 and W5 take on lavapipe).
        for tile in [None, Some(1024)] {
            let r = &bench_on(ctx, &w, tile, 2);
            let what = format!("{} tile {tile:?}", w.id);
            assert!(r.checked, "{what}: {r:?}");
            assert_eq!(r.runs_checked, 3, "{what}");
            assert_eq!(r.backend, "gpu");
            // Untiled runs time their setup apart; tiled ones include it.
            assert_eq!(r.setup_s.is_some(), tile.is_none(), "{what}: {r:?}");
            assert_eq!(r.upload_s.is_some(), tile.is_none(), "{what}");
            assert!(
                r.median_s >= r.kernel_s && r.kernel_s > 0.0,
                "{what}: {r:?}"
            );
            let fill = r.device_fill_bytes.expect("the GPU measures its fill");
            assert!(fill <= r.output_bytes.max(16), "{what}: {fill}");
        }
        // A GPU run that skips its work is caught by the poisoned output.
        let g = GpuBench::new(ctx.clone(), RunOptions::default());
        let mut b: Vec<Box<dyn BenchBackend>> =
            vec![Box::new(Faulty::new(Box::new(g), Fault::SkipRun(2)))];
        let r = run_workload(&w, &mut b, &opts(3)).unwrap();
        assert!(!r[0].checked, "{}: {:?}", w.id, r[0]);
        assert_eq!(r[0].failed_run, Some(2), "{:?}", r[0]);
    }
    // The small tile limit does make the bench backend tile.
    let w = &tiny_workloads()[1];
    let input = w.input().unwrap();
    for (tile, tiled) in [(Some(1024), true), (None, false)] {
        let o = RunOptions {
            max_tile_values: tile,
            ..RunOptions::default()
        };
        let mut g = GpuBench::new(ctx.clone(), o);
        g.prepare(w, &input).unwrap();
        assert_eq!(g.is_tiled(), tiled);
    }
}

/// Whether the adapter `ctx` runs on offers `TIMESTAMP_QUERY`, asked of
/// wgpu directly (not of the context, whose answer is under test).
/// Whether the context times kernels by timestamp queries (as its info says).
fn timestamps(ctx: &GpuContext) -> bool {
    ctx.info().kernel_timer == "timestamp"
}

fn adapter_offers_timestamps(ctx: &GpuContext) -> bool {
    subdiv::gpu::ensure_runtime_dir();
    let info = ctx.adapter_info();
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    let a = adapters
        .iter()
        .find(|a| {
            let i = a.get_info();
            i.name == info.name && i.backend == info.backend && i.device == info.device
        })
        .expect("the context's adapter is among wgpu's");
    a.features().contains(wgpu::Features::TIMESTAMP_QUERY)
}

/// A context opened with timestamp queries turned off.
fn host_timed_context() -> GpuContext {
    let ctx = GpuContext::with_options(ContextOptions { timestamps: false })
        .expect("a second context on the same adapter");
    assert!(!timestamps(&ctx));
    assert_eq!(ctx.info().kernel_timer, "host");
    ctx
}

fn contexts_use_timestamps_exactly_where_offered(ctx: &GpuContext) {
    let offered = adapter_offers_timestamps(ctx);
    assert_eq!(timestamps(ctx), offered, "{}", ctx.adapter_info().name);
    let want = if offered { "timestamp" } else { "host" };
    assert_eq!(ctx.info().kernel_timer, want);
    assert!(ctx
        .info()
        .to_string()
        .contains(&format!("kernel timer: {want}")));
    host_timed_context();
}

/// Runs the passes of each tiny workload three times through
/// `time_passes` on poisoned buffers: the output matches the f64 reference
/// (the timed recording runs every pass), and the device's time, where the
/// context has one, is positive and inside the host's wait for it.
fn time_passes(ctx: &GpuContext) {
    use subdiv::bench::OutputCheck;
    use subdiv::gpu::{schedule, RunOptions};
    for w in tiny_workloads() {
        let input = w.input().unwrap();
        let check = OutputCheck::new(&w, &input, subdiv::bench::MIN_RANDOM_SAMPLES).unwrap();
        let plan = w
            .plan(&input, &Default::default(), subdiv::plan::Target::Gpu)
            .unwrap();
        let s = schedule(&plan, &RunOptions::default().caps(ctx.caps())).unwrap();
        let host_in: Vec<f32> = input.values().iter().map(|&x| x as f32).collect();
        for run in 0..3 {
            let mut st = ctx.stage(&s, true).unwrap();
            st.upload_input(&host_in).unwrap();
            let t = st.time_passes().unwrap();
            let what = format!("{} run {run}: {t:?}", w.id);
            assert!(t.host_s > 0.0, "{what}");
            match t.device_s {
                Some(d) => {
                    assert!(timestamps(ctx), "{what}");
                    assert!(d > 0.0 && d <= t.host_s, "{what}");
                    assert_eq!((t.kernel_s(), t.timer()), (d, "timestamp"));
                }
                None => {
                    assert!(!timestamps(ctx), "{what}");
                    assert_eq!((t.kernel_s(), t.timer()), (t.host_s, "host"));
                }
            }
            let out = st.download_last().unwrap();
            let got: Vec<f64> = check.indices().iter().map(|&i| f64::from(out[i])).collect();
            let v = check.judge(&got);
            assert!(v.passes(1e-5 * w.levels as f64), "{what}: {}", v.describe());
        }
    }
}

fn time_passes_agree_with_the_host_clock(ctx: &GpuContext) {
    time_passes(ctx);
    time_passes(&host_timed_context());
}

/// The bench says which clock timed the kernels: the device's where the
/// context has timestamps (untiled, and tiled: every tile's passes summed),
/// the host's otherwise.
fn bench_reports_its_kernel_timer(ctx: &GpuContext) {
    let host_ctx = host_timed_context();
    for w in tiny_workloads() {
        let cases = [
            (ctx, None),
            (ctx, Some(1024)),
            (&host_ctx, None),
            (&host_ctx, Some(1024)),
        ];
        for (c, tile) in cases {
            let r = &bench_on(c, &w, tile, 3);
            let what = format!("{} tile {tile:?} timestamps {}: {r:?}", w.id, timestamps(c));
            assert!(r.checked, "{what}");
            let fill = r
                .device_fill_bytes_per_s
                .expect("the GPU measures its fill");
            assert!(fill > 0.0, "{what}");
            if timestamps(c) {
                assert_eq!(r.kernel_timer, "timestamp", "{what}");
                assert!(r.kernel_s > 0.0 && r.kernel_s <= r.kernel_host_s, "{what}");
            } else {
                assert_eq!(r.kernel_timer, "host", "{what}");
                assert_eq!(r.kernel_s, r.kernel_host_s, "{what}");
            }
            assert!(r.kernel_host_s <= r.median_s, "{what}");
            let rate = r.plan_bytes as f64 / r.kernel_s;
            assert!((r.plan_bytes_per_s / rate - 1.0).abs() < 1e-9, "{what}");
            assert!(
                (r.ratio_plan_fill * fill / rate - 1.0).abs() < 1e-9,
                "{what}"
            );
        }
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "gpu_bench_backend_checks_every_run_tiled_or_not",
            gpu_bench_backend_checks_every_run_tiled_or_not,
        ),
        harness::gpu(
            "contexts_use_timestamps_exactly_where_offered",
            contexts_use_timestamps_exactly_where_offered,
        ),
        harness::gpu(
            "time_passes_agree_with_the_host_clock",
            time_passes_agree_with_the_host_clock,
        ),
        harness::gpu(
            "bench_reports_its_kernel_timer",
            bench_reports_its_kernel_timer,
        ),
    ];
    harness::module(module_path!(), tests)
}
