//! Every golden file in `tests/data/golden` (or `$SUBDIV_GOLDEN_DIR`), refined
//! through the `subdiv` binary, matches `output_f64` and the exactly rounded
//! result to 1e-13 relative (‖got − ref‖∞ ≤ 1e-13 · ‖ref‖∞).

use crate::support::cli_support;
use cli_support::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn golden_dir() -> PathBuf {
    std::env::var_os("SUBDIV_GOLDEN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden"))
}

fn golden_files() -> Vec<PathBuf> {
    let dir = golden_dir();
    let mut v: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| {
            panic!(
                "golden directory {} ({e}); set SUBDIV_GOLDEN_DIR",
                dir.display()
            )
        })
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    v.sort();
    v
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        _ => panic!("not a number: {v}"),
    }
}

fn text(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Number(n) => n.to_string(),
        _ => panic!("not a parameter: {v}"),
    }
}

fn close(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(
        err <= 1e-13 * scale,
        "{what}: max error {err:e} (scale {scale:e})"
    );
}

/// The levels of a golden case as the golden file stores them: 1-D kinds hold
/// every level, 2-D kinds one array (the last level).
fn expected(case: &Value, key: &str) -> Vec<Vec<f64>> {
    let out = &case[key];
    if case["kind"] == "binary_2d" {
        vec![floats(out)]
    } else {
        out.as_array().unwrap().iter().map(floats).collect()
    }
}

#[test]
fn golden_files_through_the_cli() {
    let files = golden_files();
    assert!(
        files.len() >= 7,
        "only {} golden files in {}",
        files.len(),
        golden_dir().display()
    );
    let mut kinds = std::collections::BTreeSet::new();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let case: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let kind = case["kind"].as_str().unwrap().to_string();
        kinds.insert(kind.clone());
        let levels = case["levels"].as_u64().unwrap().to_string();
        let boundary = match case["boundary"].as_str().unwrap() {
            "open" => "trim",
            b => b,
        }
        .to_string();
        let d = tempdir();
        let input = &case["input"];
        let grid = kind == "binary_2d";
        let rows: Vec<Vec<f64>> = if grid {
            input.as_array().unwrap().iter().map(floats).collect()
        } else {
            floats(input).into_iter().map(|x| vec![x]).collect()
        };
        put(d.path(), "in.csv", &csv_rows(&rows));
        let s = &case["scheme"];
        let mut args: Vec<String> = [
            "refine",
            "--input",
            "in.csv",
            "--output",
            "last.npy",
            "--all-levels",
            "lv",
        ]
        .map(String::from)
        .to_vec();
        args.extend([
            "--levels".into(),
            levels.clone(),
            "--boundary".into(),
            boundary,
        ]);
        if grid {
            args.push("--grid".into());
        }
        match kind.as_str() {
            "binary_1d" | "binary_2d" => args.extend([
                "--scheme".into(),
                "binary".into(),
                "--m".into(),
                text(&s["m"]),
                "--n".into(),
                text(&s["n"]),
                "--mu".into(),
                text(&s["mu"]),
            ]),
            "ternary_1d" => args.extend([
                "--scheme".into(),
                "ternary".into(),
                "--beta0".into(),
                text(&s["beta0"]),
            ]),
            k => panic!("{name}: unknown kind {k}"),
        }
        let argv: Vec<&str> = args.iter().map(String::as_str).collect();
        ok(d.path(), &argv);

        let want = expected(&case, "output_f64");
        let exact_key = if case.get("output_exact_rounded").is_some() {
            "output_exact_rounded"
        } else {
            "output_hp_rounded"
        };
        let exact = expected(&case, exact_key);
        let n_levels: usize = levels.parse().unwrap();
        let first = n_levels + 1 - want.len();
        for (k, (w, x)) in want.iter().zip(&exact).enumerate() {
            let level = first + k;
            let (_, got) = get_npy(&d.path().join(format!("lv/level_{level}.npy")));
            close(&got, w, &format!("{name} level {level} vs output_f64"));
            close(&got, x, &format!("{name} level {level} vs {exact_key}"));
        }
        let (shape, last) = get_npy(&d.path().join("last.npy"));
        close(&last, want.last().unwrap(), &format!("{name} --output"));
        if grid {
            let out = case["output_f64"].as_array().unwrap();
            assert_eq!(
                shape,
                [out.len() as u64, out[0].as_array().unwrap().len() as u64],
                "{name}"
            );
        } else {
            assert_eq!(shape, [want.last().unwrap().len() as u64, 1], "{name}");
        }
    }
    for k in ["binary_1d", "ternary_1d", "binary_2d"] {
        assert!(kinds.contains(k), "no golden case of kind {k}");
    }
}
