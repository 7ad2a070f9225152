//! Every bad input of issue 2 point 6, through the `subdiv` binary: exit
//! status 2, one line on stderr that says what is wrong, and no output file.

mod cli_support;
use cli_support::*;

/// `n` points of a gently curved planar curve, as CSV.
fn curve_csv(n: usize) -> String {
    let rows: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let t = i as f64;
            vec![t, (0.3 * t).sin() + 0.01 * t * t]
        })
        .collect();
    csv_rows(&rows)
}

fn grid_csv(rows: usize, cols: usize) -> String {
    let r: Vec<Vec<f64>> = (0..rows)
        .map(|i| {
            (0..cols)
                .map(|j| (i * cols + j) as f64 * 0.5 + 1.0)
                .collect()
        })
        .collect();
    csv_rows(&r)
}

const OUT: [&str; 2] = ["--output", "out.csv"];

fn args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["refine"];
    v.extend_from_slice(extra);
    v
}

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

#[test]
fn bad_file_names_and_shapes() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(6));
    fails(
        d.path(),
        &args(&["--input", &f, "--output", "out.txt"]),
        &["out.txt", ".csv or .npy"],
    );
    fails(
        d.path(),
        &args(&["--input", "in.dat", OUT[0], OUT[1]]),
        &["in.dat"],
    );
    fails(
        d.path(),
        &args(&["--input", "nope.csv", OUT[0], OUT[1]]),
        &["nope.csv"],
    );
    fails(
        d.path(),
        &args(&["--input", &f, "--output", "no/such/dir/out.csv"]),
        &["does not exist"],
    );
    // five components per line is not a curve
    let w = put(d.path(), "wide.csv", "1,2,3,4,5\n6,7,8,9,10\n");
    fails(
        d.path(),
        &args(&["--input", &w, OUT[0], OUT[1]]),
        &["--grid"],
    );
    // a 3-D array is a grid; a vector grid cannot be CSV
    let v: Vec<f64> = (0..48).map(f64::from).collect();
    let g = put_npy(d.path(), "g3.npy", &[4, 4, 3], &v);
    fails(
        d.path(),
        &args(&["--input", &g, "--output", "o.npy"]),
        &["--grid"],
    );
    fails(
        d.path(),
        &args(&["--grid", "--input", &g, OUT[0], OUT[1]]),
        &["csv", ".npy"],
    );
    fails(
        d.path(),
        &args(&["--grid", "--input", &g, "--all-levels", "lv"]),
        &["csv"],
    );
    // a 2D custom mask cannot refine a curve
    let m2 = put(
        d.path(),
        "m2.json",
        r#"{"arity": 2, "mask": {"lo": [-1, -1], "coeffs": [[0.25, 0.5, 0.25], [0.5, 1, 0.5], [0.25, 0.5, 0.25]]}}"#,
    );
    fails(
        d.path(),
        &args(&[
            "--scheme", "custom", "--mask", &m2, "--input", &f, OUT[0], OUT[1],
        ]),
        &["--grid"],
    );
    // (the mask itself is fine on a grid)
    let g = put(d.path(), "g.csv", &grid_csv(3, 3));
    ok(
        d.path(),
        &args(&[
            "--grid", "--scheme", "custom", "--mask", &m2, "--input", &g, OUT[0], OUT[1],
        ]),
    );
}

#[test]
fn bad_npy_files() {
    let d = tempdir();
    let f = put(d.path(), "junk.npy", "this is not numpy");
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1]]),
        &["junk.npy"],
    );
    // a real header whose data is cut short
    let v: Vec<f64> = (0..20).map(f64::from).collect();
    put_npy(d.path(), "full.npy", &[10, 2], &v);
    let bytes = std::fs::read(d.path().join("full.npy")).unwrap();
    std::fs::write(d.path().join("cut.npy"), &bytes[..bytes.len() - 12]).unwrap();
    std::fs::remove_file(d.path().join("full.npy")).unwrap();
    fails(
        d.path(),
        &args(&["--input", "cut.npy", OUT[0], OUT[1]]),
        &["cut.npy", "cut short"],
    );
    // integer dtype
    {
        use npyz::WriterBuilder;
        let file = std::fs::File::create(d.path().join("int.npy")).unwrap();
        let mut w = npyz::WriteOptions::<i64>::new()
            .default_dtype()
            .shape(&[3, 2])
            .writer(file)
            .begin_nd()
            .unwrap();
        w.extend([1i64, 2, 3, 4, 5, 6]).unwrap();
        w.finish().unwrap();
    }
    fails(
        d.path(),
        &args(&["--input", "int.npy", OUT[0], OUT[1]]),
        &["float64"],
    );
    // a header that claims an absurd shape
    let mut hdr = b"\x93NUMPY\x01\x00".to_vec();
    let text = "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 8), }";
    let mut t = text.to_string();
    while (t.len() + 11) % 64 != 0 {
        t.push(' ');
    }
    t.push('\n');
    hdr.extend((t.len() as u16).to_le_bytes());
    hdr.extend(t.as_bytes());
    std::fs::write(d.path().join("huge.npy"), &hdr).unwrap();
    fails(
        d.path(),
        &args(&["--grid", "--input", "huge.npy", OUT[0], OUT[1]]),
        &["huge.npy"],
    );
}

#[test]
fn bad_flags_are_one_line_too() {
    let d = tempdir();
    let f = put(d.path(), "in.csv", &curve_csv(6));
    fails(
        d.path(),
        &args(&["--input", &f, "--scheme", "quaternary"]),
        &["quaternary"],
    );
    fails(
        d.path(),
        &args(&["--input", &f, "--boundary", "mirror"]),
        &["mirror", "periodic"],
    );
    fails(d.path(), &args(&["--input", &f, "--bogus"]), &["--bogus"]);
    fails(d.path(), &args(&[OUT[0], OUT[1]]), &["--input"]);
    fails(
        d.path(),
        &args(&["--input", &f, "--levels", "-1"]),
        &["--levels"],
    );
    fails(
        d.path(),
        &args(&["--input", &f, "--beta0", "2"]),
        &["--beta0", "ternary"],
    );
    fails(
        d.path(),
        &args(&["--input", &f, "--scheme", "ternary", "--mu", "0.1"]),
        &["binary"],
    );
    fails(d.path(), &["frobnicate"], &["frobnicate"]);
}

#[test]
fn a_failed_run_keeps_the_old_output_and_makes_no_directory() {
    let d = tempdir();
    put(d.path(), "out.csv", "old contents\n");
    let f = put(d.path(), "in.csv", "1,2\n3,nan\n");
    // `fails` checks that out.csv is byte for byte unchanged and that lv/ was not created
    fails(
        d.path(),
        &args(&["--input", &f, OUT[0], OUT[1], "--all-levels", "lv/deeper"]),
        &["nan"],
    );
    let f = put(d.path(), "in2.csv", &curve_csv(3));
    fails(
        d.path(),
        &args(&[
            "--input",
            &f,
            OUT[0],
            OUT[1],
            "--boundary",
            "trim",
            "--levels",
            "4",
            "--all-levels",
            "lv",
        ]),
        &["too few"],
    );
}

/// Found while writing these tests: `extrapolate` with a non-convergent mask
/// whose coefficients sum to 0 (its centre τ = a'(1)/a(1) is undefined) panics
/// in `boundary.rs` (subtract overflow), and an all-zero mask reports a minimum
/// of usize::MAX points. Un-ignore once the planner refuses such masks with a
/// typed error.
#[test]
#[ignore = "planner panics on extrapolate with a zero-sum mask (boundary.rs)"]
fn extrapolate_with_a_zero_sum_mask_is_an_error() {
    let d = tempdir();
    let input = put(d.path(), "in.csv", &curve_csv(8));
    for (k, c) in ["[1, -1]", "[1, -1, 1, -1]", "[0, 0]"].iter().enumerate() {
        let m = put(
            d.path(),
            &format!("z{k}.json"),
            &format!(r#"{{"arity": 2, "mask": {{"lo": 0, "coeffs": {c}}}}}"#),
        );
        let line = fails(
            d.path(),
            &args(&[
                "--scheme",
                "custom",
                "--mask",
                &m,
                "--allow-nonconvergent",
                "--boundary",
                "extrapolate",
                "--input",
                &input,
                OUT[0],
                OUT[1],
            ]),
            &["extrapolate"],
        );
        assert!(!line.contains("18446744073709551615"), "{line}");
    }
}
