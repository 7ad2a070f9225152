//! A failed allocation is one `error:` line and exit status 2, never an
//! abort: the real binary under an address-space limit (`ulimit -v`, set by
//! `sh` before `exec`), on a job the size checks allow but the limit does not.

use crate::support::cli_support::*;
use std::fs;
use std::process::Command;

#[cfg(unix)]
#[test]
fn out_of_memory_is_one_error_line_and_status_2() {
    let t = tempdir();
    let d = t.path();
    fs::write(d.join("c4.csv"), "0\n1\n3\n2\n").unwrap();
    fs::write(d.join("o.npy"), "OLD OUTPUT").unwrap();
    // 4 points × 2^26 = 2^28 values (2 GiB of f64): within the in-memory
    // limit, beyond the 1 GiB of address space the run gets.
    let script = format!(
        "ulimit -v 1048576 && exec {} refine --input c4.csv --levels 26 --backend cpu --output o.npy",
        env!("CARGO_BIN_EXE_subdiv")
    );
    let out = Command::new("sh")
        .args(["-c", &script])
        .current_dir(d)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{stderr}");
    assert!(lines[0].starts_with("error: out of memory"), "{stderr}");
    // The old output is intact and no temporary is left beside it.
    assert_eq!(fs::read(d.join("o.npy")).unwrap(), b"OLD OUTPUT");
    let names: Vec<String> = fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}
