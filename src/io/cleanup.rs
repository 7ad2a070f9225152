//! Temporary files that must not outlive the process: a registry of the
//! temporaries that exist right now, and a signal handler that removes them.
//!
//! Every temporary output (see [`super::Staged`]) is registered while it exists.
//! [`remove_temporaries_on_signals`] starts a thread that waits for SIGINT,
//! SIGTERM or SIGHUP; on one it takes the registry's lock, deletes every
//! registered temporary and exits with the shell's code for the signal
//! (130, 143, 129). Committing a set of files holds a commit lock for all its
//! renames, which the handler takes first, so a signal can never land between
//! two renames of one set: it waits until the set is wholly in place or
//! wholly rolled back.
//!
//! SIGKILL cannot be caught; temporaries left by it are named
//! `.<target>.subdiv-tmp-XXXXXX` (backups of replaced files during a commit:
//! `.<target>.subdiv-bak-XXXXXX`) beside their targets, and may be deleted.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard, Once};

/// Temporaries that exist now (paths as created).
static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Held by a commit for all its renames, and by the signal handler until exit.
static COMMIT: Mutex<()> = Mutex::new(());

/// The commit lock (see [`COMMIT`]).
pub(crate) fn lock_for_commit() -> MutexGuard<'static, ()> {
    COMMIT.lock().unwrap_or_else(|e| e.into_inner())
}

/// The registry's lock; a panic elsewhere must not stop the cleanup.
pub(crate) fn lock() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// Records `path` as a live temporary (the caller holds [`lock`]).
pub(crate) fn register(live: &mut Vec<PathBuf>, path: &Path) {
    live.push(path.to_path_buf());
}

/// Forgets `path` (it was renamed into place or deleted).
pub(crate) fn unregister(path: &Path) {
    let mut live = lock();
    if let Some(i) = live.iter().rposition(|p| p == path) {
        live.swap_remove(i);
    }
}

/// Number of temporaries this process holds now (for tests).
#[doc(hidden)]
pub fn live_temporaries() -> usize {
    lock().len()
}

/// The exit status a shell reports for death by `signal`: 128 + its number.
pub fn exit_code_for(signal: i32) -> i32 {
    128 + signal
}

/// Installs (once per process) the handler described in the module docs:
/// on SIGINT, SIGTERM or SIGHUP every temporary output is deleted, so the
/// old outputs stay as they were, and the process exits with 130, 143 or
/// 129. Call it early in `main`; library users that handle these signals
/// themselves should not call it.
pub fn remove_temporaries_on_signals() -> std::io::Result<()> {
    static ONCE: Once = Once::new();
    let mut result = Ok(());
    ONCE.call_once(|| result = install());
    result
}

/// Deletes every registered temporary now, without waiting for a lock that
/// may never be released: for a process that is about to end abnormally (the
/// binary's out-of-memory exit), where the thread that failed may hold the
/// registry. Returns whether the registry could be read.
pub fn remove_temporaries_now() -> bool {
    let _commit = COMMIT.try_lock();
    let Ok(live) = LIVE.try_lock() else {
        return false;
    };
    for p in live.iter() {
        let _ = std::fs::remove_file(p);
    }
    true
}

#[cfg(unix)]
fn install() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("subdiv-signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                // Held until exit: no commit can start or be half done.
                let _commit = lock_for_commit();
                let live = lock();
                for p in live.iter() {
                    let _ = std::fs::remove_file(p);
                }
                std::process::exit(exit_code_for(sig));
            }
        })?;
    Ok(())
}

#[cfg(not(unix))]
fn install() -> std::io::Result<()> {
    Ok(())
}
