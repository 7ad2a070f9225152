//! A `.npy` writer that takes an array band by band, for outputs larger than
//! memory.
//!
//! The header for the final shape is written first, into a temporary file in
//! the target's directory (mode 0666 less umask, as [`super::write_atomic`]),
//! once the file system is known to have room for the whole file; bands of
//! whole rows are appended in order; [`NpyStream::finish`] checks that
//! exactly the announced number of values arrived and puts the file in place
//! as [`super::Staged::commit`] does (a replaced file keeps its mode, a
//! symlink is written through). On any error, on SIGINT/SIGTERM/SIGHUP (see
//! [`super::cleanup`]), or if the writer is dropped before `finish`, the
//! temporary file is deleted and the target is left as it was.

use super::atomic::{dir_of, Entry, Staged};
use super::fault::{self, Checked, Step};
use crate::error::{Error, Result};
use crate::float::Float;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// An element type the streaming writer stores: `f32` (`<f4`) or `f64` (`<f8`).
pub trait NpyFloat: Float + bytemuck::Pod {
    /// The NumPy `descr` of the little-endian type.
    const DESCR: &'static str;
}

impl NpyFloat for f32 {
    const DESCR: &'static str = "<f4";
}

impl NpyFloat for f64 {
    const DESCR: &'static str = "<f8";
}

/// The `.npy` (version 1.0) header of a C-order array of `shape` and `descr`,
/// padded so the data start at a multiple of 64 bytes.
pub fn npy_header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let tuple = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {tuple}, }}");
    // magic (6) + version (2) + length (2) + dict + '\n' is a multiple of 64.
    let total = (10 + dict.len() + 1).div_ceil(64) * 64;
    while 10 + dict.len() + 1 < total {
        dict.push(' ');
    }
    dict.push('\n');
    let mut h = Vec::with_capacity(total);
    h.extend_from_slice(b"\x93NUMPY\x01\x00");
    h.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    h.extend_from_slice(dict.as_bytes());
    h
}

/// The `.npy` shape of an array of points laid out along `axes`
/// (`[points]` or `[rows, cols]`) with `dim` components: `(points, D)` for a
/// curve (D = 1 included), `(rows, cols)` for a scalar grid and
/// `(rows, cols, D)` otherwise — the layout every `.npy` output of subdiv
/// uses, streamed or written whole ([`super::npy::shape_of`]), whatever the
/// output's size or the budget.
pub fn npy_shape(axes: &[usize], dim: usize) -> Vec<usize> {
    let mut s = axes.to_vec();
    if axes.len() == 1 || dim != 1 {
        s.push(dim);
    }
    s
}

/// A `.npy` file being written band by band (see the module docs).
#[derive(Debug)]
pub struct NpyStream<T: NpyFloat> {
    w: BufWriter<Checked<File>>,
    entry: Entry,
    path: PathBuf,
    expected: u64,
    written: u64,
    _t: std::marker::PhantomData<T>,
}

impl<T: NpyFloat> NpyStream<T> {
    /// Starts `path` for an array of `shape` (e.g. `[rows, cols]` or
    /// `[rows, cols, D]`): the header goes to a temporary file beside it.
    pub fn create(path: &Path, shape: &[usize]) -> Result<Self> {
        if shape.is_empty() {
            return Err(Error::Shape(
                "a streamed .npy array needs at least one axis".into(),
            ));
        }
        let expected = shape
            .iter()
            .try_fold(1u64, |a, &d| a.checked_mul(d as u64))
            .ok_or_else(|| Error::Shape(format!("array shape {shape:?} overflows")))?;
        let header = npy_header(T::DESCR, shape);
        let bytes = expected
            .checked_mul(std::mem::size_of::<T>() as u64)
            .and_then(|b| b.checked_add(header.len() as u64))
            .ok_or_else(|| Error::Shape(format!("array shape {shape:?} overflows")))?;
        check_free_space(path, bytes)?;
        let entry = Entry::new(path)?;
        let mut w = BufWriter::with_capacity(1 << 20, Checked(entry.tmp.try_clone(path)?));
        w.write_all(&header)
            .map_err(|e| Error::io("write", path, e))?;
        Ok(NpyStream {
            w,
            entry,
            path: path.to_path_buf(),
            expected,
            written: 0,
            _t: std::marker::PhantomData,
        })
    }

    /// Values announced by the shape.
    pub fn expected(&self) -> u64 {
        self.expected
    }

    /// Values appended so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Appends the next values in C order; more than the shape holds is an error.
    pub fn push(&mut self, values: &[T]) -> Result<()> {
        let n = values.len() as u64;
        if self.written + n > self.expected {
            return Err(Error::Shape(format!(
                "streamed .npy {}: {} values would exceed the {} its shape holds",
                crate::error::echo_path(&self.path),
                self.written + n,
                self.expected
            )));
        }
        let res = if cfg!(target_endian = "little") {
            self.w.write_all(bytemuck::cast_slice(values))
        } else {
            values.iter().try_for_each(|v| {
                let mut b: Vec<u8> = bytemuck::bytes_of(v).to_vec();
                b.reverse();
                self.w.write_all(&b)
            })
        };
        res.map_err(|e| Error::io("write", &self.path, e))?;
        self.written += n;
        Ok(())
    }

    /// Checks the count, flushes, and renames the file into place.
    pub fn finish(self) -> Result<PathBuf> {
        if self.written != self.expected {
            return Err(Error::Shape(format!(
                "streamed .npy {}: got {} values, its shape holds {}",
                crate::error::echo_path(&self.path),
                self.written,
                self.expected
            )));
        }
        let path = self.path;
        let file = self
            .w
            .into_inner()
            .map_err(|e| Error::io("write", &path, e.into_error()))?;
        fault::check(Step::Sync)
            .and_then(|()| file.0.sync_all())
            .map_err(|e| Error::io("write", &path, e))?;
        drop(file);
        let mut s = Staged::new();
        s.push(self.entry);
        s.commit()?;
        Ok(path)
    }
}

/// [`Error::NoSpace`] unless the file system that will hold `path` has at
/// least `bytes` free. (A file being replaced is freed only after the new one
/// is complete, so its size does not count.) Where the free space cannot be
/// read, the write goes ahead and a full disk is reported when it happens.
pub fn check_free_space(path: &Path, bytes: u64) -> Result<()> {
    let target = super::atomic::resolve(path)?;
    let dir = dir_of(&target);
    if let Ok(available) = fs4::available_space(dir) {
        if bytes > available {
            return Err(Error::NoSpace {
                path: path.to_path_buf(),
                needed: bytes,
                available,
            });
        }
    }
    Ok(())
}
