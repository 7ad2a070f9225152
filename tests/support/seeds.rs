//! Seeds, property cases and the relative error: the one copy, re-exported
//! by the three test-helper modules (`common`, `fast_support`,
//! `gpu_common`).
//!
//! - [`rng`]: one generator per test, seeded from `SUBDIV_SEED` or the clock;
//!   the seed is printed (shown with a failing test's output; under the GPU
//!   harness, which captures nothing, only when the test panics).
//! - [`cases`]: a property run on [`FIXED_SEEDS`] (regressions, the same every
//!   run) and then on `n` fresh clock-derived seeds (`SUBDIV_CASES` overrides
//!   `n`). A failing case prints its own seed; `SUBDIV_SEED=<that seed>` re-runs
//!   exactly that case alone.
//! - [`rel_err`]: `‖a − b‖∞ / ‖b‖∞`, NaN when a value is NaN or the lengths
//!   differ, so a comparison `rel_err(..) <= tol` can never pass on either.
#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::SeedableRng;
use std::cell::RefCell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};

/// Set by the GPU harness (`tests/support/harness.rs`), which does not
/// capture a test's output: seeds are then kept and printed only when the
/// test panics, instead of interleaving with the report of passing tests.
pub const QUIET_ENV: &str = "SUBDIV_TEST_QUIET_SEEDS";

thread_local! {
    static NOTES: RefCell<Vec<String>> = const { RefCell::new(Vec::new()) };
}

/// Prints `msg` (the standard harness captures it and shows it with a
/// failure), or under [`QUIET_ENV`] keeps it for this thread's panic, if any.
fn note(msg: String) {
    if std::env::var_os(QUIET_ENV).is_none() {
        eprintln!("{msg}");
        return;
    }
    static HOOK: std::sync::Once = std::sync::Once::new();
    HOOK.call_once(|| {
        let prev = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            NOTES.with(|n| n.borrow().iter().for_each(|m| eprintln!("{m}")));
            prev(info);
        }));
    });
    NOTES.with(|n| n.borrow_mut().push(msg));
}

/// Seeds every [`cases`] run checks first: found-once regressions and plain
/// small values, so a property is never only as good as today's clock.
pub const FIXED_SEEDS: [u64; 3] = [1, 0x5eed_2026, 0xdead_beef_cafe];

fn env_seed() -> Option<u64> {
    std::env::var("SUBDIV_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
}

fn clock_seed() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |d| d.as_nanos() as u64)
}

/// A fresh RNG each run; the seed is printed so a failure can be replayed
/// with `SUBDIV_SEED=<seed>`.
pub fn rng(test: &str) -> StdRng {
    let seed = env_seed().unwrap_or_else(clock_seed);
    note(format!("{test}: SUBDIV_SEED={seed}"));
    StdRng::seed_from_u64(seed)
}

/// SplitMix64: well-spread case seeds from one base seed.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Runs the property `f` on the fixed seeds and on `n` fresh cases (or, with
/// `SUBDIV_SEED` set, on that one seed only). A failure names the case's seed.
pub fn cases(test: &str, n: usize, mut f: impl FnMut(StdRng)) {
    let seeds: Vec<u64> = match env_seed() {
        Some(s) => {
            note(format!("{test}: the one case SUBDIV_SEED={s}"));
            vec![s]
        }
        None => {
            let n = std::env::var("SUBDIV_CASES")
                .ok()
                .and_then(|s| s.parse().ok())
                .unwrap_or(n);
            let base = clock_seed();
            note(format!(
                "{test}: {} fixed + {n} fresh cases from base seed {base}",
                FIXED_SEEDS.len()
            ));
            FIXED_SEEDS
                .into_iter()
                .chain((0..n as u64).map(|i| mix(base.wrapping_add(i))))
                .collect()
        }
    };
    for (i, seed) in seeds.into_iter().enumerate() {
        if let Err(p) = catch_unwind(AssertUnwindSafe(|| f(StdRng::seed_from_u64(seed)))) {
            eprintln!("{test}: case {i} failed; replay it alone with SUBDIV_SEED={seed}");
            resume_unwind(p);
        }
    }
}

/// `‖a − b‖∞ / max(‖b‖∞, tiny)`; NaN if any value is NaN or the lengths differ.
pub fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    if a.len() != b.len() {
        return f64::NAN;
    }
    let mut diff: f64 = 0.0;
    let mut max: f64 = 0.0;
    for (x, y) in a.iter().zip(b) {
        if x.is_nan() || y.is_nan() {
            return f64::NAN;
        }
        diff = diff.max((x - y).abs());
        max = max.max(y.abs());
    }
    diff / max.max(1e-300)
}
