//! `subdiv render`: refine like `subdiv refine`, then draw the result to PNG
//! (surfaces through the wgpu render pipeline, curves as plots), optionally
//! exporting a mesh. When the GPU refined a grid, the renderer draws straight
//! from the refined GPU buffer.

use super::refine::{build_scheme, read_input, JobArgs};
use clap::Args;
use std::path::PathBuf;
use subdiv::render::job::{render_data, Refinement};
use subdiv::render::limits::{check_picture, PictureKind, MAX_PICTURE_BYTES};
use subdiv::render::options::{parse_origin, MuList, SchemeSpec, Size, SpacingArg};
use subdiv::render::{Colormap, RenderOptions};
use subdiv::{Boundary, Result};

/// The library's defaults, which the flags' defaults are.
fn defaults() -> RenderOptions {
    RenderOptions::default()
}

/// The flags of `subdiv render` beyond those of `subdiv refine`
/// ([`RenderOptions`], parsed by the library's own parsers).
#[derive(Debug, Clone, PartialEq, Args)]
pub struct RenderArgs {
    /// Camera azimuth in degrees, in the x–y plane from +x (surfaces).
    #[arg(long, default_value_t = defaults().azimuth, allow_negative_numbers = true)]
    pub azimuth: f32,
    /// Camera elevation in degrees above the x–y plane (surfaces).
    #[arg(long, default_value_t = defaults().elevation, allow_negative_numbers = true)]
    pub elevation: f32,
    /// Image size in pixels, WxH.
    #[arg(long, default_value_t = Size::from(defaults().size), value_parser = clap::value_parser!(Size))]
    pub size: Size,
    /// Draw the input control net (surfaces) over the refined surface.
    #[arg(long)]
    pub control_net: bool,
    /// Colour the surface by height: none or viridis (the flag alone: viridis).
    #[arg(long, default_value_t = defaults().colormap, num_args = 0..=1, default_missing_value = "viridis", value_parser = clap::value_parser!(Colormap))]
    pub colormap: Colormap,
    /// Also plot the input refined by this scheme, P(m,n,mu) or T(beta0); repeatable (curves).
    #[arg(long, value_name = "SCHEME", value_parser = clap::value_parser!(SchemeSpec))]
    pub overlay: Vec<SchemeSpec>,
    /// Also plot the main binary scheme at these tensions, e.g. 0,0.05,0.2 (curves).
    #[arg(long, value_name = "MU,...", value_parser = clap::value_parser!(MuList))]
    pub overlay_mu: Option<MuList>,
    /// Spacing of height-field rows and columns (DX,DY), or of a scalar sequence's points (DX).
    #[arg(long, value_name = "DX,DY", value_parser = clap::value_parser!(SpacingArg))]
    pub spacing: Option<SpacingArg>,
    /// Coordinates of the first row/column (X0,Y0), or of a scalar sequence's first point (X0).
    #[arg(long, value_name = "X0,Y0", value_parser = parse_origin, allow_hyphen_values = true)]
    pub origin: Option<(f64, f64)>,
    /// Also write the refined surface (.ply binary or .obj) or curve (.obj polyline).
    #[arg(long, value_name = "FILE")]
    pub mesh: Option<PathBuf>,
    /// An extra caption line (the scheme, parameters, boundary and levels are always stated).
    #[arg(long)]
    pub title: Option<String>,
    /// Leave out the bounding-box frame and axis ticks (surfaces).
    #[arg(long)]
    pub no_axes: bool,
    /// The picture to write (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub output: PathBuf,
}

impl From<RenderArgs> for RenderOptions {
    fn from(a: RenderArgs) -> RenderOptions {
        RenderOptions {
            azimuth: a.azimuth,
            elevation: a.elevation,
            size: a.size.into(),
            control_net: a.control_net,
            colormap: a.colormap,
            overlay: a.overlay.into_iter().map(|s| s.0).collect(),
            overlay_mu: a.overlay_mu.map(|m| m.0),
            spacing: a.spacing.map(|s| (s.dx, s.dy)),
            origin: a.origin,
            mesh: a.mesh,
            title: a.title,
            no_axes: a.no_axes,
            output: a.output,
            progress: super::progress::bars(),
        }
    }
}

/// `subdiv render`: the job flags of `refine` plus the picture's.
#[derive(Debug, Args)]
pub struct RenderCmd {
    #[command(flatten)]
    job: JobArgs,
    #[command(flatten)]
    render: RenderArgs,
}

pub fn run(a: RenderCmd) -> Result<()> {
    let render = RenderOptions::from(a.render);
    // Fail on bad camera angles, an unwritable picture or mesh and a
    // picture over the memory bound before any file is read.
    render.validate()?;
    render.check_outputs()?;
    let kind = if a.job.grid {
        PictureKind::Surface
    } else {
        PictureKind::Plot
    };
    check_picture(render.size, kind, MAX_PICTURE_BYTES)?;
    if let Some(mesh) = &render.mesh {
        subdiv::render::mesh::check_mesh_path(mesh, a.job.grid)?;
    }
    let scheme = build_scheme(&a.job)?;
    let how = Refinement {
        scheme: &scheme,
        levels: a.job.levels,
        boundary: Boundary::from(a.job.boundary),
    };
    let data = read_input(&a.job.input, a.job.grid, a.job.memory_budget)?;
    let (written, used) = render_data(&render, &data, how, a.job.backend)?;
    eprintln!("refined on {used}");
    for p in written {
        println!("wrote {}", subdiv::error::echo_path(&p));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;
    use subdiv::Scheme;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        r: RenderArgs,
    }

    fn parse(args: &[&str]) -> std::result::Result<RenderOptions, clap::Error> {
        Cmd::try_parse_from(std::iter::once("render").chain(args.iter().copied()))
            .map(|c| c.r.into())
    }

    /// The flags' defaults are the library's (one place, no drift).
    #[test]
    fn defaults_are_the_librarys() {
        let got = parse(&["--output", "o.png"]).unwrap();
        let want = RenderOptions {
            output: "o.png".into(),
            progress: got.progress.clone(),
            ..RenderOptions::default()
        };
        assert_eq!(got, want);
    }

    #[test]
    fn flags_parse() {
        let a = parse(&[
            "--output",
            "o.png",
            "--size",
            "640x480",
            "--azimuth",
            "-45",
            "--elevation",
            "20",
            "--colormap",
            "--control-net",
            "--overlay",
            "P(1,1,0.1)",
            "--overlay",
            "T(6)",
            "--spacing",
            "2,3",
            "--origin",
            "-1,5",
        ])
        .unwrap();
        assert_eq!(a.size, (640, 480));
        assert_eq!((a.azimuth, a.elevation), (-45.0, 20.0));
        assert_eq!(a.colormap, Colormap::Viridis);
        assert!(a.control_net);
        assert_eq!(
            a.overlay,
            vec![
                Scheme::binary(1, 1, 0.1).unwrap(),
                Scheme::ternary(6.0).unwrap()
            ]
        );
        let s = a.placement();
        assert_eq!(
            (s.x.origin, s.x.step, s.y.origin, s.y.step),
            (-1.0, 2.0, 5.0, 3.0)
        );
        let d = parse(&["--output", "o.png"]).unwrap();
        assert_eq!((d.size, d.colormap), ((800, 600), Colormap::None));
        assert_eq!(
            parse(&["--output", "o.png", "--colormap", "none"])
                .unwrap()
                .colormap,
            Colormap::None
        );
        let mu = parse(&["--output", "o.png", "--overlay-mu", "0, 0.05,0.2"]).unwrap();
        let got = mu
            .overlay_schemes(&Scheme::binary(1, 2, 0.1).unwrap())
            .unwrap();
        assert_eq!(
            got,
            [0.0, 0.05, 0.2].map(|m| Scheme::binary(1, 2, m).unwrap())
        );
        assert!(
            mu.overlay_schemes(&Scheme::ternary(6.0).unwrap()).is_err(),
            "μ overlay of a ternary scheme"
        );
        for bad in [
            &["--output", "o.png", "--size", "640"][..],
            &["--output", "o.png", "--size", "0x10"],
            &["--output", "o.png", "--overlay", "Q(1)"],
            &["--output", "o.png", "--overlay", "T(-1)"],
            &["--output", "o.png", "--spacing", "0,1"],
            &["--output", "o.png", "--colormap", "jet"],
            &["--output", "o.png", "--overlay-mu", "0.1,nan"],
            &["--size", "10x10"],
        ] {
            assert!(parse(bad).is_err(), "{bad:?} parsed");
        }
    }
}
