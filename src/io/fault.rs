//! Fault injection for the atomic writers, for tests only.
//!
//! Every fallible step of writing an output — creating a temporary, each
//! write to it (after buffering), syncing it, backing up a file it replaces,
//! and each rename — counts as one *step* on the current thread. A test arms
//! [`arm`] with a step number; that step then fails (`ENOSPC` for creating,
//! writing and syncing, as on a full disk; an I/O error for backups and
//! renames). Nothing here is reachable from the command line: it is a hidden
//! library call whose state is per thread, so tests running side by side
//! do not see each other's faults, and unarmed it only counts.

use std::cell::Cell;
use std::io::{self, Write};

/// The kind of step, for the injected error's message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Creating a temporary file.
    Create,
    /// One write of buffered data to a temporary.
    Write,
    /// Syncing a temporary to disk.
    Sync,
    /// Keeping a backup of a file about to be replaced.
    Backup,
    /// Renaming a temporary over its target.
    Rename,
}

thread_local! {
    /// (steps counted since [`arm`], the step that fails).
    static PLAN: Cell<(u64, Option<u64>)> = const { Cell::new((0, None)) };
}

/// Resets this thread's step count and makes step `fail_at` (1-based) fail;
/// `None` only counts.
#[doc(hidden)]
pub fn arm(fail_at: Option<u64>) {
    PLAN.with(|p| p.set((0, fail_at)));
}

/// Steps counted on this thread since the last [`arm`].
#[doc(hidden)]
pub fn steps() -> u64 {
    PLAN.with(|p| p.get().0)
}

/// Counts one step; fails if it is the armed one.
pub(crate) fn check(step: Step) -> io::Result<()> {
    PLAN.with(|p| {
        let (n, at) = p.get();
        p.set((n + 1, at));
        if at != Some(n + 1) {
            return Ok(());
        }
        Err(match step {
            // ENOSPC, as a full disk reports it.
            Step::Create | Step::Write | Step::Sync => io::Error::from_raw_os_error(28),
            Step::Backup | Step::Rename => {
                io::Error::other(format!("injected failure of step {} ({step:?})", n + 1))
            }
        })
    })
}

/// A writer whose every `write` is a [`Step::Write`].
#[derive(Debug)]
pub(crate) struct Checked<W>(pub W);

impl<W: Write> Write for Checked<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        check(Step::Write)?;
        self.0.write(buf)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}
