//! Replays every committed fuzz input through the fuzz harnesses on stable
//! Rust: the seed corpora (`fuzz/seeds/<target>/`) and each crash the
//! fuzzers found (`fuzz/regressions/<target>/`, fixed since). The harnesses
//! are the very functions `cargo +nightly fuzz run <target>` calls.

/// The fuzz crate's library (`fuzz/Cargo.toml` names this file as its `[lib]`).
mod harness;

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
    let mut n = 0;
    let fuzz = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut dirs = vec![fuzz.join("seeds"), fuzz.join("regressions")];
    // A fuzzer's whole corpus, replayed with this build's overflow checks and
    // debug assertions: `SUBDIV_FUZZ_REPLAY=fuzz/corpus cargo test --test cpu fuzz_seeds`.
    if let Some(extra) = std::env::var_os("SUBDIV_FUZZ_REPLAY") {
        dirs.push(extra.into());
    }
    for dir in dirs {
        let d = dir.join(target);
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            if p.file_name().is_some_and(|f| f == ".gitkeep") {
                continue;
            }
            let bytes = std::fs::read(&p).unwrap();
            let r = std::panic::catch_unwind(|| run(&bytes));
            assert!(r.is_ok(), "{} fails its harness", p.display());
            n += 1;
        }
    }
    assert!(n > 0, "no committed inputs for fuzz target {target}");
}

#[test]
fn csv_inputs() {
    replay("csv", harness::csv);
}

#[test]
fn npy_inputs() {
    replay("npy", harness::npy);
}

#[test]
fn mask_json_inputs() {
    replay("mask_json", harness::mask_json);
}

#[test]
fn scheme_args_inputs() {
    replay("scheme_args", harness::scheme_args);
}

#[test]
fn claims_inputs() {
    replay("claims", harness::claims);
}
