//! `auto`'s rule on a hardware GPU ([`subdiv::backend::refine_auto_on`]),
//! with a stand-in for the GPU that fails on purpose: input beyond f32
//! never reaches it, an f32 overflow (non-finite output) or a GPU failure
//! falls back to the fast CPU backend (whose f64 result is what `auto`
//! returns, bit for bit), and any other error is returned as it is.

use std::sync::atomic::{AtomicUsize, Ordering};
use subdiv::backend::{refine_auto_on, refine_on, BackendUsed, Refiner, Report, Sink};
use subdiv::cpu::{Cpu, CpuOptions};
use subdiv::plan::{Plan, Target};
use subdiv::{Boundary, Curve, Error, Job, Precision, Result, Scheme};

/// What the stand-in GPU does when it runs.
#[derive(Clone, Copy, PartialEq)]
enum Does {
    /// Reports an f32 overflow, as the GPU's sink does.
    Overflow,
    /// Fails as a lost device does.
    Fail,
    /// Refuses the job's parameters (the CPU would too).
    Refuse,
    /// Runs the job (on the f64 reference).
    Run,
}

struct FakeGpu {
    does: Does,
    runs: AtomicUsize,
}

impl FakeGpu {
    fn new(does: Does) -> Self {
        FakeGpu {
            does,
            runs: AtomicUsize::new(0),
        }
    }
}

impl Refiner for FakeGpu {
    fn target(&self) -> Target {
        Target::Gpu
    }
    fn used(&self) -> BackendUsed {
        BackendUsed::Gpu {
            adapter: "stand-in".into(),
        }
    }
    fn precision(&self, _job: &Job) -> Precision {
        Precision::F32
    }
    fn run(&self, job: &Job, plan: &Plan, sink: &mut Sink) -> Result<Report> {
        self.runs.fetch_add(1, Ordering::SeqCst);
        match self.does {
            Does::Overflow => Err(Error::NonFiniteOutput {
                level: job.levels,
                point: 0,
                component: 0,
                value: "inf".into(),
                hint: "the GPU computes in f32".into(),
            }),
            Does::Fail => Err(Error::Gpu("device lost".into())),
            Does::Refuse => Err(Error::param("mu", 7, "refused on purpose")),
            Does::Run => subdiv::backend::Reference.run(job, plan, sink),
        }
    }
}

fn cpu_result(job: &Job) -> Vec<f64> {
    let cpu = Cpu::new(CpuOptions::default()).unwrap();
    refine_on(job, &cpu)
        .unwrap()
        .into_last()
        .unwrap()
        .values()
        .to_vec()
}

fn job(values: Vec<f64>, mu: f64, levels: usize) -> Job {
    let c = Curve::scalar(values).unwrap();
    Job::new(
        c,
        Scheme::binary(1, 0, mu).unwrap(),
        levels,
        Boundary::Periodic,
    )
}

#[test]
fn input_beyond_f32_never_reaches_the_gpu() {
    // 1e308 and 1.7e308 are finite in f64 and round to infinity in f32.
    let j = job(vec![0.0, 1e308, -1e308, 1.7e308], 0.1, 1);
    let gpu = FakeGpu::new(Does::Run);
    let r = refine_auto_on(&j, &gpu).unwrap();
    assert_eq!(
        gpu.runs.load(Ordering::SeqCst),
        0,
        "the GPU ran a job f32 cannot hold"
    );
    assert_eq!(r.used, BackendUsed::Cpu);
    assert_eq!(r.precision, Precision::F64);
    let want = cpu_result(&j);
    assert_eq!(r.into_last().unwrap().values(), &want[..]);
    assert!(want.iter().all(|v| v.is_finite()));
}

#[test]
fn f32_overflow_and_gpu_failures_fall_back_to_the_cpu() {
    for does in [Does::Overflow, Does::Fail] {
        let j = job(vec![0.5, -1.0, 0.25, 1.0, 0.0, 2.0], 0.1, 3);
        let gpu = FakeGpu::new(does);
        let r = refine_auto_on(&j, &gpu).unwrap();
        assert_eq!(gpu.runs.load(Ordering::SeqCst), 1);
        assert_eq!(r.used, BackendUsed::Cpu);
        assert_eq!(r.into_last().unwrap().values(), &cpu_result(&j)[..]);
    }
}

#[test]
fn other_errors_and_results_come_back_as_they_are() {
    let j = job(vec![0.5, -1.0, 0.25, 1.0], 0.1, 2);
    let refused = refine_auto_on(&j, &FakeGpu::new(Does::Refuse));
    assert!(
        matches!(&refused, Err(Error::InvalidParameter { .. })),
        "{refused:?}"
    );
    let r = refine_auto_on(&j, &FakeGpu::new(Does::Run)).unwrap();
    assert_eq!(
        r.used,
        BackendUsed::Gpu {
            adapter: "stand-in".into()
        }
    );
    assert_eq!(r.precision, Precision::F32);
}

/// A scheme whose values outgrow f32 but not f64 (μ = 1e20, 12 levels):
/// the CPU, which `auto` falls back to, refines it to finite values.
#[test]
fn a_job_beyond_f32_but_within_f64_runs_on_the_cpu() {
    let j = job(vec![0.5, -1.0, 0.25, 1.0, 0.0, 2.0, -0.5, 0.75], 1e20, 12);
    let gpu = FakeGpu::new(Does::Overflow);
    let r = refine_auto_on(&j, &gpu).unwrap();
    assert_eq!(r.used, BackendUsed::Cpu);
    let got = r.into_last().unwrap();
    assert!(got.values().iter().all(|v| v.is_finite()));
    assert!(got.values().iter().any(|v| v.abs() > f32::MAX as f64));
}
