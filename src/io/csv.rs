//! CSV text: one point (curve) or one grid row (`--grid`) per line.
//!
//! Reading (through the `csv` crate, streaming): cells are separated by
//! commas, may carry surrounding spaces and may be quoted; blank lines and
//! lines starting with `#` are skipped; a first line none of whose cells is a
//! number is a header of column names and is skipped too. Messages name the
//! line and column (from 1) and the byte offset of the line.
//!
//! Bounds, checked while reading: a line of at most [`MAX_LINE_BYTES`], a
//! file of at most [`MAX_CSV_BYTES`], and at most
//! [`super::MAX_INPUT_VALUES`] values, so `/dev/zero` or an endless pipe
//! ends in an error instead of filling memory.
//!
//! Writing: no header, numbers in the shortest form that reads back as the
//! same f64 (`ryu`: `0.1`, `1e300`, `5e-324`, `-0.0`).

use crate::data::{Curve, Data, Grid, MAX_DIM};
use crate::error::{excerpt_bytes, Error, Result};
use std::io::{Read, Write};
use std::path::Path;

/// The longest CSV line read, in bytes (16 MiB: a grid row of over half a
/// million values).
pub const MAX_LINE_BYTES: usize = 16 << 20;

/// The largest CSV input read, in bytes (16 GiB; the value count,
/// [`super::MAX_INPUT_VALUES`], usually ends a read first).
pub const MAX_CSV_BYTES: u64 = 16 << 30;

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

/// Which bound a read crossed.
#[derive(Debug)]
enum Over {
    Line { line: u64 },
    File,
}

impl std::fmt::Display for Over {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Over::Line { line } => write!(
                f,
                "line {line} is longer than the limit of {MAX_LINE_BYTES} bytes; is this a CSV file?"
            ),
            Over::File => write!(f, "the input is larger than the limit of {MAX_CSV_BYTES} bytes"),
        }
    }
}

impl std::error::Error for Over {}

/// Counts what passes through and fails once a line or the whole input
/// exceeds its bound; the csv crate itself would buffer a line of any length.
struct Bounded<R> {
    inner: R,
    total: u64,
    line_len: usize,
    lines: u64,
}

impl<R: Read> Read for Bounded<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // Small chunks, so no line between two newlines of one chunk can
        // exceed the bound unseen.
        let cap = buf.len().min(64 << 10);
        let n = self.inner.read(&mut buf[..cap])?;
        let got = &buf[..n];
        self.total += n as u64;
        if self.total > MAX_CSV_BYTES {
            return Err(std::io::Error::other(Over::File));
        }
        match got.iter().rposition(|&b| b == b'\n') {
            Some(k) => {
                // Only the bytes before the first newline extend the current line.
                let first = got.iter().position(|&b| b == b'\n').unwrap_or(k);
                if self.line_len + first > MAX_LINE_BYTES {
                    return Err(self.over());
                }
                self.lines += got.iter().filter(|&&b| b == b'\n').count() as u64;
                self.line_len = n - 1 - k;
            }
            None => self.line_len += n,
        }
        if self.line_len > MAX_LINE_BYTES {
            return Err(self.over());
        }
        Ok(n)
    }
}

impl<R> Bounded<R> {
    /// The error for the line being read (lines count from 1).
    fn over(&self) -> std::io::Error {
        std::io::Error::other(Over::Line {
            line: self.lines + 1,
        })
    }
}

fn cell_text(cell: &[u8]) -> Option<f64> {
    std::str::from_utf8(cell).ok()?.parse().ok()
}

/// Reads CSV from `r` into a [`Table`]; `origin` names the source in errors.
///
/// Errors: [`Error::Parse`] for a cell that is not a number (with line and
/// column, both counted from 1) or a bound crossed, [`Error::Ragged`] for a
/// line whose cell count differs from the first data line's,
/// [`Error::NonFinite`] for `nan`/`inf`, [`Error::Empty`] when no data line
/// remains, [`Error::Io`] when reading fails.
pub fn read_table(r: impl Read, origin: &Path) -> Result<Table> {
    let parse_err = |reason: String| Error::Parse {
        path: origin.to_path_buf(),
        reason,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(Bounded {
            inner: r,
            total: 0,
            line_len: 0,
            lines: 0,
        });
    let mut rec = csv::ByteRecord::new();
    let (mut cols, mut rows, mut first_line) = (0usize, 0usize, 0u64);
    let mut values = Vec::new();
    let mut seen_content = false;
    loop {
        match rdr.read_byte_record(&mut rec) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => {
                let text = e.to_string();
                return Err(match e.into_kind() {
                    csv::ErrorKind::Io(io) => {
                        match io.get_ref().and_then(|i| i.downcast_ref::<Over>()) {
                            Some(over) => parse_err(over.to_string()),
                            None => Error::io("read", origin, io),
                        }
                    }
                    _ => parse_err(text),
                });
            }
        }
        let (line_no, byte) = rec.position().map_or((0, 0), |p| (p.line(), p.byte()));
        // Blank lines (only spaces) and comments after leading spaces; the
        // crate itself skips empty lines and `#` in the first column.
        if (rec.len() == 1 && rec[0].is_empty()) || rec.get(0).is_some_and(|c| c.starts_with(b"#"))
        {
            continue;
        }
        if !seen_content {
            seen_content = true;
            // A header names columns: none of its cells reads as a number.
            if rec.iter().all(|c| cell_text(c).is_none()) {
                continue;
            }
        }
        let start = values.len();
        for (c, cell) in rec.iter().enumerate() {
            let at = format!("line {line_no}, column {} (byte {byte})", c + 1);
            let v = cell_text(cell).ok_or_else(|| {
                parse_err(if cell.is_empty() {
                    format!("{at}: empty cell")
                } else {
                    format!("{at}: \"{}\" is not a number", excerpt_bytes(cell))
                })
            })?;
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    location: format!("line {line_no}, column {} of {}", c + 1, origin.display()),
                    value: excerpt_bytes(cell),
                });
            }
            values.push(v);
        }
        if values.len() > super::MAX_INPUT_VALUES {
            return Err(parse_err(format!(
                "line {line_no}: the input holds more than {} values, the limit for an input",
                super::MAX_INPUT_VALUES
            )));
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

/// [`read_table`] of text in memory.
pub fn parse_table(text: &str, origin: &Path) -> Result<Table> {
    read_table(text.as_bytes(), origin)
}

/// Reads CSV from `r` as a curve or, with `grid`, a scalar grid (see [`parse`]).
pub fn read(r: impl Read, origin: &Path, grid: bool) -> Result<Data> {
    table_data(read_table(r, origin)?, origin, grid)
}

/// Parses CSV text as a curve (one point of 1..=4 components per line) or,
/// with `grid`, as a scalar grid (one grid row per line).
pub fn parse(text: &str, origin: &Path, grid: bool) -> Result<Data> {
    read(text.as_bytes(), origin, grid)
}

fn table_data(t: Table, origin: &Path, grid: bool) -> Result<Data> {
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
