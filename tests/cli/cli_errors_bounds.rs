//! Bounds through the `subdiv` binary: every read is
//! bounded (`/dev/zero`, sparse files, endless stdin, trailing bytes), every
//! argument is checked before any work, and input echoed in a message is a
//! short excerpt with control characters escaped. Each case must fail fast:
//! none reads more than a few tens of MiB.

use crate::support::cli_support;
use cli_support::*;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

/// The bytes of a little-endian f64 `.npy` file of `shape` holding `values`.
fn npy_bytes(shape: &[u64], values: &[f64]) -> Vec<u8> {
    use npyz::WriterBuilder;
    let mut buf = Vec::new();
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(shape)
        .writer(&mut buf)
        .begin_nd()
        .unwrap();
    w.extend(values.iter().copied()).unwrap();
    w.finish().unwrap();
    buf
}

#[test]
fn dev_zero_as_any_input_is_refused_after_a_bounded_read() {
    let d = tempdir();
    for name in ["z.npy", "z.csv", "m.json"] {
        std::os::unix::fs::symlink("/dev/zero", d.path().join(name)).unwrap();
    }
    fails(
        d.path(),
        &args(&["--input", "z.npy", "--output", "o.npy"]),
        &["z.npy", "magic"],
    );
    // NUL bytes and no newline: the line bound (16 MiB) ends the read.
    fails(
        d.path(),
        &args(&["--input", "z.csv", OUT[0], OUT[1]]),
        &["z.csv", "line 1", "longer than the limit", "16777216"],
    );
    let input = put(d.path(), "in.csv", &curve_csv(8));
    fails(
        d.path(),
        &args(&[
            "--scheme", "custom", "--mask", "m.json", "--input", &input, OUT[0], OUT[1],
        ]),
        &[
            "m.json",
            "limit",
            &subdiv::custom::MAX_MASK_BYTES.to_string(),
        ],
    );
}

/// A version 1.0 `.npy` header for little-endian f64 data of `shape`, no data.
fn npy_header(shape: &[u64]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(u64::to_string).collect();
    let mut h = format!(
        "{{'descr': '<f8', 'fortran_order': False, 'shape': ({},), }}",
        dims.join(", ")
    );
    while (10 + h.len() + 1) % 64 != 0 {
        h.push(' ');
    }
    h.push('\n');
    let mut b = b"\x93NUMPY\x01\x00".to_vec();
    b.extend_from_slice(&(h.len() as u16).to_le_bytes());
    b.extend_from_slice(h.as_bytes());
    b
}

#[test]
fn sparse_npy_files_are_checked_before_their_data_is_read() {
    // The big files live outside the run's directory, which `fails` reads
    // back in full to prove it unchanged.
    let d = tempdir();
    let big = tempdir();
    let at = |name: &str| big.path().join(name).to_str().unwrap().to_string();
    // 2 GiB of holes without the magic
    let f = std::fs::File::create(at("sparse.npy")).unwrap();
    f.set_len(2 << 30).unwrap();
    fails(
        d.path(),
        &args(&["--input", &at("sparse.npy"), "--output", "o.npy"]),
        &["magic"],
    );
    // a valid 4-element array followed by 2 GiB of junk
    let mut bytes = npy_bytes(&[4], &[1.0, 2.0, 3.0, 4.0]);
    let valid = bytes.len() as u64;
    std::fs::write(at("junk.npy"), &bytes).unwrap();
    let f = std::fs::OpenOptions::new()
        .write(true)
        .open(at("junk.npy"))
        .unwrap();
    f.set_len(valid + (2 << 30)).unwrap();
    drop(f);
    fails(
        d.path(),
        &args(&["--input", &at("junk.npy"), "--output", "o.npy"]),
        &["junk.npy", &format!("{} bytes follow", 2u64 << 30), "(4,)"],
    );
    // a little junk is as wrong as a lot
    bytes.extend_from_slice(b"junk");
    std::fs::write(d.path().join("tail.npy"), &bytes).unwrap();
    fails(
        d.path(),
        &args(&["--input", "tail.npy", "--output", "o.npy"]),
        &["4 bytes follow", "nothing after it"],
    );
    // a header that declares far more than the file holds: no allocation
    std::fs::write(d.path().join("short.npy"), npy_header(&[1 << 27, 2])).unwrap();
    fails(
        d.path(),
        &args(&["--input", "short.npy", "--output", "o.npy"]),
        &["cut short", "2147483648 bytes"],
    );
    // and one over the input limit is refused from its header alone
    std::fs::write(d.path().join("huge.npy"), npy_header(&[1 << 20, 1 << 10])).unwrap();
    fails(
        d.path(),
        &args(&["--grid", "--input", "huge.npy", "--output", "o.npy"]),
        &["(1048576, 1024)", "limit for an input"],
    );
}

/// Runs `subdiv refine --input - …` feeding `stdin` from a thread (the
/// child may stop reading early; a broken pipe is expected then).
fn run_stdin(
    dir: &Path,
    args: &[&str],
    feed: impl FnOnce(&mut dyn Write) + Send + 'static,
) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_subdiv"))
        .args(args)
        .env("SUBDIV_BACKEND", "reference")
        .current_dir(dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let t = std::thread::spawn(move || feed(&mut stdin));
    let out = child.wait_with_output().unwrap();
    let _ = t.join();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn endless_stdin_is_bounded() {
    let d = tempdir();
    // one line that never ends
    let (code, err) = run_stdin(d.path(), &["refine", "--input", "-", OUT[0], OUT[1]], |w| {
        let chunk = vec![b'1'; 1 << 20];
        for _ in 0..64 {
            if w.write_all(&chunk).is_err() {
                return;
            }
        }
    });
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("<stdin>") && err.contains("longer than the limit"),
        "{err}"
    );
    assert!(!d.path().join("out.csv").exists());
}

#[test]
fn input_echoed_in_messages_is_short_and_escaped() {
    let d = tempdir();
    // a 4 MB cell
    let big = format!("1,2\n3,{}\n", "x".repeat(4 << 20));
    let f = put(d.path(), "big.csv", &big);
    let line = fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &[
            "line 2, column 2",
            "not a number",
            &format!("({} bytes)", 4 << 20),
        ],
    );
    assert!(line.len() < 300, "{} bytes: {line}", line.len());
    // NUL and an ANSI escape reach the terminal escaped
    let f = put(d.path(), "esc.csv", "1,2\n3,\u{1b}[31mred\u{0}\n");
    let line = fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["\\u{1b}[31mred\\u{0}"],
    );
    assert!(!line.chars().any(char::is_control), "{line:?}");
    // in a mask file's strings and in arguments too
    let input = put(d.path(), "in.csv", &curve_csv(8));
    let m = put(
        d.path(),
        "m.json",
        "{\"arity\": 2, \"mask\": {\"lo\": 0, \"coeffs\": [\"\\u001b[2J\", 1]}}",
    );
    let line = fails(
        d.path(),
        &args(&[
            "--scheme", "custom", "--mask", &m, "--input", &input, OUT[0], OUT[1],
        ]),
        &["coeffs[0]", "\\u{1b}[2J"],
    );
    assert!(!line.chars().any(char::is_control), "{line:?}");
    let long_mu = format!("\u{1b}{}", "9".repeat(100_000));
    let line = fails(
        d.path(),
        &args(&["--mu", &long_mu, "--input", &input, OUT[0], OUT[1]]),
        &["mu"],
    );
    assert!(
        line.len() < 400 && !line.chars().any(char::is_control),
        "{line:?}"
    );
}

#[test]
fn bench_arguments_are_checked_before_any_work() {
    let d = tempdir();
    for (flag, v, needle) in [
        ("--samples", "1000000000000", "samples"),
        ("--samples", "1", "samples"),
        ("--runs", "0", "runs"),
        ("--runs", "1000000000", "runs"),
        ("--threads", "0", "threads"),
        ("--workload", "W9", "W9"),
    ] {
        let mut a = vec!["bench", "--workload", "W1", "--backend", "cpu", "--quick"];
        if flag != "--runs" {
            a.extend(["--runs", "1"]);
        }
        // the workload list grows: W1,W9, and W9 is refused before W1 runs
        a.extend([flag, v]);
        fails(d.path(), &a, &[needle]);
    }
}

#[test]
fn render_and_analyze_arguments_are_checked_first() {
    let d = tempdir();
    let input = put(d.path(), "in.csv", &curve_csv(8));
    for (flag, v) in [("--azimuth", "nan"), ("--elevation", "inf")] {
        fails(
            d.path(),
            &["render", "--input", &input, "--output", "c.png", flag, v],
            &[&flag[2..], "finite"],
        );
    }
    fails(
        d.path(),
        &[
            "render",
            "--input",
            &input,
            "--output",
            "c.png",
            "--overlay",
            "P(1,0,1/1o)",
        ],
        &["overlay", "mu", "1/1o"],
    );
    fails(
        d.path(),
        &[
            "render",
            "--input",
            &input,
            "--output",
            "c.png",
            "--overlay-mu",
            "0,1/0",
        ],
        &["overlay-mu", "entry 2"],
    );
    fails(
        d.path(),
        &[
            "refine",
            "--input",
            &input,
            OUT[0],
            OUT[1],
            "--memory-budget",
            "0",
        ],
        &["memory-budget"],
    );
    fails(d.path(), &["analyze", "--mu", "1/0"], &["mu"]);
}
