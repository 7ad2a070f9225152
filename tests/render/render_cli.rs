//! The render jobs and figures end to end (the `subdiv render` flags are
//! tested where they are parsed, in src/cli/render.rs).

use crate::support::harness;
use crate::support::render_util;

use render_util::tempdir;
use subdiv::render::figures::{render_figures, table3, table5};
use subdiv::render::job::{render_data, Refinement};
use subdiv::render::Headless;
use subdiv::render::{Colormap, RenderOptions, SurfaceRenderer};
use subdiv::{reference, Backend, Boundary, Curve, Data, Grid, Scheme};

fn curve_job_writes_plot_and_obj_with_overlays() {
    let dir = tempdir();
    let a = RenderOptions {
        overlay_mu: Some(vec![0.0, 0.2]),
        size: (500, 350),
        output: dir.path().join("fig.png"),
        mesh: Some(dir.path().join("fig.obj")),
        ..RenderOptions::default()
    };
    let data = table3();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let how = Refinement {
        scheme: &s,
        levels: 3,
        boundary: Boundary::Extrapolate,
    };
    let fine = reference::refine_curve(&data, &s, 3, Boundary::Extrapolate).unwrap();
    let (files, used) =
        render_data(&a, &Data::Curve(data.clone()), how, Backend::Reference).unwrap();
    assert_eq!(used, "cpu (f64 reference)");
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
    let e = render_data(&a, &Data::Curve(c3), how, Backend::Reference).unwrap_err();
    assert!(e.to_string().contains("--mesh"), "{e}");
}

fn surface_job_writes_png_and_ply(_h: &Headless) {
    let dir = tempdir();
    let a = RenderOptions {
        size: (320, 240),
        control_net: true,
        colormap: Colormap::Viridis,
        output: dir.path().join("s.png"),
        mesh: Some(dir.path().join("s.ply")),
        ..RenderOptions::default()
    };
    let net = Grid::new(4, 4, 1, (0..16).map(|k| ((k * 7) % 5) as f64).collect()).unwrap();
    let s = Scheme::ternary(6.0).unwrap();
    let how = Refinement {
        scheme: &s,
        levels: 2,
        boundary: Boundary::Extrapolate,
    };
    let fine = reference::refine_grid(&net, &s, 2, Boundary::Extrapolate).unwrap();
    let (files, _) = render_data(&a, &Data::Grid(net.clone()), how, Backend::Reference).unwrap();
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
        let a = RenderOptions {
            size: (160, 120),
            output: dir.path().join(format!("{backend}.png")),
            ..RenderOptions::default()
        };
        let data = subdiv::Data::Grid(net.clone());
        let (files, used) = subdiv::render::job::render_data(&a, &data, how, backend).unwrap();
        assert!(used.starts_with(want), "{backend}: refined on {used}");
        assert_eq!(files, vec![a.output.clone()]);
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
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
