//! Helpers shared by the `cli_*` integration tests: run the real binary in a
//! fresh temporary directory and inspect what it left there.
#![allow(dead_code)]

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The outcome of one `subdiv` run.
pub struct Run {
    pub code: Option<i32>,
    pub stdout: String,
    pub stderr: String,
}

/// Runs `subdiv args…` with `dir` as the working directory. These tests check
/// exact f64 results, so they run on the f64 reference (`SUBDIV_BACKEND=reference`)
/// unless `args` name a `--backend`.
pub fn run(dir: &Path, args: &[&str]) -> Run {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_subdiv"));
    if !args.contains(&"--backend") {
        cmd.env("SUBDIV_BACKEND", "reference");
    }
    let out = cmd
        .args(args)
        .current_dir(dir)
        .output()
        .expect("the subdiv binary runs");
    Run {
        code: out.status.code(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Every file and directory below `dir`, relative to it.
pub fn tree(dir: &Path) -> BTreeSet<PathBuf> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeSet<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            out.insert(p.strip_prefix(root).unwrap().to_path_buf());
            if p.is_dir() {
                walk(root, &p, out);
            }
        }
    }
    let mut out = BTreeSet::new();
    walk(dir, dir, &mut out);
    out
}

/// Runs `args` in `dir`, expects success, and returns stdout.
pub fn ok(dir: &Path, args: &[&str]) -> Run {
    let r = run(dir, args);
    assert_eq!(
        r.code,
        Some(0),
        "subdiv {args:?} failed:\nstdout: {}\nstderr: {}",
        r.stdout,
        r.stderr
    );
    r
}

/// Runs `args` in `dir` and checks the failure contract: exit status 2, stdout
/// empty, stderr exactly one line `error: …` that contains every string in
/// `needles` (case-insensitively), and nothing added to or changed in `dir`.
/// Returns the error line.
pub fn fails(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let before = tree(dir);
    let contents: Vec<(PathBuf, Vec<u8>)> = before
        .iter()
        .filter(|p| dir.join(p).is_file())
        .map(|p| (p.clone(), std::fs::read(dir.join(p)).unwrap()))
        .collect();
    let r = run(dir, args);
    assert_eq!(
        r.code,
        Some(2),
        "subdiv {args:?}: expected exit 2, stderr: {}",
        r.stderr
    );
    assert!(
        r.stdout.is_empty(),
        "subdiv {args:?}: stdout not empty: {}",
        r.stdout
    );
    let lines: Vec<&str> = r.stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "subdiv {args:?}: stderr is not one line: {:?}",
        r.stderr
    );
    let line = lines[0];
    assert!(line.starts_with("error: "), "{line}");
    assert!(!line.contains("panicked"), "{line}");
    let lower = line.to_lowercase();
    for n in needles {
        assert!(
            lower.contains(&n.to_lowercase()),
            "subdiv {args:?}: error line lacks {n:?}: {line}"
        );
    }
    assert_eq!(tree(dir), before, "subdiv {args:?} left files behind");
    for (p, bytes) in contents {
        assert_eq!(
            std::fs::read(dir.join(&p)).unwrap(),
            bytes,
            "{} changed",
            p.display()
        );
    }
    line.to_string()
}

/// A fresh temporary directory.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary directory")
}

/// Writes `text` to `dir/name` and returns the name (for argument lists).
pub fn put(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// CSV text of rows of numbers, written with Rust's shortest round-trip `{:?}`.
pub fn csv_rows(rows: &[Vec<f64>]) -> String {
    rows.iter()
        .map(|r| {
            r.iter()
                .map(|v| format!("{v:?}"))
                .collect::<Vec<_>>()
                .join(",")
                + "\n"
        })
        .collect()
}

/// Writes an f64 `.npy` file of `shape` (C order).
pub fn put_npy(dir: &Path, name: &str, shape: &[u64], values: &[f64]) -> String {
    use npyz::WriterBuilder;
    let f = std::fs::File::create(dir.join(name)).unwrap();
    let mut w = npyz::WriteOptions::<f64>::new()
        .default_dtype()
        .shape(shape)
        .writer(std::io::BufWriter::new(f))
        .begin_nd()
        .unwrap();
    w.extend(values.iter().copied()).unwrap();
    w.finish().unwrap();
    name.to_string()
}

/// Reads an `.npy` file written by subdiv: (shape, values in C order).
pub fn get_npy(path: &Path) -> (Vec<u64>, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap();
    let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
    let shape = npy.shape().to_vec();
    assert_eq!(npy.order(), npyz::Order::C);
    (shape, npy.into_vec::<f64>().unwrap())
}

/// Reads a CSV file written by subdiv: one `Vec` per line.
pub fn get_csv(path: &Path) -> Vec<Vec<f64>> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .map(|l| l.split(',').map(|c| c.parse::<f64>().unwrap()).collect())
        .collect()
}

/// `n` points of a gently curved planar curve, as CSV.
pub fn curve_csv(n: usize) -> String {
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let t = i as f64;
            vec![t, (0.3 * t).sin() + 0.01 * t * t]
        })
        .collect();
    csv_rows(&rows)
}

/// A `rows × cols` scalar grid as CSV.
pub fn grid_csv(rows: usize, cols: usize) -> String {
    let r: Vec<Vec<f64>> = (0..rows)
        .map(|i| {
            (0..cols)
                .map(|j| (i * cols + j) as f64 * 0.5 + 1.0)
                .collect()
        })
        .collect();
    csv_rows(&r)
}

/// `--output out.csv`.
pub const OUT: [&str; 2] = ["--output", "out.csv"];

/// `refine` followed by `extra`.
pub fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["refine"];
    v.extend_from_slice(extra);
    v
}

/// The shape in the header of the `.npy` file at `path`, read from the
/// header's text alone (the data are not read, so the file may be large).
pub fn npy_header_shape(path: &Path) -> Vec<u64> {
    use std::io::Read;
    let mut head = vec![0u8; 4096];
    let mut f = std::fs::File::open(path).unwrap();
    let n = f.read(&mut head).unwrap();
    head.truncate(n);
    assert_eq!(
        &head[..6],
        b"\x93NUMPY",
        "{} is not an .npy file",
        path.display()
    );
    let len = u16::from_le_bytes([head[8], head[9]]) as usize;
    let text = std::str::from_utf8(&head[10..10 + len]).unwrap();
    let at = text.find("'shape': (").expect("a shape in the header") + "'shape': (".len();
    let tuple = &text[at..at + text[at..].find(')').unwrap()];
    tuple
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect()
}

/// One run of the binary with its peak resident memory.
pub struct Measured {
    /// Exit status, stdout and stderr, as [`run`] gives them.
    pub run: Run,
    /// The binary's peak resident set size in bytes.
    pub peak_rss: u64,
}

/// Runs `subdiv args…` in `dir` (on `SUBDIV_BACKEND=reference` unless
/// `args` name a `--backend`), with `stdin` as its standard input when
/// given, and measures its peak RSS with GNU time (`/usr/bin/time -f %M`),
/// which forks the binary from its own small process. (A child forked
/// from the test process itself would count the test process's resident
/// pages at the fork in its `ru_maxrss`.)
#[cfg(target_os = "linux")]
pub fn run_measured(dir: &Path, args: &[&str], stdin: Option<std::process::Stdio>) -> Measured {
    use std::process::Stdio;
    let rss_path = dir.join(".measured.rss");
    let time = Path::new("/usr/bin/time");
    assert!(
        time.exists(),
        "the memory tests need GNU time at /usr/bin/time (apt-get install time)"
    );
    let mut cmd = Command::new(time);
    if !args.contains(&"--backend") {
        cmd.env("SUBDIV_BACKEND", "reference");
    }
    cmd.args(["-f", "%M", "-o"])
        .arg(&rss_path)
        .arg(env!("CARGO_BIN_EXE_subdiv"))
        .args(args)
        .current_dir(dir)
        .stdin(stdin.unwrap_or_else(Stdio::null));
    let out = cmd.output().expect("/usr/bin/time runs the subdiv binary");
    let report = std::fs::read_to_string(&rss_path).expect("GNU time's report");
    let _ = std::fs::remove_file(&rss_path);
    // The last line is the KiB; a line before it may note a non-zero exit.
    let kib: u64 = report
        .lines()
        .last()
        .and_then(|l| l.trim().parse().ok())
        .unwrap_or_else(|| panic!("GNU time's report: {report:?}"));
    Measured {
        run: Run {
            code: out.status.code(),
            stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
            stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        },
        peak_rss: kib * 1024,
    }
}

/// The peak RSS of `subdiv --version`, the binary's own resident floor
/// (code, allocator, thread stacks), to which the tests add a job's bound.
#[cfg(target_os = "linux")]
pub fn baseline_rss(dir: &Path) -> u64 {
    run_measured(dir, &["--version"], None).peak_rss
}
