//! `subdiv demo`: the README's main job. Refines paper 000's Table 3 (a
//! monotone curve) and Table 5 (a monotone surface) with the binary and
//! ternary schemes and writes the results, one line per file.
//!
//! Each data set has its own job function returning the refinements to run;
//! later work (GPU comparison, pictures) adds functions beside them.

use super::refine::run_refine;
use super::summary::summary;
use clap::Args;
use std::path::{Path, PathBuf};
use subdiv::backend::Backend;
use subdiv::{io, Boundary, Data, Result, Scheme};

const TABLE3: &str = include_str!("../../assets/table3.csv");
const TABLE5: &str = include_str!("../../assets/table5.csv");

#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Directory the results go to (created if missing)
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
    /// Where to refine: gpu, cpu (fast f64), reference (f64 oracle) or auto (the GPU when there is one)
    #[arg(
        long,
        value_name = "BACKEND",
        default_value = "auto",
        env = "SUBDIV_BACKEND"
    )]
    backend: Backend,
}

/// One refinement of one data set, written to `out/<file>`.
struct Job {
    file: &'static str,
    scheme: Scheme,
    boundary: Boundary,
    levels: usize,
}

fn table3() -> Result<Data> {
    io::csv::parse(TABLE3, Path::new("assets/table3.csv"), false)
}

fn table5() -> Result<Data> {
    io::csv::parse(TABLE5, Path::new("assets/table5.csv"), true)
}

/// Table 3 as a planar curve (x, y). The data are open, so no periodic runs:
/// `trim` is the exact contract, `extrapolate` keeps the ends (0.1 … 66),
/// `reflect` mirrors them (whole-sample symmetric, extent kept).
fn table3_jobs() -> Result<Vec<Job>> {
    let p10 = Scheme::binary(1, 0, 0.1)?;
    let t6 = Scheme::ternary(6.0)?;
    Ok(vec![
        Job {
            file: "table3_binary_trim.csv",
            scheme: p10.clone(),
            boundary: Boundary::Trim,
            levels: 3,
        },
        Job {
            file: "table3_binary_extrapolate.csv",
            scheme: p10.clone(),
            boundary: Boundary::Extrapolate,
            levels: 4,
        },
        Job {
            file: "table3_binary_reflect.csv",
            scheme: p10,
            boundary: Boundary::Reflect,
            levels: 3,
        },
        Job {
            file: "table3_ternary_trim.csv",
            scheme: t6.clone(),
            boundary: Boundary::Trim,
            levels: 3,
        },
        Job {
            file: "table3_ternary_extrapolate.csv",
            scheme: t6,
            boundary: Boundary::Extrapolate,
            levels: 3,
        },
    ])
}

/// Table 5 as a 4×4 height field. `extrapolate`, because trimming a 4×4 grid
/// by the 7×9 mask of P(1,1,0.15) leaves almost nothing.
fn table5_jobs() -> Result<Vec<Job>> {
    Ok(vec![
        Job {
            file: "table5_binary_p10.csv",
            scheme: Scheme::binary(1, 0, 0.1)?,
            boundary: Boundary::Extrapolate,
            levels: 3,
        },
        Job {
            file: "table5_binary_p11.csv",
            scheme: Scheme::binary(1, 1, 0.15)?,
            boundary: Boundary::Extrapolate,
            levels: 3,
        },
        Job {
            file: "table5_ternary.csv",
            scheme: Scheme::ternary(6.0)?,
            boundary: Boundary::Extrapolate,
            levels: 3,
        },
    ])
}

/// Runs `jobs` on `input`, writing each result atomically; prints one line per file.
fn run_jobs(input: &Data, label: &str, jobs: Vec<Job>, out: &Path, with: Backend) -> Result<()> {
    for job in jobs {
        let (mut levels, used) = run_refine(
            input,
            &job.scheme,
            job.levels,
            job.boundary,
            false,
            with,
            &Default::default(),
        )?;
        let result = levels.pop().unwrap_or_else(|| input.clone());
        let path = out.join(job.file);
        io::write(&path, &result)?;
        println!(
            "wrote {}: {label}, {}, on {used}",
            subdiv::error::echo_path(&path),
            summary(&result, &job.scheme, job.boundary, job.levels)
        );
    }
    Ok(())
}

pub fn run(a: DemoArgs) -> Result<()> {
    std::fs::create_dir_all(&a.out)
        .map_err(|e| subdiv::Error::io("create directory", &a.out, e))?;
    run_jobs(&table3()?, "Table 3", table3_jobs()?, &a.out, a.backend)?;
    run_jobs(&table5()?, "Table 5", table5_jobs()?, &a.out, a.backend)?;
    figures(&a.out, a.backend)
}

/// The papers' figures: curve plots always; surfaces when a GPU renders them.
fn figures(out: &Path, with: Backend) -> Result<()> {
    use subdiv::gpu::GpuContext;
    use subdiv::render::{figures::render_figures, surface::SurfaceRenderer};
    // Figures refine on the f64 reference; the GPU only draws the surfaces.
    let ctx = match GpuContext::shared() {
        Ok(c) => Some(c),
        Err(e) if with != Backend::Gpu => {
            println!("note: surface figures (Fig. 6-8) need a GPU adapter ({e}); writing the curve figures only");
            None
        }
        Err(e) => return Err(e),
    };
    let renderer = ctx
        .as_ref()
        .map(|c| SurfaceRenderer::new(c.device(), c.queue()))
        .transpose()?;
    for f in render_figures(out, renderer.as_ref())? {
        println!("wrote {}: {}", subdiv::error::echo_path(&f.path), f.caption);
    }
    Ok(())
}
