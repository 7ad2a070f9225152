//! Camera framing and read-back padding, on the CPU.

use crate::support::common;

use glam::Vec3;
use rand::Rng;
use subdiv::render::camera::{Aspect, Bounds, Camera, ModelBox, ViewAngles};
use subdiv::render::readback::{padded_bytes_per_row, unpad_rows};

/// Every corner of the box lands inside the image less its margins, and the
/// box is framed tightly: it reaches the margin on at least one side.
#[test]
fn auto_framing_fits_the_box_tightly() {
    let mut rng = common::rng("auto_framing");
    for _ in 0..200 {
        let min = Vec3::new(
            rng.gen_range(-50.0..50.0),
            rng.gen_range(-50.0..50.0),
            rng.gen_range(-50.0..50.0),
        );
        let span = Vec3::new(
            rng.gen_range(0.01..100.0),
            rng.gen_range(0.01..100.0),
            rng.gen_range(0.0..100.0),
        );
        let b = Bounds {
            min,
            max: min + span,
        };
        let aspect = if rng.gen_bool(0.5) {
            Aspect::Equal
        } else {
            Aspect::Box([1.0, rng.gen_range(0.2..2.0), 0.6])
        };
        let angles = ViewAngles {
            azimuth: rng.gen_range(-180.0..180.0),
            elevation: rng.gen_range(-80.0..80.0),
            fov_y: rng.gen_range(15.0..60.0),
        };
        let size = (rng.gen_range(64..1200), rng.gen_range(64..1200));
        let m = [
            rng.gen_range(0.0..20.0),
            rng.gen_range(0.0..20.0),
            rng.gen_range(0.0..20.0),
            rng.gen_range(0.0..20.0),
        ];
        let cam = Camera::frame(&b, aspect, angles, size, m);
        let (w, h) = (size.0 as f32, size.1 as f32);
        let (mut lo, mut hi) = (glam::Vec2::splat(f32::MAX), glam::Vec2::splat(f32::MIN));
        for c in b.corners() {
            let (p, depth) = cam.project(c).expect("corner behind the camera");
            assert!(
                (0.0..=1.0).contains(&depth),
                "corner depth {depth} outside 0..1"
            );
            lo = lo.min(p);
            hi = hi.max(p);
        }
        let tol = 0.01 * w.max(h) + 0.5;
        assert!(
            lo.x >= m[0] - tol
                && lo.y >= m[1] - tol
                && hi.x <= w - m[2] + tol
                && hi.y <= h - m[3] + tol,
            "box {lo:?}..{hi:?} leaves the {w}×{h} image with margins {m:?}"
        );
        let (fw, fh) = (w - m[0] - m[2], h - m[1] - m[3]);
        let fill = ((hi.x - lo.x) / fw).max((hi.y - lo.y) / fh);
        assert!(
            fill > 0.97,
            "box fills only {fill:.3} of the frame: not tight ({b:?} {aspect:?} {angles:?} {size:?} {m:?})"
        );
    }
}

#[test]
fn model_box_is_centred_with_longest_side_two() {
    let b = Bounds {
        min: Vec3::new(1.0, 100.0, 0.5),
        max: Vec3::new(300.0, 400.0, 12.0),
    };
    let eq = ModelBox::fit(&b, Aspect::Equal);
    let (lo, hi) = (eq.apply(b.min), eq.apply(b.max));
    assert!((lo + hi).length() < 1e-5, "not centred: {lo} {hi}");
    assert!(((hi - lo).max_element() - 2.0).abs() < 1e-5);
    assert!(
        ((hi - lo).z - 2.0 * 11.5 / 300.0).abs() < 1e-5,
        "equal aspect keeps proportions"
    );
    let bx = ModelBox::fit(&b, Aspect::Box([1.0, 1.0, 0.5]));
    let d = bx.apply(b.max) - bx.apply(b.min);
    assert!((d - Vec3::new(2.0, 2.0, 1.0)).length() < 1e-5, "{d}");
    // A flat box keeps a finite scale.
    let flat = Bounds {
        min: Vec3::ZERO,
        max: Vec3::new(1.0, 1.0, 0.0),
    };
    assert!(ModelBox::fit(&flat, Aspect::Box([1.0, 1.0, 0.6]))
        .scale
        .is_finite());
}

#[test]
fn read_back_rows_are_unpadded() {
    for (w, want) in [
        (1, 256),
        (63, 256),
        (64, 256),
        (65, 512),
        (97, 512),
        (128, 512),
        (200, 1024),
    ] {
        assert_eq!(padded_bytes_per_row(w), want, "width {w}");
    }
    let (w, h) = (5u32, 3u32);
    let padded = padded_bytes_per_row(w);
    let mut data = vec![0xEEu8; (padded * h) as usize];
    for y in 0..h {
        for b in 0..w * 4 {
            data[(y * padded + b) as usize] = (y * 100 + b) as u8;
        }
    }
    let out = unpad_rows(&data, w, h, padded);
    assert_eq!(out.len(), (w * h * 4) as usize);
    for y in 0..h {
        for b in 0..w * 4 {
            assert_eq!(out[(y * w * 4 + b) as usize], (y * 100 + b) as u8);
        }
    }
    assert!(!out.contains(&0xEE), "padding leaked into the image");
}
