//! Where refined points sit: x/y coordinates of height fields and the
//! parameter of refined scalar sequences, carried through a refinement plan.
//!
//! Fine index `i` of one step sits at coarse parameter `(i − τ)/r` of the
//! extended input (τ the mask's centre, SPEC §1), i.e. at
//! `(first + k − τ)/r − ghost_lo` in input indices for output `k`. So a
//! uniform axis `x = x0 + j·dx` stays uniform, with
//! `x0' = x0 + dx·((first − τ)/r − ghost_lo)` and `dx' = dx/r`.

use crate::boundary::AxisStep;
use crate::error::{Error, Result};
use crate::plan::{CurvePlan, GridPlan};

/// A uniform axis: point `j` sits at `origin + j·step`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Axis {
    /// Coordinate of point 0.
    pub origin: f64,
    /// Distance between neighbours.
    pub step: f64,
}

impl Axis {
    /// Point 0 at 0, unit spacing: coordinates are indices.
    pub const INDEX: Axis = Axis {
        origin: 0.0,
        step: 1.0,
    };

    /// Coordinate of point `j`.
    pub fn at(&self, j: usize) -> f64 {
        self.origin + j as f64 * self.step
    }

    /// The axis after one step with mask centre `centre` and arity `arity`.
    pub fn refined(&self, step: &AxisStep, centre: f64, arity: usize) -> Axis {
        let r = arity as f64;
        Axis {
            origin: self.origin
                + self.step * ((step.first as f64 - centre) / r - step.ghost_lo as f64),
            step: self.step / r,
        }
    }
}

/// x/y placement of a height field's grid: row `r` at `x.at(r)`, column `c`
/// at `y.at(c)` (rows go with x, as in paper 000's Table 5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spacing {
    /// Rows.
    pub x: Axis,
    /// Columns.
    pub y: Axis,
}

impl Default for Spacing {
    fn default() -> Self {
        Spacing {
            x: Axis::INDEX,
            y: Axis::INDEX,
        }
    }
}

impl Spacing {
    /// Origin 0 and spacings `dx`, `dy` (both finite and non-zero).
    pub fn uniform(dx: f64, dy: f64) -> Result<Spacing> {
        for (name, v) in [("dx", dx), ("dy", dy)] {
            if !v.is_finite() || v == 0.0 {
                return Err(Error::param(
                    "spacing",
                    v,
                    format!("{name} must be finite and non-zero"),
                ));
            }
        }
        Ok(Spacing {
            x: Axis {
                origin: 0.0,
                step: dx,
            },
            y: Axis {
                origin: 0.0,
                step: dy,
            },
        })
    }

    /// Rows spread evenly over `x = (first, last)`, columns over `y`.
    pub fn spanning(rows: usize, cols: usize, x: (f64, f64), y: (f64, f64)) -> Spacing {
        let d = |n: usize, (a, b): (f64, f64)| Axis {
            origin: a,
            step: if n > 1 { (b - a) / (n - 1) as f64 } else { 1.0 },
        };
        Spacing {
            x: d(rows, x),
            y: d(cols, y),
        }
    }

    /// Where the grid refined by `plan` sits, if the input sat at `self`.
    pub fn refined(&self, plan: &GridPlan) -> Spacing {
        let mut s = *self;
        for (mask, steps) in plan.masks.iter().zip(&plan.steps) {
            let [a0, a1] = mask.axis_masks();
            s.x = s.x.refined(&steps[0], a0.centre, a0.arity);
            s.y = s.y.refined(&steps[1], a1.centre, a1.arity);
        }
        s
    }
}

/// The parameter axis of a curve refined by `plan` whose input points sat at
/// `input` (e.g. [`Axis::INDEX`]): where each refined value of a scalar
/// sequence belongs on the x axis of a plot.
pub fn refined_curve_axis(input: Axis, plan: &CurvePlan) -> Axis {
    plan.masks
        .iter()
        .zip(&plan.steps)
        .fold(input, |a, (m, s)| a.refined(s, m.centre(), m.arity))
}
