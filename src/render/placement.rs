//! Where refined points sit: x/y coordinates of height fields and the
//! parameter of refined scalar sequences. A refinement reports its output's
//! axes in input indices ([`crate::Refined::axes`], see [`Axis`]); this
//! module places them on the input's own coordinates.

use crate::error::{Error, Result};
pub use crate::levels::Axis;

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

    /// Where a grid refined to output axes `axes` (rows, columns, in input
    /// indices: [`crate::Refined::axes`]) sits, if the input sat at `self`.
    pub fn refined(&self, axes: [Axis; 2]) -> Spacing {
        Spacing {
            x: axes[0].placed_on(self.x),
            y: axes[1].placed_on(self.y),
        }
    }
}
