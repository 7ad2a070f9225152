//! The library's progress reports ([`subdiv::progress`]) drawn as
//! progress bars on stderr (indicatif: drawn only when stderr is a
//! terminal, cleared when the run ends).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::Mutex;
use subdiv::progress::{Progress, ProgressFn, Task};

/// Refinements of fewer bands or tiles than this show no bar.
const MIN_BANDS: u64 = 8;

/// A [`ProgressFn`] that draws each run the library reports as a bar.
pub fn bars() -> ProgressFn {
    let bar: Mutex<Option<ProgressBar>> = Mutex::new(None);
    ProgressFn::new(move |p| {
        let mut slot = bar.lock().unwrap_or_else(|e| e.into_inner());
        match p {
            Progress::Start { task, total } => *slot = start(task, total),
            Progress::Step { done } => {
                if let Some(b) = &*slot {
                    b.set_position(done);
                }
            }
            Progress::End => {
                if let Some(b) = slot.take() {
                    b.finish_and_clear();
                }
            }
        }
    })
}

/// The bar of a run of `total` steps of `task`, or `None` for none.
fn start(task: Task, total: u64) -> Option<ProgressBar> {
    let (bar, template) = match task {
        Task::Refine if total < MIN_BANDS => return None,
        Task::Refine => (
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr()),
            "{msg} [{bar:40}] {pos}/{len} bands, {eta} left",
        ),
        _ => (
            ProgressBar::new(total),
            "analyze μ sweep {bar:40} {pos}/{len} [{elapsed} < {eta}]",
        ),
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(if task == Task::Refine {
            style.progress_chars("=> ")
        } else {
            style
        });
    }
    if task == Task::Refine {
        bar.set_message("refining");
    }
    Some(bar)
}
