//! CSV text: one point (curve) or one grid row (`--grid`) per line.
//!
//! Reading: cells are separated by commas and may carry surrounding spaces;
//! blank lines and lines starting with `#` are skipped; a first line none of
//! whose cells is a number is a header of column names and is skipped too.
//! Writing: no header, numbers in the shortest form that reads back as the
//! same f64 (`ryu`: `0.1`, `1e300`, `5e-324`, `-0.0`).

use crate::data::{Curve, Data, Grid, MAX_DIM};
use crate::error::{Error, Result};
use std::io::Write;
use std::path::Path;

/// A rectangular table of finite numbers read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Data lines (header, blank and comment lines excluded).
    pub rows: usize,
    /// Cells per line.
    pub cols: usize,
    /// `rows * cols` values, row by row.
    pub values: Vec<f64>,
}

fn cells(line: &str) -> impl Iterator<Item = &str> {
    line.split(',').map(str::trim)
}

/// Parses CSV text into a [`Table`]; `origin` names the source in errors.
///
/// Errors: [`Error::Parse`] for a cell that is not a number (with line and
/// column, both counted from 1), [`Error::Ragged`] for a line whose cell count
/// differs from the first data line's, [`Error::NonFinite`] for `nan`/`inf`,
/// [`Error::Empty`] when no data line remains.
pub fn parse_table(text: &str, origin: &Path) -> Result<Table> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut cols = 0usize;
    let mut rows = 0usize;
    let mut first_line = 0usize;
    let mut values = Vec::new();
    let mut seen_content = false;
    for (k, raw) in text.lines().enumerate() {
        let line_no = k + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !seen_content {
            seen_content = true;
            // A header names columns: none of its cells reads as a number.
            if cells(line).all(|c| c.parse::<f64>().is_err()) {
                continue;
            }
        }
        let start = values.len();
        for (c, cell) in cells(line).enumerate() {
            let v: f64 = cell.parse().map_err(|_| Error::Parse {
                path: origin.to_path_buf(),
                reason: if cell.is_empty() {
                    format!("line {line_no}, column {}: empty cell", c + 1)
                } else {
                    format!(
                        "line {line_no}, column {}: \"{cell}\" is not a number",
                        c + 1
                    )
                },
            })?;
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    location: format!("line {line_no}, column {} of {}", c + 1, origin.display()),
                    value: cell.to_string(),
                });
            }
            values.push(v);
        }
        let n = values.len() - start;
        if rows == 0 {
            cols = n;
            first_line = line_no;
        } else if n != cols {
            return Err(Error::Ragged {
                path: origin.to_path_buf(),
                reason: format!(
                    "line {line_no} has {n} value(s), but line {first_line} has {cols}; every line needs the same number"
                ),
            });
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(Error::Empty(format!(
            "{} has no data lines",
            origin.display()
        )));
    }
    Ok(Table { rows, cols, values })
}

/// Parses CSV text as a curve (one point of 1..=4 components per line) or,
/// with `grid`, as a scalar grid (one grid row per line).
pub fn parse(text: &str, origin: &Path, grid: bool) -> Result<Data> {
    let t = parse_table(text, origin)?;
    if grid {
        return Ok(Data::Grid(Grid::new(t.rows, t.cols, 1, t.values)?));
    }
    if t.cols > MAX_DIM {
        return Err(Error::Shape(format!(
            "{} has {} values per line, but a curve's points have 1 to {MAX_DIM} components; if it is a grid, pass --grid",
            origin.display(),
            t.cols
        )));
    }
    Ok(Data::Curve(Curve::new(t.cols, t.values)?))
}

/// Checks that `data` can be written as CSV: curves always, grids only scalar.
pub fn check_writable(data: &Data) -> Result<()> {
    match data {
        Data::Grid(g) if g.dim != 1 => Err(Error::Shape(format!(
            "a grid of {}-component points cannot be written as CSV (one grid row per line holds scalars); write .npy instead",
            g.dim
        ))),
        _ => Ok(()),
    }
}

fn write_line(w: &mut dyn Write, vals: &[f64], buf: &mut ryu::Buffer) -> std::io::Result<()> {
    for (k, v) in vals.iter().enumerate() {
        if k > 0 {
            w.write_all(b",")?;
        }
        w.write_all(buf.format(*v).as_bytes())?;
    }
    w.write_all(b"\n")
}

/// Writes `data` as CSV: a curve one point per line, a scalar grid one row per line.
pub fn write(w: &mut dyn Write, data: &Data) -> std::io::Result<()> {
    let mut buf = ryu::Buffer::new();
    let width = match data {
        Data::Curve(c) => c.dim,
        Data::Grid(g) => g.cols * g.dim,
    };
    for line in data.values().chunks(width) {
        write_line(w, line, &mut buf)?;
    }
    Ok(())
}
