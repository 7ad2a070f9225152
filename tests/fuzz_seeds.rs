//! Replays every committed fuzz input through the fuzz harnesses on stable
//! Rust: the seed corpora (`fuzz/seeds/<target>/`) and each crash the
//! fuzzers found (`fuzz/regressions/<target>/`, fixed since). The harnesses
//! are the very functions `cargo +nightly fuzz run <target>` calls.

#[path = "../fuzz/src/harness.rs"]
mod harness;

use std::path::Path;

fn replay(target: &str, run: fn(&[u8])) {
    let mut n = 0;
    for dir in ["seeds", "regressions"] {
        let d = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fuzz")
            .join(dir)
            .join(target);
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
