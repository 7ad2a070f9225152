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
pub use cleanup::remove_temporaries_on_signals;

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
                path.display()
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

/// Reads a curve, or with `grid` a grid, from a `.csv` or `.npy` file.
pub fn read(path: &Path, grid: bool) -> Result<Data> {
    match Format::from_path(path)? {
        Format::Csv => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io("read", path, e))?;
            csv::parse(&text, path, grid)
        }
        Format::Npy => {
            let bytes = std::fs::read(path).map_err(|e| Error::io("read", path, e))?;
            npy::parse(&bytes, path, grid)
        }
    }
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
