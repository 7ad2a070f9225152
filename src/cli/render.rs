//! `subdiv render`: refine like `subdiv refine`, then draw the result to PNG
//! (surfaces through the wgpu render pipeline, curves as plots), optionally
//! exporting a mesh. When the GPU refined a grid, the renderer draws straight
//! from the refined GPU buffer.

use super::refine::{build_scheme, read_input, JobArgs};
use clap::Args;
use subdiv::render::cli::RenderArgs;
use subdiv::render::job::{render_data, Refinement};
use subdiv::render::limits::{check_picture, PictureKind, MAX_PICTURE_BYTES};
use subdiv::{Boundary, Result};

/// `subdiv render`: the job flags of `refine` plus the picture's.
#[derive(Debug, Args)]
pub struct RenderCmd {
    #[command(flatten)]
    job: JobArgs,
    #[command(flatten)]
    render: RenderArgs,
}

pub fn run(a: RenderCmd) -> Result<()> {
    // Fail on bad camera angles, an unwritable picture or mesh and a
    // picture over the memory bound before any file is read.
    a.render.validate()?;
    a.render.check_outputs()?;
    let kind = if a.job.grid {
        PictureKind::Surface
    } else {
        PictureKind::Plot
    };
    check_picture(a.render.size(), kind, MAX_PICTURE_BYTES)?;
    let scheme = build_scheme(&a.job)?;
    let how = Refinement {
        scheme: &scheme,
        levels: a.job.levels,
        boundary: Boundary::from(a.job.boundary),
    };
    let data = read_input(&a.job.input, a.job.grid)?;
    let (written, used) = render_data(&a.render, &data, how, a.job.backend)?;
    eprintln!("refined on {used}");
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
