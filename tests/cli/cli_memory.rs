//! What a run holds in memory and the shapes it writes, measured from
//! outside: peak RSS of the real binary (`wait4`'s `ru_maxrss`) against a
//! bound derived from `--memory-budget`, and `.npy` shapes read from the
//! files' headers.

use crate::support::cli_support::*;

/// A streamed D = 1 curve keeps the in-memory layout `(points, 1)`: the
/// header does not depend on the output's size or on the budget.
#[test]
fn streamed_scalar_curve_keeps_its_shape() {
    let t = tempdir();
    let d = t.path();
    let values: Vec<f64> = (0..50).map(|i| (i as f64 * 0.7).sin()).collect();
    put_npy(d, "a1.npy", &[50], &values);
    for backend in ["cpu", "reference"] {
        let base = [
            "refine",
            "--input",
            "a1.npy",
            "--levels",
            "3",
            "--backend",
            backend,
        ];
        ok(d, &[&base[..], &["--output", "whole.npy"]].concat());
        let r = ok(
            d,
            &[
                &base[..],
                &["--output", "streamed.npy", "--memory-budget", "2000"],
            ]
            .concat(),
        );
        assert!(r.stderr.contains("streamed"), "{backend}: {}", r.stderr);
        assert_eq!(
            npy_header_shape(&d.join("whole.npy")),
            vec![400, 1],
            "{backend}"
        );
        assert_eq!(
            npy_header_shape(&d.join("streamed.npy")),
            vec![400, 1],
            "{backend}"
        );
        assert_eq!(
            get_npy(&d.join("streamed.npy")).1,
            get_npy(&d.join("whole.npy")).1
        );
    }
    // A scalar grid stays (rows, cols) either way.
    put(d, "g.csv", &grid_csv(4, 5));
    let g = [
        "refine",
        "--grid",
        "--input",
        "g.csv",
        "--levels",
        "2",
        "--backend",
        "cpu",
    ];
    ok(d, &[&g[..], &["--output", "gw.npy"]].concat());
    ok(
        d,
        &[&g[..], &["--output", "gs.npy", "--memory-budget", "2000"]].concat(),
    );
    assert_eq!(npy_header_shape(&d.join("gw.npy")), vec![16, 20]);
    assert_eq!(npy_header_shape(&d.join("gs.npy")), vec![16, 20]);
}

/// Slack over a run's budget for what no budget covers: the writer's
/// 1 MiB buffer, the worker threads' stacks, the allocator's arenas.
#[cfg(target_os = "linux")]
const SLACK: u64 = 16 << 20;

/// The `N` of "needs at least N bytes" in an error line.
fn needed(line: &str) -> u64 {
    let at = line
        .find("needs at least ")
        .expect("a floor in the message")
        + 15;
    line[at..].split(' ').next().unwrap().parse().unwrap()
}

/// The reference (like the fast CPU backend) streams a curve under its
/// budget: 16 MB for a 128 MiB output, so a whole-output run would show.
#[cfg(target_os = "linux")]
#[test]
fn streams_stay_within_the_budget_on_every_cpu_backend() {
    let t = tempdir();
    let d = t.path();
    put(d, "c4.csv", "0\n1\n3\n2\n");
    let base = baseline_rss(d);
    let budget = 16_000_000u64;
    for backend in ["reference", "cpu"] {
        let m = run_measured(
            d,
            &[
                "refine",
                "--input",
                "c4.csv",
                "--levels",
                "22",
                "--memory-budget",
                "16000000",
                "--output",
                "o.npy",
                "--backend",
                backend,
            ],
            None,
        );
        assert_eq!(m.run.code, Some(0), "{backend}: {}", m.run.stderr);
        assert!(
            m.run
                .stderr
                .contains("streamed in tiles under 16000000 bytes"),
            "{}",
            m.run.stderr
        );
        assert_eq!(npy_header_shape(&d.join("o.npy")), vec![4 << 22, 1]);
        assert!(
            m.peak_rss <= base + budget + SLACK,
            "{backend}: peak RSS {} over {} + {budget} + {SLACK}",
            m.peak_rss,
            base
        );
    }
}

/// `--all-levels` keeps every level in memory: under a budget they do not
/// fit, the job is refused up front in one line (memory stays small, no
/// file is left); under one they fit, it runs.
#[cfg(target_os = "linux")]
#[test]
fn all_levels_over_the_budget_are_refused_up_front() {
    let t = tempdir();
    let d = t.path();
    put(d, "c4.csv", "0\n1\n3\n2\n");
    let base = baseline_rss(d);
    let job = [
        "refine",
        "--input",
        "c4.csv",
        "--all-levels",
        "lv",
        "--output",
        "o.npy",
    ];
    for backend in ["reference", "cpu"] {
        let m = run_measured(
            d,
            &[
                &job[..],
                &[
                    "--levels",
                    "22",
                    "--memory-budget",
                    "16000000",
                    "--backend",
                    backend,
                ],
            ]
            .concat(),
            None,
        );
        assert_eq!(m.run.code, Some(2), "{}", m.run.stderr);
        let lines: Vec<&str> = m.run.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{}", m.run.stderr);
        assert!(
            lines[0].starts_with("error: memory budget of 16000000 bytes"),
            "{}",
            lines[0]
        );
        assert!(lines[0].contains("every level"), "{}", lines[0]);
        // 4 points and every level up to 2^24 points, f64.
        assert_eq!(
            needed(lines[0]),
            (4 + (8..=(4 << 22))
                .step_by(1)
                .filter(|n: &u64| n.is_power_of_two())
                .sum::<u64>())
                * 8
        );
        assert!(
            m.peak_rss <= base + SLACK,
            "{backend}: peak RSS {}",
            m.peak_rss
        );
        assert!(!d.join("lv").exists() && !d.join("o.npy").exists());
    }
    let fits = (4 + (8..=4096u64).filter(|n| n.is_power_of_two()).sum::<u64>()) * 8;
    let r = ok(
        d,
        &[
            &job[..],
            &["--levels", "10", "--memory-budget", &fits.to_string()],
        ]
        .concat(),
    );
    assert_eq!(r.stderr.lines().count(), 11, "{}", r.stderr);
    fails(
        d,
        &[
            &job[..],
            &["--levels", "10", "--memory-budget", &(fits - 1).to_string()],
        ]
        .concat(),
        &["needs at least", "every level"],
    );
}

/// An `.npy` input over the budget is refused from its header, before its
/// data are read; one within it is read without copies of the file.
#[cfg(target_os = "linux")]
#[test]
fn npy_input_is_checked_against_the_budget_before_it_is_read() {
    let t = tempdir();
    let d = t.path();
    let n = 5_000_000usize; // 40 MB of f64
    let values: Vec<f64> = (0..n).map(|i| (i % 1000) as f64).collect();
    put_npy(d, "big.npy", &[n as u64, 1], &values);
    drop(values);
    let base = baseline_rss(d);
    let m = run_measured(
        d,
        &[
            "refine",
            "--input",
            "big.npy",
            "--levels",
            "1",
            "--memory-budget",
            "4000000",
            "--output",
            "o.npy",
            "--backend",
            "cpu",
        ],
        None,
    );
    assert_eq!(m.run.code, Some(2), "{}", m.run.stderr);
    let lines: Vec<&str> = m.run.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{}", m.run.stderr);
    assert!(
        lines[0].starts_with("error: memory budget of 4000000 bytes is too small"),
        "{}",
        lines[0]
    );
    // The plan's floor, from the header's shape: at least the input as f64.
    assert!(needed(lines[0]) >= n as u64 * 8, "{}", lines[0]);
    assert!(
        m.peak_rss <= base + 4_000_000 + SLACK,
        "peak RSS {}",
        m.peak_rss
    );
    // --levels 0 holds the input and its copy, the output: 2 × 40 MB.
    let m = run_measured(
        d,
        &[
            "refine",
            "--input",
            "big.npy",
            "--levels",
            "0",
            "--output",
            "o.npy",
            "--backend",
            "cpu",
        ],
        None,
    );
    assert_eq!(m.run.code, Some(0), "{}", m.run.stderr);
    assert_eq!(npy_header_shape(&d.join("o.npy")), vec![n as u64, 1]);
    let file = std::fs::metadata(d.join("big.npy")).unwrap().len();
    assert!(
        m.peak_rss <= base + 2 * file + SLACK,
        "peak RSS {} for a {file}-byte input",
        m.peak_rss
    );
}

/// An endless CSV on stdin under a budget stops as soon as its values
/// exceed the budget, holding no more than it.
#[cfg(target_os = "linux")]
#[test]
fn endless_stdin_stops_at_the_budget() {
    use std::process::{Command, Stdio};
    let t = tempdir();
    let d = t.path();
    let base = baseline_rss(d);
    let endless = |budget: &str| {
        let mut yes = Command::new("yes")
            .arg("1")
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let pipe = Stdio::from(yes.stdout.take().unwrap());
        let args = [
            "refine",
            "--input",
            "-",
            "--memory-budget",
            budget,
            "--backend",
            "cpu",
        ];
        let m = run_measured(d, &args, Some(pipe));
        let _ = yes.kill();
        let _ = yes.wait();
        assert_eq!(m.run.code, Some(2), "{}", m.run.stderr);
        assert!(m.run.stdout.is_empty());
        let lines: Vec<&str> = m.run.stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{}", m.run.stderr);
        let start = format!("error: memory budget of {budget} bytes is too small");
        assert!(lines[0].starts_with(&start), "{}", lines[0]);
        (needed(lines[0]), m.peak_rss)
    };
    // The read stops at the first line past 16 MB of values.
    let (need, rss) = endless("16000000");
    assert_eq!(need, 16_000_008);
    assert!(rss <= base + 16_000_000 + SLACK, "peak RSS {rss}");
    // Under a budget of fewer values than a budgeted read always takes
    // (2^20, so that small inputs meet the job's own floor), it stops there.
    let (need, rss) = endless("1000");
    assert_eq!(need, ((1 << 20) + 1) * 8);
    assert!(rss <= base + (8 << 20) + SLACK, "peak RSS {rss}");
}

/// One floor for every CPU backend (the GPU's half is in `gpu::cli_gpu`):
/// at the floor the reference and the fast CPU backend both run, one byte
/// below both refuse with the same line.
#[test]
fn every_backend_has_the_same_budget_floor() {
    let t = tempdir();
    let d = t.path();
    put(d, "g42.csv", "1,2\n3,4\n5,6\n7,8\n");
    put(d, "c4.csv", "0\n1\n3\n2\n");
    let jobs: [&[&str]; 4] = [
        &[
            "--grid", "--m", "3", "--n", "3", "--mu", "-3/32", "--levels", "4", "--input",
            "g42.csv",
        ],
        &[
            "--grid",
            "--m",
            "3",
            "--n",
            "3",
            "--mu",
            "-3/32",
            "--levels",
            "4",
            "--input",
            "g42.csv",
            "--no-fuse",
            "--no-separable",
        ],
        &[
            "--grid",
            "--scheme",
            "ternary",
            "--levels",
            "3",
            "--boundary",
            "reflect",
            "--input",
            "g42.csv",
        ],
        &[
            "--levels",
            "9",
            "--boundary",
            "extrapolate",
            "--m",
            "4",
            "--input",
            "c4.csv",
        ],
    ];
    for job in jobs {
        let with = |budget: u64, backend: &str, out: &str| -> Vec<String> {
            let mut v: Vec<String> = ["refine"]
                .iter()
                .chain(job)
                .map(|s| s.to_string())
                .collect();
            v.extend([
                "--memory-budget".into(),
                budget.to_string(),
                "--output".into(),
                out.into(),
            ]);
            v.extend(["--backend".into(), backend.into()]);
            v
        };
        let strs = |v: &[String]| {
            v.iter()
                .map(String::as_str)
                .collect::<Vec<_>>()
                .join("\u{0}")
        };
        // A CSV input is refused while it is read once its values exceed
        // the budget (a first, smaller floor): follow the messages up.
        let mut floor = 1;
        loop {
            let probe = with(floor, "cpu", "o.npy");
            let line = fails(
                d,
                &strs(&probe).split('\u{0}').collect::<Vec<_>>(),
                &["needs at least"],
            );
            if needed(&line) == floor {
                break;
            }
            floor = needed(&line);
            let probe = with(floor, "cpu", "o.npy");
            if run(d, &strs(&probe).split('\u{0}').collect::<Vec<_>>()).code == Some(0) {
                break;
            }
        }
        let mut refusals = Vec::new();
        for backend in ["reference", "cpu"] {
            let out = format!("{backend}.npy");
            let a = with(floor, backend, &out);
            ok(d, &strs(&a).split('\u{0}').collect::<Vec<_>>());
            let a = with(floor - 1, backend, "x.npy");
            refusals.push(fails(
                d,
                &strs(&a).split('\u{0}').collect::<Vec<_>>(),
                &["needs at least"],
            ));
        }
        assert_eq!(refusals[0], refusals[1], "{job:?}");
        assert!(
            refusals[0].contains(&format!("needs at least {floor} bytes")),
            "{}",
            refusals[0]
        );
        let (r, c) = (
            get_npy(&d.join("reference.npy")),
            get_npy(&d.join("cpu.npy")),
        );
        assert_eq!(r.0, c.0, "{job:?}");
        let scale = r.1.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (a, b) in r.1.iter().zip(&c.1) {
            assert!((a - b).abs() <= 1e-12 * scale, "{job:?}: {a} vs {b}");
        }
    }
}

/// `analyze --input` keeps every level of its shape check: one that would
/// not fit is refused before any refinement, and the level count it
/// advises runs.
#[cfg(target_os = "linux")]
#[test]
fn analyze_refuses_a_shape_check_too_large_up_front() {
    let t = tempdir();
    let d = t.path();
    let sq: String = (0..1000).map(|i| format!("{}\n", i * i)).collect();
    put(d, "sq.txt", &sq);
    let base = baseline_rss(d);
    let job = [
        "analyze", "--scheme", "ternary", "--input", "sq.txt", "--levels",
    ];
    let m = run_measured(d, &[&job[..], &["12"]].concat(), None);
    assert_eq!(m.run.code, Some(2), "{}", m.run.stderr);
    let lines: Vec<&str> = m.run.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{}", m.run.stderr);
    assert!(
        lines[0].starts_with("error: invalid parameter levels = 12"),
        "{}",
        lines[0]
    );
    assert!(m.peak_rss <= base + SLACK, "peak RSS {}", m.peak_rss);
    // 1000·3^k points at level k: 9 levels hold 29,524,000 values in all,
    // within 2^25; 10 levels would hold 88,573,000.
    assert!(lines[0].contains("--levels 9 or fewer"), "{}", lines[0]);
    ok(d, &[&job[..], &["9"]].concat());
    fails(d, &[&job[..], &["10"]].concat(), &["--levels 9 or fewer"]);
}

/// `--all-levels` past the in-memory limit says what works instead of
/// suggesting `--memory-budget`, which cannot stream every level.
#[test]
fn all_levels_too_large_gives_advice_that_works() {
    let t = tempdir();
    let d = t.path();
    put(d, "c4.csv", "0\n1\n3\n2\n");
    let line = fails(
        d,
        &[
            "refine",
            "--input",
            "c4.csv",
            "--levels",
            "28",
            "--all-levels",
            "lv",
            "--output",
            "o.npy",
        ],
        &[
            "output too large",
            "kept in memory",
            "write only the last level",
        ],
    );
    assert!(
        !line.contains("stream it to a .npy file with --memory-budget"),
        "{line}"
    );
}
