//! `subdiv bench`: the flags ([`BenchArgs`]) as the library's
//! [`BenchOptions`], run by [`subdiv::bench::run_with`].

use clap::{Args, ValueEnum};
use std::path::PathBuf;
use subdiv::bench::{self, BenchOptions};
use subdiv::Result;

/// The library's defaults, which the flags' defaults are.
fn defaults() -> BenchOptions {
    BenchOptions::default()
}

/// Which backends to time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendChoice {
    /// The fast CPU backend in f32.
    Cpu,
    /// The fast CPU backend in f64.
    CpuF64,
    /// The GPU backend (f32).
    Gpu,
    /// CPU (f32) and GPU.
    All,
}

/// Arguments of `subdiv bench`.
#[derive(Debug, Clone, Args)]
pub struct BenchArgs {
    /// Workloads to run (W1 … W7, comma-separated or repeated); all when absent.
    #[arg(long, value_delimiter = ',')]
    pub workload: Vec<String>,
    /// Backends to time. The GPU's kernels are timed by its timestamp
    /// queries where the adapter has them (`kernel_timer` in the JSON);
    /// SUBDIV_GPU_TIMESTAMPS=off times them by the host's clock.
    #[arg(long, value_enum, default_value_t = defaults().backend.into())]
    pub backend: BackendChoice,
    /// The smoke-test variants (a quarter of the input points).
    #[arg(long)]
    pub quick: bool,
    /// Also write the results as a JSON list to FILE.
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Timed runs per workload and backend (the median is reported).
    #[arg(long, default_value_t = defaults().runs)]
    pub runs: usize,
    /// Random output points checked against the f64 reference per run (at
    /// least 64), on top of every edge-band, seam and phase point.
    #[arg(long, default_value_t = defaults().samples)]
    pub samples: usize,
    /// CPU worker threads (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// The pass flags, as for `refine` (with `--gpu-tiles` the rows'
    /// backend name gains `-tiles`).
    #[command(flatten)]
    pub passes: super::refine::PassFlags,
}

impl From<BackendChoice> for bench::BackendChoice {
    fn from(b: BackendChoice) -> Self {
        match b {
            BackendChoice::Cpu => bench::BackendChoice::Cpu,
            BackendChoice::CpuF64 => bench::BackendChoice::CpuF64,
            BackendChoice::Gpu => bench::BackendChoice::Gpu,
            BackendChoice::All => bench::BackendChoice::All,
        }
    }
}

impl From<bench::BackendChoice> for BackendChoice {
    fn from(b: bench::BackendChoice) -> Self {
        match b {
            bench::BackendChoice::Cpu => BackendChoice::Cpu,
            bench::BackendChoice::CpuF64 => BackendChoice::CpuF64,
            bench::BackendChoice::Gpu => BackendChoice::Gpu,
            bench::BackendChoice::All => BackendChoice::All,
        }
    }
}

impl From<BenchArgs> for BenchOptions {
    fn from(a: BenchArgs) -> BenchOptions {
        BenchOptions {
            workload: a.workload,
            backend: a.backend.into(),
            quick: a.quick,
            json: a.json,
            runs: a.runs,
            samples: a.samples,
            threads: a.threads,
            no_fuse: a.passes.no_fuse,
            no_separable: a.passes.no_separable,
            gpu_tiles: a.passes.gpu_tiles,
            progress: super::progress::bars(),
        }
    }
}

/// Runs `subdiv bench`: checks every option before any work, then times
/// the CPU backends and, with `--backend gpu|all`, the GPU.
pub fn run(a: BenchArgs) -> Result<()> {
    let o = BenchOptions::from(a);
    o.validate()?;
    bench::run_with(&o, bench::gpu_backends(&o))
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        a: BenchArgs,
    }

    fn parse(args: &[&str]) -> BenchOptions {
        Cmd::try_parse_from(std::iter::once("bench").chain(args.iter().copied()))
            .unwrap()
            .a
            .into()
    }

    /// The flags' defaults are the library's (one place, no drift).
    #[test]
    fn defaults_are_the_librarys() {
        let got = parse(&[]);
        let want = BenchOptions {
            progress: got.progress.clone(),
            ..BenchOptions::default()
        };
        assert_eq!(got, want);
    }

    /// Every flag lands in its field, as the library reads the same text.
    #[test]
    fn flags_are_the_options_fields() {
        let got = parse(&[
            "--workload",
            "W1,W6",
            "--workload",
            "W2",
            "--backend",
            "cpu-f64",
            "--quick",
            "--json",
            "b.json",
            "--runs",
            "3",
            "--samples",
            "100",
            "--threads",
            "2",
            "--no-fuse",
            "--no-separable",
            "--gpu-tiles",
        ]);
        let json = r#"{"workload": ["W1", "W6", "W2"], "backend": "cpu-f64", "quick": true,
            "json": "b.json", "runs": 3, "samples": "100", "threads": 2, "no_fuse": true,
            "no_separable": true, "gpu_tiles": true}"#;
        let want = BenchOptions {
            progress: got.progress.clone(),
            ..serde_json::from_str(json).unwrap()
        };
        assert_eq!(got, want);
        let text: BenchOptions = serde_json::from_str(r#"{"workload": "W1,W6"}"#).unwrap();
        assert_eq!(text.workload, ["W1", "W6"]);
    }
}
