//! `--backend cpu` (the fast f64 backend) agrees with `--backend reference`
//! (the f64 oracle) through the binary, for curves and grids, every boundary.

use crate::support::cli_support;
use cli_support::*;
use std::path::Path;

fn max_rel(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// Runs the `refine` command line `base` on the reference in memory and on
/// the CPU streamed to .npy under `budget` bytes: the stream must say it
/// went in `how` ("bands" or "tiles") and its file must equal the
/// reference's to round-off (`what` names the case).
fn streamed_matches_reference(dir: &Path, base: &[&str], budget: &str, how: &str, what: &str) {
    let mut a = base.to_vec();
    a.extend(["--output", "want.npy", "--backend", "reference"]);
    ok(dir, &a);
    let mut a = base.to_vec();
    a.extend([
        "--output",
        "got.npy",
        "--memory-budget",
        budget,
        "--backend",
        "cpu",
    ]);
    let r = ok(dir, &a);
    assert!(
        r.stderr.contains(&format!("streamed in {how}")),
        "{}",
        r.stderr
    );
    let (ws, want) = get_npy(&dir.join("want.npy"));
    let (gs, got) = get_npy(&dir.join("got.npy"));
    assert_eq!(ws, gs, "{what}");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(&want)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(err <= 1e-13 * scale, "{what}: {err}");
}

/// `base` streamed to .npy on the CPU under `budget` bytes, too few for one
/// band or tile: an error naming the budget and the least that would do,
/// and no file.
fn budget_too_small(dir: &Path, base: &[&str], budget: &str) {
    let mut a = base.to_vec();
    a.extend([
        "--output",
        "small.npy",
        "--memory-budget",
        budget,
        "--backend",
        "cpu",
    ]);
    let bytes = format!("{budget} bytes");
    let line = fails(dir, &a, &[&bytes, "at least"]);
    assert!(line.contains("--memory-budget"), "{line}");
    assert!(!dir.join("small.npy").exists());
}

#[test]
fn fast_cpu_matches_reference() {
    let d = tempdir();
    let curve = put(d.path(), "c.csv", &curve_csv(23));
    let grid = put(d.path(), "g.csv", &grid_csv(9, 11));
    let cases: &[&[&str]] = &[
        &["--m", "1", "--n", "1", "--mu", "0.15", "--levels", "4"],
        &["--scheme", "ternary", "--beta0", "2.26", "--levels", "3"],
        &[
            "--grid", "--m", "1", "--n", "0", "--mu", "1/16", "--levels", "3",
        ],
        &[
            "--grid", "--scheme", "ternary", "--beta0", "6", "--levels", "2",
        ],
    ];
    for case in cases {
        for boundary in ["periodic", "trim", "extrapolate"] {
            let input = if case.contains(&"--grid") {
                &grid
            } else {
                &curve
            };
            let mut outs = Vec::new();
            for backend in ["cpu", "reference"] {
                let out = format!("{backend}.csv");
                let mut a = vec![
                    "refine",
                    "--boundary",
                    boundary,
                    "--input",
                    input,
                    "--output",
                    &out,
                    "--backend",
                    backend,
                ];
                a.extend_from_slice(case);
                let r = ok(d.path(), &a);
                let want = if backend == "cpu" {
                    "on cpu (fast f64)"
                } else {
                    "on cpu (f64 reference)"
                };
                assert!(r.stderr.contains(want), "{}", r.stderr);
                outs.push(get_csv(&d.path().join(&out)));
            }
            let e = max_rel(&outs[0], &outs[1]);
            assert!(e < 1e-13, "{case:?} {boundary}: relative difference {e}");
        }
    }
}

/// `--memory-budget` below the output's size streams a grid to .npy band by
/// band; the file equals the in-memory reference result, and a budget too
/// small for even one band is an error naming both sizes, leaving no file.
#[test]
fn memory_budget_streams_grids_to_npy() {
    let d = tempdir();
    let grid = put(d.path(), "g.csv", &grid_csv(13, 17));
    let base = [
        "refine",
        "--grid",
        "--input",
        grid.as_str(),
        "--levels",
        "2",
    ];
    for boundary in ["periodic", "trim", "extrapolate"] {
        let a = [&base[..], &["--boundary", boundary]].concat();
        streamed_matches_reference(d.path(), &a, "12000", "bands", boundary);
    }
    budget_too_small(d.path(), &base, "1000");
}

/// A curve over `--memory-budget` written to .npy streams tile by tile on
/// the CPU and equals the reference; a budget no tile fits is an error
/// naming both sizes that leaves no file.
#[test]
fn memory_budget_streams_curves_to_npy() {
    let d = tempdir();
    let curve = put(d.path(), "c.csv", &curve_csv(29));
    let base = ["refine", "--input", curve.as_str(), "--levels", "5"];
    for boundary in ["periodic", "trim", "extrapolate"] {
        let a = [&base[..], &["--boundary", boundary]].concat();
        streamed_matches_reference(d.path(), &a, "9000", "tiles", boundary);
    }
    budget_too_small(d.path(), &base, "100");
}
