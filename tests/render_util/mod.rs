//! Helpers shared by the render tests.
#![allow(dead_code)]

use subdiv::render::{open_headless, Headless};

/// A headless device, or `None` (with a loud SKIP on stderr) when there is no
/// adapter. Under `CI=true` a missing adapter fails the test instead: CI
/// installs lavapipe, so no adapter there is a broken setup, not a skip.
pub fn gpu(test: &str) -> Option<Headless> {
    match open_headless() {
        Ok(h) => Some(h),
        Err(e) => {
            if std::env::var("CI").as_deref() == Ok("true") {
                panic!("{test}: CI=true but no GPU adapter: {e}");
            }
            eprintln!("\n*** SKIP {test}: no GPU adapter ({e}) ***\n");
            None
        }
    }
}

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
