//! `--backend cpu` (the fast f64 backend) agrees with `--backend reference`
//! (the f64 oracle) through the binary, for curves and grids, every boundary.

mod cli_support;
use cli_support::*;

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
    for boundary in ["periodic", "trim", "extrapolate"] {
        let base = [
            "refine",
            "--grid",
            "--input",
            grid.as_str(),
            "--levels",
            "2",
            "--boundary",
            boundary,
        ];
        let mut a = base.to_vec();
        a.extend(["--output", "want.npy", "--backend", "reference"]);
        ok(d.path(), &a);
        let mut a = base.to_vec();
        a.extend([
            "--output",
            "got.npy",
            "--memory-budget",
            "12000",
            "--backend",
            "cpu",
        ]);
        let r = ok(d.path(), &a);
        assert!(r.stderr.contains("streamed in bands"), "{}", r.stderr);
        let (ws, want) = get_npy(&d.path().join("want.npy"));
        let (gs, got) = get_npy(&d.path().join("got.npy"));
        assert_eq!(ws, gs, "{boundary}");
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let err = got
            .iter()
            .zip(&want)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-13 * scale, "{boundary}: {err}");
    }
    let mut a = vec![
        "refine",
        "--grid",
        "--input",
        grid.as_str(),
        "--levels",
        "2",
    ];
    a.extend([
        "--output",
        "small.npy",
        "--memory-budget",
        "1000",
        "--backend",
        "cpu",
    ]);
    let line = fails(d.path(), &a, &["1000 bytes", "at least"]);
    assert!(line.contains("--memory-budget"), "{line}");
}

/// A curve over `--memory-budget` written to .npy streams tile by tile on
/// the CPU and equals the reference; a budget no tile fits is an error
/// naming both sizes that leaves no file.
#[test]
fn memory_budget_streams_curves_to_npy() {
    let d = tempdir();
    let curve = put(d.path(), "c.csv", &curve_csv(29));
    for boundary in ["periodic", "trim", "extrapolate"] {
        let base = [
            "refine",
            "--input",
            curve.as_str(),
            "--levels",
            "5",
            "--boundary",
            boundary,
        ];
        let mut a = base.to_vec();
        a.extend(["--output", "want.npy", "--backend", "reference"]);
        ok(d.path(), &a);
        let mut a = base.to_vec();
        a.extend([
            "--output",
            "got.npy",
            "--memory-budget",
            "9000",
            "--backend",
            "cpu",
        ]);
        let r = ok(d.path(), &a);
        assert!(r.stderr.contains("streamed in tiles"), "{}", r.stderr);
        let (ws, want) = get_npy(&d.path().join("want.npy"));
        let (gs, got) = get_npy(&d.path().join("got.npy"));
        assert_eq!(ws, gs, "{boundary}");
        let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let err = got
            .iter()
            .zip(&want)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(err <= 1e-13 * scale, "{boundary}: {err}");
    }
    let a = [
        "refine",
        "--input",
        curve.as_str(),
        "--levels",
        "5",
        "--output",
        "small.npy",
        "--memory-budget",
        "100",
        "--backend",
        "cpu",
    ];
    let line = fails(d.path(), &a, &["100 bytes", "at least"]);
    assert!(line.contains("--memory-budget"), "{line}");
    assert!(!d.path().join("small.npy").exists());
}
