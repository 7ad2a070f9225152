//! `subdiv analyze --claims FILE` on hostile files: every one ends in one
//! `error:` line and exit status 2, quickly and in bounded memory (the real
//! binary under a 200 MB address-space limit and a 10 s clock), and text
//! repeated from a file reaches the terminal escaped and cut. The claims
//! run with the budgets of a plain analysis, `--work-budget` included.

use crate::support::cli_support::*;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

/// Address space the hostile runs get, in KiB (about 200 MB).
const LIMIT_KIB: u64 = 200_000;

struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    took: Duration,
}

/// Runs `subdiv analyze args…` in `dir` under `ulimit -v` (set by `sh`
/// before `exec`, so the binary itself runs under it).
fn analyze(dir: &Path, args: &[&str]) -> Out {
    let script = format!("ulimit -v {LIMIT_KIB} && exec \"$0\" analyze \"$@\"",);
    let t = Instant::now();
    let out = Command::new("sh")
        .arg("-c")
        .arg(&script)
        .arg(env!("CARGO_BIN_EXE_subdiv"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    Out {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        took: t.elapsed(),
    }
}

/// One `error:` line, exit 2, under 10 s; returns the line.
fn refused(dir: &Path, args: &[&str]) -> String {
    let o = analyze(dir, args);
    assert_eq!(
        o.code,
        Some(2),
        "{args:?}: stdout {} stderr {}",
        o.stdout,
        o.stderr
    );
    let lines: Vec<&str> = o.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: {}", o.stderr);
    assert!(lines[0].starts_with("error: "), "{}", o.stderr);
    assert!(o.stdout.is_empty(), "{}", o.stdout);
    assert!(
        o.took < Duration::from_secs(10),
        "{args:?} took {:?}",
        o.took
    );
    // No message repeats much of its input.
    assert!(lines[0].chars().count() < 600, "{}", lines[0]);
    lines[0].to_string()
}

/// A claims file of one claim with check `check` (JSON text).
fn one(check: &str) -> String {
    format!(
        r#"{{"paper": "x", "claims": [{{"id": "c", "where": "w", "claimed": "t", "check": {check}}}]}}"#
    )
}

fn refused_check(check: &str) -> String {
    let t = tempdir();
    put(t.path(), "c.json", &one(check));
    refused(t.path(), &["--claims", "c.json"])
}

#[test]
fn a_huge_ternary_n_is_refused_before_anything_is_allocated() {
    // n = 10^8 asked for 4.8 GB, u32-max for 206 GB.
    for n in ["100000000", "4294967295", "18446744073709551615"] {
        let e = refused_check(&format!(
            r#"{{"property": "ternary-shape", "shape": "positivity", "beta0": "6", "n": [{n}]}}"#
        ));
        assert!(e.contains("at most"), "{e}");
    }
}

#[test]
fn oversized_lists_files_and_numbers_are_refused() {
    let t = tempdir();
    let d = t.path();
    // A file past the size bound (valid JSON padded with spaces).
    let mut big = one(r#"{"property": "weights-sum"}"#);
    big.push_str(&" ".repeat(2 << 20));
    put(d, "big.json", &big);
    let e = refused(d, &["--claims", "big.json"]);
    assert!(e.contains("limit"), "{e}");
    // A link to /dev/zero reads no more than the bound.
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("/dev/zero", d.join("zero.json")).unwrap();
        refused(d, &["--claims", "zero.json"]);
    }
    // Too many μ values in one claim.
    let many: Vec<String> = (0..300).map(|i| format!("\"{i}/1000\"")).collect();
    let e = refused_check(&format!(
        r#"{{"property": "holder", "m": [0], "n": [0], "mu": {{"values": [{}]}}}}"#,
        many.join(",")
    ));
    assert!(e.contains("at most 256"), "{e}");
    // Too many claims.
    let claim =
        r#"{"id": "c", "where": "w", "claimed": "t", "check": {"property": "weights-sum"}}"#;
    let file = format!(
        r#"{{"paper": "x", "claims": [{}]}}"#,
        vec![claim; 1001].join(",")
    );
    put(d, "many.json", &file);
    let e = refused(d, &["--claims", "many.json"]);
    assert!(e.contains("1001 claims"), "{e}");
    // m past the family's bound.
    let e = refused_check(
        r#"{"property": "continuity", "m": [4000000000], "n": [0], "mu": {"values": ["0.1"]}, "k": {"const": "1"}}"#,
    );
    assert!(e.contains("m = 4000000000"), "{e}");
    // A 200,000-digit μ: refused, and the message shows a few digits only.
    let digits = format!("0.{}", "1".repeat(200_000));
    let e = refused_check(&format!(
        r#"{{"property": "holder", "m": [0], "n": [0], "mu": {{"values": ["{digits}"]}}}}"#
    ));
    assert!(e.len() < 400 && e.contains("longer than"), "{e}");
}

#[test]
fn a_total_work_cap_gives_a_clear_error() {
    // 300 claims of 256 μ each: 76,800 mask analyses of up to 2e8 units.
    let mus: Vec<String> = (0..256).map(|i| format!("\"{i}/4096\"")).collect();
    let claim = format!(
        r#"{{"id": "c", "where": "w", "claimed": "t", "check": {{"property": "holder", "m": [0], "n": [0], "mu": {{"values": [{}]}}}}}}"#,
        mus.join(",")
    );
    let file = format!(
        r#"{{"paper": "x", "claims": [{}]}}"#,
        vec![claim.as_str(); 300].join(",")
    );
    let t = tempdir();
    put(t.path(), "c.json", &file);
    let e = refused(t.path(), &["--claims", "c.json"]);
    assert!(e.contains("capped") && e.contains("--work-budget"), "{e}");
}

#[test]
fn the_work_budget_applies_to_claims() {
    // 8 claims × 256 μ = 2048 analyses: within the cap at 1e7 units each
    // (2e10), past it at 1e9 (2e12). Only the budget differs, so the budget
    // reaches the claims run.
    let mus: Vec<String> = (0..256).map(|i| format!("\"{i}/4096\"")).collect();
    let claim = format!(
        r#"{{"id": "c", "where": "w", "claimed": "t", "check": {{"property": "holder", "m": [0], "n": [0], "mu": {{"values": [{}]}}}}}}"#,
        mus.join(",")
    );
    let file = format!(
        r#"{{"paper": "x", "claims": [{}]}}"#,
        [claim.as_str(); 8].join(",")
    );
    let t = tempdir();
    put(t.path(), "c.json", &file);
    let e = refused(t.path(), &["--claims", "c.json", "--work-budget", "1e9"]);
    assert!(e.contains("capped"), "{e}");
    // A small budget gives wider bounds than the default on the same claim:
    // the claims path computes with the budget it is given.
    let holder = one(
        r#"{"property": "holder", "m": [0], "n": [1], "mu": {"values": ["3/80"]}, "lower": {"const": "3.255"}, "upper": {"const": "3.2603"}}"#,
    );
    put(t.path(), "h.json", &holder);
    let small = ok(
        t.path(),
        &[
            "analyze",
            "--claims",
            "h.json",
            "--json",
            "--work-budget",
            "1e4",
        ],
    );
    let full = ok(t.path(), &["analyze", "--claims", "h.json", "--json"]);
    let computed = |s: &str| {
        let j: serde_json::Value = serde_json::from_str(s).unwrap();
        j["claims"][0]["computed"].as_str().unwrap().to_string()
    };
    assert_ne!(computed(&small.stdout), computed(&full.stdout));
}

#[test]
fn malformed_fields_and_empty_intervals_are_refused() {
    for bound in ["junk", "1/0", "-2/mu"] {
        let e = refused_check(&format!(
            r#"{{"property": "monotone", "m": 1, "n": 0, "mu": {{"values": ["0.5"]}}, "bound": "{bound}"}}"#
        ));
        assert!(e.contains("bound"), "{e}");
    }
    for bound in ["junk", "1/0"] {
        let e = refused_check(&format!(
            r#"{{"property": "inequalities", "bound": "{bound}", "items": []}}"#
        ));
        assert!(e.contains("not a decimal"), "{e}");
    }
    for (kind, lo, hi, word) in [
        ("open", "0.1", "0.1", "empty"),
        ("closed", "1/10", "0.1", "empty"),
        ("open", "0.2", "0.1", "reversed"),
        ("closed", "0.2", "-0.1", "reversed"),
    ] {
        let e = refused_check(&format!(
            r#"{{"property": "continuity", "m": [0], "n": [0], "mu": {{"{kind}": ["{lo}", "{hi}"]}}, "k": {{"const": "0"}}}}"#
        ));
        assert!(e.contains(word), "{kind} {lo} {hi}: {e}");
    }
    let e = refused_check(
        r#"{"property": "inequalities", "bound": "2", "items": [{"label": "(i)", "terms": [["1", 0, 0]], "rel": ">", "gamma": "(1/27, 1/90)"}]}"#,
    );
    assert!(e.contains("reversed"), "{e}");
    let e =
        refused_check(r#"{"property": "holder", "m": [0], "n": [0], "mu": {"values": ["1/0"]}}"#);
    assert!(e.contains("not a decimal"), "{e}");
}

#[test]
fn text_from_a_claims_file_is_escaped_and_cut() {
    // ESC/CSI, OSC (title-setting), CR, a bidi override, and a long title.
    let nasty = r"\u001b[31mred\u001b]0;owned\u0007\rover\u202eevil\u2066";
    let file = format!(
        r#"{{"paper": "{nasty}", "title": "{long}", "claims": [{{"id": "{nasty}", "where": "{nasty}", "claimed": "{nasty}", "check": {{"property": "weights-sum"}}}}]}}"#,
        long = "t".repeat(5000)
    );
    let t = tempdir();
    put(t.path(), "c.json", &file);
    for json in [false, true] {
        let mut args = vec!["--claims", "c.json"];
        if json {
            args.push("--json");
        }
        let o = analyze(t.path(), &args);
        assert_eq!(o.code, Some(0), "{}", o.stderr);
        for bad in ['\u{1b}', '\r', '\u{7}', '\u{202e}', '\u{2066}'] {
            assert!(!o.stdout.contains(bad), "{bad:?} reached the output");
        }
        // The escaped forms are there (JSON escapes the backslash again).
        assert!(o.stdout.contains("u{1b}[31mred"), "{}", o.stdout);
        assert!(o.stdout.contains("u{202e}evil"), "{}", o.stdout);
        // The 5000-character title is cut.
        assert!(!o.stdout.contains(&"t".repeat(400)));
        assert!(o.stdout.len() < 4000, "{} bytes", o.stdout.len());
    }
    // A failing inequality repeats its label in the verdict: escaped too.
    put(
        t.path(),
        "l.json",
        &one(&format!(
            r#"{{"property": "inequalities", "bound": "2", "items": [{{"label": "{nasty}", "terms": [["-1", 0, 0]], "rel": ">", "gamma": "(1/90, 1/27)"}}]}}"#
        )),
    );
    let o = analyze(t.path(), &["--claims", "l.json"]);
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(o.stdout.contains("CONTRADICTED"), "{}", o.stdout);
    for bad in ['\u{1b}', '\r', '\u{7}', '\u{202e}', '\u{2066}'] {
        assert!(!o.stdout.contains(bad), "{bad:?} reached the output");
    }
}
