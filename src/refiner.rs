//! The refinement contract, below every backend: a backend is a
//! [`Refiner`] that runs a planned job into the one [`Sink`] and says what it
//! did ([`Report`]); [`refine_on`] plans a job for one refiner, runs it and
//! finishes the output ([`Refined`]). The door that picks the backend and
//! falls back is [`crate::backend`].

use crate::data::Data;
use crate::error::{Error, Result};
use crate::job::{Job, Precision};
use crate::plan::{Axis, Plan, Target};
use crate::sink::{Produced, Sink};
use std::fmt;

/// The backend that actually ran a job.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BackendUsed {
    /// The fast CPU backend (f64).
    Cpu,
    /// The f64 CPU reference.
    Reference,
    /// The GPU.
    Gpu {
        /// The adapter's name.
        adapter: String,
    },
}

impl fmt::Display for BackendUsed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BackendUsed::Cpu => f.write_str("cpu (fast f64)"),
            BackendUsed::Reference => f.write_str("cpu (f64 reference)"),
            BackendUsed::Gpu { adapter } => write!(f, "gpu ({adapter})"),
        }
    }
}

/// A backend: runs a planned job into the one [`Sink`].
pub trait Refiner {
    /// The target its plans are built for (it fixes the fused groups).
    fn target(&self) -> Target;
    /// Who ran, for reports.
    fn used(&self) -> BackendUsed;
    /// The precision it computes `job` in.
    fn precision(&self, job: &Job) -> Precision;
    /// Runs `plan` (built from `job` for [`Refiner::target`]) and hands the
    /// levels it produces — or, when [`Sink::streams`], the bands of the
    /// last level in order — to `sink`.
    fn run(&self, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<Report>;
}

/// What a run did, beyond its output.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Report {
    /// Passes run (levels after fusion).
    pub passes: usize,
    /// Tiles or bands run (1: the job ran whole).
    pub tiles: usize,
}

/// A job's result: its output, who ran it and a small report.
#[derive(Debug, Clone, PartialEq)]
pub struct Refined {
    /// The levels, or the file written.
    pub output: Produced,
    /// The backend that ran (after any fallback).
    pub used: BackendUsed,
    /// Passes and tiles.
    pub report: Report,
    /// Where the last level's points sit along each axis (`[points]` for a
    /// curve, `[rows, cols]` for a grid), in input indices: input point `j`
    /// at `j`. The boundary decides it (trimmed or extended ends; see
    /// [`Axis`]), so a plot or a coordinate array lines up with the input.
    pub axes: Vec<Axis>,
    /// The precision the values were computed in: f32 on the GPU, f64 on
    /// the reference, [`crate::Options::precision`] on the fast CPU backend
    /// (f32 also for a stream to an f32 file).
    pub precision: Precision,
}

impl Refined {
    /// The levels kept in memory (`[last]` or `1..=K`); empty for a stream
    /// (to a file or to bands).
    pub fn levels(&self) -> &[Data] {
        match &self.output {
            Produced::Levels(v) => v,
            Produced::File { .. } | Produced::Bands { .. } => &[],
        }
    }

    /// The levels kept in memory, owned.
    pub fn into_levels(self) -> Vec<Data> {
        match self.output {
            Produced::Levels(v) => v,
            Produced::File { .. } | Produced::Bands { .. } => Vec::new(),
        }
    }

    /// The last level in memory, or an error for a stream or an
    /// every-level job of 0 levels.
    pub fn into_last(self) -> Result<Data> {
        self.into_levels()
            .pop()
            .ok_or_else(|| Error::Usage("the job kept no level in memory".into()))
    }
}

/// Runs `job` on `refiner` alone (no fallback): plans it for the
/// refiner's target, runs it into a fresh [`Sink`] and finishes the output.
pub fn refine_on(job: &Job, refiner: &dyn Refiner) -> Result<Refined> {
    let plan = Plan::new(job, refiner.target())?;
    let mut sink = Sink::new(job, &plan)?;
    let report = refiner.run(job, &plan, &mut sink)?;
    Ok(Refined {
        output: sink.finish()?,
        used: refiner.used(),
        report,
        axes: plan.axes(),
        precision: refiner.precision(job),
    })
}
