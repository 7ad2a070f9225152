//! Benchmarks: the workloads W1–W7 of `docs/benchmarks.md` as data, a pluggable
//! backend trait, and a runner that times each workload against the same
//! run's memset and memcpy of the output's size and checks the output of
//! every run (poisoned before it) against the f64 reference at sampled
//! points ([`check`], [`samples`], [`pointwise`]).
//!
//! `subdiv bench` ([`suite`]) and the criterion benches (`benches/`) both use
//! these definitions, so their numbers describe the same work.

pub mod check;
mod cpu_backend;
mod gpu_backend;
pub mod pointwise;
mod runner;
pub mod samples;
pub mod suite;
mod workloads;

pub use check::{OutputCheck, Verdict, MIN_RANDOM_SAMPLES};
pub use cpu_backend::CpuBench;
pub use gpu_backend::{gpu_backends, GpuBench};
pub use runner::{
    median, memcpy_bandwidth, memset_bandwidth, run_workload, BenchResult, RunnerOptions,
};
pub use samples::{SampleCounts, SampleKind};
pub use suite::{run, run_with, BackendChoice, BenchOptions};
pub use workloads::{
    all_workloads, w6_scheme, workload, BenchBackend, DeviceFill, RunTiming, Shape, Workload, IDS,
    W6_MASK_JSON,
};
