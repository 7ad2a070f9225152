//! Criterion benches of docs/benchmarks.md's workloads W1–W7 on the fast CPU backend
//! (f32, default options: fused, separable). `SUBDIV_BENCH_QUICK=1` runs the
//! `--quick` variants. Samples are few so `cargo bench` ends in minutes on
//! two cores; `subdiv bench` adds the memset/memcpy baselines.
//!
//! Each benchmark's output is checked once, after its last timed iteration,
//! against the f64 reference at the same sampled points as `subdiv bench`
//! (edge bands, seams, phases and 512 random points;
//! [`subdiv::bench::OutputCheck`]); a wrong output panics, so a fast wrong
//! kernel cannot report a time. Each iteration is a whole job as
//! `subdiv bench` times it (setup included, output vector reused).

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use std::time::Duration;
use subdiv::bench::{all_workloads, BenchBackend, CpuBench, OutputCheck};
use subdiv::cpu::CpuOptions;

fn workloads(c: &mut Criterion) {
    let quick = std::env::var("SUBDIV_BENCH_QUICK").is_ok_and(|v| v == "1");
    let mut group = c.benchmark_group("cpu-f32");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for w in all_workloads(quick).expect("workloads are valid") {
        let input = w.input().expect("workload input");
        let check = OutputCheck::new(&w, &input, 512).expect("output check");
        let mut b = CpuBench::<f32>::new(CpuOptions::default()).expect("cpu backend");
        b.prepare(&w, &input).expect("prepare");
        b.run().expect("first run");
        let points = b.output().len() / w.dim;
        group.throughput(Throughput::Elements(points as u64));
        group.bench_function(w.id, |bench| bench.iter(|| b.run().expect("run")));
        let v = check.judge_output(b.output()).expect("output length");
        let tol = b.tolerance(w.levels);
        assert!(
            v.passes(tol),
            "{}: the benchmarked output is wrong: {} (tolerance {tol:.1e})",
            w.id,
            v.describe()
        );
        b.release();
    }
    group.finish();
}

criterion_group!(benches, workloads);
criterion_main!(benches);
