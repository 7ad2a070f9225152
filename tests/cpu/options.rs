//! Every field of the door's `Options` read by its effect, through
//! `subdiv::refine` (or the plan it makes): a plumbing line that drops a
//! field fails here even where the values stay within tolerance either way.

use subdiv::fuse::Stencil2;
use subdiv::plan::Passes;
use subdiv::{Backend, Boundary, Curve, Error, Grid, Job, Options, Plan, Scheme, Target};

fn curve_job(options: Options) -> Job {
    let c = Curve::scalar((0..12).map(|k| ((k * 5) % 7) as f64).collect()).unwrap();
    Job::new(c, Scheme::binary(1, 0, 0.1).unwrap(), 6, Boundary::Periodic).with_options(options)
}

fn grid_job(options: Options) -> Job {
    let g = Grid::new(6, 7, 1, (0..42).map(|k| ((k * 3) % 5) as f64).collect()).unwrap();
    Job::new(
        g,
        Scheme::binary(1, 1, 0.05).unwrap(),
        2,
        Boundary::Periodic,
    )
    .with_options(options)
}

/// `fuse`: six periodic levels run as one fused pass, or as six.
#[test]
fn fuse_decides_the_passes_run() {
    let fused = subdiv::refine(&curve_job(Options::default()), Backend::Cpu).unwrap();
    assert_eq!(fused.report.passes, 1);
    let plain = Options {
        fuse: false,
        ..Options::default()
    };
    let r = subdiv::refine(&curve_job(plain), Backend::Cpu).unwrap();
    assert_eq!(r.report.passes, 6);
}

/// `max_group`: at most this many levels per fused pass.
#[test]
fn max_group_bounds_each_fused_pass() {
    let o = Options {
        max_group: Some(4),
        ..Options::default()
    };
    let r = subdiv::refine(&curve_job(o), Backend::Cpu).unwrap();
    assert_eq!(r.report.passes, 2);
}

/// `separable`: a rank-1 grid scheme runs as row and column passes, or
/// through the general 2D kernel when it is cleared.
#[test]
fn separable_decides_the_grid_kernel() {
    let kinds = |o: Options| -> Vec<bool> {
        let plan = Plan::new(&grid_job(o), Target::Cpu).unwrap();
        let Passes::Grid(p) = plan.passes else {
            panic!("a grid job planned curve passes")
        };
        p.iter()
            .map(|p| matches!(p.stencil, Stencil2::Separable { .. }))
            .collect()
    };
    assert!(kinds(Options::default()).iter().all(|&s| s));
    let general = Options {
        separable: false,
        ..Options::default()
    };
    assert!(kinds(general).iter().all(|&s| !s));
}

/// `threads`: the CPU backend's pool is built from it (zero is refused).
#[test]
fn threads_reach_the_cpu_backend() {
    let o = Options {
        threads: Some(0),
        ..Options::default()
    };
    let e = subdiv::refine(&curve_job(o), Backend::Cpu).unwrap_err();
    assert!(
        matches!(&e, Error::InvalidParameter { name, .. } if name == "threads"),
        "{e}"
    );
    let one = Options {
        threads: Some(1),
        ..Options::default()
    };
    subdiv::refine(&curve_job(one), Backend::Cpu).unwrap();
}

/// `memory_budget`: below the job's floor every backend refuses.
#[test]
fn memory_budget_is_checked() {
    for b in [Backend::Cpu, Backend::Reference] {
        let o = Options {
            memory_budget: Some(16),
            ..Options::default()
        };
        let e = subdiv::refine(&curve_job(o), b).unwrap_err();
        assert!(
            matches!(e, Error::MemoryBudget { budget: 16, .. }),
            "{b}: {e}"
        );
    }
}
