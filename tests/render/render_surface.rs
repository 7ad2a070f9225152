//! The surface renderer on a real adapter (lavapipe in CI): golden images,
//! structural checks that a blank or wrongly lit picture cannot pass, and the
//! GPU-buffer path against the CPU path.
//!
//! Golden images (tests/golden_images/*.png, 128×96) are compared per pixel:
//! the mean absolute channel difference must stay ≤ 2.0 (of 255) and at most
//! 1% of pixels may differ by more than 32 in any channel (room for another
//! rasteriser's edge and MSAA rounding, not for a moved or re-lit surface).
//! Regenerate them only with `SUBDIV_BLESS=1 cargo test --test render_surface`.

use crate::support::common;
use crate::support::harness;
use crate::support::render_util;

use glam::Vec3;
use rand::Rng;
use render_util::{coverage, is_background};
use std::path::PathBuf;
use subdiv::render::colormap::SURFACE_COLOR;
use subdiv::render::surface::lambert;
use subdiv::render::*;
use subdiv::{reference, Boundary, Grid, Scheme};
use wgpu::util::DeviceExt;

const GOLDEN_MEAN: f64 = 2.0;
const GOLDEN_BAD_PIXEL: u8 = 32;
const GOLDEN_BAD_FRACTION: f64 = 0.01;

fn golden_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden_images")
        .join(name)
}

fn check_golden(name: &str, img: &image::RgbaImage) {
    let path = golden_path(name);
    if std::env::var("SUBDIV_BLESS").as_deref() == Ok("1") {
        img.save(&path).expect("write golden image");
        eprintln!("blessed {}", path.display());
        return;
    }
    let want = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; generate it with SUBDIV_BLESS=1", path.display()))
        .to_rgba8();
    assert_eq!(want.dimensions(), img.dimensions(), "{name}: size differs");
    let (mut sum, mut bad) = (0u64, 0usize);
    for (a, b) in want.pixels().zip(img.pixels()) {
        let d = (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap();
        sum += (0..3).map(|c| a[c].abs_diff(b[c]) as u64).sum::<u64>();
        if d > GOLDEN_BAD_PIXEL {
            bad += 1;
        }
    }
    let n = (img.width() * img.height()) as usize;
    let mean = sum as f64 / (3 * n) as f64;
    let frac = bad as f64 / n as f64;
    if mean > GOLDEN_MEAN || frac > GOLDEN_BAD_FRACTION {
        let out = std::env::temp_dir().join(format!("subdiv-actual-{name}"));
        let _ = img.save(&out);
        panic!(
            "{name}: mean diff {mean:.3} (limit {GOLDEN_MEAN}), {:.2}% pixels off by > {GOLDEN_BAD_PIXEL} (limit {:.0}%); actual image saved to {}",
            frac * 100.0,
            GOLDEN_BAD_FRACTION * 100.0,
            out.display()
        );
    }
}

/// A smooth 7×9 height field.
fn bumps() -> Grid {
    let (rows, cols) = (7, 9);
    let mut d = Vec::new();
    for r in 0..rows {
        for c in 0..cols {
            let (x, y) = (r as f64 / 6.0, c as f64 / 8.0);
            d.push((3.0 * x).sin() * (4.0 * y).cos() + 0.5 * x);
        }
    }
    Grid::new(rows, cols, 1, d).unwrap()
}

/// A 5×5 saddle patch of 3D points, z = x·y.
fn saddle() -> Grid {
    let mut d = Vec::new();
    for r in 0..5 {
        for c in 0..5 {
            let (x, y) = (r as f64 / 2.0 - 1.0, c as f64 / 2.0 - 1.0);
            d.extend([x, y, x * y]);
        }
    }
    Grid::new(5, 5, 3, d).unwrap()
}

/// A roof: two planes z = 1 − |x| meeting at a ridge along y, 9×5 points.
fn roof() -> Grid {
    let mut d = Vec::new();
    for r in 0..9 {
        for c in 0..5 {
            let x = r as f64 / 4.0 - 1.0;
            d.extend([x, c as f64 / 2.0 - 1.0, 1.0 - x.abs()]);
        }
    }
    Grid::new(9, 5, 3, d).unwrap()
}

fn small(opts: SurfaceOptions) -> SurfaceOptions {
    SurfaceOptions {
        size: (128, 96),
        ..opts
    }
}

fn golden_height_field(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let fine = reference::refine_grid(&bumps(), &s, 2, Boundary::Extrapolate).unwrap();
    let out = r
        .render(SurfaceSource::Cpu(&fine), &small(SurfaceOptions::default()))
        .unwrap();
    check_golden("height_field.png", &out.image);
}

/// Caption, ticks on all three axes and the named colour bar over Table 5
/// refined by P(1,0,0.1): detects changes in the decorations, which the two
/// undecorated goldens cannot see (what they must show is checked without
/// pixels in tests/cpu/render_layout.rs).
fn golden_decorated_table5(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let net = figures::table5();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let fine = reference::refine_grid(&net, &s, 2, Boundary::Extrapolate).unwrap();
    let opts = SurfaceOptions {
        size: (320, 240),
        aspect: Some(Aspect::Box([1.0, 1.0, 0.7])),
        colormap: Colormap::Viridis,
        decorations: Decorations {
            caption: vec!["Table 5, P(1,0,0.1), 2 levels".into()],
            axes: Some(["x".into(), "y".into(), "f(x, y)".into()]),
            colorbar: true,
        },
        ..Default::default()
    };
    let out = r.render(SurfaceSource::Cpu(&fine), &opts).unwrap();
    check_golden("decorated_table5.png", &out.image);
}

fn golden_points_viridis_net(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let net = saddle();
    let s = Scheme::ternary(2.26).unwrap();
    let fine = reference::refine_grid(&net, &s, 2, Boundary::Extrapolate).unwrap();
    let opts = small(SurfaceOptions {
        angles: ViewAngles {
            azimuth: 30.0,
            elevation: 25.0,
            ..Default::default()
        },
        colormap: Colormap::Viridis,
        control_net: Some((net, Spacing::default())),
        frame_box: false,
        ..Default::default()
    });
    let out = r.render(SurfaceSource::Cpu(&fine), &opts).unwrap();
    check_golden("points_viridis_net.png", &out.image);
}

fn coverage_is_partial_and_corners_are_background(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let opts = SurfaceOptions {
        size: (200, 150),
        frame_box: false,
        ..Default::default()
    };
    let out = r.render(SurfaceSource::Cpu(&roof()), &opts).unwrap();
    let c = coverage(&out.image);
    assert!(
        (0.15..0.85).contains(&c),
        "surface covers {c:.3} of the image"
    );
    for (x, y) in [(0, 0), (199, 0), (0, 149), (199, 149)] {
        assert!(
            is_background(out.image.get_pixel(x, y)),
            "corner ({x},{y}) is not background"
        );
    }
    // The framed box fills the image: its projection reaches near opposite edges.
    let cols: Vec<u32> = (0..200)
        .filter(|&x| (0..150).any(|y| !is_background(out.image.get_pixel(x, y))))
        .collect();
    let span = cols.last().unwrap() - cols.first().unwrap();
    assert!(
        span > 150,
        "surface spans only {span} of 200 columns: badly framed"
    );
}

/// The two halves of a roof face the key light differently: each must show
/// the shade the Lambert model predicts for its own normal, and the half that
/// faces the upper-left key light must be the lighter one.
fn roof_halves_are_lit_as_their_normals_say(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let opts = SurfaceOptions {
        size: (240, 180),
        angles: ViewAngles {
            azimuth: -90.0,
            elevation: 30.0,
            ..Default::default()
        },
        aspect: Some(Aspect::Equal),
        frame_box: false,
        ..Default::default()
    };
    let out = r.render(SurfaceSource::Cpu(&roof()), &opts).unwrap();
    let cam = out.camera;
    let mut shades = Vec::new();
    for (x, normal) in [
        (-0.5f32, Vec3::new(-1.0, 0.0, 1.0)),
        (0.5, Vec3::new(1.0, 0.0, 1.0)),
    ] {
        let (px, _) = cam
            .project(Vec3::new(x, 0.0, 1.0 - x.abs()))
            .expect("in front");
        let p = out
            .image
            .get_pixel(px.x.round() as u32, px.y.round() as u32);
        let nv = cam.view.transform_vector3(normal.normalize()).normalize();
        let s = lambert(nv);
        for c in 0..3 {
            let want = (SURFACE_COLOR[c] * s).min(1.0) * 255.0;
            assert!(
                (p[c] as f32 - want).abs() <= 4.0,
                "half at x = {x}: channel {c} is {}, Lambert predicts {want:.1}",
                p[c]
            );
        }
        shades.push(p[0] as i32 + p[1] as i32 + p[2] as i32);
    }
    assert!(
        shades[0] > shades[1] + 30,
        "the half facing the key light (left) must be lighter: {shades:?}"
    );
}

/// Drawing from an existing GPU buffer gives the same picture as CPU data,
/// and the GPU-computed bounding box is that of the f32 data.
fn gpu_buffer_source_matches_cpu_source(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let mut rng = common::rng("gpu_buffer_source");
    let (rows, cols) = (rng.gen_range(3..40), rng.gen_range(3..40));
    let data = common::random_vec(&mut rng, rows * cols);
    let g = Grid::new(rows, cols, 1, data.clone()).unwrap();
    let f: Vec<f32> = data.iter().map(|&v| v as f32).collect();
    let buf = h
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("test grid"),
            contents: bytemuck::cast_slice(&f),
            usage: wgpu::BufferUsages::STORAGE,
        });
    let opts = SurfaceOptions {
        size: (160, 120),
        colormap: Colormap::Viridis,
        ..Default::default()
    };
    let a = r.render(SurfaceSource::Cpu(&g), &opts).unwrap();
    let b = r
        .render(
            SurfaceSource::Gpu(GridBuffer {
                buffer: &buf,
                rows,
                cols,
                dim: 1,
            }),
            &opts,
        )
        .unwrap();
    assert!(
        a.image == b.image,
        "{rows}×{cols}: GPU-buffer render differs from CPU render"
    );
    let (lo, hi) = f
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    assert_eq!((b.bounds.min.z, b.bounds.max.z), (lo, hi), "height range");
    assert_eq!(
        (b.bounds.min.x, b.bounds.max.x),
        (0.0, (rows - 1) as f32),
        "x range"
    );
    assert_eq!(
        (b.bounds.min.y, b.bounds.max.y),
        (0.0, (cols - 1) as f32),
        "y range"
    );
}

/// Captions, ticks and the colour bar put dark text pixels where they belong.
fn decorations_draw_text(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let plain = SurfaceOptions {
        size: (400, 300),
        colormap: Colormap::Viridis,
        ..Default::default()
    };
    let deco = SurfaceOptions {
        decorations: Decorations {
            caption: vec!["caption line".into()],
            axes: Some(["x".into(), "y".into(), "z".into()]),
            colorbar: true,
        },
        ..plain.clone()
    };
    let g = bumps();
    let a = r.render(SurfaceSource::Cpu(&g), &plain).unwrap().image;
    let b = r.render(SurfaceSource::Cpu(&g), &deco).unwrap().image;
    let dark = |img: &image::RgbaImage, x0: u32, x1: u32, y0: u32, y1: u32| {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y)[0] < 80 && img.get_pixel(x, y)[1] < 80)
            .count()
    };
    assert_eq!(dark(&a, 0, 200, 0, 12), 0, "plain render has no caption");
    assert!(dark(&b, 0, 200, 0, 14) > 20, "caption text missing");
}

/// A roof seen straight along its ridge is mirror-symmetric in outline; at an
/// odd width (rows padded from 404 to 512 bytes in the read-back) a padding
/// mistake would shear the picture and break the symmetry row by row.
fn odd_width_read_back_keeps_rows_aligned(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let opts = SurfaceOptions {
        size: (101, 77),
        angles: ViewAngles {
            azimuth: -90.0,
            elevation: 20.0,
            ..Default::default()
        },
        aspect: Some(Aspect::Equal),
        frame_box: false,
        margins: Some([4.0; 4]),
        ..Default::default()
    };
    let img = r.render(SurfaceSource::Cpu(&roof()), &opts).unwrap().image;
    let mut rows_checked = 0;
    for y in 0..77 {
        let xs: Vec<u32> = (0..101)
            .filter(|&x| !is_background(img.get_pixel(x, y)))
            .collect();
        let (Some(&a), Some(&b)) = (xs.first(), xs.last()) else {
            continue;
        };
        rows_checked += 1;
        let (left, right) = (a as i32, 100 - b as i32);
        assert!(
            (left - right).abs() <= 2,
            "row {y}: surface spans {a}..={b}, not symmetric"
        );
    }
    assert!(
        rows_checked > 30,
        "only {rows_checked} rows show the surface"
    );
}

/// Vulkan's standard sample positions of 4× MSAA, within a pixel.
const SAMPLES_4X: [(f32, f32); 4] = [
    (0.375, 0.125),
    (0.875, 0.375),
    (0.125, 0.625),
    (0.625, 0.875),
];

/// Pixels (x, y) with a 4× MSAA sample in a triangle of the projected mesh of a
/// `rows × cols` grid (`px`: vertices, row-major): an independent CPU
/// rasterisation of the data through the camera's projection.
fn project_mesh(px: &[glam::Vec2], rows: usize, cols: usize, (w, h): (u32, u32)) -> Vec<bool> {
    let mut mask = vec![false; (w * h) as usize];
    let edge = |a: glam::Vec2, b: glam::Vec2, p: glam::Vec2| (b - a).perp_dot(p - a);
    let mut fill = |a: glam::Vec2, b: glam::Vec2, c: glam::Vec2| {
        let lo = a.min(b).min(c).max(glam::Vec2::ZERO);
        let hi = a.max(b).max(c).min(glam::Vec2::new(w as f32, h as f32));
        for y in lo.y.floor() as u32..(hi.y.ceil() as u32).min(h) {
            for x in lo.x.floor() as u32..(hi.x.ceil() as u32).min(w) {
                // The standard 4× MSAA sample positions: a pixel shows the
                // surface when any of its samples is covered.
                let hit = SAMPLES_4X.iter().any(|&(sx, sy)| {
                    let p = glam::Vec2::new(x as f32 + sx, y as f32 + sy);
                    let (e0, e1, e2) = (edge(a, b, p), edge(b, c, p), edge(c, a, p));
                    (e0 >= 0.0 && e1 >= 0.0 && e2 >= 0.0) || (e0 <= 0.0 && e1 <= 0.0 && e2 <= 0.0)
                });
                if hit {
                    mask[(y * w + x) as usize] = true;
                }
            }
        }
    };
    for i in 0..rows - 1 {
        for j in 0..cols - 1 {
            let v = |r: usize, c: usize| px[r * cols + c];
            fill(v(i, j), v(i + 1, j), v(i + 1, j + 1));
            fill(v(i, j), v(i + 1, j + 1), v(i, j + 1));
        }
    }
    mask
}

/// Whether some pixel within `r` pixels (Chebyshev) of (x, y) is set.
fn near(mask: &[bool], (w, h): (u32, u32), x: u32, y: u32, r: i64) -> bool {
    (-r..=r).any(|dy| {
        (-r..=r).any(|dx| {
            let (xx, yy) = (x as i64 + dx, y as i64 + dy);
            xx >= 0
                && yy >= 0
                && xx < w as i64
                && yy < h as i64
                && mask[(yy * w as i64 + xx) as usize]
        })
    })
}

/// An image property that no blessed image enters: on random smooth 3D
/// surfaces seen from random directions, the picture's silhouette (its
/// non-background pixels) is the data's mesh projected by the camera the
/// render reports, rasterised independently here on the CPU at the 4× MSAA
/// sample positions: no pixel is drawn more than a pixel away from the
/// projected mesh, and every pixel more than a pixel inside it is drawn. The
/// band allows for the other diagonal of a non-planar quad and for rounding
/// at edges. A renderer that flips an axis, drops, moves or adds
/// triangles, or draws with another projection than the camera it reports
/// fails here. Viridis colours are never near white, so every covered pixel
/// counts.
fn silhouette_matches_the_cameras_projection_of_the_data(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    common::cases("silhouette", 12, |mut rng| {
        // A smooth random surface over a stretched lattice.
        let (rows, cols) = (rng.gen_range(3..9), rng.gen_range(3..9));
        let (sx, sy) = (rng.gen_range(0.5..1.5), rng.gen_range(0.5..1.5));
        let (amp, fx, fy, ph) = (
            rng.gen_range(0.1..0.3) * (rows.max(cols) - 1) as f64,
            rng.gen_range(0.2..1.0),
            rng.gen_range(0.2..1.0),
            rng.gen_range(0.0..std::f64::consts::TAU),
        );
        let mut d = Vec::new();
        for i in 0..rows {
            for j in 0..cols {
                let (x, y) = (i as f64 * sx, j as f64 * sy);
                d.extend([x, y, amp * (fx * x + ph).sin() * (fy * y).cos()]);
            }
        }
        let net = Grid::new(rows, cols, 3, d).unwrap();
        let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
        let fine = reference::refine_grid(&net, &s, 1, Boundary::Extrapolate).unwrap();
        let size = (160u32, 120u32);
        let opts = SurfaceOptions {
            size,
            angles: ViewAngles {
                azimuth: rng.gen_range(-180.0..180.0),
                elevation: rng.gen_range(15.0..70.0),
                ..Default::default()
            },
            colormap: Colormap::Viridis,
            frame_box: false,
            margins: Some([6.0; 4]),
            ..Default::default()
        };
        let out = r.render(SurfaceSource::Cpu(&fine), &opts).unwrap();
        if let Ok(p) = std::env::var("SUBDIV_DUMP") {
            out.image.save(&p).unwrap();
        }
        let what = format!("{rows}×{cols} net, {:?}, seed printed above", opts.angles);
        let px: Vec<glam::Vec2> = fine
            .data
            .chunks(3)
            .map(|p| {
                let v = Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32);
                out.camera.project(v).expect("every vertex in front").0
            })
            .collect();
        let want = project_mesh(&px, fine.rows, fine.cols, size);
        let drawn: Vec<bool> = out.image.pixels().map(|p| !is_background(p)).collect();
        let (mut outside, mut missing, mut inside) = (0, 0, 0);
        for y in 0..size.1 {
            for x in 0..size.0 {
                let k = (y * size.0 + x) as usize;
                if drawn[k] && !near(&want, size, x, y, 1) {
                    outside += 1;
                }
                // More than a pixel inside the projection: every neighbour is in it.
                let deep = !near(&want.iter().map(|b| !b).collect::<Vec<_>>(), size, x, y, 1);
                if deep {
                    inside += 1;
                    if !drawn[k] {
                        missing += 1;
                    }
                }
            }
        }
        assert!(
            inside > 200,
            "{what}: the projected surface is only {inside} pixels"
        );
        assert_eq!(
            outside, 0,
            "{what}: {outside} pixels drawn off the projected mesh"
        );
        assert_eq!(
            missing, 0,
            "{what}: {missing} of {inside} pixels inside the projected mesh not drawn"
        );
    });
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::render("golden_height_field", golden_height_field),
        harness::render("golden_decorated_table5", golden_decorated_table5),
        harness::render("golden_points_viridis_net", golden_points_viridis_net),
        harness::render(
            "coverage_is_partial_and_corners_are_background",
            coverage_is_partial_and_corners_are_background,
        ),
        harness::render(
            "roof_halves_are_lit_as_their_normals_say",
            roof_halves_are_lit_as_their_normals_say,
        ),
        harness::render(
            "gpu_buffer_source_matches_cpu_source",
            gpu_buffer_source_matches_cpu_source,
        ),
        harness::render("decorations_draw_text", decorations_draw_text),
        harness::render(
            "odd_width_read_back_keeps_rows_aligned",
            odd_width_read_back_keeps_rows_aligned,
        ),
        harness::render(
            "silhouette_matches_the_cameras_projection_of_the_data",
            silhouette_matches_the_cameras_projection_of_the_data,
        ),
    ];
    harness::module(module_path!(), tests)
}
