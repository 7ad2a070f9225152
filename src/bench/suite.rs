//! What `subdiv bench` runs ([`BenchOptions`], which the binary fills from
//! its flags) and the driver that runs it ([`run_with`]).

use super::check::MIN_RANDOM_SAMPLES;
use super::cpu_backend::CpuBench;
use super::runner::{run_workload, BenchResult, RunnerOptions};
use super::workloads::{all_workloads, workload, BenchBackend};
use crate::cpu::CpuOptions;
use crate::error::{Error, Result};
use crate::progress::ProgressFn;
use crate::serde_text;
use serde::Deserialize;
use std::path::PathBuf;

/// Which backends to time (deserialized from `cpu`, `cpu-f64`, `gpu`, `all`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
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

/// What `subdiv bench` runs: its flags (the field names are the flags'
/// with `_` for `-`).
///
/// Deserialized (e.g. from JSON) every field is optional, defaults to
/// [`BenchOptions::default`], and takes the text its flag takes (numbers
/// also as numbers, `workload` also as a list); an unknown field is an
/// error that names it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BenchOptions {
    /// Workloads to run (`W1` … `W7`; as text comma-separated); all when empty.
    #[serde(deserialize_with = "workloads")]
    pub workload: Vec<String>,
    /// Backends to time. The GPU's kernels are timed by its timestamp
    /// queries where the adapter has them (`kernel_timer` in the JSON);
    /// SUBDIV_GPU_TIMESTAMPS=off times them by the host's clock.
    pub backend: BackendChoice,
    /// The smoke-test variants (a quarter of the input points).
    pub quick: bool,
    /// Also write the results as a JSON list to this file.
    pub json: Option<PathBuf>,
    /// Timed runs per workload and backend (the median is reported).
    #[serde(deserialize_with = "serde_text::number")]
    pub runs: usize,
    /// Random output points checked against the f64 reference per run (at
    /// least [`MIN_RANDOM_SAMPLES`]), on top of every edge-band, seam and phase point.
    #[serde(deserialize_with = "serde_text::number")]
    pub samples: usize,
    /// CPU worker threads (`None`: one per core).
    #[serde(deserialize_with = "serde_text::number_opt")]
    pub threads: Option<usize>,
    /// Run every level as its own pass (no fused groups).
    pub no_fuse: bool,
    /// Use the general 2D kernel even for rank-1 and low-rank masks.
    pub no_separable: bool,
    /// GPU: run the interior of the general 2D kernel (`no_separable`, or
    /// masks of high rank) and of the column passes through workgroup tiles;
    /// the rows' backend name gains `-tiles`.
    pub gpu_tiles: bool,
    /// Where tiled GPU runs report their tiles ([`crate::progress`]; not
    /// deserialized).
    #[serde(skip)]
    pub progress: ProgressFn,
}

impl Default for BenchOptions {
    /// The defaults of `subdiv bench`'s flags (the binary's flags take
    /// theirs from here).
    fn default() -> Self {
        BenchOptions {
            workload: Vec::new(),
            backend: BackendChoice::All,
            quick: false,
            json: None,
            runs: 5,
            samples: 512,
            threads: None,
            no_fuse: false,
            no_separable: false,
            gpu_tiles: false,
            progress: ProgressFn::none(),
        }
    }
}

fn workloads<'de, D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Vec<String>, D::Error> {
    // A list, or comma-separated text (as `--workload W1,W6`).
    let parts: Vec<Vec<String>> = serde_text::with_each(d, |s| {
        Ok(s.split(',').map(str::to_string).collect::<Vec<_>>())
    })?;
    Ok(parts.into_iter().flatten().collect())
}

/// The most timed runs per workload and backend `--runs` accepts.
pub const MAX_RUNS: usize = 1000;

/// The most output points `--samples` checks per run (each is recomputed
/// with the f64 reference, so more would only take longer).
pub const MAX_SAMPLES: usize = 1 << 20;

/// The most CPU worker threads `--threads` accepts.
pub const MAX_THREADS: usize = 1024;

impl BenchOptions {
    /// Checks every argument before any work: `--runs` 1..=[`MAX_RUNS`],
    /// `--samples` [`MIN_RANDOM_SAMPLES`]..=[`MAX_SAMPLES`], `--threads` 1..=[`MAX_THREADS`],
    /// every `--workload` name, and that a `--json` file could be written.
    pub fn validate(&self) -> Result<()> {
        // A --json path that cannot be written fails before any workload runs.
        if let Some(path) = &self.json {
            crate::io::check_target(path, true)?;
        }
        if !(1..=MAX_RUNS).contains(&self.runs) {
            return Err(Error::param(
                "runs",
                self.runs,
                format!("give 1 to {MAX_RUNS} timed runs"),
            ));
        }
        if !(MIN_RANDOM_SAMPLES..=MAX_SAMPLES).contains(&self.samples) {
            return Err(Error::param(
                "samples",
                self.samples,
                format!("give {MIN_RANDOM_SAMPLES} to {MAX_SAMPLES} random output points to check (edges, seams and phases are checked on top)"),
            ));
        }
        if let Some(t) = self.threads {
            if !(1..=MAX_THREADS).contains(&t) {
                return Err(Error::param(
                    "threads",
                    t,
                    format!("give 1 to {MAX_THREADS} threads"),
                ));
            }
        }
        for id in &self.workload {
            workload(id.trim(), true)?;
        }
        Ok(())
    }

    /// The CPU options these options ask for.
    pub fn cpu_options(&self) -> CpuOptions {
        CpuOptions {
            fuse: !self.no_fuse,
            separable: !self.no_separable,
            threads: self.threads,
            ..CpuOptions::default()
        }
    }
}

/// Runs `subdiv bench` with the CPU backends only (see [`run_with`]).
pub fn run(args: &BenchOptions) -> Result<()> {
    run_with(args, Vec::new())
}

/// Runs `subdiv bench`; `gpu` holds the GPU backends the binary can offer
/// (empty when it has none), used for `--backend gpu|all`. Prints a table,
/// writes `--json`, and fails when any output check failed or any backend
/// could not run a workload.
pub fn run_with(args: &BenchOptions, gpu: Vec<Box<dyn BenchBackend>>) -> Result<()> {
    args.validate()?;
    let opts = args.cpu_options();
    let mut backends: Vec<Box<dyn BenchBackend>> = Vec::new();
    match args.backend {
        BackendChoice::Cpu | BackendChoice::All => {
            backends.push(Box::new(CpuBench::<f32>::new(opts)?))
        }
        BackendChoice::CpuF64 => backends.push(Box::new(CpuBench::<f64>::new(opts)?)),
        BackendChoice::Gpu => {}
    }
    if matches!(args.backend, BackendChoice::Gpu | BackendChoice::All) {
        if gpu.is_empty() {
            if args.backend == BackendChoice::Gpu {
                return Err(Error::param(
                    "backend",
                    "gpu",
                    "this build has no GPU bench backend; use --backend cpu",
                ));
            }
            eprintln!("note: no GPU bench backend in this build; timing the CPU only");
        }
        backends.extend(gpu);
    }
    let workloads = if args.workload.is_empty() {
        all_workloads(args.quick)?
    } else {
        args.workload
            .iter()
            .map(|id| workload(id.trim(), args.quick))
            .collect::<Result<Vec<_>>>()?
    };
    let ropts = RunnerOptions {
        runs: args.runs,
        // The runner rejects too few samples (`MIN_RANDOM_SAMPLES`).
        samples: args.samples,
    };
    println!("{}", header());
    let mut all = Vec::new();
    for w in &workloads {
        eprintln!("{}", w.describe());
        for r in run_workload(w, &mut backends, &ropts)? {
            println!("{}", row(&r));
            all.push(r);
        }
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&all).expect("results serialise");
        crate::io::write_atomic(path, |w| {
            w.write_all((text + "\n").as_bytes())
                .map_err(|e| Error::io("write", path, e))
        })?;
    }
    let bad: Vec<String> = all
        .iter()
        .filter(|r| !r.checked)
        .map(|r| {
            format!(
                "{} on {}: {}",
                r.workload,
                r.backend,
                r.error.clone().unwrap_or_else(|| format!(
                    "sampled error {:.2e} over tolerance {:.1e}",
                    r.max_rel_err.unwrap_or(f64::NAN),
                    r.tolerance
                ))
            )
        })
        .collect();
    if !bad.is_empty() {
        return Err(Error::Shape(format!(
            "benchmark failed: {}",
            bad.join("; ")
        )));
    }
    Ok(())
}

fn header() -> String {
    format!(
        "{:<4} {:<8} {:>13} {:>10} {:>9} {:>10} {:>9} {:>9} {:>9} {:>7} {:>7} {:>8} {:>9} {:>8} {:>6} {:>20}",
        "id",
        "backend",
        "out points",
        "median ms",
        "setup ms",
        "kernel ms",
        "up/dn ms",
        "Mpts/s",
        "GB/s",
        "memset",
        "memcpy",
        "dev fill",
        "plan fill",
        "err",
        "check",
        "samples e/s/p/i"
    )
}

fn ms(x: f64) -> String {
    format!("{:.2}", x * 1e3)
}

fn row(r: &BenchResult) -> String {
    if let Some(e) = &r.error {
        return format!("{:<4} {:<8} error: {e}", r.workload, r.backend);
    }
    let updown = match (r.upload_s, r.download_s) {
        (None, None) => "-".to_string(),
        (u, d) => format!("{}/{}", u.map_or("-".into(), ms), d.map_or("-".into(), ms)),
    };
    let c = r.sample_counts;
    format!(
        "{:<4} {:<8} {:>13} {:>10} {:>9} {:>10} {:>9} {:>9.1} {:>9.2} {:>6.0}% {:>6.0}% {:>8} {:>8.0}% {:>8.1e} {:>6} {:>20}",
        r.workload,
        r.backend,
        r.output_points,
        ms(r.median_s),
        r.setup_s.map_or("incl.".into(), ms),
        ms(r.kernel_s),
        updown,
        r.points_per_s / 1e6,
        r.bytes_per_s / 1e9,
        r.ratio_memset * 100.0,
        r.ratio_memcpy * 100.0,
        r.ratio_device_fill
            .map_or("-".into(), |x| format!("{:.0}%", x * 100.0)),
        r.ratio_plan_fill * 100.0,
        r.max_rel_err.unwrap_or(f64::NAN),
        if r.checked {
            format!("ok×{}", r.runs_checked)
        } else {
            "FAIL".into()
        },
        format!("{}/{}/{}/{}", c.edge, c.seam, c.phase, c.interior)
    )
}
