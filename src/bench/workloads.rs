//! The workloads W1–W7 as data ([`Workload`], [`workload`]), the backend
//! trait the runner times ([`BenchBackend`]) and what a run measures
//! ([`RunTiming`], [`DeviceFill`]).

use crate::boundary::Boundary;
use crate::custom::parse_custom;
use crate::data::{Curve, Data, Grid};
use crate::error::{Error, Result};
use crate::float::Float;
use crate::scheme::Scheme;
use std::path::Path;

/// The W6 mask file's text (`assets/w6_mask.json`), built in so benchmarks
/// run from any directory.
pub const W6_MASK_JSON: &str = include_str!("../../assets/w6_mask.json");

/// The W6 scheme: the non-separable 7×7 arity-2 mask of `assets/w6_mask.json`.
pub fn w6_scheme() -> Result<Scheme> {
    parse_custom(W6_MASK_JSON, Path::new("assets/w6_mask.json"), false)
}

/// The input of a workload.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A curve of `n` points.
    Curve {
        /// Points.
        n: usize,
    },
    /// A `rows × cols` grid.
    Grid {
        /// Rows.
        rows: usize,
        /// Columns.
        cols: usize,
    },
}

/// One benchmark workload (a row of docs/benchmarks.md's table).
#[derive(Debug, Clone, PartialEq)]
pub struct Workload {
    /// `W1` … `W7`.
    pub id: &'static str,
    /// What it stands for.
    pub what: &'static str,
    /// Whether this is the `--quick` variant.
    pub quick: bool,
    /// The scheme.
    pub scheme: Scheme,
    /// Input shape.
    pub shape: Shape,
    /// Components per point.
    pub dim: usize,
    /// Levels.
    pub levels: usize,
    /// Boundary.
    pub boundary: Boundary,
}

/// The workload ids, in docs/benchmarks.md order.
pub const IDS: [&str; 7] = ["W1", "W2", "W3", "W4", "W5", "W6", "W7"];

/// The binary scheme of W1, W2 and W4 (the four-point scheme, w = 1/16).
fn four_point() -> Result<Scheme> {
    Scheme::binary(1, 0, 1.0 / 16.0)
}

fn curve(n: usize) -> Shape {
    Shape::Curve { n }
}

fn square(n: usize) -> Shape {
    Shape::Grid { rows: n, cols: n }
}

/// A row of docs/benchmarks.md's table: what it stands for, its scheme, its input (a
/// curve or a square grid) of so many points per axis (full, quick),
/// components per point, levels and boundary.
type Row = (
    &'static str,
    fn() -> Result<Scheme>,
    fn(usize) -> Shape,
    (usize, usize),
    usize,
    usize,
    Boundary,
);

/// The workloads, in [`IDS`] order: the one place their parameters live.
#[rustfmt::skip]
const TABLE: [Row; 7] = [
    ("curve, 3D points", four_point, curve, (1024, 256), 3, 10, Boundary::Periodic),
    ("height field", four_point, square, (512, 256), 1, 3, Boundary::Periodic),
    ("curve, 2D points", || Scheme::ternary(6.0), curve, (1024, 256), 2, 6, Boundary::Periodic),
    ("large height field", four_point, square, (2048, 1024), 1, 3, Boundary::Periodic),
    ("surface net, 3D points", || Scheme::ternary(2.26), square, (256, 128), 3, 3, Boundary::Periodic),
    ("general 2D mask", w6_scheme, square, (512, 256), 1, 3, Boundary::Periodic),
    ("curve, higher order", || Scheme::binary(1, 3, 0.04), curve, (4096, 1024), 2, 8, Boundary::Trim),
];

/// Workload `id` (case-insensitive); `quick` gives the smoke-test variant
/// (a quarter of the input points, so about a quarter of the output).
pub fn workload(id: &str, quick: bool) -> Result<Workload> {
    let Some(k) = IDS.iter().position(|x| x.eq_ignore_ascii_case(id)) else {
        return Err(crate::error::Error::param(
            "workload",
            id,
            format!("use one of {}", IDS.join(", ")),
        ));
    };
    let (what, scheme, shape, (full, small), dim, levels, boundary) = TABLE[k];
    Ok(Workload {
        id: IDS[k],
        what,
        quick,
        scheme: scheme()?,
        shape: shape(if quick { small } else { full }),
        dim,
        levels,
        boundary,
    })
}

/// All seven workloads.
pub fn all_workloads(quick: bool) -> Result<Vec<Workload>> {
    IDS.iter().map(|id| workload(id, quick)).collect()
}

/// A small deterministic hash of an index, in `[−1, 1)`: noise that needs no RNG crate.
pub(super) fn noise(i: u64) -> f64 {
    let mut x = i.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 27;
    (x >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

impl Workload {
    /// The input data: a noisy closed curve, or a noisy smooth height field
    /// / surface, the same on every run.
    pub fn input(&self) -> Result<Data> {
        let d = self.dim;
        match self.shape {
            Shape::Curve { n } => {
                let mut v = Vec::with_capacity(n * d);
                for i in 0..n {
                    let t = i as f64 / n as f64 * std::f64::consts::TAU;
                    for c in 0..d {
                        let base =
                            ((c + 2) as f64 * t + c as f64).sin() * (1.0 + 0.3 * (3.0 * t).cos());
                        v.push(base + 0.05 * noise((i * d + c) as u64));
                    }
                }
                Ok(Data::Curve(Curve::new(d, v)?))
            }
            Shape::Grid { rows, cols } => {
                let mut v = Vec::with_capacity(rows * cols * d);
                for i in 0..rows {
                    let y = i as f64 / rows as f64 * std::f64::consts::TAU;
                    for j in 0..cols {
                        let x = j as f64 / cols as f64 * std::f64::consts::TAU;
                        for c in 0..d {
                            let base =
                                (x + c as f64).cos() * (2.0 * y).sin() + 0.5 * (3.0 * x - y).sin();
                            v.push(base + 0.05 * noise(((i * cols + j) * d + c) as u64));
                        }
                    }
                }
                Ok(Data::Grid(Grid::new(rows, cols, d, v)?))
            }
        }
    }

    /// A one-line description.
    pub fn describe(&self) -> String {
        let shape = match self.shape {
            Shape::Curve { n } => format!("{n} points"),
            Shape::Grid { rows, cols } => format!("{rows}×{cols}"),
        };
        format!(
            "{}{}: {} — {}, {shape}, D={}, {} levels, {}",
            self.id,
            if self.quick { " (quick)" } else { "" },
            self.what,
            self.scheme.describe(),
            self.dim,
            self.levels,
            self.boundary
        )
    }
}

/// Times of one run of a backend, in seconds.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunTiming {
    /// Wall time of the whole job from the f64 input in host memory to the
    /// output in host memory: setup + upload + kernels + download.
    pub total_s: f64,
    /// The part of `total_s` spent on setup (planning, f64 → working
    /// precision conversion, programs or schedule, device buffers and bind
    /// groups), where the backend can time it apart; `None` where it is
    /// interleaved with the work (the GPU's tiled runs) and only in `total_s`.
    pub setup_s: Option<f64>,
    /// Host → device copies, where the backend has them.
    pub upload_s: Option<f64>,
    /// The refinement passes, by the host's clock.
    pub kernel_s: f64,
    /// The refinement passes by the device's timestamp queries, where the
    /// backend has them (the GPU's untiled runs on an adapter with
    /// `TIMESTAMP_QUERY`); the runner then reports these as `kernel_s`.
    pub device_kernel_s: Option<f64>,
    /// Device → host copies, where the backend has them.
    pub download_s: Option<f64>,
}

/// A backend the benchmark runner can time (the CPU here; the GPU plugs in the same way).
pub trait BenchBackend {
    /// Its name in tables and JSON (`cpu`, `gpu`, …).
    fn name(&self) -> String;
    /// Bytes per output value (4 for f32).
    fn value_bytes(&self) -> usize;
    /// Relative tolerance (to the largest sampled magnitude) of the output
    /// check after `levels` levels.
    fn tolerance(&self, levels: usize) -> f64;
    /// Plans and prepares a workload (not timed); `input` is its data.
    fn prepare(&mut self, w: &Workload, input: &Data) -> Result<()>;
    /// Runs the prepared workload once.
    fn run(&mut self) -> Result<RunTiming>;
    /// Overwrites the output and every buffer a run writes (host and device)
    /// with NaN, so that a run that skips any of its work leaves NaN behind
    /// instead of the previous run's values. The runner calls it before
    /// every timed run, outside the timed region, and checks that the
    /// output reads NaN afterwards.
    fn poison(&mut self) -> Result<()>;
    /// Values (points × components) the last run's output has.
    fn output_values(&self) -> usize;
    /// Values of the last run's output at flat value indices, widened to f64.
    fn sample(&self, idx: &[usize]) -> Result<Vec<f64>>;
    /// Frees what `prepare` and `run` allocated.
    fn release(&mut self) {}
    /// The device's own write bandwidth for an output of `bytes`, median of
    /// `runs`, where the backend has a device apart from the host's memory
    /// (the GPU's fill kernel); `None` otherwise.
    fn device_fill(&mut self, _bytes: u64, _runs: usize) -> Option<DeviceFill> {
        None
    }
}

/// A measured device fill ([`BenchBackend::device_fill`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceFill {
    /// Bytes written per second, by the host's clock around each fill.
    pub bytes_per_s: f64,
    /// Bytes written per second by the device's timestamp queries, where
    /// it has them: the rate the runner divides by when it reports
    /// timestamp-timed kernels, so both come from the same clock.
    pub timestamp_bytes_per_s: Option<f64>,
    /// Size of the buffer filled: the output's size, or less where one
    /// storage binding of the device cannot hold the output (lavapipe:
    /// 128 MiB), in which case it is the largest buffer one kernel can write.
    pub bytes: u64,
}

/// The values at `idx` of a backend's last output, widened to f64 (what
/// [`BenchBackend::sample`] returns for every backend).
pub(crate) fn sample_of<T: Float>(out: &[T], idx: &[usize]) -> Result<Vec<f64>> {
    idx.iter()
        .map(|&i| {
            out.get(i).map(|x| x.to_f64()).ok_or_else(|| {
                Error::Shape(format!(
                    "sample index {i} is outside the output ({} values)",
                    out.len()
                ))
            })
        })
        .collect()
}

impl Workload {
    /// This workload on `input`, planned for `target` under `options`
    /// (last level in memory): the same [`crate::plan::Plan`] the door builds.
    pub fn plan(
        &self,
        input: &Data,
        options: &crate::job::Options,
        target: crate::plan::Target,
    ) -> Result<crate::plan::Plan> {
        let shape = match input {
            Data::Curve(c) => vec![c.len()],
            Data::Grid(g) => vec![g.rows, g.cols],
        };
        let what = crate::plan::What {
            scheme: &self.scheme,
            levels: self.levels,
            boundary: self.boundary,
            options,
            output: &crate::job::Output::Last,
        };
        crate::plan::Plan::for_shape(&shape, input.dim(), &what, target)
    }
}
