//! Helpers shared by the render tests.
#![allow(dead_code)]

/// Fraction of pixels that differ from the white background.
pub fn coverage(img: &image::RgbaImage) -> f64 {
    let n = img
        .pixels()
        .filter(|p| p[0] < 250 || p[1] < 250 || p[2] < 250)
        .count();
    n as f64 / (img.width() * img.height()) as f64
}

/// Whether a pixel is (near) white background.
pub fn is_background(p: &image::Rgba<u8>) -> bool {
    p[0] >= 250 && p[1] >= 250 && p[2] >= 250
}

/// A temporary directory for test output.
pub fn tempdir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temporary directory")
}
