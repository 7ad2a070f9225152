//! One door for every backend: the same [`Job`]
//! through [`subdiv::backend::refine_on`] on the reference, the fast CPU
//! backend and the GPU gives the same levels for every output kind (the
//! last level, every level, a stream to `.npy`) — 1e-12 between the CPU
//! backends, the documented f32 bound ([`gpu_common::tolerance`]) on the
//! GPU — and the same bad jobs are refused alike, streams included; `auto`
//! falls back for streams as for in-memory outputs.

use crate::support::gpu_common;

use gpu_common::*;
use rand::Rng;
use std::path::Path;
use subdiv::backend::{refine_on, Reference};
use subdiv::cpu::{Cpu, CpuOptions};
use subdiv::gpu::GpuContext;
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::scheme::CustomMasks;
use subdiv::{
    Backend, BackendUsed, Boundary, Curve, Data, Error, Grid, Job, Precision, Produced, Refiner,
    Scheme,
};

const CPU_TOL: f64 = 1e-12;

fn cpu() -> Cpu {
    Cpu::new(CpuOptions::default()).unwrap()
}

/// The levels a job produced, read back from its file when it streamed.
fn levels(r: subdiv::Refined, grid: bool) -> Vec<Vec<f64>> {
    match r.output {
        Produced::Levels(v) => v.into_iter().map(|d| d.values().to_vec()).collect(),
        Produced::File { path, .. } => {
            let d = subdiv::io::read(&path, grid).unwrap();
            vec![d.values().to_vec()]
        }
        Produced::Bands { .. } => panic!("no job here streams to bands"),
    }
}

/// The jobs of one input: last level, every level, and a stream to `dir`
/// under a budget half the output's (so it is cut).
fn jobs(
    data: Data,
    s: &Scheme,
    k: usize,
    b: Boundary,
    out_values: usize,
    dir: &Path,
    tag: &str,
) -> Vec<(String, Job)> {
    let base = Job::new(data, s.clone(), k, b);
    let budget = (out_values * 8 / 2) as u64;
    vec![
        ("last".into(), base.clone()),
        ("every".into(), base.clone().every_level()),
        (
            "stream".into(),
            base.stream_to(dir.join(format!("{tag}.npy")), Precision::F64)
                .with_budget(budget),
        ),
    ]
}

fn compare(what: &str, got: &[Vec<f64>], want: &[Vec<f64>], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: levels");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert_eq!(g.len(), w.len(), "{what}: level {k} size");
        assert_close(&format!("{what}, level {k}"), g, w, tol);
    }
}

/// Reference, fast CPU and (when given) GPU on the same jobs.
fn same_job_everywhere(ctx: Option<&GpuContext>) {
    let mut rng = rng("door_same_job");
    let dir = tempfile::tempdir().unwrap();
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    for b in [
        Boundary::Periodic,
        Boundary::Trim,
        Boundary::Extrapolate,
        Boundary::Reflect,
    ] {
        let n = 23;
        let c = Curve::new(2, random_values(&mut rng, 2 * n)).unwrap();
        let cp = plan_curve(n, 2, &s, 3, b).unwrap();
        let (rows, cols) = (11, 9);
        let g = Grid::new(rows, cols, 1, random_values(&mut rng, rows * cols)).unwrap();
        let gp = plan_grid(rows, cols, 1, &s, 2, b).unwrap();
        let (ro, co) = gp.output_shape(rows, cols);
        let cases = [
            (
                Data::Curve(c),
                3,
                cp.output_len(n) * 2,
                curve_tolerance(&cp),
                false,
            ),
            (Data::Grid(g), 2, ro * co, grid_tolerance(&gp), true),
        ];
        for (data, k, out, gpu_tol, grid) in cases {
            for (kind, job) in jobs(
                data.clone(),
                &s,
                k,
                b,
                out,
                dir.path(),
                &format!("{b}-{grid}"),
            ) {
                let what = format!("{b}, grid={grid}, {kind}");
                let mut job = job;
                // A stream under the least of 1/2, 5/8, 3/4, 7/8 of the output's
                // bytes that the CPU's band model accepts: always cut in pieces.
                let mut r = refine_on(&job, &cpu());
                for eighths in [5, 6, 7] {
                    if !matches!(r, Err(Error::MemoryBudget { .. })) {
                        break;
                    }
                    job.options.memory_budget = Some((out * 8 * eighths / 8) as u64);
                    r = refine_on(&job, &cpu());
                }
                let r = r.unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(r.used, BackendUsed::Cpu);
                if kind == "stream" {
                    let t = r.report.tiles;
                    assert!(t > 1, "{what}: cpu streamed in {t} piece(s)");
                }
                // Read each result before the next backend rewrites the same file.
                let got = levels(r, grid);
                let want = levels(refine_on(&job, &Reference).unwrap(), grid);
                compare(&format!("cpu {what}"), &got, &want, CPU_TOL);
                if let Some(ctx) = ctx {
                    let r = ctx.refine(&job).unwrap();
                    assert!(matches!(r.used, BackendUsed::Gpu { .. }));
                    if kind == "stream" {
                        assert!(
                            r.report.tiles > 1,
                            "{what}: gpu streamed in {} piece(s)",
                            r.report.tiles
                        );
                    }
                    compare(&format!("gpu {what}"), &levels(r, grid), &want, gpu_tol);
                }
            }
        }
    }
}

/// Every backend's error for `job` (an `Ok` is a failure).
fn refusals(job: &Job, ctx: Option<&GpuContext>) -> Vec<(String, Error)> {
    let mut v = vec![
        (
            "reference".to_string(),
            refine_on(job, &Reference).expect_err("reference accepted"),
        ),
        (
            "cpu".to_string(),
            refine_on(job, &cpu()).expect_err("cpu accepted"),
        ),
    ];
    if let Some(ctx) = ctx {
        v.push((
            "gpu".to_string(),
            ctx.refine(job).expect_err("gpu accepted"),
        ));
    }
    v
}

/// A budget below the input plus one output row is refused by every
/// backend with the same message, for every output kind: a 146×562×4 grid
/// (2.6 MB as f64) under 961651 bytes was accepted by the GPU alone.
fn a_budget_below_the_floor_is_refused_alike(ctx: Option<&GpuContext>) {
    let dir = tempfile::tempdir().unwrap();
    let g = Grid::new(146, 562, 4, vec![0.25; 146 * 562 * 4]).unwrap();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let base = Job::new(g, s, 1, Boundary::Periodic).with_budget(961_651);
    let path = dir.path().join("budget.npy");
    for (kind, job) in [
        ("last", base.clone()),
        ("every", base.clone().every_level()),
        ("stream", base.clone().stream_to(&path, Precision::F64)),
        ("stream f32", base.stream_to(&path, Precision::F32)),
    ] {
        let errs = refusals(&job, ctx);
        all_same(
            &format!("961651 bytes, {kind}"),
            &errs,
            |e| matches!(e, Error::MemoryBudget { budget: 961_651, needed, .. } if *needed > 961_651),
        );
        assert!(!path.exists(), "{kind}: a refused stream left a file");
    }
}

/// Non-finite values are the same typed error on the CPU backends for every
/// output kind — a stream included, which leaves no file — naming the level
/// where they appear; on the GPU (f32) they are the same error type with the
/// f32 cause named.
fn non_finite_outputs_are_refused_alike_streams_included(ctx: Option<&GpuContext>) {
    let dir = tempfile::tempdir().unwrap();
    // ×2 per level: 6e307 stays finite at level 1 and overflows at level 2.
    let m = subdiv::Mask1::new(2, 0, vec![2.0, 2.0]).unwrap();
    let s = Scheme::Custom(CustomMasks::Curve(vec![m]));
    let c = Curve::new(1, vec![6e307, 6e307, 6e307]).unwrap();
    let path = dir.path().join("nan.npy");
    let base = Job::new(c, s.clone(), 2, Boundary::Periodic);
    for (kind, job) in [
        ("last", base.clone()),
        ("every", base.clone().every_level()),
        (
            "stream",
            base.stream_to(&path, Precision::F64).with_budget(1 << 20),
        ),
    ] {
        let errs = refusals(&job, None);
        all_same(&format!("overflow, {kind}"), &errs, |e| {
            matches!(e, Error::NonFiniteOutput { level: 2, .. })
        });
        assert!(
            errs[0].1.to_string().contains("overflowed"),
            "{}",
            errs[0].1
        );
        assert!(!path.exists(), "{kind}: a failed stream left a file");
    }
    let Some(ctx) = ctx else { return };
    // Finite in f64, beyond f32 at level 2 (2e38, then 4e38): only the GPU overflows.
    let c = Curve::new(1, vec![1e38, 1e38, 1e38]).unwrap();
    let base = Job::new(c, s, 2, Boundary::Periodic);
    for (kind, job) in [
        ("last", base.clone()),
        ("every", base.clone().every_level()),
        (
            "stream",
            base.stream_to(&path, Precision::F64).with_budget(1 << 20),
        ),
    ] {
        let e = ctx.refine(&job).expect_err("f32 overflow accepted");
        assert!(
            matches!(e, Error::NonFiniteOutput { level: 2, .. }),
            "{kind}: {e:?}"
        );
        assert!(e.to_string().contains("f32"), "{kind}: {e}");
        assert!(!path.exists(), "{kind}: a failed stream left a file");
        assert!(refine_on(&job, &cpu()).is_ok(), "{kind}: f64 holds 4e38");
        let _ = std::fs::remove_file(&path);
    }
}

/// `auto` falls back to the CPU when the GPU cannot do a stream (here: a
/// per-buffer limit no tile fits), exactly as for in-memory outputs; `gpu`
/// does not fall back. The fallback's file equals the CPU's own.
fn auto_falls_back_for_streams(ctx: &GpuContext) {
    let mut rng = rng("door_auto_stream");
    let dir = tempfile::tempdir().unwrap();
    let g = Grid::new(9, 7, 2, random_values(&mut rng, 9 * 7 * 2)).unwrap();
    let s = Scheme::binary(1, 0, 0.0625).unwrap();
    let mut job =
        Job::new(g, s, 2, Boundary::Trim).stream_to(dir.path().join("a.npy"), Precision::F64);
    job.options.max_tile_values = Some(1);
    for r in [ctx.refine(&job), subdiv::refine(&job, Backend::Gpu)] {
        match r {
            Err(Error::Gpu(m)) => assert!(m.contains("one-point tile"), "{m}"),
            other => panic!("a one-value buffer limit must fail on the GPU, got {other:?}"),
        }
    }
    assert!(
        !dir.path().join("a.npy").exists(),
        "the failed GPU stream left a file"
    );
    // `auto`'s rule with this GPU (on a software adapter `auto` itself
    // would not try the GPU at all).
    let r = subdiv::backend::refine_auto_on(&job, ctx).expect("auto falls back");
    assert_eq!(r.used, BackendUsed::Cpu);
    let auto = levels(r, true);
    let mut cpu_job = job.clone();
    cpu_job.output = subdiv::Output::Stream {
        path: dir.path().join("c.npy"),
        precision: Precision::F64,
    };
    let want = levels(refine_on(&cpu_job, &cpu()).unwrap(), true);
    assert_eq!(auto, want, "the fallback streamed what the CPU streams");
    // In memory the same rule holds.
    let mut last = job.clone();
    last.output = subdiv::Output::Last;
    assert_eq!(
        subdiv::backend::refine_auto_on(&last, ctx).unwrap().used,
        BackendUsed::Cpu
    );
    assert_eq!(
        Cpu::new(CpuOptions::default()).unwrap().target(),
        subdiv::Target::Cpu
    );
}

/// The door's drawing variant keeps a grid's last level on the GPU: the
/// buffer holds the reference's values (within the f32 bound, every value
/// written: the buffer is compared whole), with the reference's axes; on
/// the CPU backends and for every-level jobs it is the door's own result.
fn drawing_variant_keeps_the_last_level_on_the_gpu(ctx: &GpuContext) {
    use subdiv::backend::{refine_for_drawing, ForDrawing};
    let mut rng = rng("door_drawing");
    let (rows, cols) = (5 + rng.gen_range(0..4), 6 + rng.gen_range(0..5));
    let g = Grid::new(rows, cols, 2, random_values(&mut rng, rows * cols * 2)).unwrap();
    let s = Scheme::binary(1, 1, 0.05).unwrap();
    let mut job = Job::new(g.clone(), s.clone(), 3, Boundary::Extrapolate);
    // Outputs start as NaN on the device: an unwritten value fails below.
    job.options.poison = true;
    let want = subdiv::refine(&job, Backend::Reference).unwrap();
    let ForDrawing::Gpu {
        buffer, axes, used, ..
    } = refine_for_drawing(&job, Backend::Gpu).unwrap()
    else {
        panic!("backend gpu gave a host result");
    };
    assert!(matches!(used, BackendUsed::Gpu { .. }), "{used}");
    assert_eq!(axes, want.axes);
    let got: Vec<f64> = buffer
        .download(ctx)
        .unwrap()
        .iter()
        .map(|&v| v as f64)
        .collect();
    assert_eq!(got.len(), want.levels()[0].values().len());
    let plan = plan_grid(rows, cols, 2, &s, 3, Boundary::Extrapolate).unwrap();
    assert_close(
        "kept on the GPU",
        &got,
        want.levels()[0].values(),
        grid_tolerance(&plan),
    );
    for b in [Backend::Cpu, Backend::Reference] {
        let ForDrawing::Host(r) = refine_for_drawing(&job, b).unwrap() else {
            panic!("backend {b} kept a GPU buffer");
        };
        assert_eq!(r.used, subdiv::refine(&job, b).unwrap().used);
        assert_eq!(r.axes, want.axes);
    }
    let every = job.clone().every_level();
    let ForDrawing::Host(r) = refine_for_drawing(&every, Backend::Gpu).unwrap() else {
        panic!("an every-level job kept a GPU buffer");
    };
    assert_eq!(r.levels().len(), 3);
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu("same_job_agrees_on_the_cpu_backends", || {
            same_job_everywhere(None)
        }),
        harness::gpu("same_job_agrees_on_every_backend", |c| {
            same_job_everywhere(Some(c))
        }),
        harness::cpu("budget_floor_refused_alike_on_the_cpu_backends", || {
            a_budget_below_the_floor_is_refused_alike(None)
        }),
        harness::gpu("budget_floor_refused_alike_on_every_backend", |c| {
            a_budget_below_the_floor_is_refused_alike(Some(c))
        }),
        harness::cpu("non_finite_refused_alike_on_the_cpu_backends", || {
            non_finite_outputs_are_refused_alike_streams_included(None)
        }),
        harness::gpu("non_finite_refused_on_every_backend", |c| {
            non_finite_outputs_are_refused_alike_streams_included(Some(c))
        }),
        harness::gpu("auto_falls_back_for_streams", auto_falls_back_for_streams),
        harness::gpu(
            "drawing_variant_keeps_the_last_level_on_the_gpu",
            drawing_variant_keeps_the_last_level_on_the_gpu,
        ),
    ];
    harness::module(module_path!(), tests)
}
