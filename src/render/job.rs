//! `subdiv render` as library calls: given the input, the refinement it went
//! through and the refined result, write the picture (and the mesh) that
//! [`RenderOptions`] ask for. The binary refines (any backend) and calls these.

use super::annotate::Decorations;
use super::door::reference_curve;
use super::mesh::{check_mesh_path, write_curves_obj_into, write_mesh_into, Mesh};
use super::options::RenderOptions;
use super::output::Files;
use super::placement::Axis;
use super::plot::{curve_xy, plot_png_into, PlotSpec, Series};
use super::readback::read_buffer;
use super::surface::{SurfaceOptions, SurfaceRenderer, SurfaceSource};
use crate::boundary::Boundary;
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use crate::scheme::Scheme;
use std::path::PathBuf;

/// How the data was refined.
#[derive(Debug, Clone, Copy)]
pub struct Refinement<'a> {
    /// The scheme.
    pub scheme: &'a Scheme,
    /// Levels applied.
    pub levels: usize,
    /// Boundary mode.
    pub boundary: Boundary,
}

impl Refinement<'_> {
    /// "scheme, K levels, boundary B".
    pub fn describe(&self) -> String {
        format!(
            "{}, {} level{}, boundary {}",
            self.scheme.describe(),
            self.levels,
            if self.levels == 1 { "" } else { "s" },
            self.boundary
        )
    }
}

/// Renders the refined surface of `input` as `args` says and returns the
/// files written (the PNG, then the mesh if `mesh`). `refined` is the
/// refinement's result on the CPU or in a GPU buffer, its rows and columns
/// at `axes` (in input indices: [`crate::Refined::axes`]); a mesh from a GPU
/// buffer is read back (the buffer then needs COPY_SRC).
fn render_surface(
    args: &RenderOptions,
    r: &SurfaceRenderer<'_>,
    input: &Grid,
    how: Refinement<'_>,
    refined: SurfaceSource<'_>,
    axes: [Axis; 2],
) -> Result<Vec<PathBuf>> {
    args.check_outputs()?;
    r.check_size(args.size)?;
    let spacing_in = args.placement();
    let spacing = spacing_in.refined(axes);
    let (rows, cols) = match refined {
        SurfaceSource::Cpu(g) => (g.rows, g.cols),
        SurfaceSource::Gpu(b) => (b.rows, b.cols),
    };
    let mut caption = vec![format!(
        "{}: {}×{} → {rows}×{cols} points",
        how.describe(),
        input.rows,
        input.cols
    )];
    caption.extend(args.title.clone());
    let z = if input.dim == 1 { "f" } else { "z" };
    let opts = SurfaceOptions {
        size: args.size,
        angles: args.angles(),
        spacing,
        colormap: args.colormap,
        control_net: args.control_net.then(|| (input.clone(), spacing_in)),
        frame_box: !args.no_axes,
        decorations: Decorations {
            caption,
            axes: (!args.no_axes).then(|| ["x".into(), "y".into(), z.into()]),
            colorbar: true,
        },
        ..Default::default()
    };
    let out = r.render(refined, &opts)?;
    // The picture and the mesh are one set: both are replaced, or neither.
    let mut staged = crate::io::Staged::new();
    let mut files = Files::Staged(&mut staged);
    super::output::save_png_into(&mut files, &args.output, &out.image)?;
    drop(out);
    if let Some(path) = &args.mesh {
        let grid = match refined {
            SurfaceSource::Cpu(g) => std::borrow::Cow::Borrowed(g),
            SurfaceSource::Gpu(b) => std::borrow::Cow::Owned(read_grid(r, b)?),
        };
        write_mesh_into(&mut files, path, &Mesh::from_grid(&grid, &spacing)?)?;
    }
    staged.commit()
}

fn read_grid(r: &SurfaceRenderer<'_>, b: super::GridBuffer<'_>) -> Result<Grid> {
    let n = b.rows * b.cols * b.dim;
    let (device, queue) = r.device_queue();
    let bytes = read_buffer(device, queue, b.buffer, n as u64 * 4)?;
    let f: &[f32] = bytemuck::try_cast_slice(&bytes).map_err(|e| Error::Gpu(e.to_string()))?;
    Grid::new(b.rows, b.cols, b.dim, f.iter().map(|&v| v as f64).collect())
}

/// Plots the control polygon of `input` and its refinement `refined` (its
/// points at `refined_axis`, in input indices), plus the overlays `args`
/// asks for (refined here with the f64 reference), and returns the files
/// written (the PNG, then the OBJ if `mesh`).
fn render_curve(
    args: &RenderOptions,
    input: &Curve,
    how: Refinement<'_>,
    refined: &Curve,
    refined_axis: Axis,
) -> Result<Vec<PathBuf>> {
    args.check_outputs()?;
    if input.dim > 2 {
        return Err(Error::Shape(format!(
            "curve plots show scalar sequences or 2D curves; this curve has {} components (export it with --mesh FILE.obj, or use --grid for a surface)",
            input.dim
        )));
    }
    let axis = args.curve_axis();
    let mut runs = vec![(how.scheme.clone(), refined.clone(), refined_axis)];
    for s in args.overlay_schemes(how.scheme)? {
        let (c, a) = reference_curve(input, &s, how.levels, how.boundary)?;
        runs.push((s, c, a));
    }
    let mut series = vec![Series::control_polygon(
        format!("control polygon ({} points)", input.len()),
        curve_xy(input, axis)?,
    )];
    let mut objs = vec![("control_polygon".to_string(), input.clone(), axis)];
    for (s, c, a) in &runs {
        let ax = a.placed_on(axis);
        series.push(Series::refined(
            format!("{}: {} points", s.describe(), c.len()),
            curve_xy(c, ax)?,
        ));
        objs.push((s.describe(), c.clone(), ax));
    }
    let mut caption = vec![format!(
        "{}{}: {} → {} points",
        if runs.len() > 1 {
            "overlay of schemes; "
        } else {
            ""
        },
        how.describe(),
        input.len(),
        refined.len()
    )];
    caption.extend(args.title.clone());
    let (xl, yl) = if input.dim == 1 {
        ("parameter", "f")
    } else {
        ("x", "y")
    };
    // The picture and the mesh are one set: both are replaced, or neither.
    let mut staged = crate::io::Staged::new();
    let mut files = Files::Staged(&mut staged);
    plot_png_into(
        &mut files,
        &args.output,
        &PlotSpec {
            caption,
            x_label: xl.into(),
            y_label: yl.into(),
            size: args.size,
            series,
            ..Default::default()
        },
    )?;
    if let Some(path) = &args.mesh {
        let refs: Vec<(String, &Curve, _)> =
            objs.iter().map(|(n, c, a)| (n.clone(), c, *a)).collect();
        let closed = how.boundary == Boundary::Periodic;
        write_curves_obj_into(&mut files, path, &refs, closed)?;
    }
    staged.commit()
}

/// The context rendering needs, with the message users expect when there is none.
fn render_context() -> Result<crate::gpu::GpuContext> {
    crate::gpu::GpuContext::shared().map_err(|e| {
        Error::NoRenderAdapter(match e {
            Error::NoAdapter(s) => s,
            e => e.to_string(),
        })
    })
}

/// `subdiv render` after its arguments are read, for the command line and
/// the Python package alike: checks the picture's size and memory before
/// any work, refines `data` on `backend` (as `refine` does), then draws it
/// — surfaces through the GPU render pipeline, straight from the refined
/// GPU buffer when the GPU refined; curves as plots — and writes the files
/// `args` names. Returns them and what refined the data.
pub fn render_data(
    args: &RenderOptions,
    data: &crate::data::Data,
    how: Refinement<'_>,
    backend: crate::backend::Backend,
) -> Result<(Vec<PathBuf>, String)> {
    use super::limits::{check_picture, PictureKind, MAX_PICTURE_BYTES};
    use super::surface::GridBuffer;
    use crate::backend::{refine, refine_for_drawing, ForDrawing};
    use crate::data::Data;
    use crate::job::Job;
    args.validate()?;
    args.check_outputs()?;
    let kind = match data {
        Data::Curve(_) => PictureKind::Plot,
        Data::Grid(_) => PictureKind::Surface,
    };
    check_picture(args.size, kind, MAX_PICTURE_BYTES)?;
    if let Some(mesh) = &args.mesh {
        check_mesh_path(mesh, kind == PictureKind::Surface)?;
    }
    let mut job = Job::new(data.clone(), how.scheme.clone(), how.levels, how.boundary);
    job.options.progress = args.progress.clone();
    match data {
        Data::Curve(c) => {
            let r = refine(&job, backend)?;
            let used = r.used.to_string();
            let axis = r.axes[0];
            let Data::Curve(refined) = r.into_last()? else {
                return Err(Error::Shape("a curve job gave a grid".into()));
            };
            Ok((render_curve(args, c, how, &refined, axis)?, used))
        }
        Data::Grid(g) => {
            let ctx = render_context()?;
            let renderer = SurfaceRenderer::new(ctx.device(), ctx.queue())?;
            renderer.check_size(args.size)?;
            // `--backend` means what it means for `refine`, fallback
            // included; on the GPU the last level stays there: no round trip.
            let axes = |a: &[Axis]| -> Result<[Axis; 2]> {
                <[Axis; 2]>::try_from(a).map_err(|_| Error::Shape("a grid job gave a curve".into()))
            };
            match refine_for_drawing(&job, backend)? {
                ForDrawing::Host(r) => {
                    let used = r.used.to_string();
                    let axes = axes(&r.axes)?;
                    let Data::Grid(refined) = r.into_last()? else {
                        return Err(Error::Shape("a grid job gave a curve".into()));
                    };
                    let src = SurfaceSource::Cpu(&refined);
                    let files = render_surface(args, &renderer, g, how, src, axes)?;
                    Ok((files, used))
                }
                ForDrawing::Gpu {
                    buffer,
                    axes: a,
                    used,
                    ..
                } => {
                    let (rows, cols) = match buffer.shape() {
                        crate::gpu::Shape::Grid(r, c) => (r, c),
                        crate::gpu::Shape::Curve(_) => {
                            return Err(Error::Shape("a grid job gave a curve".into()))
                        }
                    };
                    let src = SurfaceSource::Gpu(GridBuffer {
                        buffer: buffer.raw(),
                        rows,
                        cols,
                        dim: g.dim,
                    });
                    let files = render_surface(args, &renderer, g, how, src, axes(&a)?)?;
                    Ok((files, used.to_string()))
                }
            }
        }
    }
}
