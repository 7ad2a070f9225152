//! `subdiv demo` runs without a GPU, writes what it says it writes, and its
//! results agree with independent facts: the golden file of Table 3 (G01),
//! the ternary scheme's interpolation of the data, and the ends `extrapolate` keeps.
// Table 5 starts with 0.6931 (ln 2 to four places, as printed): data, not a constant.
#![allow(clippy::approx_constant)]

use crate::support::cli_support;
use cli_support::*;
use std::path::Path;

const TABLE3: [[f64; 2]; 11] = [
    [0.1, 1.0],
    [4.0, 1.0],
    [6.5, 2.0],
    [10.0, 3.5],
    [15.0, 5.5],
    [25.0, 5.5],
    [40.0, 10.0],
    [50.0, 10.0],
    [62.0, 12.5],
    [65.0, 18.0],
    [66.0, 20.0],
];

const TABLE5: [[f64; 4]; 4] = [
    [0.6931, 9.2104, 10.5967, 11.4076],
    [9.2104, 9.9035, 10.8198, 11.5129],
    [10.5967, 10.8198, 11.2898, 11.7753],
    [11.4076, 11.5129, 11.7753, 12.1007],
];

fn column(rows: &[Vec<f64>], c: usize) -> Vec<f64> {
    rows.iter().map(|r| r[c]).collect()
}

#[test]
fn demo_writes_what_it_prints() {
    let d = tempdir();
    let r = ok(d.path(), &["demo", "--out", "res/x"]);
    let lines: Vec<&str> = r.stdout.lines().filter(|l| l.contains(".csv:")).collect();
    assert_eq!(lines.len(), 8, "{}", r.stdout);
    let mut files: Vec<String> = Vec::new();
    // The figures: PNG files that decode, one per line; the surfaces need a GPU.
    let pngs: Vec<&str> = r.stdout.lines().filter(|l| l.contains(".png:")).collect();
    // This test opens the GPU itself, so it takes the application's first step.
    subdiv::gpu::ensure_runtime_dir();
    let want = if subdiv::backend::gpu_available() {
        9
    } else {
        6
    };
    assert_eq!(pngs.len(), want, "{}", r.stdout);
    for l in &pngs {
        let path = l
            .strip_prefix("wrote ")
            .and_then(|s| s.split(':').next())
            .unwrap();
        let img = image::open(d.path().join(path)).unwrap_or_else(|e| panic!("{path}: {e}"));
        assert!(img.width() >= 400 && img.height() >= 300, "{path}");
        files.push(path.to_string());
    }
    for l in &lines {
        let path = l
            .strip_prefix("wrote ")
            .and_then(|s| s.split(':').next())
            .unwrap_or_else(|| panic!("unexpected line {l}"));
        assert!(path.starts_with("res/x/"), "{l}");
        let rows = get_csv(&d.path().join(path));
        // the printed shape is the file's shape
        let shape = if l.contains(" grid") {
            format!("{}×{} grid", rows.len(), rows[0].len())
        } else {
            format!("{} points × {}", rows.len(), rows[0].len())
        };
        assert!(l.contains(&shape), "{l}: file holds {shape}");
        assert!(
            l.contains("levels")
                && ["trim", "extrapolate", "reflect"]
                    .iter()
                    .any(|b| l.contains(b)),
            "{l}"
        );
        files.push(path.to_string());
    }
    let mut on_disk: Vec<String> = tree(&d.path().join("res/x"))
        .into_iter()
        .map(|p| format!("res/x/{}", p.display()))
        .collect();
    on_disk.sort();
    files.sort();
    assert_eq!(files, on_disk, "stray or missing files");
    assert!(r.stderr.is_empty(), "{}", r.stderr);
}

#[test]
fn demo_defaults_to_out() {
    let d = tempdir();
    ok(d.path(), &["demo"]);
    assert!(d.path().join("out/table3_binary_trim.csv").is_file());
    assert!(d.path().join("out/table5_ternary.csv").is_file());
}

#[test]
fn demo_results_agree_with_independent_facts() {
    let d = tempdir();
    ok(d.path(), &["demo", "--out", "o"]);
    let o = d.path().join("o");

    // Table 3 y with P(1,0,1/10), trim, 3 levels is golden case G01.
    let golden = std::env::var_os("SUBDIV_GOLDEN_DIR")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden"));
    let g01: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(golden.join("G01_binary_open_table3y_q10_mu0.1.json"))
            .unwrap_or_else(|e| panic!("golden G01 in {}: {e}", golden.display())),
    )
    .unwrap();
    let want: Vec<f64> = g01["output_f64"][2]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let trim = get_csv(&o.join("table3_binary_trim.csv"));
    let y = column(&trim, 1);
    assert_eq!(y.len(), want.len());
    for (a, b) in y.iter().zip(&want) {
        assert!((a - b).abs() <= 1e-13 * 20.0, "{a} vs {b}");
    }

    // The ternary scheme interpolates: every 27th point after 3 levels is a datum.
    let t = get_csv(&o.join("table3_ternary_extrapolate.csv"));
    assert_eq!(t.len(), 27 * 10 + 1);
    for (i, p) in TABLE3.iter().enumerate() {
        assert_eq!(t[27 * i], p.to_vec(), "point {i}");
    }
    let t5 = get_csv(&o.join("table5_ternary.csv"));
    assert_eq!((t5.len(), t5[0].len()), (82, 82));
    for (i, row) in TABLE5.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            assert_eq!(t5[27 * i][27 * j], *v, "({i}, {j})");
        }
    }

    // extrapolate with a symmetric mask of integer centre keeps the end points.
    let e = get_csv(&o.join("table3_binary_extrapolate.csv"));
    for (got, want) in [(&e[0], TABLE3[0]), (e.last().unwrap(), TABLE3[10])] {
        for c in 0..2 {
            assert!(
                (got[c] - want[c]).abs() <= 1e-12 * 66.0,
                "{got:?} vs {want:?}"
            );
        }
    }
    assert_eq!(e.len(), 16 * 10 + 1);

    // reflect keeps r(N − 1) + 1 points per level for the integer centre τ = 3,
    // and the mirror makes the curve leave the end points flat: its ends lie
    // strictly inside the data (an approximating scheme pulls them towards
    // the mirrored neighbour).
    let m = get_csv(&o.join("table3_binary_reflect.csv"));
    assert_eq!(m.len(), 8 * 10 + 1);
    assert!(
        m[0][0] > TABLE3[0][0] && m[0][0] < TABLE3[1][0],
        "{:?}",
        m[0]
    );
}
