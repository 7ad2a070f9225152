//! The fast CPU backend as a [`BenchBackend`].

use super::{BenchBackend, RunTiming, Workload};
use crate::cpu::{Cpu, CpuOptions, CurveProgram, Float, GridProgram, Scratch};
use crate::data::Data;
use crate::error::{Error, Result};
use crate::plan::{plan_curve, plan_grid};
use std::time::Instant;

enum Prepared<T> {
    None,
    Curve(CurveProgram<T>, Vec<T>),
    Grid(GridProgram<T>, Vec<T>),
}

/// The CPU backend in precision `T` (`cpu` for f32, `cpu-f64` for f64).
/// The input is converted to `T` when the workload is prepared; there is no
/// upload or download, so those times are absent.
pub struct CpuBench<T> {
    cpu: Cpu,
    prepared: Prepared<T>,
    out: Vec<T>,
    scratch: Scratch<T>,
}

impl<T: Float> CpuBench<T> {
    /// A CPU bench backend with `opts`.
    pub fn new(opts: CpuOptions) -> Result<Self> {
        Ok(CpuBench {
            cpu: Cpu::new(opts)?,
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
        let conv = |v: &[f64]| v.iter().map(|&x| T::from_f64(x)).collect::<Vec<T>>();
        let opts = self.cpu.options();
        self.prepared = match input {
            Data::Curve(c) => {
                let plan = plan_curve(c.len(), c.dim, &w.scheme, w.levels, w.boundary)?;
                Prepared::Curve(CurveProgram::new(&plan, opts)?, conv(&c.data))
            }
            Data::Grid(g) => {
                let plan = plan_grid(g.rows, g.cols, g.dim, &w.scheme, w.levels, w.boundary)?;
                Prepared::Grid(GridProgram::new(&plan, &w.scheme, opts)?, conv(&g.data))
            }
        };
        Ok(())
    }

    fn run(&mut self) -> Result<RunTiming> {
        let (out, scratch) = (&mut self.out, &mut self.scratch);
        let start = Instant::now();
        match &self.prepared {
            Prepared::None => return Err(Error::Shape("no workload prepared".into())),
            Prepared::Curve(p, x) => self.cpu.install(|| p.run(x, out, scratch))?,
            Prepared::Grid(p, x) => self.cpu.install(|| p.run(x, out, scratch))?,
        }
        let t = start.elapsed().as_secs_f64();
        Ok(RunTiming {
            total_s: t,
            upload_s: None,
            kernel_s: t,
            download_s: None,
        })
    }

    fn sample(&self, idx: &[usize]) -> Result<Vec<f64>> {
        idx.iter()
            .map(|&i| {
                self.out.get(i).map(|x| x.to_f64()).ok_or_else(|| {
                    Error::Shape(format!(
                        "sample index {i} is outside the output ({} values)",
                        self.out.len()
                    ))
                })
            })
            .collect()
    }

    fn release(&mut self) {
        self.prepared = Prepared::None;
        self.out = Vec::new();
        self.scratch = Scratch::default();
    }
}
