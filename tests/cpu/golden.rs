//! Every golden vector of `tests/data/golden` through the library's f64 reference.

use crate::support::common;

use common::{nums, nums2, rel_err};
use serde_json::Value;
use subdiv::custom::parse_rational;
use subdiv::mask::Mask1;
use subdiv::reference::{refine_curve_levels, refine_grid_levels};
use subdiv::scheme::{self, CustomMasks, Scheme};
use subdiv::{Boundary, Curve, Grid};

fn boundary(g: &Value) -> Boundary {
    match g["boundary"].as_str().unwrap() {
        "open" => Boundary::Trim,
        "periodic" => Boundary::Periodic,
        b => panic!("unknown golden boundary {b}"),
    }
}

fn binary_params(g: &Value) -> (u32, u32, f64) {
    let s = &g["scheme"];
    let mu = match &s["mu"] {
        Value::String(t) => parse_rational(t).unwrap(),
        v => v.as_f64().unwrap(),
    };
    (
        s["m"].as_u64().unwrap() as u32,
        s["n"].as_u64().unwrap() as u32,
        mu,
    )
}

/// Our scheme for a golden file, and (for binary files) the scheme built from
/// the file's stored mask doubles, which must reproduce `output_f64` bit for bit.
fn schemes(g: &Value) -> (Scheme, Option<Scheme>) {
    match g["kind"].as_str().unwrap() {
        "binary_1d" => {
            let (m, n, mu) = binary_params(g);
            let stored = Mask1::new(2, 0, nums(&g["mask"])).unwrap();
            let ours = scheme::binary_mask(m, n, mu);
            assert!(
                rel_err(&ours.coeffs, &stored.coeffs) < 1e-15,
                "mask of {}",
                g["id"]
            );
            (
                Scheme::binary(m, n, mu).unwrap(),
                Some(Scheme::Custom(CustomMasks::Curve(vec![stored]))),
            )
        }
        "binary_2d" => {
            let (m, n, mu) = binary_params(g);
            let (r, c, stored) = nums2(&g["mask"]);
            let ours = scheme::bivariate_mask(m, n, mu);
            assert_eq!((ours.rows, ours.cols), (r, c));
            assert!(
                rel_err(&ours.coeffs, &stored) < 1e-15,
                "mask of {}",
                g["id"]
            );
            let stored = subdiv::Mask2::new(2, [0, 0], r, c, stored).unwrap();
            (
                Scheme::binary(m, n, mu).unwrap(),
                Some(Scheme::Custom(CustomMasks::Grid(vec![stored]))),
            )
        }
        "ternary_1d" => {
            let beta0 = g["scheme"]["beta0"].as_f64().unwrap();
            let params = g["per_level_parameters_f64"].as_array().unwrap();
            let ours = scheme::ternary_levels(beta0, params.len());
            for (p, o) in params.iter().zip(&ours) {
                // Same formula, same f64 operations: bit-identical parameters.
                assert_eq!(p["gamma"].as_f64().unwrap(), o.gamma);
                assert_eq!(nums(&p["weights"]), o.weights.to_vec());
            }
            (Scheme::ternary(beta0).unwrap(), None)
        }
        k => panic!("unknown golden kind {k}"),
    }
}

fn exact_key(g: &Value) -> &Value {
    g.get("output_exact_rounded")
        .or_else(|| g.get("output_hp_rounded"))
        .expect("exact output")
}

#[test]
fn golden_curves() {
    let mut seen = 0;
    for (name, g) in common::golden_files() {
        if !g["kind"].as_str().unwrap().ends_with("_1d") {
            continue;
        }
        seen += 1;
        let levels = g["levels"].as_u64().unwrap() as usize;
        let input = Curve::scalar(nums(&g["input"])).unwrap();
        let (ours, stored) = schemes(&g);
        let got = refine_curve_levels(&input, &ours, levels, boundary(&g)).unwrap();
        let f64s = g["output_f64"].as_array().unwrap();
        let exact = exact_key(&g).as_array().unwrap();
        assert_eq!(got.len(), levels);
        for k in 0..levels {
            let want = nums(&f64s[k]);
            assert_eq!(got[k].data.len(), want.len(), "{name} level {}", k + 1);
            // A few ulps of the independent f64 result, ~1e-13 of the exact one.
            assert!(
                rel_err(&got[k].data, &want) < 1e-14,
                "{name} level {} vs output_f64",
                k + 1
            );
            assert!(
                rel_err(&got[k].data, &nums(&exact[k])) < 1e-13,
                "{name} level {} vs exact",
                k + 1
            );
        }
        if let Some(stored) = stored {
            let bit = refine_curve_levels(&input, &stored, levels, boundary(&g)).unwrap();
            for k in 0..levels {
                assert_eq!(
                    bit[k].data,
                    nums(&f64s[k]),
                    "{name}: stored mask, level {} bit for bit",
                    k + 1
                );
            }
        }
    }
    assert!(seen >= 5);
}

#[test]
fn golden_grids() {
    let mut seen = 0;
    for (name, g) in common::golden_files() {
        if g["kind"].as_str().unwrap() != "binary_2d" {
            continue;
        }
        seen += 1;
        let levels = g["levels"].as_u64().unwrap() as usize;
        let (r, c, data) = nums2(&g["input"]);
        let input = Grid::new(r, c, 1, data).unwrap();
        let (ours, stored) = schemes(&g);
        let got = refine_grid_levels(&input, &ours, levels, boundary(&g)).unwrap();
        let last = got.last().unwrap();
        let (wr, wc, want) = nums2(&g["output_f64"]);
        assert_eq!((last.rows, last.cols), (wr, wc), "{name}");
        assert!(rel_err(&last.data, &want) < 1e-14, "{name} vs output_f64");
        let (_, _, exact) = nums2(exact_key(&g));
        assert!(rel_err(&last.data, &exact) < 1e-13, "{name} vs exact");
        let bit = refine_grid_levels(&input, &stored.unwrap(), levels, boundary(&g)).unwrap();
        assert_eq!(
            bit.last().unwrap().data,
            want,
            "{name}: stored mask bit for bit"
        );
    }
    assert!(seen >= 2);
}

#[test]
fn table5_open_gives_three_by_four() {
    // Golden README §3: Table 5 (4×4) with the 7×6 mask, trimmed, gives 3×4 points.
    let g = Grid::new(4, 4, 1, vec![1.0; 16]).unwrap();
    let out =
        subdiv::reference::refine_grid(&g, &Scheme::binary(1, 0, 0.1).unwrap(), 1, Boundary::Trim)
            .unwrap();
    assert_eq!((out.rows, out.cols), (3, 4));
}
