//! Files in and out: exact f64 round trips through CSV and `.npy` (library and
//! CLI), headers, float32 and Fortran-order input, grids, `--all-levels`.

use crate::support::cli_support;
use cli_support::*;
use rand::{rngs::StdRng, Rng, SeedableRng};
use std::path::Path;
use subdiv::{io, Curve, Data, Grid};

/// Values that stress shortest round-trip formatting, then random finite bit patterns.
fn awkward_values(rng: &mut StdRng, n: usize) -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        0.1,
        1.0 / 3.0,
        -2.0 / 3.0,
        1e300,
        -1e300,
        5e-324,
        -5e-324,
        f64::MAX,
        f64::MIN,
        f64::MIN_POSITIVE,
        f64::EPSILON,
        1e16,
        123456789012345680.0,
        9007199254740993.0,
        0.30000000000000004,
    ];
    while v.len() < n {
        let x = f64::from_bits(rng.gen::<u64>());
        if x.is_finite() {
            v.push(x);
        }
        v.push(rng.gen_range(-1e3..1e3));
    }
    v.truncate(n);
    v
}

fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

fn seed() -> u64 {
    std::env::var("SUBDIV_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0x5eed_2024)
}

#[test]
fn library_round_trip_is_exact() {
    let s = seed();
    let mut rng = StdRng::seed_from_u64(s);
    let d = tempdir();
    for dim in 1..=4 {
        let n = 7 * dim + 13;
        let c = Curve::new(dim, awkward_values(&mut rng, n * dim)).unwrap();
        for ext in ["csv", "npy"] {
            let p = d.path().join(format!("c{dim}.{ext}"));
            io::write(&p, &Data::Curve(c.clone())).unwrap();
            let back = io::read(&p, false).unwrap();
            let Data::Curve(b) = back else {
                panic!("not a curve")
            };
            assert_eq!(b.dim, dim, "seed {s}");
            assert!(
                same_bits(&b.data, &c.data),
                "seed {s}: {ext} round trip of D={dim} differs"
            );
        }
        let g = Grid::new(5, 6, dim, awkward_values(&mut rng, 30 * dim)).unwrap();
        let p = d.path().join(format!("g{dim}.npy"));
        io::write(&p, &Data::Grid(g.clone())).unwrap();
        assert_eq!(
            io::read(&p, true).unwrap(),
            Data::Grid(g.clone()),
            "seed {s}"
        );
        if dim == 1 {
            let p = d.path().join("g.csv");
            io::write(&p, &Data::Grid(g.clone())).unwrap();
            let Data::Grid(b) = io::read(&p, true).unwrap() else {
                panic!()
            };
            assert_eq!((b.rows, b.cols, b.dim), (5, 6, 1));
            assert!(same_bits(&b.data, &g.data), "seed {s}");
        }
    }
    // no temporary files left over
    let names: Vec<_> = tree(d.path()).into_iter().collect();
    assert!(
        names
            .iter()
            .all(|p| !p.to_string_lossy().contains(".subdiv-")),
        "{names:?}"
    );
}

#[test]
fn csv_numbers_are_compact() {
    let c = Curve::new(1, vec![1e300, 5e-324, 0.1, -0.0, 1.0, 2.5e-7, 123.456]).unwrap();
    let mut buf = Vec::new();
    io::csv::write(&mut buf, &Data::Curve(c)).unwrap();
    let text = String::from_utf8(buf).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(
        lines,
        ["1e300", "5e-324", "0.1", "-0.0", "1.0", "2.5e-7", "123.456"]
    );
}

#[test]
fn cli_round_trip_with_zero_levels() {
    let s = seed() ^ 1;
    let mut rng = StdRng::seed_from_u64(s);
    let d = tempdir();
    for dim in 1..=4 {
        let v = awkward_values(&mut rng, 19 * dim);
        let rows: Vec<Vec<f64>> = v.chunks(dim).map(<[f64]>::to_vec).collect();
        put(d.path(), "in.csv", &csv_rows(&rows));
        put_npy(d.path(), "in.npy", &[19, dim as u64], &v);
        for (inp, out) in [
            ("in.csv", "o.csv"),
            ("in.csv", "o.npy"),
            ("in.npy", "o.csv"),
            ("in.npy", "o.npy"),
        ] {
            ok(
                d.path(),
                &["refine", "--levels", "0", "--input", inp, "--output", out],
            );
            let got = if out.ends_with(".csv") {
                let r = get_csv(&d.path().join(out));
                assert!(r.iter().all(|l| l.len() == dim));
                r.concat()
            } else {
                let (shape, g) = get_npy(&d.path().join(out));
                assert_eq!(shape, [19, dim as u64]);
                g
            };
            assert!(same_bits(&got, &v), "seed {s}: {inp} → {out}, D={dim}");
        }
    }
}

#[test]
fn header_line_comments_and_spaces_are_skipped() {
    let d = tempdir();
    put(
        d.path(),
        "h.csv",
        "\u{feff}x, y\n# a comment\n 1 , 2\r\n\n3,4\r\n5,6\n",
    );
    put(d.path(), "p.csv", "1,2\n3,4\n5,6\n");
    ok(
        d.path(),
        &["refine", "--input", "h.csv", "--output", "h_out.csv"],
    );
    ok(
        d.path(),
        &["refine", "--input", "p.csv", "--output", "p_out.csv"],
    );
    let a = get_csv(&d.path().join("h_out.csv"));
    assert_eq!(a.len(), 6);
    assert_eq!(a, get_csv(&d.path().join("p_out.csv")));
}

#[test]
fn float32_fortran_and_one_dimensional_npy() {
    use npyz::WriterBuilder;
    let d = tempdir();
    // 6 points of 2 components, values exactly representable in f32
    let c_order: Vec<f64> = (0..12).map(|k| k as f64 * 0.25 - 1.0).collect();
    put_npy(d.path(), "c.npy", &[6, 2], &c_order);
    {
        let f = std::fs::File::create(d.path().join("f32.npy")).unwrap();
        let mut w = npyz::WriteOptions::<f32>::new()
            .default_dtype()
            .shape(&[6, 2])
            .writer(f)
            .begin_nd()
            .unwrap();
        w.extend(c_order.iter().map(|&x| x as f32)).unwrap();
        w.finish().unwrap();
        // Fortran order stores column by column
        let f = std::fs::File::create(d.path().join("fortran.npy")).unwrap();
        let mut w = npyz::WriteOptions::<f64>::new()
            .default_dtype()
            .order(npyz::Order::Fortran)
            .shape(&[6, 2])
            .writer(f)
            .begin_nd()
            .unwrap();
        let co = &c_order;
        let cols: Vec<f64> = (0..2)
            .flat_map(|c| (0..6).map(move |r| co[r * 2 + c]))
            .collect();
        w.extend(cols).unwrap();
        w.finish().unwrap();
    }
    for f in ["c.npy", "f32.npy", "fortran.npy"] {
        let Data::Curve(c) = io::read(&d.path().join(f), false).unwrap() else {
            panic!()
        };
        assert_eq!(c.dim, 2, "{f}");
        assert!(same_bits(&c.data, &c_order), "{f}");
    }
    // (points,) is a scalar curve
    put_npy(d.path(), "flat.npy", &[12], &c_order);
    ok(
        d.path(),
        &[
            "refine", "--levels", "0", "--input", "flat.npy", "--output", "flat.csv",
        ],
    );
    let r = get_csv(&d.path().join("flat.csv"));
    assert_eq!(r.len(), 12);
    assert!(same_bits(&r.concat(), &c_order));
}

#[test]
fn vector_grids_through_npy() {
    let d = tempdir();
    let v: Vec<f64> = (0..4 * 5 * 3).map(|k| (k as f64).sqrt()).collect();
    put_npy(d.path(), "g.npy", &[4, 5, 3], &v);
    ok(
        d.path(),
        &["refine", "--grid", "--input", "g.npy", "--output", "o.npy"],
    );
    let (shape, out) = get_npy(&d.path().join("o.npy"));
    assert_eq!(shape, [8, 10, 3]);
    // each component refines on its own: compare with the scalar grids
    for c in 0..3 {
        let comp: Vec<f64> = v.iter().skip(c).step_by(3).copied().collect();
        put_npy(d.path(), "s.npy", &[4, 5], &comp);
        ok(
            d.path(),
            &[
                "refine",
                "--grid",
                "--input",
                "s.npy",
                "--output",
                "s_out.npy",
            ],
        );
        let (sshape, s) = get_npy(&d.path().join("s_out.npy"));
        assert_eq!(sshape, [8, 10]);
        let mine: Vec<f64> = out.iter().skip(c).step_by(3).copied().collect();
        assert!(same_bits(&mine, &s), "component {c}");
    }
}

fn level_files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn all_levels_writes_every_level() {
    let d = tempdir();
    let pts: Vec<Vec<f64>> = (0..9)
        .map(|i| vec![i as f64, ((i * i) % 7) as f64])
        .collect();
    put(d.path(), "in.csv", &csv_rows(&pts));
    let r = ok(
        d.path(),
        &[
            "refine",
            "--boundary",
            "trim",
            "--levels",
            "3",
            "--input",
            "in.csv",
            "--output",
            "last.npy",
            "--all-levels",
            "lv/a",
        ],
    );
    assert_eq!(
        level_files(&d.path().join("lv/a")),
        ["level_1.npy", "level_2.npy", "level_3.npy"]
    );
    // one summary line per file written, naming it
    assert_eq!(r.stderr.lines().count(), 4, "{}", r.stderr);
    assert!(r.stderr.contains("lv/a/level_2.npy") && r.stderr.contains("last.npy"));
    // each level is one more step from the one before (L = 7 taps: 2n − 5 points)
    let mut n = 9u64;
    for k in 1..=3 {
        let (shape, _) = get_npy(&d.path().join(format!("lv/a/level_{k}.npy")));
        n = 2 * n - 5;
        assert_eq!(shape, [n, 2]);
    }
    assert_eq!(
        get_npy(&d.path().join("lv/a/level_3.npy")),
        get_npy(&d.path().join("last.npy"))
    );
    // step by step through the CLI gives the same levels
    let mut prev = "in.csv".to_string();
    for k in 1..=3 {
        let next = format!("step{k}.npy");
        ok(
            d.path(),
            &[
                "refine",
                "--boundary",
                "trim",
                "--input",
                &prev,
                "--output",
                &next,
            ],
        );
        assert_eq!(
            get_npy(&d.path().join(&next)),
            get_npy(&d.path().join(format!("lv/a/level_{k}.npy")))
        );
        prev = next;
    }
    // without --output the levels are CSV and stdout stays empty
    let r = ok(
        d.path(),
        &[
            "refine",
            "--levels",
            "2",
            "--input",
            "in.csv",
            "--all-levels",
            "lv/b",
        ],
    );
    assert!(r.stdout.is_empty());
    assert_eq!(
        level_files(&d.path().join("lv/b")),
        ["level_1.csv", "level_2.csv"]
    );
    assert_eq!(get_csv(&d.path().join("lv/b/level_2.csv")).len(), 36);
}

#[test]
fn stdout_and_stdin() {
    let d = tempdir();
    put(d.path(), "in.csv", "0\n1\n0\n0\n");
    let r = ok(d.path(), &["refine", "--input", "in.csv", "--output", "-"]);
    let a: Vec<f64> = r.stdout.lines().map(|l| l.parse().unwrap()).collect();
    ok(
        d.path(),
        &["refine", "--input", "in.csv", "--output", "f.csv"],
    );
    assert_eq!(a, get_csv(&d.path().join("f.csv")).concat());
    assert_eq!(a.len(), 8);
    let r = ok(d.path(), &["refine", "--input", "in.csv"]);
    assert_eq!(r.stdout.lines().count(), 8);
    assert!(r.stderr.is_empty(), "{}", r.stderr);
    // "-" as input reads CSV from stdin
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_subdiv"))
        .args([
            "refine",
            "--input",
            "-",
            "--output",
            "-",
            "--backend",
            "reference",
        ])
        .current_dir(d.path())
        .stdin(std::fs::File::open(d.path().join("in.csv")).unwrap())
        .output()
        .unwrap();
    assert!(out.status.success());
    let b: Vec<f64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(a, b);
}

/// Outputs get the mode any new file gets here (0666 less the umask), not the
/// 0600 of a temporary file.
#[cfg(unix)]
#[test]
fn outputs_have_the_usual_file_mode() {
    use std::os::unix::fs::PermissionsExt;
    let d = tempdir();
    let input = put(d.path(), "in.csv", &curve_csv(8));
    ok(d.path(), &args(&["--input", &input, "--output", "o.csv"]));
    let plain = d.path().join("plain");
    std::fs::File::create(&plain).unwrap();
    let mode = |p: &std::path::Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&d.path().join("o.csv")), mode(&plain));
}

/// The CSV reader (the `csv` crate) keeps every rule of the
/// hand-written one: optional header, `#` comments (also indented), blank
/// and space-only lines, CRLF, a BOM before numbers; it also reads quoted
/// cells, and its messages give line, column and the line's byte offset.
#[test]
fn csv_reader_rules_and_positions() {
    let p = Path::new("t.csv");
    let t = io::csv::parse_table(
        "\u{feff}1,2\r\n   \n  # indented comment, with a comma\n#x\n\"3\", 4 \n\t5,6\n",
        p,
    )
    .unwrap();
    assert_eq!((t.rows, t.cols), (3, 2));
    assert_eq!(t.values, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let t = io::csv::parse_table("a,b\n1,2\n", p).unwrap();
    assert_eq!(t.values, [1.0, 2.0]);
    // "1,2\n" is 4 bytes, "3,x" starts at byte 4 and x is its column 2
    let e = io::csv::parse_table("1,2\n3,x\n", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 2, column 2 (byte 4)"), "{e}");
    let e = io::csv::parse_table("1,2\n\n# c\n3,\n", p)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 4, column 2") && e.contains("empty cell"),
        "{e}"
    );
    let e = io::csv::parse_table("# only\n\n", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("no data lines"), "{e}");
    // a line over the bound, and values from a reader
    let long = vec![b'1'; io::csv::MAX_LINE_BYTES + 1];
    let e = io::csv::read_table(&long[..], p).unwrap_err().to_string();
    assert!(e.contains("line 1 is longer than the limit"), "{e}");
    let mut ok_then_long = b"1\n2\n".to_vec();
    ok_then_long.extend_from_slice(&long);
    let e = io::csv::read_table(&ok_then_long[..], p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 3 is longer"), "{e}");
    let line = vec![b'0'; io::csv::MAX_LINE_BYTES];
    let t = io::csv::read_table(&line[..], p).unwrap();
    assert_eq!(t.values.len(), 1);
}

/// Big-endian `.npy` files (read in blocks since the reader stopped copying
/// the file) give the same values as little-endian ones: a Fortran-order
/// `>f8` grid and a `>f4` curve, written byte by byte here.
#[test]
fn big_endian_npy_reads_the_same_values() {
    fn npy(descr: &str, fortran: bool, shape: &str, data: &[u8]) -> Vec<u8> {
        let mut dict = format!(
            "{{'descr': '{descr}', 'fortran_order': {}, 'shape': {shape}, }}",
            if fortran { "True" } else { "False" }
        );
        while (10 + dict.len() + 1) % 64 != 0 {
            dict.push(' ');
        }
        dict.push('\n');
        let mut v = b"\x93NUMPY\x01\x00".to_vec();
        v.extend_from_slice(&(dict.len() as u16).to_le_bytes());
        v.extend_from_slice(dict.as_bytes());
        v.extend_from_slice(data);
        v
    }
    let d = tempdir();
    // The grid [[1, 2, 3], [4, 5, 6]] stored column by column.
    let grid: Vec<u8> = [1.0f64, 4.0, 2.0, 5.0, 3.0, 6.0]
        .iter()
        .flat_map(|v| v.to_be_bytes())
        .collect();
    std::fs::write(d.path().join("g.npy"), npy(">f8", true, "(2, 3)", &grid)).unwrap();
    let curve: Vec<u8> = [0.5f32, -1.25, 3.0]
        .iter()
        .flat_map(|v| v.to_be_bytes())
        .collect();
    std::fs::write(d.path().join("c.npy"), npy(">f4", false, "(3,)", &curve)).unwrap();
    let r = ok(
        d.path(),
        &["refine", "--grid", "--input", "g.npy", "--levels", "0"],
    );
    assert_eq!(r.stdout, "1.0,2.0,3.0\n4.0,5.0,6.0\n");
    let r = ok(d.path(), &["refine", "--input", "c.npy", "--levels", "0"]);
    assert_eq!(r.stdout, "0.5\n-1.25\n3.0\n");
}
