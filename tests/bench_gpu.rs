//! The GPU bench backend: every run, tiled or not, is poisoned and checked,
//! and a GPU run that skips its work is caught.

mod bench_support;
#[path = "gpu_common/harness.rs"]
mod harness;

use bench_support::*;
use subdiv::bench::{run_workload, workload, BenchBackend, Shape, Workload};
use subdiv::gpu::GpuContext;

/// Tiny workloads of the same kinds as BENCH.md's (a trimmed curve, a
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

fn gpu_bench_backend_checks_every_run_tiled_or_not(ctx: &GpuContext) {
    use subdiv::bench::GpuBench;
    use subdiv::gpu::RunOptions;
    for w in tiny_workloads() {
        // Whole, and tiled by a small tile limit (the path W4 and W5 take on lavapipe).
        for tile in [None, Some(1024)] {
            let o = RunOptions {
                max_tile_values: tile,
                ..RunOptions::default()
            };
            let mut b: Vec<Box<dyn BenchBackend>> = vec![Box::new(GpuBench::new(ctx.clone(), o))];
            let r = run_workload(&w, &mut b, &opts(2)).unwrap();
            let r = &r[0];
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

fn main() -> std::process::ExitCode {
    harness::main(vec![harness::gpu(
        "gpu_bench_backend_checks_every_run_tiled_or_not",
        gpu_bench_backend_checks_every_run_tiled_or_not,
    )])
}
