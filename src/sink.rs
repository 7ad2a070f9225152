//! The one place every backend's results pass through, for every output
//! kind: [`Sink`] checks each level, band or tile for non-finite values
//! ([`crate::Error::NonFiniteOutput`], naming the level and the scheme's
//! likely cause) before it is kept or written, and writes streamed outputs
//! to their `.npy` file (atomically: a failed job leaves nothing) or hands
//! them to the caller's [`crate::job::BandFn`].

use crate::data::{Curve, Data, Grid};
use crate::error::{Error, Result};
use crate::float::Float;
use crate::io::npy_stream::{npy_shape, NpyStream};
use crate::job::{BandFn, Job, Output, Precision};
use crate::plan::{Plan, Target};
use std::path::PathBuf;

/// What a job produced.
#[derive(Debug, Clone, PartialEq)]
pub enum Produced {
    /// Levels in memory: the last one ([`Output::Last`]) or `1..=K`
    /// ([`Output::Every`]).
    Levels(Vec<Data>),
    /// The `.npy` file a stream wrote, and its array shape.
    File {
        /// Where it is.
        path: PathBuf,
        /// Its shape (`(points, D)`, `(rows, cols)` or `(rows, cols, D)`: [`crate::io::npy_stream::npy_shape`]).
        shape: Vec<usize>,
    },
    /// The bands handed to the job's [`BandFn`] ([`Output::Bands`]), and
    /// the shape of the level they make up (as for a file).
    Bands {
        /// `(points[, D])` or `(rows, cols[, D])`.
        shape: Vec<usize>,
    },
}

enum File {
    F32(NpyStream<f32>),
    F64(NpyStream<f64>),
}

enum Kind {
    Levels(Vec<Data>),
    File {
        file: File,
        path: PathBuf,
        shape: Vec<usize>,
    },
    Bands {
        to: BandFn,
        shape: Vec<usize>,
    },
}

/// Receives a backend's results (see the module docs).
pub struct Sink {
    hint: String,
    last: usize,
    dim: usize,
    shape_out: Vec<usize>,
    done: u64,
    kind: Kind,
}

impl std::fmt::Debug for Sink {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Sink")
            .field("level", &self.last)
            .field("values_done", &self.done)
            .finish_non_exhaustive()
    }
}

/// Refuses the first NaN or infinity in `v` (interleaved, `dim` per
/// point; `offset` values precede it in the level) as
/// [`Error::NonFiniteOutput`] at `level` with `hint`.
pub(crate) fn check_finite<T: Float>(
    level: usize,
    offset: u64,
    v: &[T],
    dim: usize,
    hint: &str,
) -> Result<()> {
    // Branch-free over chunks (it vectorises), the position only on failure.
    const CHUNK: usize = 4096;
    let bad = v
        .chunks(CHUNK)
        .position(|c| !c.iter().fold(true, |ok, x| ok & x.to_f64().is_finite()));
    let Some(k) = bad else { return Ok(()) };
    let j = v[k * CHUNK..]
        .iter()
        .position(|x| !x.to_f64().is_finite())
        .unwrap_or(0);
    let i = offset + (k * CHUNK + j) as u64;
    let d = dim.max(1) as u64;
    Err(Error::NonFiniteOutput {
        level,
        point: (i / d) as usize,
        component: (i % d) as usize,
        value: v[k * CHUNK + j].to_f64().to_string(),
        hint: hint.to_string(),
    })
}

/// The likely cause of a non-finite value on `target` for `job`.
pub(crate) fn hint(job: &Job, target: Target) -> String {
    let h = job.scheme.overflow_hint();
    match target {
        Target::Gpu => {
            format!("{h}; the GPU computes in f32 (|value| ≤ 3.4e38): try --backend cpu")
        }
        _ => h,
    }
}

impl Sink {
    /// The sink of `job` as `plan` shapes it; a stream starts its file
    /// (a temporary beside the target, renamed into place by [`Sink::finish`]).
    pub(crate) fn new(job: &Job, plan: &Plan) -> Result<Sink> {
        let kind = match &job.output {
            Output::Stream { path, precision } => {
                let shape = npy_shape(&plan.shape_out, plan.dim);
                let file = match precision {
                    Precision::F32 => File::F32(NpyStream::create(path, &shape)?),
                    Precision::F64 => File::F64(NpyStream::create(path, &shape)?),
                };
                Kind::File {
                    file,
                    path: path.clone(),
                    shape,
                }
            }
            Output::Bands { to, .. } => Kind::Bands {
                to: to.clone(),
                shape: npy_shape(&plan.shape_out, plan.dim),
            },
            _ => Kind::Levels(Vec::new()),
        };
        Ok(Sink {
            hint: hint(job, plan.target),
            last: job.levels,
            dim: plan.dim,
            shape_out: plan.shape_out.clone(),
            done: 0,
            kind,
        })
    }

    /// Whether this sink takes bands of a stream ([`Sink::band`]) rather
    /// than whole levels ([`Sink::level`]).
    pub fn streams(&self) -> bool {
        !matches!(self.kind, Kind::Levels(_))
    }

    /// Keeps level `level` (checked first). On a stream, a whole level is
    /// written as one band.
    pub fn level(&mut self, level: usize, data: Data) -> Result<()> {
        check_finite(level, 0, data.values(), self.dim, &self.hint)?;
        match &mut self.kind {
            Kind::Levels(v) => {
                v.push(data);
                Ok(())
            }
            _ => self.band(data.values()),
        }
    }

    /// Keeps the last level from its values (interleaved, in the plan's
    /// output shape), widened to f64.
    pub fn last_values<T: Float>(&mut self, values: &[T]) -> Result<()> {
        if self.streams() {
            return self.band(values);
        }
        self.last_owned(values.iter().map(|x| x.to_f64()).collect())
    }

    /// [`Sink::last_values`] of f64 values the sink may keep as they are
    /// (no copy is made of a level kept in memory).
    pub fn last_owned(&mut self, values: Vec<f64>) -> Result<()> {
        if self.streams() {
            return self.band(&values);
        }
        check_finite(self.last, 0, &values, self.dim, &self.hint)?;
        let d = match self.shape_out.as_slice() {
            [rows, cols] => Data::Grid(Grid {
                rows: *rows,
                cols: *cols,
                dim: self.dim,
                data: values,
            }),
            _ => Data::Curve(Curve {
                dim: self.dim,
                data: values,
            }),
        };
        match &mut self.kind {
            Kind::Levels(v) => v.push(d),
            _ => unreachable!("streams take bands"),
        }
        Ok(())
    }

    /// Appends the next values of the last level (whole points, in order)
    /// to a stream, checked first.
    pub fn band<T: Float>(&mut self, values: &[T]) -> Result<()> {
        check_finite(self.last, self.done, values, self.dim, &self.hint)?;
        match &mut self.kind {
            Kind::File { file, .. } => match file {
                File::F32(f) => push(f, values)?,
                File::F64(f) => push(f, values)?,
            },
            Kind::Bands { to, .. } => {
                let v: Vec<f64> = values.iter().map(|x| x.to_f64()).collect();
                to.send(self.done, &v)?;
            }
            Kind::Levels(_) => {
                return Err(Error::Shape(
                    "a band was sent to a job that keeps its levels in memory".into(),
                ))
            }
        }
        self.done += values.len() as u64;
        Ok(())
    }

    /// Finishes the output: renames a stream's file into place.
    pub(crate) fn finish(self) -> Result<Produced> {
        match self.kind {
            Kind::Levels(v) => Ok(Produced::Levels(v)),
            Kind::File { file, path, shape } => {
                match file {
                    File::F32(f) => f.finish()?,
                    File::F64(f) => f.finish()?,
                };
                Ok(Produced::File { path, shape })
            }
            Kind::Bands { shape, .. } => Ok(Produced::Bands { shape }),
        }
    }
}

fn push<T: Float, U: crate::io::npy_stream::NpyFloat>(
    f: &mut NpyStream<U>,
    values: &[T],
) -> Result<()> {
    // One conversion per band (a copy when the types agree): bands are
    // small next to the work that made them.
    let v: Vec<U> = values.iter().map(|x| U::from_f64(x.to_f64())).collect();
    f.push(&v)
}
