//! Writing files so that a failure leaves nothing behind and loses nothing.
//!
//! Every file is first written to a temporary file in its target's directory
//! (so the final rename stays on one file system and is atomic), named
//! `.<target>.subdiv-tmp-XXXXXX` so a user who finds one after a SIGKILL can
//! tell what it is. A set of files ([`Staged`]) is committed as one
//! transaction:
//!
//! 1. every temporary is written in full first;
//! 2. every target is checked (no directory or other non-file in the way,
//!    its mode read) before anything is renamed;
//! 3. each existing target is kept as a backup (a hard link, or a copy where
//!    links are not possible) and the temporary renamed over it;
//! 4. if any step fails, the targets already replaced get their backups back
//!    and the files that were new are removed, so every existing file is left
//!    exactly as it was; only when all renames succeed are the backups deleted.
//!
//! A replaced file keeps its permission bits. A symlinked target is written
//! through: the file the link points to is replaced, the link stays. A
//! temporary that is never committed is deleted when dropped, on a signal
//! (see [`super::cleanup`]) and on early return or unwinding.

use super::cleanup;
use super::fault::{self, Checked, Step};
use crate::error::{Error, Result};
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use tempfile::NamedTempFile;

/// Symlinks followed before a target counts as a loop.
const MAX_LINKS: usize = 40;

pub(crate) fn dir_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// The file `path` names once symlinks are followed (itself if it is not a
/// link; a dangling link gives the path it points to, created on commit).
pub(crate) fn resolve(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&p).map_err(|e| Error::io("follow the link", path, e))?;
                p = if to.is_absolute() {
                    to
                } else {
                    dir_of(&p).join(to)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::io(
        "write",
        path,
        io::Error::other(format!("more than {MAX_LINKS} symbolic links in a row")),
    ))
}

/// `.<name>.subdiv-<kind>-` for files beside `target` (name cut to stay
/// well under the 255-byte limit of a file name).
fn prefix(target: &Path, kind: &str) -> String {
    let name = target
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let cut: String = name.chars().take(120).collect();
    format!(".{cut}.subdiv-{kind}-")
}

/// A registered temporary file beside a target (see the module docs).
#[derive(Debug)]
pub(crate) struct Temp {
    file: Option<NamedTempFile>,
}

impl Temp {
    /// A temporary in `target`'s directory (so renaming it onto `target` is
    /// atomic), mode 0666 less umask. `shown` names the target in errors.
    pub(crate) fn beside(target: &Path, shown: &Path) -> Result<Temp> {
        let dir = dir_of(target);
        if !dir.is_dir() {
            let why = io::Error::new(
                io::ErrorKind::NotFound,
                format!("directory {} does not exist", crate::error::echo_path(dir)),
            );
            return Err(Error::io("write", shown, why));
        }
        let mut b = tempfile::Builder::new();
        let pre = prefix(target, "tmp");
        b.prefix(&pre).suffix("");
        // tempfile creates 0600 files; new outputs get the usual 0666 less umask.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            b.permissions(fs::Permissions::from_mode(0o666));
        }
        // Created and registered under the lock, so a signal sees it at once.
        let mut live = cleanup::lock();
        fault::check(Step::Create).map_err(|e| Error::io("create a file in", dir, e))?;
        let file = b
            .tempfile_in(dir)
            .map_err(|e| Error::io("create a file in", dir, e))?;
        cleanup::register(&mut live, file.path());
        Ok(Temp { file: Some(file) })
    }

    fn inner(&self) -> &NamedTempFile {
        self.file
            .as_ref()
            .expect("a temporary is present until persisted")
    }

    /// The open file.
    pub(crate) fn as_file(&self) -> &File {
        self.inner().as_file()
    }

    /// A second handle to the file (for writers that own theirs).
    pub(crate) fn try_clone(&self, shown: &Path) -> Result<File> {
        self.as_file()
            .try_clone()
            .map_err(|e| Error::io("write", shown, e))
    }

    fn path(&self) -> &Path {
        self.inner().path()
    }

    /// Renames the temporary onto `target` (one [`Step::Rename`]).
    fn persist(&mut self, target: &Path) -> io::Result<()> {
        fault::check(Step::Rename)?;
        let file = self.file.take().expect("persisted once");
        let from = file.path().to_path_buf();
        match file.persist(target) {
            Ok(_) => {
                cleanup::unregister(&from);
                Ok(())
            }
            Err(e) => {
                self.file = Some(e.file);
                Err(e.error)
            }
        }
    }
}

impl Drop for Temp {
    fn drop(&mut self) {
        if let Some(f) = self.file.take() {
            let p = f.path().to_path_buf();
            drop(f);
            cleanup::unregister(&p);
        }
    }
}

/// One staged file: its temporary, the file it replaces (symlinks followed)
/// and the path as the caller named it (for messages).
#[derive(Debug)]
pub(crate) struct Entry {
    pub(crate) tmp: Temp,
    pub(crate) target: PathBuf,
    pub(crate) shown: PathBuf,
}

impl Entry {
    /// A fresh temporary for `path`.
    pub(crate) fn new(path: &Path) -> Result<Entry> {
        let target = resolve(path)?;
        refuse_non_file(&target, path)?;
        let tmp = Temp::beside(&target, path)?;
        Ok(Entry {
            tmp,
            target,
            shown: path.to_path_buf(),
        })
    }
}

/// [`Error::Io`] when something other than a regular file is at `target`.
fn refuse_non_file(target: &Path, shown: &Path) -> Result<Option<fs::Metadata>> {
    match fs::metadata(target) {
        Ok(m) if m.is_file() => Ok(Some(m)),
        Ok(m) => {
            let what = if m.is_dir() {
                "it is a directory; name a file, or remove or rename the directory"
            } else {
                "it is not a regular file (a device, pipe or socket); name a regular file, or \"-\" for stdout"
            };
            Err(Error::io(
                "write",
                shown,
                io::Error::new(io::ErrorKind::AlreadyExists, what),
            ))
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::io("write", shown, e)),
    }
}

/// Fails fast, before any work, when `path` could not be written: something
/// other than a regular file (a directory, a device) is in the way, or a
/// symlink loops. The parent directory is checked too when `dir_must_exist`.
/// [`Staged::commit`] checks again; this only moves the failure earlier.
pub fn check_target(path: &Path, dir_must_exist: bool) -> Result<()> {
    let target = resolve(path)?;
    refuse_non_file(&target, path)?;
    let dir = dir_of(&target);
    if dir_must_exist && !dir.is_dir() {
        let why = io::Error::new(
            io::ErrorKind::NotFound,
            format!("directory {} does not exist", crate::error::echo_path(dir)),
        );
        return Err(Error::io("write", path, why));
    }
    Ok(())
}

/// A set of files written to temporary files and put in place together by
/// [`Staged::commit`] (see the module docs); dropping it uncommitted removes
/// every temporary file and touches no target.
#[derive(Debug, Default)]
pub struct Staged {
    files: Vec<Entry>,
}

impl Staged {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// Writes the contents of `path` through `write` into a temporary file
    /// beside it (beside the file it links to, for a symlink). Nothing is
    /// visible at `path` until [`Staged::commit`]. Staging a path twice keeps
    /// the later contents.
    pub fn add(
        &mut self,
        path: &Path,
        write: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        let e = Entry::new(path)?;
        let mut w = BufWriter::new(Checked(e.tmp.as_file()));
        write(&mut w)?;
        w.flush().map_err(|err| Error::io("write", path, err))?;
        drop(w);
        self.files.retain(|f| f.target != e.target);
        self.files.push(e);
        Ok(())
    }

    pub(crate) fn push(&mut self, e: Entry) {
        self.files.retain(|f| f.target != e.target);
        self.files.push(e);
    }

    /// Number of files staged so far.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// True when nothing is staged.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// Puts every staged file in place as one transaction (see the module
    /// docs) and returns the paths as they were staged. On error, every
    /// target is as it was before the call.
    pub fn commit(self) -> Result<Vec<PathBuf>> {
        // Held throughout: a signal waits until the set is in place or rolled back.
        let _live = cleanup::lock_for_commit();
        let mut files = self.files;
        // Check every target before touching any.
        let mut existed = Vec::with_capacity(files.len());
        for e in &files {
            let meta = refuse_non_file(&e.target, &e.shown)?;
            if let Some(m) = &meta {
                fs::set_permissions(e.tmp.path(), m.permissions())
                    .map_err(|err| Error::io("write", &e.shown, err))?;
            }
            existed.push(meta.is_some());
        }
        let mut done: Vec<(usize, Option<NamedTempFile<()>>)> = Vec::with_capacity(files.len());
        for i in 0..files.len() {
            let backup = if existed[i] {
                match backup_of(&files[i].target) {
                    Ok(b) => Some(b),
                    Err(err) => {
                        let e = Error::io("keep a backup of", &files[i].shown, err);
                        return Err(rollback(&files, done, e));
                    }
                }
            } else {
                None
            };
            let e = &mut files[i];
            if let Err(err) = e.tmp.persist(&e.target) {
                let e = Error::io("write", &e.shown, err);
                // This target was not replaced: its backup just goes.
                drop(backup);
                return Err(rollback(&files, done, e));
            }
            done.push((i, backup));
        }
        // Committed: the backups (dropped with `done`) are deleted.
        Ok(files.iter().map(|e| e.shown.clone()).collect())
    }
}

/// A backup of `target` beside it: a hard link (same inode, so nothing is
/// copied), or a copy where the file system has no links.
fn backup_of(target: &Path) -> io::Result<NamedTempFile<()>> {
    fault::check(Step::Backup)?;
    let mut b = tempfile::Builder::new();
    let pre = prefix(target, "bak");
    b.prefix(&pre).suffix("");
    let dir = dir_of(target);
    b.make_in(dir, |p| fs::hard_link(target, p))
        .or_else(|_| b.make_in(dir, |p| fs::copy(target, p).map(drop)))
}

/// Undoes the renames in `done` (newest first) and returns `err`, with any
/// file that could not be restored named in it.
fn rollback(files: &[Entry], done: Vec<(usize, Option<NamedTempFile<()>>)>, err: Error) -> Error {
    let mut lost = Vec::new();
    for (i, backup) in done.into_iter().rev() {
        let e = &files[i];
        let res = match backup {
            Some(b) => b.persist(&e.target).map_err(|p| {
                // Keep the backup file so the old contents are not lost.
                let kept = p.file.into_temp_path().keep().ok();
                (p.error, kept)
            }),
            None => fs::remove_file(&e.target).map_err(|x| (x, None)),
        };
        if let Err((why, kept)) = res {
            lost.push(match kept {
                Some(k) => format!(
                    "{} (its old contents are in {}: {why})",
                    crate::error::echo_path(&e.shown),
                    crate::error::echo_path(&k)
                ),
                None => format!("{} ({why})", crate::error::echo_path(&e.shown)),
            });
        }
    }
    if lost.is_empty() {
        return err;
    }
    Error::Shape(format!(
        "{err}; and these files could not be put back as they were: {}",
        lost.join(", ")
    ))
}

/// Writes one file atomically: `write` fills a temporary file in the target's
/// directory, which is then renamed to `path`. On any error `path` is left as
/// it was (absent, or its old contents) and no temporary file remains.
pub fn write_atomic(path: &Path, write: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    let mut s = Staged::new();
    s.add(path, write)?;
    s.commit().map(|_| ())
}
