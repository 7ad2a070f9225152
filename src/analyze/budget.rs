//! How far the analysis' searches go: a largest L and a work budget
//! ([`Limits`]), and the counter one search spends it from ([`Clock`]).
//! Budgets count work, never time, so the same question gives the same
//! numbers on any machine under any load.

/// The largest L searched when neither a largest L nor a work budget is given.
pub const DEFAULT_MAX_L: usize = 8;

/// The largest L ever searched (the coefficient and word caps usually stop sooner).
pub const HARD_MAX_L: usize = 64;

/// The work budget of one mask's analysis when the command line gives neither
/// `--max-l` nor `--work-budget`: about a second of one core, and the same for
/// a single mask and for each point of a sweep (so a sweep point is the
/// single-point run).
pub const DEFAULT_WORK: u64 = 200_000_000;

/// How far the L searches go. Budgets count work (multiply-adds of the norm
/// computations, matrix products and eigenvalue problems of the word search,
/// each weighted by its size), never time, so the same question gives the
/// same numbers on any machine under any load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// The largest L (`None`: as far as the work budget allows).
    pub max_l: Option<usize>,
    /// Work budget for one mask's analysis (`None`: no limit).
    pub work: Option<u64>,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_l: Some(DEFAULT_MAX_L),
            work: None,
        }
    }
}

impl Limits {
    /// Only a largest L.
    pub fn max_l(l: usize) -> Limits {
        Limits {
            max_l: Some(l),
            work: None,
        }
    }

    /// Only a work budget.
    pub fn work(w: u64) -> Limits {
        Limits {
            max_l: None,
            work: Some(w),
        }
    }

    /// The same limits with the work budget scaled by `frac` (for sub-analyses).
    pub fn share(&self, frac: f64) -> Limits {
        Limits {
            max_l: self.max_l,
            work: self.work.map(|w| (w as f64 * frac) as u64),
        }
    }

    /// A work counter with `frac` of the budget.
    pub fn clock(&self, frac: f64) -> Clock {
        let max_l = match (self.max_l, self.work) {
            (Some(l), _) => l.min(HARD_MAX_L),
            (None, Some(_)) => HARD_MAX_L,
            (None, None) => DEFAULT_MAX_L,
        };
        Clock {
            budget: self.work.map(|w| (w as f64 * frac) as u64),
            spent: std::cell::Cell::new(0),
            max_l,
        }
    }
}

/// A work budget and a largest L for one search (deterministic: no clock).
#[derive(Debug, Clone)]
pub struct Clock {
    budget: Option<u64>,
    pub(super) spent: std::cell::Cell<u64>,
    max_l: usize,
}

impl Clock {
    /// Whether the search may compute length `l`, which is predicted to cost
    /// `predicted` units of work (L = 1 is always allowed).
    pub fn allows(&self, l: usize, predicted: u64) -> bool {
        if l > self.max_l.max(1) {
            return false;
        }
        l == 1
            || self
                .budget
                .is_none_or(|b| self.spent.get().saturating_add(predicted) <= b)
    }

    /// Records `w` units of work done.
    pub fn spend(&self, w: u64) {
        self.spent.set(self.spent.get().saturating_add(w));
    }

    /// Whether the budget is used up.
    pub fn expired(&self) -> bool {
        self.budget.is_some_and(|b| self.spent.get() > b)
    }

    /// The largest L this clock allows.
    pub fn max_l(&self) -> usize {
        self.max_l
    }
}
