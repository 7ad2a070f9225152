//! Progress of long runs, reported to whoever asked for it.
//!
//! The library draws nothing itself: a streamed or tiled refinement
//! ([`crate::job::Options::progress`]) and a μ sweep of `subdiv analyze`
//! ([`crate::analyze::AnalyzeRequest::progress`]) call the application's
//! [`ProgressFn`] with a [`Progress`] report as they go. The default,
//! [`ProgressFn::none`], reports to nobody. The `subdiv` binary draws the
//! reports as progress bars on stderr; the Python package hands them to
//! its `progress=` callable and checks for Ctrl-C at each one.
//!
//! A callback made with [`ProgressFn::cancellable`] may also stop the run:
//! when it returns `false` the run ends at that step with
//! [`crate::Error::Cancelled`] (a stream then leaves no file). Steps are the
//! bands or tiles of a stream and the levels of an every-level CPU job,
//! so these are the run's cancellation points.
//!
//! ```
//! use std::sync::{Arc, Mutex};
//! use subdiv::progress::{Progress, ProgressFn};
//!
//! let seen = Arc::new(Mutex::new(Vec::new()));
//! let log = seen.clone();
//! let progress = ProgressFn::new(move |p: Progress| log.lock().unwrap().push(p));
//! let options = subdiv::Options { progress, ..Default::default() };
//! # let _ = options;
//! ```

use std::sync::Arc;

/// What a run's steps are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum Task {
    /// The bands or tiles of one refinement (a stream to `.npy` or to the
    /// caller's bands, or a GPU job run tile by tile), or the levels of an
    /// every-level job on the fast CPU backend.
    Refine,
    /// The grid points of a μ sweep (`subdiv analyze --sweep-mu`).
    Sweep,
}

/// One report of a run's progress.
///
/// A run reports [`Progress::Start`] once, then [`Progress::Step`] after
/// each step (`done` counting up from 1), then [`Progress::End`] once, also
/// when it fails on the way. Runs report one after another, never nested.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// A run of `total` steps of `task` starts.
    Start {
        /// What the steps are.
        task: Task,
        /// How many steps the run has.
        total: u64,
    },
    /// `done` steps of the run are done.
    Step {
        /// Steps done so far.
        done: u64,
    },
    /// The run ended: every step done, or failed on the way.
    End,
}

/// Where progress reports go: nowhere ([`ProgressFn::none`], the default)
/// or to a callback ([`ProgressFn::new`]). Cloning shares the callback.
///
/// Two `ProgressFn`s are equal when both report to nobody or both share
/// one callback, so options that differ only in where progress goes
/// compare unequal.
#[derive(Clone, Default)]
pub struct ProgressFn(Option<Arc<dyn Fn(Progress) -> bool + Send + Sync>>);

impl ProgressFn {
    /// Reports to `f`, which may be called from any thread (one report at
    /// a time; a run's reports come from one thread).
    pub fn new(f: impl Fn(Progress) + Send + Sync + 'static) -> ProgressFn {
        ProgressFn(Some(Arc::new(move |p| {
            f(p);
            true
        })))
    }

    /// Reports to `f`, which returns whether the run goes on: `false` after
    /// a [`Progress::Step`] (or the [`Progress::Start`]) stops the run there
    /// with [`crate::Error::Cancelled`]. What `f` returns for
    /// [`Progress::End`] is ignored.
    pub fn cancellable(f: impl Fn(Progress) -> bool + Send + Sync + 'static) -> ProgressFn {
        ProgressFn(Some(Arc::new(f)))
    }

    /// Reports to nobody.
    pub fn none() -> ProgressFn {
        ProgressFn(None)
    }

    /// Whether reports go anywhere.
    pub fn is_some(&self) -> bool {
        self.0.is_some()
    }

    /// Sends `p` to the callback, if any; whether the run goes on (`true`
    /// without a callback).
    pub fn report(&self, p: Progress) -> bool {
        match &self.0 {
            Some(f) => f(p),
            None => true,
        }
    }

    /// Starts a run of `total` steps of `task`: reports
    /// [`Progress::Start`] now, and [`Progress::End`] when the returned
    /// counter is dropped. A callback that stops the run at the start makes
    /// the counter's first [`Counter::step`] fail.
    pub(crate) fn start(&self, task: Task, total: usize) -> Counter {
        let total = total as u64;
        let go = self.report(Progress::Start { task, total });
        Counter {
            to: self.clone(),
            done: 0,
            stopped: !go,
        }
    }
}

impl std::fmt::Debug for ProgressFn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(if self.is_some() {
            "ProgressFn(callback)"
        } else {
            "ProgressFn(none)"
        })
    }
}

impl PartialEq for ProgressFn {
    fn eq(&self, other: &Self) -> bool {
        match (&self.0, &other.0) {
            (None, None) => true,
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }
}

impl Eq for ProgressFn {}

/// The steps of one run ([`ProgressFn::start`]); reports the end when dropped.
pub(crate) struct Counter {
    to: ProgressFn,
    done: u64,
    stopped: bool,
}

impl Counter {
    /// One more step done; [`crate::Error::Cancelled`] when the callback
    /// stops the run (the run's cancellation point).
    pub(crate) fn step(&mut self) -> crate::error::Result<()> {
        if self.stopped {
            return Err(crate::error::Error::Cancelled);
        }
        self.done += 1;
        if self.to.report(Progress::Step { done: self.done }) {
            Ok(())
        } else {
            self.stopped = true;
            Err(crate::error::Error::Cancelled)
        }
    }
}

impl Drop for Counter {
    fn drop(&mut self) {
        let _ = self.to.report(Progress::End);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn a_run_reports_start_steps_and_end_even_when_cut_short() {
        let seen = Arc::new(Mutex::new(Vec::new()));
        let log = seen.clone();
        let p = ProgressFn::new(move |r| log.lock().unwrap().push(r));
        {
            let mut c = p.start(Task::Refine, 3);
            c.step().unwrap();
            c.step().unwrap();
        }
        assert_eq!(
            *seen.lock().unwrap(),
            [
                Progress::Start {
                    task: Task::Refine,
                    total: 3
                },
                Progress::Step { done: 1 },
                Progress::Step { done: 2 },
                Progress::End
            ]
        );
        assert_eq!(p, p.clone());
        assert_ne!(p, ProgressFn::none());
        assert_eq!(ProgressFn::none(), ProgressFn::default());
        ProgressFn::none().start(Task::Sweep, 1).step().unwrap();
    }

    #[test]
    fn a_cancellable_callback_stops_the_run_at_the_step_it_refuses() {
        let p = ProgressFn::cancellable(|r| r != Progress::Step { done: 2 });
        let mut c = p.start(Task::Refine, 3);
        assert!(c.step().is_ok());
        assert!(matches!(c.step(), Err(crate::Error::Cancelled)));
        assert!(matches!(c.step(), Err(crate::Error::Cancelled)));
        let refuse_start = ProgressFn::cancellable(|r| !matches!(r, Progress::Start { .. }));
        assert!(refuse_start.start(Task::Refine, 1).step().is_err());
    }
}
