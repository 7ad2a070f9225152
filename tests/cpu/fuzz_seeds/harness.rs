//! The fuzz harnesses, one function per target. Each feeds arbitrary bytes
//! to one parser and checks what must hold for every input: no panic, and an
//! error message that is one short line without control characters (input
//! is only ever echoed through `subdiv::error::excerpt`).
//!
//! The same functions replay the seed corpora and every crash found so far
//! in the main crate's `tests/cpu/fuzz_seeds.rs` (this file is that test's
//! `harness` module, and this crate's library), on stable Rust.

use std::path::Path;

/// The longest error message accepted: generous for the fixed text, far
/// short of anything that echoes a whole input.
const MAX_MESSAGE: usize = 600;

fn check_message(e: &subdiv::Error, input_len: usize) {
    let m = e.to_string();
    assert!(
        !m.chars().any(char::is_control),
        "control character in message: {m:?}"
    );
    assert!(
        m.len() <= MAX_MESSAGE || m.len() < input_len / 2,
        "message of {} bytes for {input_len} bytes of input: {m:?}",
        m.len()
    );
}

/// CSV: as a table, a curve and a grid.
pub fn csv(data: &[u8]) {
    let p = Path::new("fuzz.csv");
    for grid in [false, true] {
        match subdiv::io::csv::read(data, p, grid) {
            Ok(d) => assert!(d.values().iter().all(|v| v.is_finite())),
            Err(e) => check_message(&e, data.len()),
        }
    }
}

/// `.npy`: as a curve and as a grid.
pub fn npy(data: &[u8]) {
    let p = Path::new("fuzz.npy");
    for grid in [false, true] {
        match subdiv::io::npy::parse(data, p, grid) {
            Ok(d) => assert!(d.values().iter().all(|v| v.is_finite())),
            Err(e) => check_message(&e, data.len()),
        }
    }
}

/// A custom mask file, with and without the sum-rule check.
pub fn mask_json(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.json");
    for allow in [false, true] {
        if let Err(e) = subdiv::custom::parse_custom(text, p, allow) {
            check_message(&e, data.len());
        }
    }
}

/// A claims file (`subdiv analyze --claims`): parsed and checked against its
/// bounds (sizes, numbers, intervals, total work), never computed; the
/// texts a report repeats must come out escaped and cut.
pub fn claims(data: &[u8]) {
    use subdiv::analyze::{claims, claims_bounds as b};
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match claims::parse(text) {
        Ok(f) => {
            for t in [&f.paper, &f.title]
                .into_iter()
                .chain(f.claims.iter().flat_map(|c| [&c.id, &c.at, &c.claimed]))
            {
                assert!(!t.chars().any(subdiv::error::is_unsafe), "{t:?}");
                assert!(t.chars().count() <= b::MAX_CLAIMED_CHARS + 40, "{t:?}");
            }
            if let Err(e) = b::validate(&f, subdiv::analyze::DEFAULT_WORK) {
                check_message(&e, data.len());
            }
        }
        Err(e) => check_message(&e, data.len()),
    }
}

/// The scheme-argument parser: a scheme, a real and a list of reals.
pub fn scheme_args(data: &[u8]) {
    use subdiv::scheme_args as sa;
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match sa::SchemeArg::parse("overlay", text) {
        Ok(a) => {
            if let Err(e) = a.scheme() {
                check_message(&e, data.len());
            }
        }
        Err(e) => check_message(&e, data.len()),
    }
    match sa::parse_real("mu", text) {
        Ok(r) => {
            if let (Some(x), false) = (&r.exact, text.contains('/')) {
                // An exact decimal and its f64 are the same double: both are
                // the decimal correctly rounded.
                let v = subdiv::analyze::rational::to_f64(x);
                assert!(v == r.value, "{text:?}: {v} vs {}", r.value);
            }
        }
        Err(e) => check_message(&e, data.len()),
    }
    if let Err(e) = sa::parse_real_list("overlay-mu", text) {
        check_message(&e, data.len());
    }
}
