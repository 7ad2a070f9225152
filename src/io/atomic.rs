//! Writing files so that a failure leaves nothing behind.
//!
//! Every file is first written to a temporary file in its target directory
//! (so the final rename stays on one file system and is atomic), then renamed
//! over the target. A temporary file that is never committed is deleted when
//! it is dropped, including on early return and unwinding.

use crate::error::{Error, Result};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

/// A set of files written to temporary files and renamed into place together
/// by [`Staged::commit`]; dropping it uncommitted removes every temporary file.
#[derive(Debug, Default)]
pub struct Staged {
    files: Vec<(NamedTempFile, PathBuf)>,
}

fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A temporary file in `path`'s directory (so renaming it onto `path` is
/// atomic), created with mode 0666 less umask; deleted when dropped.
pub(crate) fn temp_beside(path: &Path) -> Result<NamedTempFile> {
    let dir = dir_of(path);
    if !dir.is_dir() {
        let why = std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("directory {} does not exist", dir.display()),
        );
        return Err(Error::io("write", path, why));
    }
    let mut b = tempfile::Builder::new();
    b.prefix(".subdiv-").suffix(".tmp");
    // tempfile creates 0600 files; outputs should get the usual mode (0666 less umask).
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        b.permissions(fs::Permissions::from_mode(0o666));
    }
    b.tempfile_in(dir)
        .map_err(|e| Error::io("create a file in", dir, e))
}

impl Staged {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes the contents of `path` through `write` into a temporary file
    /// beside it. Nothing is visible at `path` until [`Staged::commit`].
    pub fn add(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        let tmp = temp_beside(path)?;
        let mut w = BufWriter::new(tmp.as_file());
        write(&mut w)?;
        w.flush().map_err(|e| Error::io("write", path, e))?;
        drop(w);
        self.files.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Number of files staged so far.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True when nothing is staged.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Renames every staged file into place. If one rename fails (rare: the
    /// data are already on disk beside their targets), the files already
    /// renamed by this call are removed again and the rest discarded, so no
    /// partial set remains; a target that existed before such a failure is
    /// then gone rather than restored.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        let mut done: Vec<PathBuf> = Vec::with_capacity(self.files.len());
        for (tmp, path) in self.files {
            if let Err(e) = tmp.persist(&path) {
                for p in &done {
                    let _ = fs::remove_file(p);
                }
                return Err(Error::io("write", &path, e.error));
            }
            done.push(path);
        }
        Ok(done)
    }
}

/// Writes one file atomically: `write` fills a temporary file in the target's
/// directory, which is then renamed to `path`. On any error `path` is left as
/// it was (absent, or its old contents) and no temporary file remains.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let mut s = Staged::new();
    s.add(path, write)?;
    s.commit().map(|_| ())
}
