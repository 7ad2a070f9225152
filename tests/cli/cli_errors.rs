//! Every bad input, through the `subdiv` binary: exit
//! status 2, one line on stderr that says what is wrong, and no output file.
//! Data and parameter errors here; file, flag and format errors in
//! `cli_errors_files.rs`.

use crate::support::cli_support;
use cli_support::*;

#[test]
fn non_finite_values_in_csv() {
    let d = tempdir();
    for (text, line, col, what) in [
        ("x,y\n1,2\n3,nan\n4,5\n", 3, 2, "nan"),
        ("1,2\n3,4\ninf,5\n", 3, 1, "inf"),
        ("1\n2\n-inf\n", 3, 1, "-inf"),
        ("1,2\n3,NaN\n", 2, 2, "NaN"),
    ] {
        let f = put(d.path(), "in.csv", text);
        let msg = fails(
            d.path(),
            &args(&["--input", &f, OUT[0], OUT[1]]),
            &["non-finite", &format!("line {line}, column {col}"), what],
        );
        assert!(msg.contains("in.csv"), "{msg}");
    }
}

#[test]
fn non_finite_values_in_npy() {
    let d = tempdir();
    let mut v: Vec<f64> = (0..12).map(|i| i as f64).collect();
    v[7] = f64::NAN; // row 3, column 1 of a (6, 2) array
    let f = put_npy(d.path(), "nan.npy", &[6, 2], &v);
    fails(
        d.path(),
        &args(&["--input", &f, "--output", "out.npy"]),
        &["non-finite", "[3, 1]", "nan.npy"],
    );
    v[7] = 1.0;
    v[10] = f64::INFINITY;
    let f = put_npy(d.path(), "inf.npy", &[6, 2], &v);
    fails(
        d.path(),
        &args(&["--input", &f, "--output", "out.npy"]),
        &["non-finite", "inf", "[5, 0]"],
    );
    // and in a grid
    let mut g = vec![1.0; 16];
    g[6] = f64::NEG_INFINITY;
    let f = put_npy(d.path(), "grid.npy", &[4, 4], &g);
    fails(
        d.path(),
        &args(&["--grid", "--input", &f, "--output", "out.npy"]),
        &["non-finite", "[1, 2]"],
    );
}

#[test]
fn ragged_csv_names_the_line() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", "x,y\n1,2\n3,4\n5\n6,7\n");
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["ragged", "line 4", "line 2"],
    );
    let f = put(d.path(), "g.csv", "1,2,3\n4,5,6\n7,8,9,10\n");
    fails(
        d.path(),
        &args(&["--grid", "--input", &f, OUT[0], OUT[1]]),
        &["ragged", "line 3"],
    );
}

#[test]
fn non_numeric_csv_names_line_and_column() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", "x,y\n1,2\n3,4\n5,abc\n");
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["line 4, column 2", "abc"],
    );
    // a header is only skipped on the first line
    let f = put(d.path(), "in2.csv", "1,2\nx,y\n3,4\n");
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["line 2, column 1", "\"x\""],
    );
    let f = put(d.path(), "in3.csv", "1,2\n3,\n");
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["line 2, column 2", "empty"],
    );
}

#[test]
fn empty_input() {
    let d = tempdir();
    for (name, text) in [
        ("empty.csv", ""),
        ("header.csv", "x,y\n"),
        ("blank.csv", "\n \n# c\n"),
    ] {
        let f = put(d.path(), name, text);
        fails(
            d.path(),
            &args(&["--input", &f, OUT[0], OUT[1]]),
            &["empty", name],
        );
    }
    let f = put_npy(d.path(), "empty.npy", &[0, 2], &[]);
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["empty", "(0, 2)"],
    );
}

/// The minimum the message names must be the true one: it works with that many
/// points and fails with one fewer.
fn check_minimum(extra: &[&str], grid: bool) {
    let d = tempdir();
    let make = |n: usize| if grid { grid_csv(n, n) } else { curve_csv(n) };
    let mut base = args(extra);
    if grid {
        base.push("--grid");
    }
    let f = put(d.path(), "in.csv", &make(2));
    let mut a = base.clone();
    a.extend(["--input", &f, OUT[0], OUT[1]]);
    let msg = fails(d.path(), &a, &["too few points", "needs at least"]);
    let min: usize = msg
        .split("needs at least ")
        .nth(1)
        .and_then(|s| s.split(|c: char| !c.is_ascii_digit()).next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no minimum in {msg}"));
    assert!(min > 2, "{extra:?}: minimum {min}");
    let f = put(d.path(), "in.csv", &make(min - 1));
    let msg2 = fails(
        d.path(),
        &a,
        &[&format!("has {}", min - 1), &format!("at least {min}")],
    );
    assert!(msg2.contains("too few points"));
    put(d.path(), "in.csv", &make(min));
    let _ = f;
    ok(d.path(), &a);
    assert!(d.path().join("out.csv").is_file());
}

#[test]
fn too_few_points_names_the_minimum() {
    check_minimum(&["--boundary", "trim", "--levels", "1"], false);
    check_minimum(
        &[
            "--boundary",
            "trim",
            "--levels",
            "3",
            "--m",
            "2",
            "--n",
            "1",
        ],
        false,
    );
    check_minimum(
        &["--boundary", "trim", "--scheme", "ternary", "--levels", "2"],
        false,
    );
    check_minimum(&["--boundary", "trim", "--levels", "2"], true);
    check_minimum(&["--boundary", "trim", "--scheme", "ternary"], true);
}

#[test]
fn extrapolate_needs_two_points() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", "1,2\n");
    fails(
        d.path(),
        &args(&["--boundary", "extrapolate", "--input", &f, OUT[0], OUT[1]]),
        &["too few points", "at least 2"],
    );
    put(d.path(), "in.csv", "1,2\n3,5\n");
    ok(
        d.path(),
        &args(&["--boundary", "extrapolate", "--input", &f, OUT[0], OUT[1]]),
    );
}

#[test]
fn bad_beta0() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(12));
    for (b, needle) in [
        ("-1", "-1"),
        ("-2.5", "at least"),
        ("-3", "-3"),
        ("nan", "finite"),
        ("inf", "finite"),
    ] {
        fails(
            d.path(),
            &args(&[
                "--scheme", "ternary", "--beta0", b, "--input", &f, OUT[0], OUT[1],
            ]),
            &["beta0", needle],
        );
    }
    // the edges of the domain are accepted
    for b in ["-2", "-0.999", "2", "1e6"] {
        ok(
            d.path(),
            &args(&[
                "--scheme", "ternary", "--beta0", b, "--input", &f, OUT[0], OUT[1],
            ]),
        );
    }
}

#[test]
fn non_finite_mu() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(12));
    for mu in ["nan", "inf", "-inf", "NaN"] {
        fails(
            d.path(),
            &args(&["--mu", mu, "--input", &f, OUT[0], OUT[1]]),
            &["mu", "finite"],
        );
    }
    fails(
        d.path(),
        &args(&["--mu", "abc", "--input", &f, OUT[0], OUT[1]]),
        &["--mu", "abc"],
    );
    ok(
        d.path(),
        &args(&["--mu", "-1/16", "--input", &f, OUT[0], OUT[1]]),
    );
}

#[test]
fn m_and_n_beyond_the_maximum() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(12));
    let m = (subdiv::scheme::MAX_M + 1).to_string();
    let n = (subdiv::scheme::MAX_N + 1).to_string();
    fails(
        d.path(),
        &args(&["--m", &m, "--input", &f, OUT[0], OUT[1]]),
        &[
            &format!("m = {m}"),
            &format!("at most {}", subdiv::scheme::MAX_M),
        ],
    );
    fails(
        d.path(),
        &args(&["--n", &n, "--input", &f, OUT[0], OUT[1]]),
        &[
            &format!("n = {n}"),
            &format!("at most {}", subdiv::scheme::MAX_N),
        ],
    );
    fails(
        d.path(),
        &args(&["--m", "-1", "--input", &f, OUT[0], OUT[1]]),
        &["--m"],
    );
    let m = subdiv::scheme::MAX_M.to_string();
    let n = subdiv::scheme::MAX_N.to_string();
    ok(
        d.path(),
        &args(&["--m", &m, "--n", &n, "--input", &f, OUT[0], OUT[1]]),
    );
}

#[test]
fn custom_mask_breaking_the_sum_rules() {
    let d = tempdir();
    // phase 0 sums to 1, phase 1 to 0.9
    let mask = put(
        d.path(),
        "bad.json",
        r#"{"arity": 2, "mask": {"lo": 0, "coeffs": [0.5, 0.5, 0.5, 0.4]}}"#,
    );
    let input = put(d.path(), "in.csv", "1\n0\n0\n0\n0\n");
    let a = args(&[
        "--scheme", "custom", "--mask", &mask, "--input", &input, OUT[0], OUT[1],
    ]);
    fails(
        d.path(),
        &a,
        &["sum rules", "phase 1", "0.9", "--allow-nonconvergent"],
    );
    // opted out: it runs, and an impulse shows the mask itself (periodic, lo = 0)
    let mut a2 = a.clone();
    a2.push("--allow-nonconvergent");
    ok(d.path(), &a2);
    let got: Vec<f64> = get_csv(&d.path().join("out.csv")).concat();
    assert_eq!(got, [0.5, 0.5, 0.5, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    // 2D masks too
    let m2 = put(
        d.path(),
        "bad2.json",
        r#"{"arity": 2, "mask": {"lo": [0, 0], "coeffs": [[0.25, 0.25], [0.25, 0.2]]}}"#,
    );
    let g = put(d.path(), "g.csv", &grid_csv(4, 4));
    fails(
        d.path(),
        &args(&[
            "--grid", "--scheme", "custom", "--mask", &m2, "--input", &g, "--output", "g.npy",
        ]),
        &["sum rules", "--allow-nonconvergent"],
    );
}

#[test]
fn custom_mask_that_does_not_parse() {
    let d = tempdir();
    let input = put(d.path(), "in.csv", &curve_csv(8));
    for (name, text, needle) in [
        (
            "trunc.json",
            r#"{"arity": 2, "mask": {"lo": 0, "#,
            "invalid json",
        ),
        (
            "noarity.json",
            r#"{"mask": {"lo": 0, "coeffs": [0.5, 1, 0.5]}}"#,
            "arity",
        ),
        (
            "badnum.json",
            r#"{"arity": 2, "mask": {"lo": 0, "coeffs": [0.5, "x", 0.5]}}"#,
            "coeffs[1]",
        ),
        (
            "nolo.json",
            r#"{"arity": 2, "mask": {"coeffs": [0.5, 1, 0.5]}}"#,
            "lo",
        ),
    ] {
        let m = put(d.path(), name, text);
        fails(
            d.path(),
            &args(&[
                "--scheme", "custom", "--mask", &m, "--input", &input, OUT[0], OUT[1],
            ]),
            &[name, needle],
        );
    }
    fails(
        d.path(),
        &args(&[
            "--scheme",
            "custom",
            "--mask",
            "missing.json",
            "--input",
            &input,
            OUT[0],
            OUT[1],
        ]),
        &["missing.json"],
    );
    fails(
        d.path(),
        &args(&["--scheme", "custom", "--input", &input, OUT[0], OUT[1]]),
        &["--mask"],
    );
}

#[test]
fn levels_beyond_the_output_limit() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(10));
    let limit = subdiv::MAX_OUTPUT_VALUES.to_string();
    for l in ["40", "200", "100000", "18446744073709551615"] {
        fails(
            d.path(),
            &args(&["--levels", l, "--input", &f, OUT[0], OUT[1]]),
            &["too large", &limit],
        );
    }
    fails(
        d.path(),
        &args(&[
            "--scheme", "ternary", "--levels", "30", "--input", &f, OUT[0], OUT[1],
        ]),
        &["too large"],
    );
    let g = put(d.path(), "g.csv", &grid_csv(5, 5));
    fails(
        d.path(),
        &args(&[
            "--grid",
            "--levels",
            "20",
            "--input",
            &g,
            OUT[0],
            OUT[1],
            "--all-levels",
            "lv",
        ]),
        &["too large"],
    );
    // 2^29 values is the limit: 2 points → 2^28 points of 2 components is allowed
    // in principle, one more level is not.
    let two = put(d.path(), "two.csv", "0,0\n1,1\n");
    fails(
        d.path(),
        &args(&["--levels", "29", "--input", &two, OUT[0], OUT[1]]),
        &["too large"],
    );
}

/// What an error or a `wrote` line echoes is cut and escaped in one way:
/// numbers in exponent form, long paths cut around `…`, control and
/// bidirectional formatting characters escaped.
#[test]
fn echoed_numbers_and_paths_are_cut_and_escaped() {
    let t = tempdir();
    let d = t.path();
    put(d, "c4.csv", "0\n1\n3\n2\n");
    let line = fails(
        d,
        &["refine", "--input", "c4.csv", "--mu", "1e300"],
        &["μ = 1e300"],
    );
    assert!(line.len() < 300, "{} bytes: {line}", line.len());
    let long = "a".repeat(250);
    let path = format!("{long}/{long}/{long}/x.csv");
    let line = fails(
        d,
        &["refine", "--input", "c4.csv", "--output", &path],
        &["…", "bytes)"],
    );
    assert!(line.len() < 600, "{} bytes: {line}", line.len());
    let bad = "o\u{1b}[31m\u{202e}x.csv";
    let r = ok(d, &["refine", "--input", "c4.csv", "--output", bad]);
    assert!(
        r.stderr.starts_with("wrote o\\u{1b}[31m\\u{202e}x.csv: "),
        "{}",
        r.stderr
    );
    assert!(!r.stderr.contains('\u{1b}') && !r.stderr.contains('\u{202e}'));
    let line = fails(
        d,
        &["refine", "--input", "n\u{2067}o.csv"],
        &["n\\u{2067}o.csv"],
    );
    assert!(!line.contains('\u{2067}'), "{line}");
}

/// Arguments of `render` and `bench` are checked before any work: a mesh
/// of a kind subdiv does not write, a `--json` path that is a directory.
#[test]
fn render_and_bench_arguments_fail_before_any_work() {
    let t = tempdir();
    let d = t.path();
    let table5 = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/table5.csv");
    let start = std::time::Instant::now();
    fails(
        d,
        &[
            "render", "--grid", "--input", table5, "--levels", "9", "--mesh", "x.stl", "--output",
            "s.png",
        ],
        &["invalid parameter mesh = x.stl", ".ply or .obj"],
    );
    fails(
        d,
        &[
            "render", "--input", table5, "--mesh", "x.ply", "--output", "s.png",
        ],
        &["curves are exported as .obj"],
    );
    std::fs::create_dir(d.join("out")).unwrap();
    fails(
        d,
        &[
            "bench",
            "--workload",
            "W1",
            "--quick",
            "--runs",
            "1",
            "--json",
            "out",
        ],
        &["out"],
    );
    assert!(start.elapsed().as_secs_f64() < 3.0, "{:?}", start.elapsed());
}

/// The ternary scheme ignores a mask, so a mask with it is refused.
#[test]
fn a_mask_with_another_scheme_is_refused() {
    let t = tempdir();
    let d = t.path();
    put(d, "c.csv", &curve_csv(12));
    let dd = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/examples/dd.json");
    fails(
        d,
        &[
            "refine", "--input", "c.csv", "--scheme", "ternary", "--mask", dd,
        ],
        &["--mask applies only to --scheme custom"],
    );
    assert!(matches!(
        subdiv::scheme_args::check_custom_only(false, true, false, subdiv::scheme_args::Spelling::PYTHON),
        Err(subdiv::Error::Usage(m)) if m == "mask= applies only to scheme=\"custom\""
    ));
}
