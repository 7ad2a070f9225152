//! The GPU as a backend: a [`Plan`] scheduled, run (whole, or tile by tile
//! past the device's limits or a budget), and handed to the [`Sink`].
//! With [`super::context`], this file is the whole public face of
//! [`GpuContext`].

use super::buffer::{widen, GpuBuffer};
use super::caps::DeviceCaps;
use super::context::GpuContext;
use super::exec::StagedRun;
use super::options::{Download, RunOptions};
use super::schedule::Schedule;
use super::tile::TiledRun;
use crate::data::Data;
use crate::error::{Error, Result};
use crate::job::{Job, Output};
use crate::plan::{Passes, Plan, Steps, Target};
use crate::progress::ProgressFn;
use crate::refiner::{refine_on, BackendUsed, Refined, Refiner, Report};
use crate::sink::Sink;

/// f64 → f32, refusing values f32 cannot hold (they would become infinite).
pub(crate) fn narrow(data: &Data) -> Result<Vec<f32>> {
    let (dim, cols) = match data {
        Data::Curve(c) => (c.dim, 0),
        Data::Grid(g) => (g.dim, g.cols),
    };
    let mut out = Vec::with_capacity(data.values().len());
    for (k, &v) in data.values().iter().enumerate() {
        let x = v as f32;
        if !x.is_finite() {
            let p = k / dim;
            let place = match p.checked_div(cols) {
                None => format!("point {p}"),
                Some(r) => format!("row {r}, column {}", p % cols),
            };
            return Err(Error::Shape(format!(
                "{place}, component {}: {v} is outside the f32 range the GPU computes in; use --backend cpu",
                k % dim
            )));
        }
        out.push(x);
    }
    Ok(out)
}

/// The GPU schedule of `plan`'s passes (the plan's fused groups and
/// separable factors; nothing is re-derived) against `caps`.
pub fn schedule(plan: &Plan, caps: &DeviceCaps) -> Result<Schedule> {
    match (&plan.steps, &plan.passes) {
        (Steps::Curve(lv), Passes::Curve(p)) => {
            Schedule::for_curve_passes(lv, p, plan.shape_in[0], caps)
        }
        (Steps::Grid(lv), Passes::Grid(p)) => {
            Schedule::for_grid_passes(lv, p, plan.shape_in[0], plan.shape_in[1], caps)
        }
        _ => Err(Error::Shape("a plan mixes curve and grid passes".into())),
    }
}

/// A job's last level kept on the device ([`GpuContext::refine_on_gpu`]).
pub(crate) struct KeptOnGpu {
    pub(crate) buffer: GpuBuffer,
    pub(crate) axes: Vec<crate::plan::Axis>,
    pub(crate) report: Report,
}

impl GpuContext {
    /// Runs `job` on this GPU through the one door ([`refine_on`]): planned
    /// for [`Target::Gpu`], tiled past the device's limits,
    /// [`crate::job::Options::max_tile_values`] or the memory budget, every
    /// level, band or tile checked finite; streams written atomically. The
    /// report says how many tiles ran. No fallback (see [`crate::refine`]).
    pub fn refine(&self, job: &Job) -> Result<Refined> {
        refine_on(job, self)
    }

    /// Runs `job`'s last level untiled and keeps it on the GPU (for a
    /// renderer to draw from): nothing is downloaded, so nothing is checked.
    /// Reached through the door's drawing variant
    /// ([`crate::backend::refine_for_drawing`]), which owns the fallback.
    pub(crate) fn refine_on_gpu(&self, job: &Job) -> Result<KeptOnGpu> {
        let plan = Plan::new(job, Target::Gpu)?;
        let o = RunOptions {
            download: Download::Nothing,
            ..RunOptions::of(&job.options)
        };
        let s = schedule(&plan, &o.caps(self.caps()))?;
        let run = self.run(&s, &narrow(&job.data)?, &o)?;
        Ok(KeptOnGpu {
            buffer: run.buffer,
            axes: plan.axes(),
            report: Report {
                passes: plan.passes.len(),
                tiles: 1,
            },
        })
    }

    /// Makes the buffers and bind groups of `schedule`, so that its upload,
    /// kernels and download can be run (and timed) apart ([`StagedRun`]);
    /// `poison` fills the outputs with NaN first.
    pub fn stage(&self, schedule: &Schedule, poison: bool) -> Result<StagedRun> {
        self.restage(schedule, poison, None)
    }

    /// Measures the device's write bandwidth (bytes per second) over
    /// `runs` fills of a `bytes`-byte buffer: the benchmarks' roofline, by
    /// the host's clock around each fill and its wait (the benchmarks also
    /// read the device's timestamps where it has them, `timing.rs`).
    pub fn fill_bandwidth(&self, bytes: u64, runs: usize) -> Result<f64> {
        Ok(self.fill_rate(bytes, runs)?.host)
    }

    /// The last level of `plan` on `input` into `out` (its memory reused
    /// when it already has the output's length); returns the tiles run and,
    /// when tiled, their kernels' time on the device (each tile reported to
    /// `progress`).
    pub(crate) fn last_into(
        &self,
        plan: &Plan,
        input: &[f32],
        o: &RunOptions,
        progress: &ProgressFn,
        out: &mut Vec<f32>,
    ) -> Result<TiledRun> {
        let caps = o.caps(self.caps());
        let whole = schedule(plan, &super::tile::unlimited(&caps))?;
        if super::tile::fits(&whole, &caps, o) {
            let last = RunOptions {
                download: Download::Last,
                ..o.clone()
            };
            let run = self.run(&whole, input, &last)?;
            *out = run.levels.into_iter().next_back().expect("last level").1;
            return Ok(TiledRun {
                tiles: 1,
                device_s: None,
            });
        }
        let n = plan.output_values() as usize;
        if out.len() != n {
            out.clear();
            out.resize(n, 0.0);
        }
        let (dim, cols) = (plan.dim, plan.shape_out.get(1).copied().unwrap_or(0));
        self.run_tiles(plan, input, o, false, progress, &mut |w, v| {
            place(out, w, v, dim, cols);
            Ok(())
        })
    }
}

/// Copies a tile's values (points `w[0]`, or rows `w[0]` × columns `w[1]`,
/// inclusive) into the whole output (`cols` columns when a grid).
fn place(out: &mut [f32], w: &[super::tile::Win], v: &[f32], dim: usize, cols: usize) {
    match w {
        [t] => out[t.0 as usize * dim..(t.1 as usize + 1) * dim].copy_from_slice(v),
        [tr, tc] => {
            let tw = (tc.1 - tc.0 + 1) as usize * dim;
            for (k, i) in (tr.0..=tr.1).enumerate() {
                let b = (i as usize * cols + tc.0 as usize) * dim;
                out[b..b + tw].copy_from_slice(&v[k * tw..(k + 1) * tw]);
            }
        }
        _ => unreachable!("tiles have one or two axes"),
    }
}

impl Refiner for GpuContext {
    fn target(&self) -> Target {
        Target::Gpu
    }

    fn used(&self) -> BackendUsed {
        BackendUsed::Gpu {
            adapter: self.adapter_info().name.clone(),
        }
    }
    fn precision(&self, _job: &Job) -> crate::job::Precision {
        crate::job::Precision::F32
    }

    /// Every level: one untiled run downloading each. The last level:
    /// whole when it fits, else tile by tile. A stream: tiles (grids: bands
    /// of whole rows) handed to the sink in order.
    fn run(&self, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<Report> {
        let o = RunOptions::of(&job.options);
        let input = narrow(&job.data)?;
        let passes = plan.passes.len();
        if sink.streams() {
            let progress = &job.options.progress;
            let tiles =
                (self.run_tiles(plan, &input, &o, true, progress, &mut |_, v| sink.band(v))?).tiles;
            return Ok(Report { passes, tiles });
        }
        if job.output == Output::Every {
            let all = RunOptions {
                download: Download::All,
                ..o
            };
            let s = schedule(plan, &all.caps(self.caps()))?;
            for (k, v) in self.run(&s, &input, &all)?.levels {
                sink.level(k, plan.level_data(k, widen(&v)))?;
            }
            return Ok(Report { passes, tiles: 1 });
        }
        let mut out = Vec::new();
        let tiles = (self.last_into(plan, &input, &o, &job.options.progress, &mut out)?).tiles;
        sink.last_values(&out)?;
        Ok(Report { passes, tiles })
    }
}
