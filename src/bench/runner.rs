//! The benchmark runner: baselines, timed runs, and the output check.

use super::check::{OutputCheck, Verdict};
use super::samples::SampleCounts;
use super::workloads::{BenchBackend, RunTiming, Workload};
use crate::data::Data;
use crate::error::{Error, Result};
pub use crate::stats::median;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// How the runner measures.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunnerOptions {
    /// Timed runs per workload and backend (after one warm-up run).
    pub runs: usize,
    /// Random interior points checked against the reference per run, on
    /// top of the edge, seam and phase points
    /// (at least [`super::MIN_RANDOM_SAMPLES`]).
    pub samples: usize,
}

impl Default for RunnerOptions {
    fn default() -> Self {
        RunnerOptions {
            runs: 5,
            samples: 512,
        }
    }
}

/// One workload on one backend. Rates are of the output: `points_per_s` =
/// output points / `median_s`, `bytes_per_s` = output bytes / `median_s`, and
/// the ratios divide `bytes_per_s` by the same run's memset and memcpy
/// bandwidth (bytes written per second for a buffer of the output's size).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BenchResult {
    /// `W1` … `W7`.
    pub workload: String,
    /// Backend name.
    pub backend: String,
    /// The `--quick` variant.
    pub quick: bool,
    /// The workload in words.
    pub description: String,
    /// Timed runs.
    pub runs: usize,
    /// Output points.
    pub output_points: u64,
    /// Output bytes (points × D × value size).
    pub output_bytes: u64,
    /// Median wall time of the whole job: setup, upload, kernels and
    /// download (see [`RunTiming::total_s`]).
    pub median_s: f64,
    /// Median setup time (part of `median_s`), where the backend times it
    /// apart; `None` where setup is interleaved with the work (GPU tiles).
    pub setup_s: Option<f64>,
    /// Median time of the kernels alone, by the clock `kernel_timer` names.
    pub kernel_s: f64,
    /// Median time of the kernels alone by the host's clock (the same runs
    /// as `kernel_s`; equal to it where `kernel_timer` is `"host"`).
    pub kernel_host_s: f64,
    /// Median upload time, where the backend has one.
    pub upload_s: Option<f64>,
    /// Median download time, where the backend has one.
    pub download_s: Option<f64>,
    /// Output points per second.
    pub points_per_s: f64,
    /// Output bytes per second.
    pub bytes_per_s: f64,
    /// Memset bandwidth of the output's size, this run (bytes/s).
    pub memset_bytes_per_s: f64,
    /// Memcpy bandwidth of the output's size, this run (bytes copied/s).
    pub memcpy_bytes_per_s: f64,
    /// `bytes_per_s / memset_bytes_per_s`.
    pub ratio_memset: f64,
    /// `bytes_per_s / memcpy_bytes_per_s`.
    pub ratio_memcpy: f64,
    /// The device's own write bandwidth for the output's size (the GPU's
    /// fill kernel, this run; bytes/s), timed by the same clock as
    /// `kernel_s` (`kernel_timer`); `None` for host backends.
    pub device_fill_bytes_per_s: Option<f64>,
    /// Size of the buffer that fill wrote: the output's size, or the largest
    /// one storage binding of the device holds when that is smaller.
    pub device_fill_bytes: Option<u64>,
    /// The bytes the plan must move at the least: the input read once and
    /// the output written once, in the backend's value size. Intermediate
    /// levels, halos and re-reads of the input by wide stencils come on top.
    pub plan_bytes: u64,
    /// `plan_bytes / kernel_s`: the least traffic the kernels achieved per
    /// second.
    pub plan_bytes_per_s: f64,
    /// `plan_bytes_per_s` over the device's own fill bandwidth
    /// (`device_fill_bytes_per_s`), or over this run's memset where the
    /// backend has no device apart from the host's memory.
    pub ratio_plan_fill: f64,
    /// How `kernel_s` (and the device fill) was measured: `"timestamp"`
    /// (GPU timestamp queries from the beginning of the first pass to the
    /// end of the last, in every timed run, and around every fill) or
    /// `"host"` (the host's clock around the submission and the wait).
    pub kernel_timer: String,
    /// Output bandwidth of the kernels alone (output bytes / `kernel_s`)
    /// over `device_fill_bytes_per_s`: how close the kernels come to what
    /// the device can write at all.
    pub ratio_device_fill: Option<f64>,
    /// Whether the sampled output of every run (warm-up included) matched
    /// the f64 reference within tolerance.
    pub checked: bool,
    /// Runs whose output was checked (the warm-up and every timed run).
    pub runs_checked: usize,
    /// The first run whose output failed the check (0 = the warm-up).
    pub failed_run: Option<usize>,
    /// Largest sampled error relative to the largest sampled reference
    /// magnitude, over the runs checked (the failing run's, if one failed;
    /// `None` when a backend error stopped the runs or values were not finite).
    pub max_rel_err: Option<f64>,
    /// The tolerance it was held to.
    pub tolerance: f64,
    /// Output points checked per run (all kinds).
    pub samples: usize,
    /// Output points checked per run, by kind.
    pub sample_counts: SampleCounts,
    /// Why the backend could not run the workload, if it could not.
    pub error: Option<String>,
}

/// A buffer of `bytes` bytes whose pages are already mapped.
fn touched(bytes: usize) -> Vec<u8> {
    let mut b = vec![0u8; bytes];
    b.par_chunks_mut(1 << 20).for_each(|c| c.fill(1));
    b
}

/// Median of `runs` timings of `f`, in seconds.
fn time(runs: usize, mut f: impl FnMut()) -> f64 {
    let mut t: Vec<f64> = (0..runs.max(1))
        .map(|_| {
            let s = Instant::now();
            f();
            s.elapsed().as_secs_f64()
        })
        .collect();
    median(&mut t)
}

/// Memset bandwidth (bytes/s) for a warm buffer of `bytes`: the better of a
/// one-thread `fill` and a fill split over the thread pool.
pub fn memset_bandwidth(bytes: usize, runs: usize) -> f64 {
    let mut b = touched(bytes.max(1));
    let mut k = 0u8;
    let one = time(runs, || {
        k = k.wrapping_add(1);
        b.fill(k);
        std::hint::black_box(&b);
    });
    let all = time(runs, || {
        k = k.wrapping_add(1);
        b.par_chunks_mut(1 << 20).for_each(|c| c.fill(k));
        std::hint::black_box(&b);
    });
    bytes as f64 / one.min(all)
}

/// Memcpy bandwidth (bytes copied/s) between two warm buffers of `bytes`:
/// the better of one thread and the thread pool.
pub fn memcpy_bandwidth(bytes: usize, runs: usize) -> f64 {
    let src = touched(bytes.max(1));
    let mut dst = touched(bytes.max(1));
    let one = time(runs, || {
        dst.copy_from_slice(&src);
        std::hint::black_box(&dst);
    });
    let all = time(runs, || {
        dst.par_chunks_mut(1 << 20)
            .zip(src.par_chunks(1 << 20))
            .for_each(|(d, s)| d.copy_from_slice(s));
        std::hint::black_box(&dst);
    });
    bytes as f64 / one.min(all)
}

/// What the timed runs of one backend gave: their timings and the worst
/// verdict among them (the first failing run, if any).
struct Measured {
    timings: Vec<RunTiming>,
    worst: Verdict,
    failed_run: Option<usize>,
    runs_checked: usize,
}

/// Prepares `b`, runs it once to warm up, then `opts.runs` times, each
/// after poisoning its buffers (outside the timed region); checks that the
/// poison reached the output, and the length and sampled values of the
/// output of every run, the warm-up included (run 0).
fn measure(
    b: &mut dyn BenchBackend,
    w: &Workload,
    input: &Data,
    opts: &RunnerOptions,
    check: &OutputCheck,
    tol: f64,
) -> Result<Measured> {
    b.prepare(w, input)?;
    let idx = check.indices();
    let mut m = Measured {
        timings: Vec::with_capacity(opts.runs),
        worst: Verdict {
            max_rel_err: 0.0,
            worst: None,
            non_finite: 0,
        },
        failed_run: None,
        runs_checked: 0,
    };
    for run in 0..=opts.runs.max(1) {
        if run > 0 {
            b.poison()?;
            let p = b.sample(idx)?;
            if let Some(k) = p.iter().position(|x| !x.is_nan()) {
                return Err(Error::Shape(format!(
                    "run {run}: the output still holds {} at value {} after poisoning; \
                     the backend's poison does not reach its output",
                    p[k], idx[k]
                )));
            }
        }
        // Run 0 is the warm-up: grows buffers, maps pages, compiles pipelines.
        let t = b.run()?;
        if run > 0 {
            m.timings.push(t);
        }
        if b.output_values() != check.values() {
            return Err(Error::Shape(format!(
                "run {run}: the output has {} values, the workload makes {}",
                b.output_values(),
                check.values()
            )));
        }
        let v = check.judge(&b.sample(idx)?);
        m.runs_checked += 1;
        if m.failed_run.is_none() && !v.passes(tol) {
            m.failed_run = Some(run);
            m.worst = v;
        } else if m.failed_run.is_none() && v.max_rel_err >= m.worst.max_rel_err {
            m.worst = v;
        }
    }
    Ok(m)
}

/// Runs workload `w` on every backend: baselines of the output's size first,
/// then a warm-up run and `opts.runs` timed runs per backend, each poisoned
/// before and checked after (see [`OutputCheck`]). Fewer than
/// [`super::MIN_RANDOM_SAMPLES`] random samples is an error.
pub fn run_workload(
    w: &Workload,
    backends: &mut [Box<dyn BenchBackend>],
    opts: &RunnerOptions,
) -> Result<Vec<BenchResult>> {
    let input = w.input()?;
    let check = OutputCheck::new(w, &input, opts.samples)?;
    let (rows, cols) = check.shape();
    let d = w.dim;
    let out_points = (rows * cols) as u64;
    let mut results = Vec::new();
    for b in backends.iter_mut() {
        let bytes = out_points * d as u64 * b.value_bytes() as u64;
        let memset = memset_bandwidth(bytes as usize, opts.runs);
        let memcpy = memcpy_bandwidth(bytes as usize, opts.runs);
        let tol = b.tolerance(w.levels);
        let fill = b.device_fill(bytes, opts.runs);
        let plan_bytes =
            (input.values().len() as u64 + out_points * d as u64) * b.value_bytes() as u64;
        let mut r = BenchResult {
            workload: w.id.to_string(),
            backend: b.name(),
            quick: w.quick,
            description: w.describe(),
            runs: opts.runs.max(1),
            output_points: out_points,
            output_bytes: bytes,
            median_s: 0.0,
            kernel_s: 0.0,
            kernel_host_s: 0.0,
            upload_s: None,
            download_s: None,
            points_per_s: 0.0,
            bytes_per_s: 0.0,
            memset_bytes_per_s: memset,
            memcpy_bytes_per_s: memcpy,
            ratio_memset: 0.0,
            ratio_memcpy: 0.0,
            setup_s: None,
            // Host-timed until the runs say which clock the kernels had.
            device_fill_bytes_per_s: fill.map(|f| f.bytes_per_s),
            device_fill_bytes: fill.map(|f| f.bytes),
            ratio_device_fill: None,
            plan_bytes,
            plan_bytes_per_s: 0.0,
            ratio_plan_fill: 0.0,
            kernel_timer: String::new(),
            checked: false,
            runs_checked: 0,
            failed_run: None,
            max_rel_err: None,
            tolerance: tol,
            samples: check.counts().total(),
            sample_counts: check.counts(),
            error: None,
        };
        match measure(b.as_mut(), w, &input, opts, &check, tol) {
            Ok(m) => {
                let t = &m.timings;
                let med = |f: &dyn Fn(&RunTiming) -> f64| {
                    median(&mut t.iter().map(f).collect::<Vec<_>>())
                };
                r.median_s = med(&|x| x.total_s);
                r.kernel_host_s = med(&|x| x.kernel_s);
                r.kernel_s = r.kernel_host_s;
                r.kernel_timer = "host".into();
                // The device's clock only where every timed run and the fill
                // have it: one median, and one ratio, never mixes clocks.
                let device: Option<Vec<f64>> = t.iter().map(|x| x.device_kernel_s).collect();
                let device_fill = fill.map(|f| f.timestamp_bytes_per_s);
                if let (Some(mut d), None | Some(Some(_))) = (device, device_fill) {
                    r.kernel_s = median(&mut d);
                    r.kernel_timer = "timestamp".into();
                    r.device_fill_bytes_per_s = device_fill.flatten();
                }
                r.setup_s = t[0].setup_s.map(|_| med(&|x| x.setup_s.unwrap_or(0.0)));
                r.upload_s = t[0].upload_s.map(|_| med(&|x| x.upload_s.unwrap_or(0.0)));
                r.download_s = t[0]
                    .download_s
                    .map(|_| med(&|x| x.download_s.unwrap_or(0.0)));
                r.points_per_s = out_points as f64 / r.median_s;
                r.bytes_per_s = bytes as f64 / r.median_s;
                r.ratio_memset = r.bytes_per_s / memset;
                r.ratio_memcpy = r.bytes_per_s / memcpy;
                r.ratio_device_fill = r
                    .device_fill_bytes_per_s
                    .map(|f| bytes as f64 / r.kernel_s / f);
                r.plan_bytes_per_s = plan_bytes as f64 / r.kernel_s;
                r.ratio_plan_fill =
                    r.plan_bytes_per_s / r.device_fill_bytes_per_s.unwrap_or(memset);
                r.runs_checked = m.runs_checked;
                r.failed_run = m.failed_run;
                r.checked = m.failed_run.is_none();
                if m.worst.non_finite == 0 && m.worst.max_rel_err.is_finite() {
                    r.max_rel_err = Some(m.worst.max_rel_err);
                }
                if let Some(k) = m.failed_run {
                    r.error = Some(format!(
                        "run {k} failed the check: {} (tolerance {tol:.1e})",
                        m.worst.describe()
                    ));
                }
            }
            Err(e) => r.error = Some(e.to_string()),
        }
        b.release();
        results.push(r);
    }
    Ok(results)
}
