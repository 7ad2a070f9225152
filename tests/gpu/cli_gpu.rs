//! `--backend gpu` through the binary: the GPU result agrees with the f64
//! reference backend (`--backend reference`) within the f32 tolerance, the
//! summary says which backend ran, and `subdiv info` reports the adapter.
//! The GPU harness ([`harness`]) reports these tests as ignored when no
//! adapter opens, and fails them with `CI=true`.

use crate::support::cli_support;
use crate::support::harness;
use cli_support::*;
use subdiv::gpu::GpuContext;

fn refine_on_gpu_matches_the_f64_reference(_ctx: &GpuContext) {
    let d = tempdir();
    let input = put(d.path(), "in.csv", &curve_csv(37));
    for (backend, out, says) in [
        ("gpu", "g.csv", "on gpu"),
        ("reference", "c.csv", "(f64 reference)"),
    ] {
        let r = ok(
            d.path(),
            &args(&[
                "--scheme",
                "ternary",
                "--beta0",
                "2.26",
                "--levels",
                "4",
                "--boundary",
                "extrapolate",
                "--input",
                &input,
                "--output",
                out,
                "--backend",
                backend,
            ]),
        );
        assert!(r.stderr.contains(says), "{}", r.stderr);
    }
    let g = get_csv(&d.path().join("g.csv"));
    let c = get_csv(&d.path().join("c.csv"));
    assert_eq!(g.len(), c.len());
    let scale = c.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = g
        .iter()
        .flatten()
        .zip(c.iter().flatten())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // f32 over 4 levels of a 4-tap ternary stencil: ~1e-6 per level, with margin.
    assert!(err / scale < 1e-5, "relative error {}", err / scale);
}

/// A grid over `--memory-budget` written to .npy streams in bands on the
/// backend asked for; the GPU's file agrees with the CPU's.
fn streamed_npy_runs_on_the_gpu_when_asked(_ctx: &GpuContext) {
    let d = tempdir();
    let input = put(d.path(), "in.csv", &grid_csv(11, 9));
    for (backend, out) in [("gpu", "g.npy"), ("cpu", "c.npy")] {
        let r = ok(
            d.path(),
            &args(&[
                "--grid",
                "--levels",
                "3",
                "--memory-budget",
                "20000",
                "--input",
                &input,
                "--output",
                out,
                "--backend",
                backend,
            ]),
        );
        assert!(
            r.stderr.contains(&format!("on {backend}")) && r.stderr.contains("streamed"),
            "{}",
            r.stderr
        );
    }
    let (gs, g) = get_npy(&d.path().join("g.npy"));
    let (cs, c) = get_npy(&d.path().join("c.npy"));
    assert_eq!(gs, cs);
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = g
        .iter()
        .zip(&c)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(err / scale < 1e-5, "relative error {}", err / scale);
}

fn info_reports_adapter_and_limits(ctx: &GpuContext) {
    let d = tempdir();
    let r = ok(d.path(), &["info"]);
    // The binary opens the same adapter as the harness (same environment).
    let name = &ctx.adapter_info().name;
    assert!(
        r.stdout.contains(name.as_str()),
        "{name} missing from:\n{}",
        r.stdout
    );
    for needle in [
        "adapter:",
        "max storage buffer binding",
        "max buffer size",
        "max workgroups",
        "grid of",
    ] {
        assert!(
            r.stdout.contains(needle),
            "{needle} missing from:\n{}",
            r.stdout
        );
    }
}

fn demo_says_which_backend_ran(_ctx: &GpuContext) {
    let d = tempdir();
    let r = ok(d.path(), &["demo", "--out", "o", "--backend", "gpu"]);
    let data: Vec<&str> = r.stdout.lines().filter(|l| l.contains(".csv:")).collect();
    assert_eq!(data.len(), 8, "{}", r.stdout);
    assert!(data.iter().all(|l| l.contains("on gpu")), "{}", r.stdout);
}

/// `--backend auto` on a software adapter (lavapipe: a CPU device) runs the
/// fast CPU backend in f64, silently: its file is byte for byte the one
/// `--backend cpu` writes, and the summary says `cpu (fast f64)`. On a
/// hardware adapter it runs on the GPU. Input beyond f32 (1e308) refines
/// under `auto` on either, where `--backend gpu` refuses it.
fn auto_refine_runs_on_the_cpu_on_a_software_adapter(ctx: &GpuContext) {
    let d = tempdir();
    let input = put(d.path(), "in.csv", &curve_csv(23));
    let software = ctx.adapter_info().device_type == wgpu::DeviceType::Cpu;
    let mut stderr = Vec::new();
    for (backend, out) in [("auto", "a.csv"), ("cpu", "c.csv")] {
        let r = ok(
            d.path(),
            &args(&[
                "--levels",
                "3",
                "--input",
                &input,
                "--output",
                out,
                "--backend",
                backend,
            ]),
        );
        stderr.push(r.stderr);
    }
    if software {
        assert!(stderr[0].contains("on cpu (fast f64)"), "{}", stderr[0]);
        assert!(!stderr[0].contains("subdiv:"), "a notice: {}", stderr[0]);
        let a = std::fs::read(d.path().join("a.csv")).unwrap();
        let c = std::fs::read(d.path().join("c.csv")).unwrap();
        assert_eq!(
            a, c,
            "auto on a software adapter wrote other values than cpu"
        );
    } else {
        assert!(stderr[0].contains("on gpu"), "{}", stderr[0]);
    }
    let big = put(d.path(), "big.csv", "0\n1e308\n-1e308\n1.7e308\n");
    let r = run(d.path(), &args(&["--input", &big, "--backend", "gpu"]));
    assert_eq!(r.code, Some(2), "{}", r.stderr);
    assert!(r.stderr.contains("f32 range"), "{}", r.stderr);
    let r = ok(d.path(), &args(&["--input", &big, "--backend", "auto"]));
    let rows: Vec<f64> = r
        .stdout
        .lines()
        .map(|l| l.trim().parse::<f64>().unwrap())
        .collect();
    assert_eq!(rows.len(), 8, "{}", r.stdout);
    assert!(rows.iter().any(|v| v.abs() > 1e307), "{}", r.stdout);
    let want = ok(d.path(), &args(&["--input", &big, "--backend", "cpu"]));
    assert_eq!(r.stdout, want.stdout);
}

/// The demo under `auto` refines where `refine` would: on the CPU (f64) on
/// a software adapter, on the GPU otherwise.
fn demo_auto_follows_the_refine_rule(ctx: &GpuContext) {
    let d = tempdir();
    let r = ok(d.path(), &["demo", "--out", "o", "--backend", "auto"]);
    let data: Vec<&str> = r.stdout.lines().filter(|l| l.contains(".csv:")).collect();
    assert_eq!(data.len(), 8, "{}", r.stdout);
    let want = if ctx.adapter_info().device_type == wgpu::DeviceType::Cpu {
        "on cpu (fast f64)"
    } else {
        "on gpu"
    };
    assert!(data.iter().all(|l| l.contains(want)), "{}", r.stdout);
}

/// One budget floor for every backend: a grid job at its floor runs on
/// the reference, the fast CPU backend and the GPU; one byte below, all
/// three refuse with the same line.
fn every_backend_has_the_same_budget_floor(_ctx: &GpuContext) {
    let d = tempdir();
    let d = d.path();
    put(d, "g42.csv", "1,2\n3,4\n5,6\n7,8\n");
    for extra in [&[][..], &["--no-fuse", "--no-separable"][..]] {
        let job = |budget: u64, backend: &str, out: &str| -> Vec<String> {
            let mut v: Vec<String> = [
                "refine",
                "--grid",
                "--m",
                "3",
                "--n",
                "3",
                "--mu",
                "-3/32",
                "--levels",
                "4",
                "--input",
                "g42.csv",
                "--output",
                out,
                "--backend",
                backend,
                "--memory-budget",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect();
            v.push(budget.to_string());
            v.extend(extra.iter().map(|s| s.to_string()));
            v
        };
        // The floor, from the refusal of a budget far below it (a CSV input
        // is first refused while read: follow the messages up).
        let mut floor = 1u64;
        loop {
            let a = job(floor, "gpu", "o.npy");
            let a: Vec<&str> = a.iter().map(String::as_str).collect();
            let r = run(d, &a);
            if r.code == Some(0) {
                break;
            }
            let at = r.stderr.find("needs at least ").expect("a floor") + 15;
            let n: u64 = r.stderr[at..].split(' ').next().unwrap().parse().unwrap();
            assert!(n > floor, "{}", r.stderr);
            floor = n;
        }
        let mut lines = Vec::new();
        for backend in ["reference", "cpu", "gpu"] {
            let a = job(floor, backend, &format!("{backend}.npy"));
            ok(d, &a.iter().map(String::as_str).collect::<Vec<_>>());
            let a = job(floor - 1, backend, "x.npy");
            lines.push(fails(
                d,
                &a.iter().map(String::as_str).collect::<Vec<_>>(),
                &["needs at least"],
            ));
        }
        assert!(lines.iter().all(|l| *l == lines[0]), "{lines:#?}");
        let (r, g) = (
            get_npy(&d.join("reference.npy")),
            get_npy(&d.join("gpu.npy")),
        );
        assert_eq!(r.0, g.0);
        assert_eq!(r.0, get_npy(&d.join("cpu.npy")).0);
        let scale = r.1.iter().fold(1.0f64, |m, x| m.max(x.abs()));
        for (a, b) in r.1.iter().zip(&g.1) {
            assert!((a - b).abs() <= 1e-4 * scale, "{a} vs {b}");
        }
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "every_backend_has_the_same_budget_floor",
            every_backend_has_the_same_budget_floor,
        ),
        harness::gpu(
            "refine_on_gpu_matches_the_f64_reference",
            refine_on_gpu_matches_the_f64_reference,
        ),
        harness::gpu(
            "streamed_npy_runs_on_the_gpu_when_asked",
            streamed_npy_runs_on_the_gpu_when_asked,
        ),
        harness::gpu(
            "info_reports_adapter_and_limits",
            info_reports_adapter_and_limits,
        ),
        harness::gpu("demo_says_which_backend_ran", demo_says_which_backend_ran),
        harness::gpu(
            "auto_refine_runs_on_the_cpu_on_a_software_adapter",
            auto_refine_runs_on_the_cpu_on_a_software_adapter,
        ),
        harness::gpu(
            "demo_auto_follows_the_refine_rule",
            demo_auto_follows_the_refine_rule,
        ),
    ];
    harness::module(module_path!(), tests)
}
