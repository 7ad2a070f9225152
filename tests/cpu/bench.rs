//! The benchmark module: the pointwise reference equals the full reference,
//! the workloads are docs/benchmarks.md's, the W6 mask is what it claims, and the
//! runner reports, checks (and can fail) as documented.

use crate::support::bench_support;
use crate::support::fast_support;

use bench_support::*;
use fast_support::*;
use rand::Rng;
use subdiv::bench::pointwise::{curve_points, grid_points};
use subdiv::bench::{
    all_workloads, run_workload, w6_scheme, workload, BenchBackend, CpuBench, OutputCheck,
    RunTiming, RunnerOptions, SampleKind, Shape, Workload, MIN_RANDOM_SAMPLES,
};
use subdiv::bench::{run, BackendChoice, BenchOptions};
use subdiv::cpu::CpuOptions;
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::scheme::CustomMasks;
use subdiv::{reference, Data, Scheme};

#[test]
fn pointwise_curves_equal_the_reference_exactly() {
    let mut rng = rng("pointwise_curves_equal_the_reference_exactly");
    for (name, s) in curve_schemes() {
        for b in BOUNDARIES {
            let levels = 3;
            let n = min_curve(&s, levels, b) + rng.gen_range(0..4);
            let c = rand_curve(&mut rng, n, 2);
            let want = reference::refine_curve(&c, &s, levels, b).unwrap();
            let plan = plan_curve(n, 2, &s, levels, b).unwrap();
            let m = want.len();
            let idx: Vec<usize> = (0..12)
                .map(|_| rng.gen_range(0..m))
                .chain([0, m - 1])
                .collect();
            let got = curve_points(&plan, &c.data, &idx);
            let exp: Vec<f64> = idx.iter().flat_map(|&i| want.point(i).to_vec()).collect();
            assert_eq!(got, exp, "{name}, {b}, n={n}");
        }
    }
}

#[test]
fn pointwise_grids_equal_the_reference_exactly() {
    let mut rng = rng("pointwise_grids_equal_the_reference_exactly");
    for (name, s) in grid_schemes() {
        for b in BOUNDARIES {
            let (r0, c0) = min_grid(&s, 2, b);
            let (rows, cols) = (r0 + rng.gen_range(0..3), c0 + 1);
            let g = rand_grid(&mut rng, rows, cols, 3);
            let want = reference::refine_grid(&g, &s, 2, b).unwrap();
            let plan = plan_grid(rows, cols, 3, &s, 2, b).unwrap();
            let pts: Vec<(usize, usize)> = (0..10)
                .map(|_| (rng.gen_range(0..want.rows), rng.gen_range(0..want.cols)))
                .chain([(0, 0), (want.rows - 1, want.cols - 1)])
                .collect();
            let got = grid_points(&plan, &g.data, cols, &pts);
            let exp: Vec<f64> = pts
                .iter()
                .flat_map(|&(i, j)| want.point(i, j).to_vec())
                .collect();
            assert_eq!(got, exp, "{name}, {b}, {rows}×{cols}");
        }
    }
}

#[test]
fn w6_mask_is_non_separable_and_convergent() {
    let Scheme::Custom(CustomMasks::Grid(m)) = w6_scheme().unwrap() else {
        panic!("W6 must be a 2D custom mask");
    };
    assert_eq!(m.len(), 1);
    let m = &m[0];
    assert_eq!((m.arity, m.rows, m.cols), (2, 7, 7));
    m.check_sum_rules().unwrap();
    assert!(m.rank1_factors().is_none(), "W6 must not be rank 1");
}

fn out_points(w: &Workload) -> usize {
    match w.shape {
        Shape::Curve { n } => plan_curve(n, w.dim, &w.scheme, w.levels, w.boundary)
            .unwrap()
            .output_len(n),
        Shape::Grid { rows, cols } => {
            let (r, c) = plan_grid(rows, cols, w.dim, &w.scheme, w.levels, w.boundary)
                .unwrap()
                .output_shape(rows, cols);
            r * c
        }
    }
}

#[test]
fn workloads_are_benchmark_md() {
    let full = all_workloads(false).unwrap();
    let sizes: Vec<usize> = full.iter().map(out_points).collect();
    assert_eq!(
        sizes[..6],
        [
            1 << 20,
            4096 * 4096,
            746_496,
            16384 * 16384,
            6912 * 6912,
            4096 * 4096
        ]
    );
    assert!(
        (1_000_000..1_100_000).contains(&sizes[6]),
        "W7 makes {}",
        sizes[6]
    );
    let quick = all_workloads(true).unwrap();
    for ((f, q), n) in full.iter().zip(&quick).zip(&sizes) {
        let m = out_points(q);
        assert!(m * 3 < *n, "{} quick makes {m} of {n}", f.id);
        assert_eq!(
            (f.scheme.clone(), f.levels, f.boundary, f.dim),
            (q.scheme.clone(), q.levels, q.boundary, q.dim)
        );
    }
    assert!(workload("W9", false).is_err());
    assert_eq!(workload("w3", true).unwrap().id, "W3");
}

#[test]
fn runner_reports_and_checks() {
    let opts = RunnerOptions {
        runs: 1,
        samples: 64,
    };
    // W2 quick writes 16 MiB, more than the CPU's L2 caches.
    for id in ["W2", "W7", "W5"] {
        let w = workload(id, true).unwrap();
        let mut b: Vec<Box<dyn BenchBackend>> = vec![
            Box::new(CpuBench::<f32>::new(CpuOptions::default()).unwrap()),
            Box::new(
                CpuBench::<f64>::new(CpuOptions {
                    fuse: false,
                    ..CpuOptions::default()
                })
                .unwrap(),
            ),
        ];
        let res = run_workload(&w, &mut b, &opts).unwrap();
        assert_eq!(res.len(), 2);
        for r in &res {
            assert!(r.checked, "{id} on {}: {:?}", r.backend, r);
            assert!(r.median_s > 0.0 && r.memset_bytes_per_s > 0.0 && r.memcpy_bytes_per_s > 0.0);
            let v = serde_json::to_value(r).unwrap();
            for key in [
                "workload",
                "backend",
                "median_s",
                "points_per_s",
                "bytes_per_s",
                "ratio_memset",
                "ratio_memcpy",
                "checked",
            ] {
                assert!(v.get(key).is_some(), "missing {key}");
            }
        }
        assert_eq!(res[0].output_bytes * 2, res[1].output_bytes);
    }
}

/// A backend that returns wrong values at one sampled point.
struct Wrong(CpuBench<f32>);

impl BenchBackend for Wrong {
    fn name(&self) -> String {
        "wrong".into()
    }
    fn value_bytes(&self) -> usize {
        4
    }
    fn tolerance(&self, levels: usize) -> f64 {
        self.0.tolerance(levels)
    }
    fn prepare(&mut self, w: &Workload, input: &Data) -> subdiv::Result<()> {
        self.0.prepare(w, input)
    }
    fn run(&mut self) -> subdiv::Result<RunTiming> {
        self.0.run()
    }
    fn poison(&mut self) -> subdiv::Result<()> {
        self.0.poison()
    }
    fn output_values(&self) -> usize {
        self.0.output_values()
    }
    fn sample(&self, idx: &[usize]) -> subdiv::Result<Vec<f64>> {
        let mut v = self.0.sample(idx)?;
        v[idx.len() / 2] += 1e-3;
        Ok(v)
    }
}

#[test]
fn runner_catches_a_wrong_output() {
    let w = workload("W3", true).unwrap();
    let mut b: Vec<Box<dyn BenchBackend>> = vec![Box::new(Wrong(
        CpuBench::new(CpuOptions::default()).unwrap(),
    ))];
    let r = run_workload(
        &w,
        &mut b,
        &RunnerOptions {
            runs: 1,
            samples: 64,
        },
    )
    .unwrap();
    assert!(!r[0].checked);
    assert_eq!(
        r[0].failed_run,
        Some(0),
        "the warm-up's output is checked too"
    );
    assert!(r[0].max_rel_err.unwrap() > 1e-4);
}

#[test]
fn bench_cli_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.json");
    let opts = BenchOptions {
        workload: vec!["W1".into(), "W6".into()],
        backend: BackendChoice::Cpu,
        quick: true,
        runs: 1,
        json: Some(path.clone()),
        ..BenchOptions::default()
    };
    run(&opts).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 2);
    assert_eq!(list[0]["workload"], "W1");
    assert_eq!(list[1]["workload"], "W6");
    assert!(list
        .iter()
        .all(|r| r["backend"] == "cpu" && r["checked"] == true));
    for r in list {
        // The warm-up and the one timed run, every kind of sample.
        assert_eq!(r["runs_checked"], 2, "{r}");
        for kind in ["edge", "seam", "phase", "interior"] {
            assert!(
                r["sample_counts"][kind].as_u64().unwrap() > 0,
                "{kind}: {r}"
            );
        }
        assert!(r["setup_s"].as_f64().unwrap() > 0.0, "{r}");
        // The least traffic: the input read once, the output written once, in f32.
        let w = workload(r["workload"].as_str().unwrap(), true).unwrap();
        let in_values = w.input().unwrap().values().len() as u64;
        let out_values = r["output_points"].as_u64().unwrap() * w.dim as u64;
        assert_eq!(r["plan_bytes"], (in_values + out_values) * 4, "{r}");
        let rate = r["plan_bytes"].as_f64().unwrap() / r["kernel_s"].as_f64().unwrap();
        assert!((r["plan_bytes_per_s"].as_f64().unwrap() / rate - 1.0).abs() < 1e-9);
        let memset = r["memset_bytes_per_s"].as_f64().unwrap();
        assert!((r["ratio_plan_fill"].as_f64().unwrap() * memset / rate - 1.0).abs() < 1e-9);
        assert_eq!(r["kernel_timer"], "host", "{r}");
    }
    // W1 --quick by hand: 256 points of D = 3, 10 binary levels, periodic.
    assert_eq!(list[0]["plan_bytes"], (256 * 3 + (256 << 10) * 3) * 4);
    let gpu = BenchOptions {
        backend: BackendChoice::Gpu,
        quick: true,
        ..BenchOptions::default()
    };
    let e = run(&gpu).unwrap_err();
    assert!(e.to_string().contains("--backend cpu"), "{e}");
}

fn cpu_f32() -> Box<dyn BenchBackend> {
    Box::new(CpuBench::<f32>::new(CpuOptions::default()).unwrap())
}

#[test]
fn runner_catches_a_skipped_run_a_missing_poison_and_a_short_output() {
    let w = workload("W7", true).unwrap();
    for (fault, why) in [
        (Fault::SkipRun(3), "run 3"),
        (Fault::SkipRun(1), "run 1"),
        (Fault::NoPoison, "poison"),
        (Fault::Short, "values"),
    ] {
        let mut b: Vec<Box<dyn BenchBackend>> = vec![Box::new(Faulty::new(cpu_f32(), fault))];
        let r = run_workload(&w, &mut b, &opts(4)).unwrap();
        assert!(!r[0].checked, "{fault:?} passed: {:?}", r[0]);
        let e = r[0].error.as_deref().unwrap_or_default();
        assert!(e.contains(why), "{fault:?}: {e}");
    }
    // The same wrapper without a fault passes: the check is not just strict.
    let mut b: Vec<Box<dyn BenchBackend>> =
        vec![Box::new(Faulty::new(cpu_f32(), Fault::SkipRun(99)))];
    let r = run_workload(&w, &mut b, &opts(4)).unwrap();
    assert!(r[0].checked, "{:?}", r[0]);
    assert_eq!(r[0].runs_checked, 5);
}

#[test]
fn too_few_samples_is_an_error() {
    let w = workload("W1", true).unwrap();
    let mut b = vec![cpu_f32()];
    let e = run_workload(
        &w,
        &mut b,
        &RunnerOptions {
            runs: 1,
            samples: 2,
        },
    )
    .unwrap_err();
    assert!(e.to_string().contains("samples"), "{e}");
    assert!(
        e.to_string().contains(&MIN_RANDOM_SAMPLES.to_string()),
        "{e}"
    );
}

/// The correct f32 output of `w` on the CPU backend, and its check.
fn correct_output(w: &Workload) -> (Vec<f32>, OutputCheck, f64) {
    let input = w.input().unwrap();
    let check = OutputCheck::new(w, &input, 64).unwrap();
    let mut b = CpuBench::<f32>::new(CpuOptions::default()).unwrap();
    b.prepare(w, &input).unwrap();
    b.run().unwrap();
    let out = b.output().to_vec();
    let tol = b.tolerance(w.levels);
    let v = check.judge_output(&out).unwrap();
    assert!(v.passes(tol), "the unbroken output fails: {}", v.describe());
    (out, check, tol)
}

/// Asserts the check rejects `out`, and that the worst point is of `kind`
/// when one is named.
fn rejected(check: &OutputCheck, out: &[f32], tol: f64, what: &str, kind: Option<SampleKind>) {
    let v = check.judge_output(out).unwrap();
    assert!(!v.passes(tol), "{what} passed the check");
    if let Some(k) = kind {
        assert_eq!(v.worst.map(|w| w.1), Some(k), "{what}: {}", v.describe());
    }
}

#[test]
fn check_rejects_a_wrong_border_seam_phase_and_swapped_tiles() {
    // W2 quick: 2048 × 2048 values, one component.
    let w = workload("W2", true).unwrap();
    let (out, check, tol) = correct_output(&w);
    let (rows, cols) = check.shape();
    let off = |v: &mut Vec<f32>, i: usize| v[i] += 1e-2;
    // A wrong border: one row, then one column, inside the edge band but
    // away from the very ends.
    for r in [3, rows - 5] {
        let mut bad = out.clone();
        (0..cols).for_each(|j| off(&mut bad, r * cols + j));
        rejected(&check, &bad, tol, &format!("wrong row {r}"), None);
    }
    for c in [2, cols - 7] {
        let mut bad = out.clone();
        (0..rows).for_each(|i| off(&mut bad, i * cols + c));
        rejected(&check, &bad, tol, &format!("wrong column {c}"), None);
    }
    // A wrong seam: the last row of the first of four GPU tiles, and the
    // first column after a CPU column tile (within its 32-byte lead).
    let r = rows / 4 - 1;
    let mut bad = out.clone();
    (0..cols).for_each(|j| off(&mut bad, r * cols + j));
    rejected(&check, &bad, tol, "wrong tile seam row", None);
    let c = subdiv::cpu::GRID_TILE_VALUES + 3;
    let mut bad = out.clone();
    (0..rows).for_each(|i| off(&mut bad, i * cols + c));
    rejected(&check, &bad, tol, "wrong column-tile seam", None);
    // Two tiles swapped: the top-left and top-right quarters of the first
    // row band (a tiler placing tile (0, 1) at (0, 0) and back).
    let mut bad = out.clone();
    for i in 0..rows / 4 {
        for j in 0..cols / 2 {
            bad.swap(i * cols + j, i * cols + j + cols / 2);
        }
    }
    rejected(&check, &bad, tol, "swapped tiles", None);
    // One wrong phase: every 8th column (phase 5 of the fused 3-level step),
    // in the middle rows only.
    let mut bad = out.clone();
    for i in rows / 3..2 * rows / 3 {
        for j in (5..cols).step_by(8) {
            off(&mut bad, i * cols + j);
        }
    }
    rejected(&check, &bad, tol, "wrong phase", None);
    // And a wrong length is an error, not a verdict.
    assert!(check.judge_output(&out[1..]).is_err());
}

#[test]
fn check_rejects_a_wrong_curve_chunk_seam_and_end() {
    // W1 quick: 262144 points of 3 components, chunks of 16384/3 points.
    let w = workload("W1", true).unwrap();
    let (out, check, tol) = correct_output(&w);
    let chunk = subdiv::cpu::CURVE_CHUNK_VALUES / 3;
    for (p, what, kind) in [
        // (The first chunk seam lies inside W1's 8185-point end band.)
        (
            2 * chunk,
            "first point of the third chunk",
            SampleKind::Seam,
        ),
        (
            3 * chunk - 1,
            "last point of the third chunk",
            SampleKind::Seam,
        ),
        (
            5 * chunk,
            "first point of the sixth chunk",
            SampleKind::Seam,
        ),
        (
            out.len() / 3 - 9,
            "a point of the end band",
            SampleKind::Edge,
        ),
    ] {
        let mut bad = out.clone();
        bad[p * 3 + 1] -= 1e-2;
        rejected(&check, &bad, tol, what, Some(kind));
    }
}

#[test]
fn samples_cover_every_band_seam_and_phase() {
    for id in ["W2", "W4", "W5", "W1", "W3"] {
        let w = workload(id, true).unwrap();
        let input = w.input().unwrap();
        let check = OutputCheck::new(&w, &input, 64).unwrap();
        let s = check.samples();
        let c = check.counts();
        assert_eq!(c.interior + c.edge + c.seam + c.phase, s.points.len());
        assert!(
            c.edge > 0 && c.seam > 0 && c.phase > 0 && c.interior > 0,
            "{id}: {c:?}"
        );
        let has = |p: (usize, usize)| s.points.binary_search(&p).is_ok();
        let (rows, cols) = check.shape();
        // Every row of the end bands (8 points deep at least) is sampled,
        // and so are both sides of every cut of 2…64 equal tiles.
        for k in 0..8 {
            if rows > 1 {
                assert!(s.points.iter().any(|p| p.0 == k), "{id}: row {k}");
                assert!(
                    s.points.iter().any(|p| p.0 == rows - 1 - k),
                    "{id}: row −{k}"
                );
            }
            assert!(s.points.iter().any(|p| p.1 == k), "{id}: col {k}");
            assert!(
                s.points.iter().any(|p| p.1 == cols - 1 - k),
                "{id}: col −{k}"
            );
        }
        for parts in [2, 4, 8, 16, 32, 64] {
            for t in 1..parts {
                let b = t * cols / parts;
                for j in [b - 1, b] {
                    assert!(s.points.iter().any(|p| p.1 == j), "{id}: col {j}");
                }
                if rows > 1 {
                    let b = t * rows / parts;
                    assert!(s.points.iter().any(|p| p.0 == b - 1), "{id}: row {b}");
                }
            }
        }
        // Every phase of the composite step, in both axes at once.
        let r = match id {
            "W1" => 1024,
            "W3" => 729,
            "W5" => 27,
            _ => 8,
        };
        let phases: std::collections::BTreeSet<_> =
            s.points.iter().map(|p| (p.0 % r, p.1 % r)).collect();
        let want = if rows > 1 { r * r } else { r };
        assert_eq!(phases.len(), want, "{id}: phases sampled");
        assert!(has((0, 0)) && has((rows - 1, cols - 1)), "{id}: corners");
    }
}
