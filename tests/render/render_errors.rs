//! Render error cases: images beyond the device's texture limit, outputs that
//! cannot be written (refused before any work, no file left behind), bad
//! shapes, and the no-adapter message.

use crate::support::harness;
use crate::support::render_util;

use render_util::tempdir;
use std::path::{Path, PathBuf};
use subdiv::render::job::{render_data, Refinement};
use subdiv::render::output::{check_writable, write_atomic};
use subdiv::render::*;
use subdiv::{Backend, Boundary, Curve, Error, Grid, Scheme};

fn args(output: PathBuf) -> RenderOptions {
    RenderOptions {
        output,
        ..RenderOptions::default()
    }
}

fn texture_too_large_names_the_limit(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let limit = h.device.limits().max_texture_dimension_2d;
    let g = Grid::new(2, 2, 1, vec![0.0, 1.0, 1.0, 2.0]).unwrap();
    for size in [(limit + 1, 16), (16, limit + 1)] {
        let opts = SurfaceOptions {
            size,
            ..Default::default()
        };
        let e = r.render(SurfaceSource::Cpu(&g), &opts).unwrap_err();
        match &e {
            Error::TextureTooLarge { limit: l, .. } => assert_eq!(*l, limit),
            other => panic!("expected TextureTooLarge, got {other:?}"),
        }
        let msg = e.to_string();
        assert!(
            msg.contains("max_texture_dimension_2d") && msg.contains(&limit.to_string()),
            "{msg}"
        );
    }
    // At the limit itself the size check passes.
    r.check_size((limit, 1)).unwrap();
    let zero = SurfaceOptions {
        size: (0, 10),
        ..Default::default()
    };
    assert!(matches!(
        r.render(SurfaceSource::Cpu(&g), &zero),
        Err(Error::InvalidParameter { .. })
    ));
}

fn bad_grids_are_typed_errors(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let opts = SurfaceOptions {
        size: (32, 32),
        ..Default::default()
    };
    let line = Grid::new(1, 5, 1, vec![0.0; 5]).unwrap();
    assert!(matches!(
        r.render(SurfaceSource::Cpu(&line), &opts),
        Err(Error::Shape(_))
    ));
    let d4 = Grid::new(2, 2, 4, vec![0.0; 16]).unwrap();
    assert!(matches!(
        r.render(SurfaceSource::Cpu(&d4), &opts),
        Err(Error::Shape(_))
    ));
    // A buffer smaller than rows × cols × dim floats.
    let buf = h.device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 16,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    let src = SurfaceSource::Gpu(GridBuffer {
        buffer: &buf,
        rows: 3,
        cols: 3,
        dim: 1,
    });
    assert!(matches!(r.render(src, &opts), Err(Error::Shape(_))));
}

fn unwritable_outputs_fail_up_front() {
    let dir = tempdir();
    let missing = dir.path().join("no/such/dir/out.png");
    let e = check_writable(&missing).unwrap_err();
    assert!(matches!(e, Error::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("does not exist"), "{e}");
    // A directory is not a file.
    assert!(check_writable(dir.path()).is_err());
    check_writable(&dir.path().join("fine.png")).unwrap();
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "the check left a file"
    );
}

/// The job checks the output before refining or drawing anything: a plot to
/// a missing directory fails with the path in the message, and `--mesh` to a
/// missing directory fails before the PNG is written.
fn render_job_refuses_bad_paths_before_work() {
    let dir = tempdir();
    let curve = Curve::scalar(vec![1.0, 2.0, 0.5, 3.0, 2.0, 1.0]).unwrap();
    let s = Scheme::ternary(6.0).unwrap();
    let how = Refinement {
        scheme: &s,
        levels: 1,
        boundary: Boundary::Trim,
    };
    let data = subdiv::Data::Curve(curve);
    let bad = dir.path().join("missing/plot.png");
    let e = render_data(&args(bad.clone()), &data, how, Backend::Reference).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    let mut a = args(dir.path().join("plot.png"));
    a.mesh = Some(dir.path().join("missing/curve.obj"));
    assert!(render_data(&a, &data, how, Backend::Reference).is_err());
    assert!(
        !dir.path().join("plot.png").exists(),
        "PNG written although --mesh was unwritable"
    );
}

fn atomic_writes_leave_nothing_on_error() {
    let dir = tempdir();
    let path = dir.path().join("out.ply");
    std::fs::write(&path, b"old").unwrap();
    let r = write_atomic(&path, |w| {
        w.write_all(b"half a file").unwrap();
        Err(Error::Plot("stop".into()))
    });
    assert!(r.is_err());
    assert_eq!(
        std::fs::read(&path).unwrap(),
        b"old",
        "target changed by a failed write"
    );
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "temporary files left behind: {names:?}");
    // Writing into a missing directory fails without creating it.
    assert!(write_atomic(Path::new("/nonexistent-subdiv-dir/x.obj"), |_| Ok(())).is_err());
    assert!(!Path::new("/nonexistent-subdiv-dir").exists());
}

fn no_adapter_message_says_how_to_install_lavapipe() {
    let msg = Error::NoRenderAdapter("no adapters".into()).to_string();
    for want in [
        "Vulkan",
        "GL",
        "lavapipe",
        "apt-get install -y mesa-vulkan-drivers",
    ] {
        assert!(msg.contains(want), "message lacks {want:?}: {msg}");
    }
}

fn non_finite_gpu_data_is_an_error(h: &Headless) {
    use wgpu::util::DeviceExt;
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let mut f = vec![0.5f32; 3 * 4];
        f[7] = bad;
        let buf = h
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: None,
                contents: bytemuck::cast_slice(&f),
                usage: wgpu::BufferUsages::STORAGE,
            });
        let src = SurfaceSource::Gpu(GridBuffer {
            buffer: &buf,
            rows: 3,
            cols: 4,
            dim: 1,
        });
        let opts = SurfaceOptions {
            size: (32, 32),
            ..Default::default()
        };
        match r.render(src, &opts) {
            Err(Error::NonFinite { location, .. }) => assert!(location.contains('1'), "{location}"),
            other => panic!("{bad}: expected NonFinite, got {other:?}"),
        }
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::render(
            "texture_too_large_names_the_limit",
            texture_too_large_names_the_limit,
        ),
        harness::render("bad_grids_are_typed_errors", bad_grids_are_typed_errors),
        harness::cpu(
            "unwritable_outputs_fail_up_front",
            unwritable_outputs_fail_up_front,
        ),
        harness::cpu(
            "render_job_refuses_bad_paths_before_work",
            render_job_refuses_bad_paths_before_work,
        ),
        harness::cpu(
            "atomic_writes_leave_nothing_on_error",
            atomic_writes_leave_nothing_on_error,
        ),
        harness::cpu(
            "no_adapter_message_says_how_to_install_lavapipe",
            no_adapter_message_says_how_to_install_lavapipe,
        ),
        harness::render(
            "non_finite_gpu_data_is_an_error",
            non_finite_gpu_data_is_an_error,
        ),
    ];
    harness::module(module_path!(), tests)
}
