//! Helpers shared by the integration tests.
#![allow(dead_code)]

use rand::rngs::StdRng;
use rand::Rng;
use std::path::PathBuf;

#[allow(unused_imports)] // each test binary uses its own subset
pub use super::seeds::{cases, rel_err, rng, FIXED_SEEDS};

/// `n` values uniform in [-1, 1).
pub fn random_vec(rng: &mut StdRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect()
}

/// The golden vectors: `$SUBDIV_GOLDEN_DIR`, else the vendored `tests/data/golden`.
pub fn golden_dir() -> PathBuf {
    if let Ok(d) = std::env::var("SUBDIV_GOLDEN_DIR") {
        return PathBuf::from(d);
    }
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/golden");
    assert!(
        d.is_dir(),
        "golden vectors not found at {} (set SUBDIV_GOLDEN_DIR)",
        d.display()
    );
    d
}

/// Every golden JSON file, parsed, with its file name.
pub fn golden_files() -> Vec<(String, serde_json::Value)> {
    let mut v: Vec<_> = std::fs::read_dir(golden_dir())
        .expect("read golden dir")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("read golden file");
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                serde_json::from_str(&text).expect("golden JSON"),
            )
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    assert!(v.len() >= 7, "expected the golden files, found {}", v.len());
    v
}

/// A JSON array of numbers as f64s.
pub fn nums(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

/// A JSON array of arrays of numbers, flattened row-major, with its row count.
pub fn nums2(v: &serde_json::Value) -> (usize, usize, Vec<f64>) {
    let rows = v.as_array().expect("array");
    let cols = rows[0].as_array().expect("row").len();
    (rows.len(), cols, rows.iter().flat_map(nums).collect())
}
