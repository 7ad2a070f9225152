//! The fast CPU backend through the door ([`subdiv::refine`] with
//! [`Backend::Cpu`]), for tests that name its options ([`CpuOptions`]:
//! fusion, separable passes, the fused group, threads) and its precision.
//! The same job, plan, finite check and errors as every other caller.
#![allow(dead_code)]

use subdiv::cpu::{CpuOptions, CurveOf, GridOf};
use subdiv::{Backend, Boundary, Curve, Data, Grid, Job, Options, Precision, Result, Scheme};

/// The job of `data` with the engine options `o`, computed in `p`.
pub fn job(
    data: impl Into<Data>,
    s: &Scheme,
    k: usize,
    b: Boundary,
    o: &CpuOptions,
    p: Precision,
) -> Job {
    let mut j = Job::new(data, s.clone(), k, b);
    j.options = Options {
        fuse: o.fuse,
        separable: o.separable,
        max_group: Some(o.max_group),
        threads: o.threads,
        precision: p,
        ..Options::default()
    };
    j
}

fn last(job: Job) -> Result<Data> {
    subdiv::refine(&job, Backend::Cpu)?.into_last()
}

fn curve(d: Data) -> Curve {
    match d {
        Data::Curve(c) => c,
        Data::Grid(_) => panic!("a curve job gave a grid"),
    }
}

fn grid(d: Data) -> Grid {
    match d {
        Data::Grid(g) => g,
        Data::Curve(_) => panic!("a grid job gave a curve"),
    }
}

fn narrow(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

/// A curve refined in f64.
pub fn refine_curve_f64(
    c: &Curve,
    s: &Scheme,
    k: usize,
    b: Boundary,
    o: &CpuOptions,
) -> Result<Curve> {
    last(job(c.clone(), s, k, b, o, Precision::F64)).map(curve)
}

/// A curve refined in f32 (its values f32, as computed).
pub fn refine_curve_f32(
    c: &Curve,
    s: &Scheme,
    k: usize,
    b: Boundary,
    o: &CpuOptions,
) -> Result<CurveOf<f32>> {
    let r = curve(last(job(c.clone(), s, k, b, o, Precision::F32))?);
    Ok(CurveOf {
        dim: r.dim,
        data: narrow(&r.data),
    })
}

/// A grid refined in f64.
pub fn refine_grid_f64(
    g: &Grid,
    s: &Scheme,
    k: usize,
    b: Boundary,
    o: &CpuOptions,
) -> Result<Grid> {
    last(job(g.clone(), s, k, b, o, Precision::F64)).map(grid)
}

/// A grid refined in f32 (its values f32, as computed).
pub fn refine_grid_f32(
    g: &Grid,
    s: &Scheme,
    k: usize,
    b: Boundary,
    o: &CpuOptions,
) -> Result<GridOf<f32>> {
    let r = grid(last(job(g.clone(), s, k, b, o, Precision::F32))?);
    Ok(GridOf {
        rows: r.rows,
        cols: r.cols,
        dim: r.dim,
        data: narrow(&r.data),
    })
}

/// `data` refined under `budget` bytes and streamed to the `.npy` file
/// `path` in `p`; returns the output's points per axis.
#[allow(clippy::too_many_arguments)]
pub fn to_npy(
    data: Data,
    s: &Scheme,
    k: usize,
    b: Boundary,
    budget: u64,
    o: &CpuOptions,
    path: &std::path::Path,
    p: Precision,
) -> Result<Vec<usize>> {
    let axes = match data {
        Data::Curve(_) => 1,
        Data::Grid(_) => 2,
    };
    let job = job(data, s, k, b, o, Precision::F64)
        .stream_to(path, p)
        .with_budget(budget);
    match subdiv::refine(&job, Backend::Cpu)?.output {
        subdiv::Produced::File { mut shape, .. } => {
            shape.truncate(axes);
            Ok(shape)
        }
        o => panic!("a stream job gave {o:?}"),
    }
}
