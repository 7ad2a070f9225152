//! The data being refined: curves (point sequences) and grids.
//!
//! Both store f64 values with the D components of a point interleaved
//! (`x0 y0 z0 x1 y1 z1 …`); grids are row-major, the row being array axis 0
//! (SPEC §1: the first index goes with `z1`).

use crate::error::{Error, Result};

/// The largest number of components a point may have.
pub const MAX_DIM: usize = 4;

/// A sequence of points with `dim` components each.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    /// Components per point, 1..=4.
    pub dim: usize,
    /// `len() * dim` values, point-major.
    pub data: Vec<f64>,
}

/// A regular grid of points with `dim` components each.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// Number of rows (array axis 0).
    pub rows: usize,
    /// Number of columns (array axis 1).
    pub cols: usize,
    /// Components per point, 1..=4 (1 = a height field).
    pub dim: usize,
    /// `rows * cols * dim` values, row-major, components innermost.
    pub data: Vec<f64>,
}

fn check_dim(dim: usize) -> Result<()> {
    if dim == 0 || dim > MAX_DIM {
        return Err(Error::Shape(format!(
            "points must have 1 to {MAX_DIM} components, got {dim}"
        )));
    }
    Ok(())
}

/// Fails with [`Error::NonFinite`] on the first NaN or infinity.
fn check_finite(data: &[f64], dim: usize, what: impl Fn(usize) -> String) -> Result<()> {
    if let Some(k) = data.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            location: format!("{}, component {}", what(k / dim), k % dim),
            value: data[k].to_string(),
        });
    }
    Ok(())
}

impl Curve {
    /// A curve from interleaved values; checks shape and finiteness.
    pub fn new(dim: usize, data: Vec<f64>) -> Result<Self> {
        check_dim(dim)?;
        if data.is_empty() {
            return Err(Error::Empty("the curve has no points".into()));
        }
        if data.len() % dim != 0 {
            return Err(Error::Shape(format!(
                "{} values do not make whole points of {dim} components",
                data.len()
            )));
        }
        check_finite(&data, dim, |p| format!("point {p}"))?;
        Ok(Curve { dim, data })
    }

    /// A scalar sequence (D = 1).
    pub fn scalar(data: Vec<f64>) -> Result<Self> {
        Self::new(1, data)
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The components of point `i`.
    pub fn point(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }
}

impl Grid {
    /// A grid from row-major interleaved values; checks shape and finiteness.
    pub fn new(rows: usize, cols: usize, dim: usize, data: Vec<f64>) -> Result<Self> {
        check_dim(dim)?;
        if rows == 0 || cols == 0 {
            return Err(Error::Empty(format!("the grid is {rows}×{cols}")));
        }
        if data.len() != rows * cols * dim {
            return Err(Error::Shape(format!(
                "a {rows}×{cols} grid of {dim}-component points needs {} values, got {}",
                rows * cols * dim,
                data.len()
            )));
        }
        check_finite(&data, dim, |p| {
            format!("row {}, column {}", p / cols, p % cols)
        })?;
        Ok(Grid {
            rows,
            cols,
            dim,
            data,
        })
    }

    /// The components of the point at (`r`, `c`).
    pub fn point(&self, r: usize, c: usize) -> &[f64] {
        let k = (r * self.cols + c) * self.dim;
        &self.data[k..k + self.dim]
    }
}

/// A curve or a grid: what the facade and the I/O layer pass around.
#[derive(Debug, Clone, PartialEq)]
pub enum Data {
    /// A point sequence.
    Curve(Curve),
    /// A regular grid.
    Grid(Grid),
}

impl Data {
    /// Components per point.
    pub fn dim(&self) -> usize {
        match self {
            Data::Curve(c) => c.dim,
            Data::Grid(g) => g.dim,
        }
    }

    /// All values, interleaved.
    pub fn values(&self) -> &[f64] {
        match self {
            Data::Curve(c) => &c.data,
            Data::Grid(g) => &g.data,
        }
    }
}

impl From<Curve> for Data {
    fn from(c: Curve) -> Data {
        Data::Curve(c)
    }
}

impl From<Grid> for Data {
    fn from(g: Grid) -> Data {
        Data::Grid(g)
    }
}
