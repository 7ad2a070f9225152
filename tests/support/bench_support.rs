//! Helpers shared by the bench tests (`cpu::bench`, `gpu::bench_gpu`): a backend
//! broken on purpose, to show the runner's check can fail.
#![allow(dead_code)]

use subdiv::bench::{BenchBackend, RunTiming, RunnerOptions, Workload};
use subdiv::Data;

/// A backend that breaks the CPU backend in one chosen way, to show the
/// runner's check rejects it.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Fault {
    /// Timed run `k` (1-based; 0 is the warm-up) does no work.
    SkipRun(usize),
    /// Poisoning does nothing (a backend that forgets its buffers).
    NoPoison,
    /// The output loses its last point.
    Short,
}

pub struct Faulty {
    inner: Box<dyn BenchBackend>,
    fault: Fault,
    runs: usize,
}

impl Faulty {
    pub fn new(inner: Box<dyn BenchBackend>, fault: Fault) -> Self {
        Faulty {
            inner,
            fault,
            runs: 0,
        }
    }
}

impl BenchBackend for Faulty {
    fn name(&self) -> String {
        format!("{:?}", self.fault)
    }
    fn value_bytes(&self) -> usize {
        self.inner.value_bytes()
    }
    fn tolerance(&self, levels: usize) -> f64 {
        self.inner.tolerance(levels)
    }
    fn prepare(&mut self, w: &Workload, input: &Data) -> subdiv::Result<()> {
        self.runs = 0;
        self.inner.prepare(w, input)
    }
    fn run(&mut self) -> subdiv::Result<RunTiming> {
        let k = self.runs;
        self.runs += 1;
        if self.fault == Fault::SkipRun(k) {
            return Ok(RunTiming {
                total_s: 1e-9,
                kernel_s: 1e-9,
                ..RunTiming::default()
            });
        }
        self.inner.run()
    }
    fn poison(&mut self) -> subdiv::Result<()> {
        if self.fault == Fault::NoPoison {
            return Ok(());
        }
        self.inner.poison()
    }
    fn output_values(&self) -> usize {
        self.inner.output_values() - usize::from(self.fault == Fault::Short)
    }
    fn sample(&self, idx: &[usize]) -> subdiv::Result<Vec<f64>> {
        self.inner.sample(idx)
    }
}

/// Runner options with `runs` timed runs and the minimum of random samples.
pub fn opts(runs: usize) -> RunnerOptions {
    RunnerOptions {
        runs,
        samples: subdiv::bench::MIN_RANDOM_SAMPLES,
    }
}
