//! CSV text: one point (curve) or one grid row (`--grid`) per line.
//!
//! Reading, streaming line by line: cells are separated by commas, may carry
//! surrounding spaces and may be quoted (`"1.5"`; split by `csv-core`, the
//! parser of the `csv` crate); blank lines and lines starting with `#` are
//! skipped; a first line whose every cell looks like a name (empty, or
//! starting with neither a digit, a sign, a point nor a dash, see
//! `looks_like_name`) is a header of column names and is skipped too, so a
//! number in a notation this reader refuses (`−1` with a Unicode minus,
//! `0x10`, `1_000`, `1d5`) is an error on the first line as on any other. Messages name the line and column (from
//! 1) and the byte offset of the line (from 0).
//!
//! Lines are cut here rather than by `csv::Reader`, whose record positions
//! do not count the comment and blank lines it skips (a record on line 4
//! after a blank and a comment line reads as line 2), so its messages would
//! name the wrong line. A quoted cell therefore cannot span lines.
//!
//! Bounds, checked while reading: a line of at most [`MAX_LINE_BYTES`], an
//! input of at most [`MAX_CSV_BYTES`], and at most
//! [`crate::limits::MAX_INPUT_VALUES`] values, so `/dev/zero` or an endless pipe
//! ends in an error instead of filling memory.
//!
//! Writing: no header, numbers in the shortest form that reads back as the
//! same f64 (`ryu`: `0.1`, `1e300`, `5e-324`, `-0.0`).

use crate::data::{Curve, Data, Grid, MAX_DIM};
use crate::error::{excerpt_bytes, Error, Result};
use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

/// The longest CSV line read, in bytes (16 MiB: a grid row of over half a
/// million values).
pub const MAX_LINE_BYTES: usize = 16 << 20;

/// The largest CSV input read, in bytes (16 GiB; the value count,
/// [`crate::limits::MAX_INPUT_VALUES`], usually ends a read first).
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

fn cell_value(cell: &[u8]) -> Option<f64> {
    std::str::from_utf8(cell).ok()?.parse().ok()
}

/// Whether a cell can be a column name of a header line: it is empty, or
/// its first character is none of a digit, `+`, `-`, `.`, a Unicode minus
/// or dash (U+2010..=U+2015, U+2212, U+FE63, U+FF0D) or `∞`. So `x`, `time
/// (s)` and `"f"` are names, while `−1`, `0x10`, `1_000`, `1d5` and `.5e`
/// are numbers written in a notation the reader refuses, to be reported.
fn looks_like_name(cell: &[u8]) -> bool {
    let Some(c) = String::from_utf8_lossy(cell).chars().next() else {
        return true;
    };
    !(c.is_ascii_digit()
        || matches!(
            c,
            '+' | '-' | '.' | '\u{2010}'..='\u{2015}' | '\u{2212}' | '\u{fe63}' | '\u{ff0d}' | '∞'
        ))
}

/// Splits one line (without its newline) into cells with `csv-core`
/// (quotes removed), each trimmed of surrounding ASCII white space;
/// `fields` and `ends` are buffers reused from line to line.
fn split<'a>(
    core: &mut csv_core::Reader,
    line: &[u8],
    fields: &'a mut Vec<u8>,
    ends: &mut Vec<usize>,
) -> Vec<&'a [u8]> {
    use csv_core::ReadRecordResult as R;
    // A cell is never longer than the line and there is at most one per
    // comma, plus one, so the buffers never fill; growing them is a fallback.
    fields.resize(line.len().max(1), 0);
    ends.resize(line.iter().filter(|&&b| b == b',').count() + 1, 0);
    core.reset();
    let (mut input, mut nout, mut nend) = (line, 0, 0);
    loop {
        // Once the line is used up, the call with empty input marks its end.
        let (res, nin, o, e) = core.read_record(input, &mut fields[nout..], &mut ends[nend..]);
        input = &input[nin..];
        nout += o;
        nend += e;
        match res {
            R::InputEmpty => {}
            R::OutputFull => fields.resize(2 * fields.len(), 0),
            R::OutputEndsFull => ends.resize(2 * ends.len(), 0),
            R::Record | R::End => break,
        }
    }
    let fields: &'a [u8] = &fields[..nout];
    let mut start = 0;
    ends[..nend]
        .iter()
        .map(|&end| {
            let cell = fields[start..end].trim_ascii();
            start = end;
            cell
        })
        .collect()
}

/// Reads CSV from `r` into a [`Table`]; `origin` names the source in errors.
///
/// Errors: [`Error::Parse`] for a cell that is not a number (with line and
/// column, both counted from 1) or a bound crossed, [`Error::Ragged`] for a
/// line whose cell count differs from the first data line's,
/// [`Error::NonFinite`] for `nan`/`inf`, [`Error::Empty`] when no data line
/// remains, [`Error::Io`] when reading fails.
pub fn read_table(r: impl Read, origin: &Path) -> Result<Table> {
    read_table_within(r, origin, None)
}

/// The values a CSV read under a memory budget holds at least before it
/// checks them against the budget ([`read_table_within`]): 2^20 (8 MiB as
/// f64), so that a small input over a small budget is refused by the job's
/// own floor, which names all it needs.
pub const MIN_BUDGET_READ_VALUES: usize = 1 << 20;

/// [`read_table`] under a memory budget: with `budget`, the input is refused
/// ([`Error::MemoryBudget`]) as soon as its values as f64 would take more
/// than `budget` bytes and more than [`MIN_BUDGET_READ_VALUES`] values,
/// checked line by line before they are stored, so an endless input holds
/// no more than that (nor, without a budget, the input limit).
pub fn read_table_within(r: impl Read, origin: &Path, budget: Option<u64>) -> Result<Table> {
    let max_values = budget.map_or(crate::limits::MAX_INPUT_VALUES, |b| {
        ((b / 8).max(MIN_BUDGET_READ_VALUES as u64)).min(crate::limits::MAX_INPUT_VALUES as u64)
            as usize
    });
    let parse_err = |reason: String| Error::Parse {
        path: origin.to_path_buf(),
        reason,
    };
    let mut r = BufReader::new(r);
    // Only newlines end a record: the line is cut before, and a bare CR
    // inside it stays part of a cell (and is reported), as before.
    let mut core = csv_core::ReaderBuilder::new()
        .terminator(csv_core::Terminator::Any(b'\n'))
        .build();
    let (mut buf, mut fields, mut ends) = (Vec::new(), Vec::new(), Vec::new());
    let (mut cols, mut rows, mut first_line) = (0usize, 0usize, 0u64);
    let (mut line_no, mut offset) = (0u64, 0u64);
    let mut values = Vec::new();
    let mut seen_content = false;
    loop {
        buf.clear();
        let n = (&mut r)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut buf)
            .map_err(|e| Error::io("read", origin, e))?;
        if n == 0 {
            break;
        }
        line_no += 1;
        let byte = offset;
        offset += n as u64;
        if offset > MAX_CSV_BYTES {
            return Err(parse_err(format!(
                "the input is larger than the limit of {MAX_CSV_BYTES} bytes"
            )));
        }
        let mut line = buf.strip_suffix(b"\n").unwrap_or(&buf);
        if line.len() > MAX_LINE_BYTES {
            return Err(parse_err(format!(
                "line {line_no} is longer than the limit of {MAX_LINE_BYTES} bytes; is this a CSV file?"
            )));
        }
        line = line.strip_suffix(b"\r").unwrap_or(line);
        if line_no == 1 {
            line = line.strip_prefix("\u{feff}".as_bytes()).unwrap_or(line);
        }
        let trimmed = line.trim_ascii();
        if trimmed.is_empty() || trimmed.starts_with(b"#") {
            continue;
        }
        let cells = split(&mut core, line, &mut fields, &mut ends);
        if !seen_content {
            seen_content = true;
            // A header names columns: none of its cells reads as a number,
            // or looks like one written in another notation (then the line
            // is data, and its first bad cell is reported below).
            if cells
                .iter()
                .all(|c| cell_value(c).is_none() && looks_like_name(c))
            {
                continue;
            }
        }
        let start = values.len();
        // Checked before the values are stored, and stored into memory
        // reserved without a panic, so an endless input ends in an error
        // at the limit (not after the vector doubled past it), and a
        // failed allocation in an `error:` line.
        if start + cells.len() > crate::limits::MAX_INPUT_VALUES {
            return Err(parse_err(format!(
                "line {line_no}: the input holds more than {} values, the limit for an input",
                crate::limits::MAX_INPUT_VALUES
            )));
        }
        if let (Some(budget), true) = (budget, start + cells.len() > max_values) {
            return Err(Error::MemoryBudget {
                budget,
                needed: (start + cells.len()) as u64 * 8,
                what: format!(
                    "the input's values as f64, {} by line {line_no}",
                    start + cells.len()
                ),
            });
        }
        if values.capacity() < start + cells.len() {
            let want = (values.capacity() * 2)
                .clamp(start + cells.len(), max_values.max(start + cells.len()))
                .max(1024.min(max_values));
            values.try_reserve_exact(want - start).map_err(|_| {
                parse_err(format!(
                    "line {line_no}: out of memory holding {want} values of the input"
                ))
            })?;
        }
        for (c, cell) in cells.iter().enumerate() {
            let v = cell_value(cell).ok_or_else(|| {
                let at = format!("line {line_no}, column {} (byte {byte})", c + 1);
                parse_err(if cell.is_empty() {
                    format!("{at}: empty cell")
                } else {
                    format!("{at}: \"{}\" is not a number", excerpt_bytes(cell))
                })
            })?;
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    location: format!(
                        "line {line_no}, column {} of {}",
                        c + 1,
                        crate::error::echo_path(origin)
                    ),
                    value: excerpt_bytes(cell),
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
            crate::error::echo_path(origin)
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
    read_within(r, origin, grid, None)
}

/// [`read`] under a memory budget for the input's values ([`read_table_within`]).
pub fn read_within(r: impl Read, origin: &Path, grid: bool, budget: Option<u64>) -> Result<Data> {
    table_data(read_table_within(r, origin, budget)?, origin, grid)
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
            crate::error::echo_path(origin),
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A first line is a header only when every cell looks like a name;
    /// numbers in refused notations fail there as on line 2, naming the cell.
    #[test]
    fn a_first_line_of_odd_numbers_is_an_error_not_a_header() {
        let p = Path::new("t.csv");
        for bad in [
            "\u{2212}1",
            "0x10",
            "1_000",
            "1d5",
            "+inf_",
            ".5e",
            "\u{2013}3",
        ] {
            for text in [format!("{bad}\n2\n3\n4\n"), format!("1\n{bad}\n3\n4\n")] {
                let e = parse_table(&text, p)
                    .map(|t| t.values)
                    .unwrap_err()
                    .to_string();
                assert!(
                    e.contains("column 1") && e.contains("is not a number"),
                    "{text:?}: {e}"
                );
            }
        }
        for header in ["x", "time (s)", "\"f\"", "", "_a", "\u{3b1}"] {
            let t = parse_table(&format!("{header}\n1\n2\n"), p).expect(header);
            assert_eq!(t.values, [1.0, 2.0], "{header:?} is a header");
        }
        // Mixed: a name beside a refused number is not a header either.
        let e = parse_table("x,0x10\n1,2\n", p).unwrap_err().to_string();
        assert!(e.contains("line 1, column 1"), "{e}");
    }
}
