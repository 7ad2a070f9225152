//! The fast CPU backend as a [`BenchBackend`].

use super::workloads::{sample_of, BenchBackend, RunTiming, Workload};
use crate::cpu::{Cpu, CpuOptions, CurveProgram, Float, GridProgram, Scratch};
use crate::data::Data;
use crate::error::{Error, Result};
use crate::plan::{Passes, Target};
use std::time::Instant;

enum Prepared<T> {
    None,
    Curve(CurveProgram<T>, Vec<T>),
    Grid(GridProgram<T>, Vec<T>),
}

/// The CPU backend in precision `T` (`cpu` for f32, `cpu-f64` for f64).
///
/// Every run repeats the setup a job pays (planning, the programs' tap
/// tables, converting the f64 input to `T`), timed as `setup_s`, then runs
/// the programs (`kernel_s`); the total is their sum. There is no upload or
/// download, so those times are absent. The output and scratch vectors are
/// kept from run to run, so their pages are already mapped (a fresh job
/// also pays the page faults of its output).
pub struct CpuBench<T> {
    cpu: Cpu,
    job: Option<(Workload, Data)>,
    prepared: Prepared<T>,
    out: Vec<T>,
    scratch: Scratch<T>,
}

impl<T: Float> CpuBench<T> {
    /// A CPU bench backend with `opts`.
    pub fn new(opts: CpuOptions) -> Result<Self> {
        Ok(CpuBench {
            cpu: Cpu::new(opts)?,
            job: None,
            prepared: Prepared::None,
            out: Vec::new(),
            scratch: Scratch::default(),
        })
    }

    /// The last run's output (interleaved values).
    pub fn output(&self) -> &[T] {
        &self.out
    }
}

impl<T: Float> CpuBench<T> {
    /// Plans `w` and prepares its programs and converted input.
    fn setup(&mut self, w: &Workload, input: &Data) -> Result<()> {
        let conv = |v: &[f64]| v.iter().map(|&x| T::from_f64(x)).collect::<Vec<T>>();
        // Planned through the same Plan every backend runs.
        let plan = w.plan(input, &self.cpu.job_options(), Target::Cpu)?;
        let d = input.dim();
        self.prepared = match &plan.passes {
            Passes::Curve(p) => {
                Prepared::Curve(CurveProgram::from_passes(d, p)?, conv(input.values()))
            }
            Passes::Grid(p) => {
                Prepared::Grid(GridProgram::from_passes(d, p)?, conv(input.values()))
            }
        };
        Ok(())
    }

    /// Runs the prepared programs into the output; returns the seconds taken.
    fn run_prepared(&mut self) -> Result<f64> {
        let (out, scratch) = (&mut self.out, &mut self.scratch);
        let start = Instant::now();
        match &self.prepared {
            Prepared::None => return Err(Error::Shape("no workload prepared".into())),
            Prepared::Curve(p, x) => self.cpu.install(|| p.run(x, out, scratch))?,
            Prepared::Grid(p, x) => self.cpu.install(|| p.run(x, out, scratch))?,
        }
        Ok(start.elapsed().as_secs_f64())
    }
}

impl<T: Float> BenchBackend for CpuBench<T> {
    fn name(&self) -> String {
        if T::NAME == "f32" {
            "cpu".into()
        } else {
            format!("cpu-{}", T::NAME)
        }
    }

    fn value_bytes(&self) -> usize {
        std::mem::size_of::<T>()
    }

    fn tolerance(&self, levels: usize) -> f64 {
        if std::mem::size_of::<T>() == 4 {
            4e-6 * levels.max(1) as f64
        } else {
            1e-12
        }
    }

    fn prepare(&mut self, w: &Workload, input: &Data) -> Result<()> {
        self.setup(w, input)?;
        self.job = Some((w.clone(), input.clone()));
        Ok(())
    }

    fn run(&mut self) -> Result<RunTiming> {
        let start = Instant::now();
        let (w, input) = self
            .job
            .take()
            .ok_or_else(|| Error::Shape("no workload prepared".into()))?;
        let setup = self.setup(&w, &input);
        self.job = Some((w, input));
        setup?;
        let setup_s = start.elapsed().as_secs_f64();
        let kernel_s = self.run_prepared()?;
        Ok(RunTiming {
            total_s: setup_s + kernel_s,
            setup_s: Some(setup_s),
            upload_s: None,
            kernel_s,
            device_kernel_s: None,
            download_s: None,
        })
    }

    fn poison(&mut self) -> Result<()> {
        self.out.fill(T::from_f64(f64::NAN));
        self.scratch.poison(T::from_f64(f64::NAN));
        Ok(())
    }

    fn output_values(&self) -> usize {
        self.out.len()
    }

    fn sample(&self, idx: &[usize]) -> Result<Vec<f64>> {
        sample_of(&self.out, idx)
    }

    fn release(&mut self) {
        self.job = None;
        self.prepared = Prepared::None;
        self.out = Vec::new();
        self.scratch = Scratch::default();
    }
}
