//! The golden vectors of `tests/data/golden/` through the GPU path, against their
//! exactly rounded results, to the f32 tolerance of `common::tolerance`.
//!
//! The folder is `$SUBDIV_GOLDEN_DIR`, else the vendored `tests/data/golden`;
//! a missing folder is a failure, never a skip.

use crate::support::gpu_common;

use gpu_common::*;
use serde_json::Value;
use std::path::PathBuf;
use subdiv::custom::parse_rational;
use subdiv::gpu::GpuContext;
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::{Boundary, Curve, Grid, Scheme};

fn golden_dir() -> PathBuf {
    let dir = std::env::var_os("SUBDIV_GOLDEN_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden"));
    assert!(
        dir.is_dir(),
        "the golden folder {} is missing (set SUBDIV_GOLDEN_DIR)",
        dir.display()
    );
    dir
}

fn num(v: &Value) -> f64 {
    match v {
        Value::Number(n) => n.as_f64().expect("number"),
        Value::String(s) => parse_rational(s).unwrap_or_else(|| panic!("not a number: {s}")),
        _ => panic!("not a number: {v}"),
    }
}

fn list(v: &Value) -> Vec<f64> {
    v.as_array().expect("list").iter().map(num).collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("list of rows")
        .iter()
        .map(list)
        .collect()
}

fn boundary(v: &Value) -> Boundary {
    match v.as_str().expect("boundary") {
        "open" => Boundary::Trim,
        s => s.parse().expect("boundary name"),
    }
}

fn scheme(g: &Value) -> Scheme {
    let s = &g["scheme"];
    match g["kind"].as_str().expect("kind") {
        "ternary_1d" => Scheme::ternary(num(&s["beta0"])).expect("β0"),
        _ => Scheme::binary(
            s["m"].as_u64().expect("m") as u32,
            s["n"].as_u64().expect("n") as u32,
            num(&s["mu"]),
        )
        .expect("P(m,n,μ)"),
    }
}

fn expected(g: &Value) -> &Value {
    g.get("output_exact_rounded")
        .or_else(|| g.get("output_hp_rounded"))
        .expect("an exactly rounded output")
}

fn golden_files_through_the_gpu(ctx: &GpuContext) {
    let dir = golden_dir();
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("golden folder readable")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    assert!(!files.is_empty(), "no golden files in {}", dir.display());
    let mut kinds = std::collections::BTreeSet::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let g: Value = serde_json::from_str(&std::fs::read_to_string(f).expect("readable"))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let kind = g["kind"].as_str().expect("kind").to_string();
        let scheme = scheme(&g);
        let b = boundary(&g["boundary"]);
        let levels = g["levels"].as_u64().expect("levels") as usize;
        match kind.as_str() {
            "binary_1d" | "ternary_1d" => {
                if kind == "binary_1d" {
                    // Same mask as the file's, so the comparison is of the same scheme.
                    let ours = scheme.curve_mask(0).expect("mask");
                    let theirs = list(&g["mask"]);
                    assert_eq!(ours.lo, 0, "{name}");
                    assert_close(&format!("{name}: mask"), &ours.coeffs, &theirs, 1e-15);
                }
                let input = Curve::scalar(list(&g["input"])).expect("input");
                let plan = plan_curve(input.len(), 1, &scheme, levels, b).expect("plan");
                let tol = curve_tolerance(&plan);
                let run = ctx
                    .run_curve_plan(&plan, &input, &poisoned_all())
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                let want = expected(&g).as_array().expect("levels");
                assert_eq!(want.len(), levels, "{name}");
                for ((k, got), w) in run.levels.iter().zip(want) {
                    assert_close(&format!("{name}, level {k}"), &got.data, &list(w), tol);
                }
            }
            "binary_2d" => {
                let ours = scheme.grid_mask(0).expect("mask");
                let theirs = rows(&g["mask"]);
                assert_eq!(
                    (ours.rows, ours.cols),
                    (theirs.len(), theirs[0].len()),
                    "{name}"
                );
                assert_close(
                    &format!("{name}: mask"),
                    &ours.coeffs,
                    &theirs.concat(),
                    1e-15,
                );
                let input = rows(&g["input"]);
                let grid =
                    Grid::new(input.len(), input[0].len(), 1, input.concat()).expect("input");
                let plan = plan_grid(grid.rows, grid.cols, 1, &scheme, levels, b).expect("plan");
                let tol = grid_tolerance(&plan);
                let run = ctx
                    .run_grid_plan(&plan, &grid, &poisoned_all())
                    .unwrap_or_else(|e| panic!("{name}: {e}"));
                let want = rows(expected(&g));
                let (_, got) = run.levels.last().expect("last level");
                assert_eq!(
                    (got.rows, got.cols),
                    (want.len(), want[0].len()),
                    "{name}: shape"
                );
                assert_close(
                    &format!("{name}, level {levels}"),
                    &got.data,
                    &want.concat(),
                    tol,
                );
            }
            other => panic!("{name}: unknown kind {other}"),
        }
        kinds.insert(kind);
    }
    for k in ["binary_1d", "ternary_1d", "binary_2d"] {
        assert!(kinds.contains(k), "no golden file of kind {k}");
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![harness::gpu(
        "golden_files_through_the_gpu",
        golden_files_through_the_gpu,
    )];
    harness::module(module_path!(), tests)
}
