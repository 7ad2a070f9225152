//! The benchmark runner: baselines, timed runs, and the output check.

use super::pointwise::{curve_points, grid_points};
use super::{noise, BenchBackend, Shape, Workload};
use crate::data::Data;
use crate::error::Result;
use crate::plan::{plan_curve, plan_grid};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// How the runner measures.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunnerOptions {
    /// Timed runs per workload and backend (after one warm-up run).
    pub runs: usize,
    /// Output points checked against the reference.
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
    /// Median wall time of the refinement.
    pub median_s: f64,
    /// Median time of the kernels alone.
    pub kernel_s: f64,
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
    /// fill kernel, this run; bytes/s); `None` for host backends.
    pub device_fill_bytes_per_s: Option<f64>,
    /// Output bandwidth of the kernels alone (output bytes / `kernel_s`)
    /// over `device_fill_bytes_per_s`: how close the kernels come to what
    /// the device can write at all.
    pub ratio_device_fill: Option<f64>,
    /// Whether the sampled output matched the f64 reference within tolerance.
    pub checked: bool,
    /// Largest sampled error relative to the largest sampled reference
    /// magnitude (`None` when the run failed or the output was not finite).
    pub max_rel_err: Option<f64>,
    /// The tolerance it was held to.
    pub tolerance: f64,
    /// Output points checked.
    pub samples: usize,
    /// Why the backend could not run the workload, if it could not.
    pub error: Option<String>,
}

/// The median (mean of the middle two for an even count).
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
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

/// The output points checked, as `(row, col)` (row 0 for curves), and the output shape.
struct Samples {
    pts: Vec<(usize, usize)>,
    rows: usize,
    cols: usize,
}

/// Output points sampled for the check: the first and last, then a
/// deterministic scatter.
fn sample_points(w: &Workload, input: &Data, count: usize) -> Result<Samples> {
    let (rows, cols) = match (w.shape, input) {
        (Shape::Curve { .. }, Data::Curve(c)) => {
            let p = plan_curve(c.len(), c.dim, &w.scheme, w.levels, w.boundary)?;
            (1, p.output_len(c.len()))
        }
        (_, Data::Grid(g)) => {
            let p = plan_grid(g.rows, g.cols, g.dim, &w.scheme, w.levels, w.boundary)?;
            p.output_shape(g.rows, g.cols)
        }
        _ => unreachable!("Workload::input matches the shape"),
    };
    let n = rows * cols;
    let mut pts: Vec<usize> = vec![0, n - 1];
    pts.extend(
        (0..count.saturating_sub(2) as u64)
            .map(|i| ((noise(i + 17) + 1.0) * 0.5 * n as f64) as usize % n),
    );
    pts.sort_unstable();
    pts.dedup();
    Ok(Samples {
        pts: pts.iter().map(|&p| (p / cols, p % cols)).collect(),
        rows,
        cols,
    })
}

/// Reference values at the sampled points.
fn reference_at(w: &Workload, input: &Data, pts: &[(usize, usize)]) -> Result<Vec<f64>> {
    Ok(match input {
        Data::Curve(c) => {
            let p = plan_curve(c.len(), c.dim, &w.scheme, w.levels, w.boundary)?;
            let idx: Vec<usize> = pts.iter().map(|&(_, j)| j).collect();
            curve_points(&p, &c.data, &idx)
        }
        Data::Grid(g) => {
            let p = plan_grid(g.rows, g.cols, g.dim, &w.scheme, w.levels, w.boundary)?;
            grid_points(&p, &g.data, g.cols, pts)
        }
    })
}

fn measure(
    b: &mut dyn BenchBackend,
    w: &Workload,
    input: &Data,
    opts: &RunnerOptions,
    flat: &[usize],
    want: &[f64],
) -> Result<(Vec<super::RunTiming>, f64)> {
    b.prepare(w, input)?;
    b.run()?; // warm-up: grows buffers, maps pages, compiles pipelines
    let mut t = Vec::with_capacity(opts.runs);
    for _ in 0..opts.runs.max(1) {
        t.push(b.run()?);
    }
    let got = b.sample(flat)?;
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let err = got.iter().zip(want).fold(0.0f64, |e, (x, y)| {
        if x.is_finite() {
            e.max((x - y).abs())
        } else {
            f64::INFINITY
        }
    }) / scale;
    Ok((t, err))
}

/// Runs workload `w` on every backend: baselines of the output's size first,
/// then a warm-up run and `opts.runs` timed runs per backend, then the check.
pub fn run_workload(
    w: &Workload,
    backends: &mut [Box<dyn BenchBackend>],
    opts: &RunnerOptions,
) -> Result<Vec<BenchResult>> {
    let input = w.input()?;
    let Samples { pts, rows, cols } = sample_points(w, &input, opts.samples)?;
    let want = reference_at(w, &input, &pts)?;
    let d = w.dim;
    let flat: Vec<usize> = pts
        .iter()
        .flat_map(|&(a, b)| (0..d).map(move |c| (a * cols + b) * d + c))
        .collect();
    let out_points = (rows * cols) as u64;
    let mut results = Vec::new();
    for b in backends.iter_mut() {
        let bytes = out_points * d as u64 * b.value_bytes() as u64;
        let memset = memset_bandwidth(bytes as usize, opts.runs);
        let memcpy = memcpy_bandwidth(bytes as usize, opts.runs);
        let tol = b.tolerance(w.levels);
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
            upload_s: None,
            download_s: None,
            points_per_s: 0.0,
            bytes_per_s: 0.0,
            memset_bytes_per_s: memset,
            memcpy_bytes_per_s: memcpy,
            ratio_memset: 0.0,
            ratio_memcpy: 0.0,
            device_fill_bytes_per_s: b.device_fill(bytes, opts.runs),
            ratio_device_fill: None,
            checked: false,
            max_rel_err: None,
            tolerance: tol,
            samples: pts.len(),
            error: None,
        };
        match measure(b.as_mut(), w, &input, opts, &flat, &want) {
            Ok((t, err)) => {
                let med = |f: &dyn Fn(&super::RunTiming) -> f64| {
                    median(&mut t.iter().map(f).collect::<Vec<_>>())
                };
                r.median_s = med(&|x| x.total_s);
                r.kernel_s = med(&|x| x.kernel_s);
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
                if err.is_finite() {
                    r.max_rel_err = Some(err);
                    r.checked = err <= tol;
                } else {
                    r.error =
                        Some("the output has NaN or infinite values at sampled points".into());
                }
            }
            Err(e) => r.error = Some(e.to_string()),
        }
        b.release();
        results.push(r);
    }
    Ok(results)
}
