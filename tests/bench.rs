//! The benchmark module: the pointwise reference equals the full reference,
//! the workloads are BENCH.md's, the W6 mask is what it claims, and the
//! runner reports, checks (and can fail) as documented.

mod fast_support;

use clap::Parser;
use fast_support::*;
use rand::Rng;
use subdiv::bench::cli::{run, BenchArgs};
use subdiv::bench::pointwise::{curve_points, grid_points};
use subdiv::bench::{
    all_workloads, run_workload, w6_scheme, workload, BenchBackend, CpuBench, RunTiming,
    RunnerOptions, Shape, Workload,
};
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
    // W2 quick writes 16 MiB: the non-temporal store path.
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
            samples: 32,
        },
    )
    .unwrap();
    assert!(!r[0].checked);
    assert!(r[0].max_rel_err.unwrap() > 1e-4);
}

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: BenchArgs,
}

#[test]
fn bench_cli_writes_json() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.json");
    let cli = Cli::parse_from([
        "bench",
        "--workload",
        "W1,W6",
        "--backend",
        "cpu",
        "--quick",
        "--runs",
        "1",
        "--json",
        path.to_str().unwrap(),
    ]);
    run(&cli.args).unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let list = v.as_array().unwrap();
    assert_eq!(list.len(), 2);
    assert_eq!(list[0]["workload"], "W1");
    assert_eq!(list[1]["workload"], "W6");
    assert!(list
        .iter()
        .all(|r| r["backend"] == "cpu" && r["checked"] == true));
    let gpu = Cli::parse_from(["bench", "--backend", "gpu", "--quick"]);
    let e = run(&gpu.args).unwrap_err();
    assert!(e.to_string().contains("--backend cpu"), "{e}");
}
