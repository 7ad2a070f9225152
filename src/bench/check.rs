//! The bench's output check: a workload's expected output length and its
//! f64 reference values at the sampled points ([`super::samples`]), and the
//! verdict on one output.
//!
//! It takes an output as values (or as a lookup of values) and nothing from
//! the backend, so a test can corrupt one value of a correct output at an
//! edge band or a seam and see the check reject it.

use super::pointwise::{curve_points, grid_points};
use super::samples::{AxisGeom, SampleCounts, SampleKind, SampleSet};
use super::workloads::Workload;
use crate::data::Data;
use crate::error::{Error, Result};
use crate::plan::{plan_curve, plan_grid};

/// The fewest random interior points a check may ask for. Below this the
/// random part is too thin to stand for the interior (`--samples 2` used to
/// pass); the structural samples always come on top.
pub const MIN_RANDOM_SAMPLES: usize = 64;

/// What a workload's output must be: its length and its reference values
/// at the sampled points.
#[derive(Debug, Clone)]
pub struct OutputCheck {
    set: SampleSet,
    dim: usize,
    flat: Vec<usize>,
    want: Vec<f64>,
    scale: f64,
}

/// The verdict on one output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    /// Largest sampled error relative to the largest sampled reference
    /// magnitude; infinite when a sampled value is NaN or infinite.
    pub max_rel_err: f64,
    /// The point (row, column; row 0 for curves) and kind of the largest error.
    pub worst: Option<((usize, usize), SampleKind)>,
    /// Sampled values that are NaN or infinite.
    pub non_finite: usize,
}

impl Verdict {
    /// Whether the output passes at tolerance `tol`.
    pub fn passes(&self, tol: f64) -> bool {
        self.non_finite == 0 && self.max_rel_err <= tol
    }

    /// A sentence saying where it failed.
    pub fn describe(&self) -> String {
        let at = self.worst.map_or(String::new(), |((i, j), k)| {
            format!(" at row {i}, column {j} ({} sample)", k.name())
        });
        if self.non_finite > 0 {
            format!("{} sampled values are NaN or infinite{at}", self.non_finite)
        } else {
            format!("sampled error {:.2e}{at}", self.max_rel_err)
        }
    }
}

impl OutputCheck {
    /// The check of workload `w` on `input` with `random` interior points on
    /// top of the structural ones; fewer than [`MIN_RANDOM_SAMPLES`] is an error.
    pub fn new(w: &Workload, input: &Data, random: usize) -> Result<Self> {
        if random < MIN_RANDOM_SAMPLES {
            return Err(Error::param(
                "samples",
                random,
                format!(
                    "check at least {MIN_RANDOM_SAMPLES} random points (edge, seam and \
                     phase points are added on top)"
                ),
            ));
        }
        let (set, want) = match input {
            Data::Curve(c) => {
                let p = plan_curve(c.len(), c.dim, &w.scheme, w.levels, w.boundary)?;
                let lv: Vec<(usize, usize)> = p.masks.iter().map(|m| (m.arity, m.len())).collect();
                let axis = AxisGeom::new(p.output_len(c.len()), &lv);
                let set = SampleSet::curve(axis, c.dim, random);
                let idx: Vec<usize> = set.points.iter().map(|&(_, j)| j).collect();
                let want = curve_points(&p, &c.data, &idx);
                (set, want)
            }
            Data::Grid(g) => {
                let p = plan_grid(g.rows, g.cols, g.dim, &w.scheme, w.levels, w.boundary)?;
                let (nr, nc) = p.output_shape(g.rows, g.cols);
                let lv = |a: usize| -> Vec<(usize, usize)> {
                    p.masks
                        .iter()
                        .map(|m| (m.arity, if a == 0 { m.rows } else { m.cols }))
                        .collect()
                };
                let set = SampleSet::grid(
                    AxisGeom::new(nr, &lv(0)),
                    AxisGeom::new(nc, &lv(1)),
                    g.dim,
                    random,
                );
                let want = grid_points(&p, &g.data, g.cols, &set.points);
                (set, want)
            }
        };
        let d = w.dim;
        let cols = set.cols;
        let flat = set
            .points
            .iter()
            .flat_map(|&(a, b)| (0..d).map(move |c| (a * cols + b) * d + c))
            .collect();
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
        Ok(OutputCheck {
            set,
            dim: d,
            flat,
            want,
            scale,
        })
    }

    /// Values (points × components) the output must have.
    pub fn values(&self) -> usize {
        self.set.rows * self.set.cols * self.dim
    }

    /// Output `(rows, cols)` (rows = 1 for a curve).
    pub fn shape(&self) -> (usize, usize) {
        (self.set.rows, self.set.cols)
    }

    /// Flat value indices the check reads, in the order [`OutputCheck::judge`] expects.
    pub fn indices(&self) -> &[usize] {
        &self.flat
    }

    /// The sampled points and their kinds.
    pub fn samples(&self) -> &SampleSet {
        &self.set
    }

    /// How many points of each kind are checked.
    pub fn counts(&self) -> SampleCounts {
        self.set.counts()
    }

    /// The verdict on `got`, the output's values at [`OutputCheck::indices`].
    pub fn judge(&self, got: &[f64]) -> Verdict {
        let mut v = Verdict {
            max_rel_err: 0.0,
            worst: None,
            non_finite: 0,
        };
        let d = self.dim.max(1);
        for (k, (x, y)) in got.iter().zip(&self.want).enumerate() {
            let e = if x.is_finite() {
                (x - y).abs() / self.scale
            } else {
                v.non_finite += 1;
                f64::INFINITY
            };
            if e > v.max_rel_err || (e.is_infinite() && v.worst.is_none()) {
                v.max_rel_err = e;
                v.worst = Some((self.set.points[k / d], self.set.kinds[k / d]));
            }
        }
        if got.len() != self.want.len() {
            v.max_rel_err = f64::INFINITY;
        }
        v
    }

    /// The verdict on a whole output; a wrong length is an error.
    pub fn judge_output<T: Copy + Into<f64>>(&self, out: &[T]) -> Result<Verdict> {
        if out.len() != self.values() {
            return Err(Error::Shape(format!(
                "the output has {} values, the workload makes {}",
                out.len(),
                self.values()
            )));
        }
        let got: Vec<f64> = self.flat.iter().map(|&i| out[i].into()).collect();
        Ok(self.judge(&got))
    }
}
