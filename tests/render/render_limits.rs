//! Picture sizes and memory: a picture over its memory
//! bound is refused before any input is read or refined, with the size that
//! fits; surfaces are drawn on the GPU in strips of rows, and a picture drawn
//! in several strips equals the one drawn in one.

use crate::support::cli_support;
use crate::support::harness;

use std::time::{Duration, Instant};
use subdiv::render::limits::{largest_fitting, PictureKind, MAX_PICTURE_BYTES};
use subdiv::render::{
    Colormap, Decorations, Headless, SurfaceOptions, SurfaceRenderer, SurfaceSource,
};
use subdiv::{reference, Boundary, Error, Grid, Scheme};

/// The refusal comes before the input is read: a missing input would
/// otherwise be the error, and the whole run takes well under a second.
fn oversized_pictures_are_refused_before_any_work() {
    let t = cli_support::tempdir();
    let d = t.path();
    for (grid, kind) in [(true, PictureKind::Surface), (false, PictureKind::Plot)] {
        let mut a = vec![
            "render",
            "--input",
            "missing.csv",
            "--levels",
            "2",
            "--size",
            "16384x16384",
            "--output",
            "c.png",
        ];
        if grid {
            a.push("--grid");
        }
        let start = Instant::now();
        let (w, h) = largest_fitting((16384, 16384), kind, MAX_PICTURE_BYTES);
        let fit = format!("{w}x{h}");
        let line = cli_support::fails(d, &a, &["16384x16384", "memory", &fit]);
        assert!(!line.contains("missing.csv"), "{line}");
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "{:?}",
            start.elapsed()
        );
        // What the message offers does render (up to the input, which is missing).
        let size = fit.clone();
        let mut b = a.clone();
        b[6] = &size;
        let r = cli_support::run(d, &b);
        assert!(r.stderr.contains("missing.csv"), "{fit}: {}", r.stderr);
    }
}

/// A bump with a control net and a frame box, in colour.
fn scene() -> (Grid, SurfaceOptions) {
    let (rows, cols) = (6, 7);
    let mut z = Vec::new();
    for i in 0..rows {
        for j in 0..cols {
            let (x, y) = (i as f64 - 2.5, j as f64 - 3.0);
            z.push((-(x * x + y * y) / 6.0).exp() + 0.05 * x);
        }
    }
    let net = Grid::new(rows, cols, 1, z).unwrap();
    let opts = SurfaceOptions {
        colormap: Colormap::Viridis,
        control_net: Some((net.clone(), Default::default())),
        frame_box: true,
        decorations: Decorations {
            caption: vec!["strips".into()],
            axes: Some(["x".into(), "y".into(), "z".into()]),
            colorbar: true,
        },
        ..Default::default()
    };
    (net, opts)
}

const W: usize = 320;
const H: usize = 256;

fn a_surface_in_strips_equals_the_surface_in_one_pass(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let (net, base) = scene();
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let fine = reference::refine_grid(&net, &s, 2, Boundary::Extrapolate).unwrap();
    // 320 × 256: strips of 64 rows (powers of two: the narrowed projection
    // is exact), of 100 rows (the last one reaches past the bottom, and the
    // scale 2.56 is not exact in binary). The whole picture is
    // drawn as one strip: the projection unchanged.
    let whole = SurfaceOptions {
        size: (W as u32, H as u32),
        strip_rows: Some(H as u32),
        ..base.clone()
    };
    let one = r.render(SurfaceSource::Cpu(&fine), &whole).unwrap().image;
    let surface_pixels = one.pixels().filter(|p| p[0] < 250 || p[2] < 250).count();
    assert!(
        surface_pixels > W * H / 20,
        "the scene is nearly empty: {surface_pixels}"
    );
    // Edge pixels may flip where rounding moves a triangle edge by an ulp.
    for (rows, most_off) in [(64, W * H / 1000), (100, W * H / 1000)] {
        let opts = SurfaceOptions {
            strip_rows: Some(rows),
            ..whole.clone()
        };
        let strips = r.render(SurfaceSource::Cpu(&fine), &opts).unwrap().image;
        assert_eq!(strips.dimensions(), one.dimensions());
        // Pixels that differ by more than one step of 8 bits in a channel.
        let off = one
            .pixels()
            .zip(strips.pixels())
            .filter(|(a, b)| (0..4).any(|c| a[c].abs_diff(b[c]) > 1))
            .count();
        eprintln!("strips of {rows}: {off} of {} pixels differ", W * H);
        assert!(off <= most_off, "strips of {rows}: {off} pixels differ");
    }
}

fn a_surface_over_the_bound_is_refused_by_the_library_too(h: &Headless) {
    let r = SurfaceRenderer::new(&h.device, &h.queue).unwrap();
    let (net, base) = scene();
    let opts = SurfaceOptions {
        size: (100, 100),
        memory_budget: Some(100 * 100 * 12 - 1),
        ..base
    };
    match r.render(SurfaceSource::Cpu(&net), &opts) {
        Err(Error::PictureTooLarge { fits, .. }) => assert_eq!(fits, (99, 99)),
        other => panic!("expected PictureTooLarge, got {other:?}"),
    }
}

/// A surface with more points than the device can bind as vertices
/// (Table 5 at 10 levels: 3073×3073 points, 32 bytes each, past
/// lavapipe's 128 MiB) is drawn, thinned, on the CPU backend: one line on
/// stderr, exit 0, and a picture that matches the same surface at 8 levels
/// (1025×1025 points, drawn whole) pixel for pixel within a small mean
/// difference; no advice to use `--backend cpu`.
fn a_surface_past_the_binding_limit_is_drawn_thinned(_h: &Headless) {
    let t = cli_support::tempdir();
    let d = t.path();
    let table5 = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/table5.csv");
    let render = |levels: &str, out: &str| {
        cli_support::run(
            d,
            &[
                "render",
                "--grid",
                "--input",
                table5,
                "--levels",
                levels,
                "--boundary",
                "extrapolate",
                "--backend",
                "cpu",
                "--size",
                "320x240",
                "--no-axes",
                "--output",
                out,
            ],
        )
    };
    let big = render("10", "big.png");
    assert_eq!(big.code, Some(0), "{}", big.stderr);
    assert_eq!(
        big.stderr.lines().collect::<Vec<_>>(),
        ["refined on cpu (fast f64)"]
    );
    let small = render("8", "small.png");
    assert_eq!(small.code, Some(0), "{}", small.stderr);
    let a = image::open(d.join("big.png")).unwrap().to_rgba8();
    let b = image::open(d.join("small.png")).unwrap().to_rgba8();
    assert_eq!(a.dimensions(), b.dimensions());
    // The captions differ (levels, points): compare below them.
    let top = 40;
    let (mut diff, mut n) = (0u64, 0u64);
    for (x, y, p) in a.enumerate_pixels() {
        if y < top {
            continue;
        }
        let q = b.get_pixel(x, y);
        diff += (0..3)
            .map(|c| (p[c] as i64 - q[c] as i64).unsigned_abs())
            .sum::<u64>();
        n += 3;
    }
    let mean = diff as f64 / n as f64;
    assert!(mean < 2.0, "mean pixel difference {mean}");
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::render(
            "a_surface_past_the_binding_limit_is_drawn_thinned",
            a_surface_past_the_binding_limit_is_drawn_thinned,
        ),
        harness::cpu(
            "oversized_pictures_are_refused_before_any_work",
            oversized_pictures_are_refused_before_any_work,
        ),
        harness::render(
            "a_surface_in_strips_equals_the_surface_in_one_pass",
            a_surface_in_strips_equals_the_surface_in_one_pass,
        ),
        harness::render(
            "a_surface_over_the_bound_is_refused_by_the_library_too",
            a_surface_over_the_bound_is_refused_by_the_library_too,
        ),
    ];
    harness::module(module_path!(), tests)
}
