//! The failure contract (exit 2, one `error:` line, no output file) for bad
//! file names, bad `.npy` files, bad flags, and what a failed run leaves.

use crate::support::cli_support;
use cli_support::*;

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

/// `extrapolate` with a non-convergent mask whose coefficients sum to 0 (its
/// centre τ = a'(1)/a(1) is undefined) is a typed error, not a panic.
#[test]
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
