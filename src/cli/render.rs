//! `subdiv render`: refine like `subdiv refine`, then draw the result to PNG
//! (surfaces through the wgpu render pipeline, curves as plots), optionally
//! exporting a mesh. When the GPU refined a grid, the renderer draws straight
//! from the refined GPU buffer.

use super::refine::{build_scheme, read_input, JobArgs};
use clap::Args;
use subdiv::backend::{self, Backend};
use subdiv::gpu::{Download, GpuContext, RunOptions};
use subdiv::render::cli::RenderArgs;
use subdiv::render::job::{render_curve, render_surface, Refinement};
use subdiv::render::surface::{GridBuffer, SurfaceRenderer, SurfaceSource};
use subdiv::{reference, Boundary, Data, Error, Result};

/// `subdiv render`: the job flags of `refine` plus the picture's.
#[derive(Debug, Args)]
pub struct RenderCmd {
    #[command(flatten)]
    job: JobArgs,
    #[command(flatten)]
    render: RenderArgs,
}

/// The context rendering needs, with the message issue-free users expect when there is none.
fn render_context() -> Result<GpuContext> {
    GpuContext::shared().map_err(|e| {
        Error::NoRenderAdapter(match e {
            Error::NoAdapter(s) => s,
            e => e.to_string(),
        })
    })
}

pub fn run(a: RenderCmd) -> Result<()> {
    // Fail on a bad argument, or an unwritable picture or mesh, before any work.
    a.render.validate()?;
    a.render.check_outputs()?;
    // A picture too large for its memory bound fails before reading or refining.
    {
        use subdiv::render::limits::{check_picture, PictureKind, MAX_PICTURE_BYTES};
        let kind = if a.job.grid {
            PictureKind::Surface
        } else {
            PictureKind::Plot
        };
        check_picture(a.render.size(), kind, MAX_PICTURE_BYTES)?;
    }
    let scheme = build_scheme(&a.job)?;
    let boundary = Boundary::from(a.job.boundary);
    let how = Refinement {
        scheme: &scheme,
        levels: a.job.levels,
        boundary,
    };
    let written = match read_input(&a.job.input, a.job.grid)? {
        Data::Curve(c) => {
            let (refined, used) =
                backend::refine_curve(&c, &scheme, a.job.levels, boundary, a.job.backend)?;
            eprintln!("refined on {used}");
            render_curve(&a.render, &c, how, &refined)?
        }
        Data::Grid(g) => {
            let ctx = render_context()?;
            let renderer = SurfaceRenderer::new(ctx.device(), ctx.queue())?;
            renderer.check_size(a.render.size())?;
            if a.job.backend == Backend::Cpu {
                let refined = reference::refine_grid(&g, &scheme, a.job.levels, boundary)?;
                eprintln!("refined on cpu (f64 reference)");
                render_surface(&a.render, &renderer, &g, how, SurfaceSource::Cpu(&refined))?
            } else {
                // Refine on the GPU and keep the last level there: no round trip.
                let opts = RunOptions {
                    download: Download::Nothing,
                    ..RunOptions::default()
                };
                let run = ctx.refine_grid(&g, &scheme, a.job.levels, boundary, &opts)?;
                let (rows, cols) = match run.buffer.shape() {
                    subdiv::gpu::Shape::Grid(r, c) => (r, c),
                    subdiv::gpu::Shape::Curve(_) => unreachable!("a grid job gives a grid"),
                };
                eprintln!("refined on gpu ({})", ctx.adapter_info().name);
                let src = SurfaceSource::Gpu(GridBuffer {
                    buffer: run.buffer.raw(),
                    rows,
                    cols,
                    dim: g.dim,
                });
                render_surface(&a.render, &renderer, &g, how, src)?
            }
        }
    };
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(())
}
