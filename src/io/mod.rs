//! Reading and writing curves and grids: CSV and NumPy `.npy`, chosen by the
//! file's extension, and atomic output.
//!
//! | format | curve | grid |
//! |---|---|---|
//! | `.csv` | one point per line, its D = 1..=4 components comma-separated | scalar only: one grid row per line |
//! | `.npy` | shape `(points, D)`; `(points,)` reads as D = 1 | `(rows, cols)` or `(rows, cols, D)` |
//!
//! CSV input may start with one line of column names (skipped when none of its
//! cells is a number); blank lines and `#` comment lines are skipped. CSV output
//! has no header and writes each f64 in its shortest round-trip form, so
//! writing and reading back gives the same bits. `.npy` input may be float64
//! or float32; output is float64.
//!
//! Every writer goes through [`Staged`]/[`write_atomic`]: the data are written
//! to a temporary file beside the target and renamed into place, so an error
//! never leaves a partial or stray file behind.

mod atomic;
pub mod cleanup;
pub mod csv;
#[doc(hidden)]
pub mod fault;
pub mod npy;
pub mod npy_stream;

pub use atomic::{check_target, write_atomic, Staged};
pub use cleanup::{remove_temporaries_now, remove_temporaries_on_signals};

use crate::data::Data;
use crate::error::{Error, Result};
use std::path::Path;

/// A file format, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated text (`.csv`).
    Csv,
    /// NumPy array (`.npy`).
    Npy,
}

impl Format {
    /// The format of `path` from its extension (case-insensitive), or
    /// [`Error::Shape`] naming the extensions that are understood.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("csv") => Ok(Format::Csv),
            Some("npy") => Ok(Format::Npy),
            _ => Err(Error::Shape(format!(
                "cannot tell the format of {}: use a .csv or .npy file name",
                crate::error::echo_path(path)
            ))),
        }
    }

    /// The file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Npy => "npy",
        }
    }

    /// Checks that `data` can be stored in this format (CSV holds scalar grids only).
    pub fn check_writable(self, data: &Data) -> Result<()> {
        match self {
            Format::Csv => csv::check_writable(data),
            Format::Npy => Ok(()),
        }
    }
}

pub use crate::limits::MAX_INPUT_VALUES;

/// The largest other text input read whole ([`read_text`]), in bytes
/// (256 MiB): `analyze --input` in its free text format.
pub const MAX_TEXT_BYTES: u64 = 256 << 20;

/// Reads a curve, or with `grid` a grid, from a `.csv` or `.npy` file,
/// within the bounds of [`csv`] and [`npy`] (a file of any kind, `/dev/zero`
/// included, ends in data or an error after a bounded read).
pub fn read(path: &Path, grid: bool) -> Result<Data> {
    read_within(path, grid, None)
}

/// [`read`], refusing an input whose values as f64 take more than `budget`
/// bytes ([`crate::Error::MemoryBudget`]) before its data are held: an
/// `.npy` file by its header, a CSV file line by line as it is read.
pub fn read_within(path: &Path, grid: bool, budget: Option<u64>) -> Result<Data> {
    match Format::from_path(path)? {
        Format::Csv => {
            let f = std::fs::File::open(path).map_err(|e| Error::io("read", path, e))?;
            check_size(&f, path, csv::MAX_CSV_BYTES)?;
            csv::read_within(std::io::BufReader::new(f), path, grid, budget)
        }
        Format::Npy => npy::read_path(path, grid, budget),
    }
}

/// Fails before reading when `f` is a regular file over `limit` bytes.
fn check_size(f: &std::fs::File, path: &Path, limit: u64) -> Result<()> {
    let meta = f.metadata().map_err(|e| Error::io("read", path, e))?;
    if meta.is_file() && meta.len() > limit {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            reason: format!(
                "the file is {} bytes, over the limit of {limit} bytes for this kind of input",
                meta.len()
            ),
        });
    }
    Ok(())
}

/// Reads a text file of at most `limit` bytes (a regular file is checked
/// against its size first; anything else is read up to one byte past the
/// limit), as UTF-8.
pub fn read_text(path: &Path, limit: u64) -> Result<String> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| Error::io("read", path, e))?;
    check_size(&f, path, limit)?;
    let mut bytes = Vec::new();
    f.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io("read", path, e))?;
    if bytes.len() as u64 > limit {
        return Err(Error::Parse {
            path: path.to_path_buf(),
            reason: format!("the input is larger than the limit of {limit} bytes"),
        });
    }
    String::from_utf8(bytes).map_err(|e| Error::Parse {
        path: path.to_path_buf(),
        reason: format!(
            "not UTF-8 text (invalid bytes at offset {})",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Writes `data` to `w` in `format`; `path` names the destination in errors.
pub fn encode(w: &mut dyn std::io::Write, data: &Data, format: Format, path: &Path) -> Result<()> {
    format.check_writable(data)?;
    match format {
        Format::Csv => csv::write(w, data),
        Format::Npy => npy::write(w, data),
    }
    .map_err(|e| Error::io("write", path, e))
}

/// Stages `data` for `path` in the format its extension names (see [`Staged`]).
pub fn stage(staged: &mut Staged, path: &Path, data: &Data) -> Result<()> {
    let format = Format::from_path(path)?;
    format.check_writable(data)?;
    staged.add(path, |w| encode(w, data, format, path))
}

/// Writes `data` to `path` atomically, in the format its extension names.
pub fn write(path: &Path, data: &Data) -> Result<()> {
    let mut s = Staged::new();
    stage(&mut s, path, data)?;
    s.commit().map(|_| ())
}
