//! SIGINT, SIGTERM and SIGHUP during a streamed write:
//! the real binary, a real signal mid-stream, then no temporary may remain,
//! the old output must be intact and the exit status the shell's 128 + N.

use crate::support::cli_support;

use cli_support::*;
use std::fs;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The temporaries of `big.npy` in `dir` (named `.big.npy.subdiv-tmp-…`).
fn temporaries(dir: &Path) -> Vec<(String, u64)> {
    fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with(".big.npy.subdiv-")
                .then(|| (name, e.metadata().map(|m| m.len()).unwrap_or(0)))
        })
        .collect()
}

fn interrupt_stream(signal: i32, code: i32) {
    let t = tempdir();
    let d = t.path();
    fs::write(d.join("big.npy"), "OLD OUTPUT").unwrap();
    let input = format!("{}/assets/table5.csv", env!("CARGO_MANIFEST_DIR"));
    // A 1.26 GB stream: it cannot finish in the moment it takes to signal it.
    let mut child = Command::new(env!("CARGO_BIN_EXE_subdiv"))
        .args([
            "refine",
            "--grid",
            "--input",
            &input,
            "--levels",
            "12",
            "--memory-budget",
            "16000000",
            "--output",
            "big.npy",
            "--backend",
            "cpu",
        ])
        .current_dir(d)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the temporary exists and holds data: the stream is under way.
    let start = Instant::now();
    loop {
        if temporaries(d).iter().any(|(_, len)| *len > 1 << 20) {
            break;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the job ended before it could be signalled"
        );
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no temporary appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    // SAFETY: kill has no memory-safety preconditions; the pid is our child's.
    assert_eq!(unsafe { libc::kill(child.id() as i32, signal) }, 0);
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(code),
        "signal {signal}: {:?}, stderr {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(temporaries(d), vec![], "signal {signal} left a temporary");
    assert_eq!(fs::read_to_string(d.join("big.npy")).unwrap(), "OLD OUTPUT");
}

#[test]
fn sigint_mid_stream_removes_the_temporary() {
    interrupt_stream(libc::SIGINT, 130);
}

#[test]
fn sigterm_mid_stream_removes_the_temporary() {
    interrupt_stream(libc::SIGTERM, 143);
}

#[test]
fn sighup_mid_stream_removes_the_temporary() {
    interrupt_stream(libc::SIGHUP, 129);
}
