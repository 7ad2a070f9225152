//! The `subdiv render` flags (parsed through clap as the binary will) and the
//! render jobs and figures end to end.

use crate::support::harness;
use crate::support::render_util;

use clap::Parser;
use render_util::tempdir;
use subdiv::render::cli::{RenderArgs, SchemeSpec, Size};
use subdiv::render::figures::{render_figures, table3, table5};
use subdiv::render::job::{render_curve, render_surface, Refinement};
use subdiv::render::Headless;
use subdiv::render::{Colormap, SurfaceRenderer, SurfaceSource};
use subdiv::{reference, Boundary, Curve, Grid, Scheme};

#[derive(Parser)]
struct Cmd {
    #[command(flatten)]
    r: RenderArgs,
}

fn parse(args: &[&str]) -> Result<RenderArgs, clap::Error> {
    Cmd::try_parse_from(std::iter::once("render").chain(args.iter().copied())).map(|c| c.r)
}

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
    assert_eq!(
        a.size,
        Size {
            width: 640,
            height: 480
        }
    );
    assert_eq!((a.azimuth, a.elevation), (-45.0, 20.0));
    assert_eq!(a.colormap, Colormap::Viridis);
    assert!(a.control_net);
    assert_eq!(
        a.overlay,
        vec![
            SchemeSpec(Scheme::binary(1, 1, 0.1).unwrap()),
            SchemeSpec(Scheme::ternary(6.0).unwrap())
        ]
    );
    let s = a.spacing();
    assert_eq!(
        (s.x.origin, s.x.step, s.y.origin, s.y.step),
        (-1.0, 2.0, 5.0, 3.0)
    );
    let d = parse(&["--output", "o.png"]).unwrap();
    assert_eq!(
        (d.size.width, d.size.height, d.colormap),
        (800, 600, Colormap::None)
    );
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

fn curve_job_writes_plot_and_obj_with_overlays() {
    let dir = tempdir();
    let mut a = parse(&[
        "--output",
        "x.png",
        "--overlay-mu",
        "0,0.2",
        "--size",
        "500x350",
    ])
    .unwrap();
    a.output = dir.path().join("fig.png");
    a.mesh = Some(dir.path().join("fig.obj"));
    let data = table3();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let how = Refinement {
        scheme: &s,
        levels: 3,
        boundary: Boundary::Extrapolate,
    };
    let fine = reference::refine_curve(&data, &s, 3, Boundary::Extrapolate).unwrap();
    let files = render_curve(&a, &data, how, &fine).unwrap();
    assert_eq!(files, vec![a.output.clone(), a.mesh.clone().unwrap()]);
    let img = image::open(&a.output).unwrap();
    assert_eq!((img.width(), img.height()), (500, 350));
    let obj = std::fs::read_to_string(a.mesh.as_ref().unwrap()).unwrap();
    // Control polygon and three refined curves, each one object and one line.
    assert_eq!(obj.lines().filter(|l| l.starts_with("o ")).count(), 4);
    assert_eq!(obj.lines().filter(|l| l.starts_with("l ")).count(), 4);
    assert_eq!(
        obj.lines().filter(|l| l.starts_with("v ")).count(),
        data.len() + 3 * fine.len()
    );
    // 3D curves are refused for plots with a pointer to --mesh.
    let c3 = Curve::new(3, vec![0.0; 12]).unwrap();
    let e = render_curve(&a, &c3, how, &c3).unwrap_err();
    assert!(e.to_string().contains("--mesh"), "{e}");
}

fn surface_job_writes_png_and_ply(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let dir = tempdir();
    let mut a = parse(&[
        "--output",
        "x.png",
        "--size",
        "320x240",
        "--control-net",
        "--colormap",
    ])
    .unwrap();
    a.output = dir.path().join("s.png");
    a.mesh = Some(dir.path().join("s.ply"));
    let net = Grid::new(4, 4, 1, (0..16).map(|k| ((k * 7) % 5) as f64).collect()).unwrap();
    let s = Scheme::ternary(6.0).unwrap();
    let how = Refinement {
        scheme: &s,
        levels: 2,
        boundary: Boundary::Extrapolate,
    };
    let fine = reference::refine_grid(&net, &s, 2, Boundary::Extrapolate).unwrap();
    let files = render_surface(&a, &r, &net, how, SurfaceSource::Cpu(&fine)).unwrap();
    assert_eq!(files.len(), 2);
    let img = image::open(&a.output).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (320, 240));
    assert!(render_util::coverage(&img) > 0.1);
    let ply = std::fs::read(a.mesh.as_ref().unwrap()).unwrap();
    let head = String::from_utf8_lossy(&ply[..200]);
    assert!(
        head.contains(&format!("element vertex {}", fine.rows * fine.cols)),
        "{head}"
    );
}

/// All figures in one go, the surface ones drawn on the GPU.
fn figures_are_written(h: &Headless) {
    let dir = tempdir();
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let figs = render_figures(dir.path(), Some(&r)).unwrap();
    assert_eq!(figs.len(), 9);
    for f in &figs {
        let img = image::open(&f.path).unwrap_or_else(|e| panic!("{}: {e}", f.path.display()));
        assert!(
            img.width() >= 600 && img.height() >= 400,
            "{}",
            f.path.display()
        );
        let c = &f.caption;
        let scheme = c.contains("P(1,") || c.contains("ternary");
        assert!(
            scheme
                && c.contains("boundary")
                && c.contains("level")
                && (c.contains("μ =") || c.contains("β0 =")),
            "caption of {} must state scheme, parameters, boundary and levels: {c}",
            f.path.display()
        );
    }
    assert!(
        figs.iter()
            .any(|f| f.caption.contains("μ = 0.1") && f.caption.contains("5 levels")),
        "Fig. 1 caption"
    );
    assert_eq!(table5().rows, 4);
    assert!(render_figures(&dir.path().join("missing"), None).is_err());
}

/// `--backend` means for `render` what it means for `refine`: `cpu` is the
/// fast CPU backend, `reference` the f64 oracle, on grids as on curves.
fn backend_means_the_same_as_for_refine(_h: &Headless) {
    let dir = tempdir();
    let net = Grid::new(4, 5, 1, (0..20).map(|k| ((k * 7) % 5) as f64).collect()).unwrap();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let how = Refinement {
        scheme: &s,
        levels: 2,
        boundary: Boundary::Extrapolate,
    };
    for (backend, want) in [
        (subdiv::backend::Backend::Cpu, "cpu (fast f64)"),
        (subdiv::backend::Backend::Reference, "cpu (f64 reference)"),
        (subdiv::backend::Backend::Gpu, "gpu ("),
    ] {
        let mut a = parse(&["--output", "x.png", "--size", "160x120"]).unwrap();
        a.output = dir.path().join(format!("{backend}.png"));
        let data = subdiv::Data::Grid(net.clone());
        let (files, used) = subdiv::render::job::render_data(&a, &data, how, backend).unwrap();
        assert!(used.starts_with(want), "{backend}: refined on {used}");
        assert_eq!(files, vec![a.output.clone()]);
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu("flags_parse", flags_parse),
        harness::cpu(
            "curve_job_writes_plot_and_obj_with_overlays",
            curve_job_writes_plot_and_obj_with_overlays,
        ),
        harness::render(
            "surface_job_writes_png_and_ply",
            surface_job_writes_png_and_ply,
        ),
        harness::render("figures_are_written", figures_are_written),
        harness::render(
            "backend_means_the_same_as_for_refine",
            backend_means_the_same_as_for_refine,
        ),
    ];
    harness::module(module_path!(), tests)
}
