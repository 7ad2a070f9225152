//! How much memory a picture takes, checked before any work.
//!
//! A picture of `W × H` pixels costs, on the CPU, the final RGBA image plus
//! the copies the decorations and plots draw into ([`SURFACE_CPU_BYTES`] or
//! [`PLOT_CPU_BYTES`] per pixel, streamed into the PNG encoder without a
//! further copy). On the GPU a surface is drawn in strips of whole rows, each
//! with its own 4× MSAA colour and depth targets, resolve texture and
//! read-back buffer ([`SURFACE_GPU_BYTES`] per pixel), so the GPU holds at
//! most [`STRIP_BYTES`] of targets whatever the picture's height. The CPU
//! side is bounded by [`MAX_PICTURE_BYTES`]: a larger picture is refused
//! up front, with the largest size of the same shape that fits.

use crate::error::{Error, Result};

/// Modelled CPU bytes per pixel of a surface picture: the RGBA image (4),
/// the RGB canvas the decorations draw on (3) and its labelled copy (3),
/// rounded up for the encoder's and plotters' row buffers.
pub const SURFACE_CPU_BYTES: u64 = 12;
/// Modelled CPU bytes per pixel of a curve plot: plotters' RGB canvas at 2×
/// supersampling (12), the filter's intermediate of the half-size image in
/// four f32 channels (2 × 16) and the final RGB image (3), rounded up.
pub const PLOT_CPU_BYTES: u64 = 48;
/// GPU bytes per pixel of a strip: MSAA colour (4 × 4) and depth (4 × 4),
/// the resolved colour (4) and the read-back buffer (4).
pub const SURFACE_GPU_BYTES: u64 = 40;
/// Largest modelled CPU footprint of one picture: 2 GiB (a 13 377 × 13 377
/// surface, a 6 688 × 6 688 plot).
pub const MAX_PICTURE_BYTES: u64 = 2 << 30;
/// Largest GPU footprint of one strip of a surface: 256 MiB.
pub const STRIP_BYTES: u64 = 256 << 20;

/// What is drawn, for the per-pixel cost.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PictureKind {
    /// A lit surface drawn on the GPU (plus decorations).
    Surface,
    /// A curve plot drawn on the CPU.
    Plot,
}

impl PictureKind {
    fn cpu_bytes(self) -> u64 {
        match self {
            PictureKind::Surface => SURFACE_CPU_BYTES,
            PictureKind::Plot => PLOT_CPU_BYTES,
        }
    }

    fn name(self) -> &'static str {
        match self {
            PictureKind::Surface => "surface",
            PictureKind::Plot => "plot",
        }
    }
}

/// The modelled CPU bytes of a `size` picture of `kind`.
pub fn picture_bytes(size: (u32, u32), kind: PictureKind) -> u64 {
    size.0 as u64 * size.1 as u64 * kind.cpu_bytes()
}

/// The largest `W × H` with the aspect of `size` whose picture fits `budget`.
pub fn largest_fitting(size: (u32, u32), kind: PictureKind, budget: u64) -> (u32, u32) {
    let pixels = (budget / kind.cpu_bytes()) as f64;
    let (w, h) = (size.0 as f64, size.1 as f64);
    let k = (pixels / (w * h)).sqrt().min(1.0);
    let (mut fw, mut fh) = (
        ((w * k).floor() as u32).max(1),
        ((h * k).floor() as u32).max(1),
    );
    // Rounding may overshoot by a pixel row or column.
    while picture_bytes((fw, fh), kind) > budget && fw > 1 && fh > 1 {
        fw -= 1;
        fh = ((fw as f64 * h / w).floor() as u32).max(1);
    }
    (fw, fh)
}

/// Fails with [`Error::PictureTooLarge`] unless a `size` picture of `kind`
/// fits `budget` bytes (see the module docs); an empty size is an invalid
/// parameter. Cheap: call it before reading or refining anything.
pub fn check_picture(size: (u32, u32), kind: PictureKind, budget: u64) -> Result<()> {
    check_not_empty(size)?;
    let (w, h) = size;
    let needed = picture_bytes(size, kind);
    if needed > budget {
        let fits = largest_fitting(size, kind, budget);
        return Err(Error::PictureTooLarge {
            width: w,
            height: h,
            kind: kind.name().into(),
            needed,
            limit: budget,
            fits,
        });
    }
    Ok(())
}

/// Refuses a `size` with no pixels as an invalid parameter: the one rule for
/// pictures ([`check_picture`]) and GPU images
/// ([`crate::render::surface::check_image_size`]).
pub(crate) fn check_not_empty((w, h): (u32, u32)) -> Result<()> {
    if w == 0 || h == 0 {
        return Err(Error::param(
            "size",
            format!("{w}x{h}"),
            "width and height must be at least 1",
        ));
    }
    Ok(())
}

/// Rows per GPU strip of a surface `width` pixels wide: as many as fit
/// [`STRIP_BYTES`], at least one, at most `height` and `max_rows` (the
/// device's texture limit).
pub fn strip_rows(width: u32, height: u32, max_rows: u32) -> u32 {
    let per_row = width as u64 * SURFACE_GPU_BYTES;
    let rows = (STRIP_BYTES / per_row.max(1)).clamp(1, u32::MAX as u64) as u32;
    rows.min(height).min(max_rows).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_sizes_are_refused_with_what_fits() {
        // 16384² × 12 B = 3 GiB > 2 GiB: refused; the fit keeps the square shape.
        let e = check_picture((16384, 16384), PictureKind::Surface, MAX_PICTURE_BYTES).unwrap_err();
        let Error::PictureTooLarge { fits, needed, .. } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(*needed, 16384 * 16384 * 12);
        assert_eq!(fits.0, fits.1);
        assert!(picture_bytes(*fits, PictureKind::Surface) <= MAX_PICTURE_BYTES);
        assert!(picture_bytes((fits.0 + 1, fits.1 + 1), PictureKind::Surface) > MAX_PICTURE_BYTES);
        let msg = e.to_string();
        assert!(msg.contains(&format!("{}x{}", fits.0, fits.1)), "{msg}");
        // 2 GiB / 12 B = 178 956 970 px: 13377² = 178 944 129 fits, 13378² does not.
        assert_eq!(fits.0, 13377);
        // Plots: 2 GiB / 48 B = 44 739 242 px, 6688² = 44 729 344.
        let e = check_picture((16384, 16384), PictureKind::Plot, MAX_PICTURE_BYTES).unwrap_err();
        assert!(e.to_string().contains("6688x6688"), "{e}");
        check_picture((6688, 6688), PictureKind::Plot, MAX_PICTURE_BYTES).unwrap();
        // A wide picture keeps its shape: 4:1.
        let (w, h) = largest_fitting((40000, 10000), PictureKind::Surface, MAX_PICTURE_BYTES);
        assert!((w as f64 / h as f64 - 4.0).abs() < 0.01, "{w}x{h}");
    }

    #[test]
    fn strips_fit_their_budget() {
        // 16384 wide: 16384 × 40 B per row, 256 MiB / 640 KiB = 409 rows.
        assert_eq!(strip_rows(16384, 16384, 16384), 409);
        let rows = strip_rows(16384, 16384, 16384) as u64;
        assert!(rows * 16384 * SURFACE_GPU_BYTES <= STRIP_BYTES);
        assert!((rows + 1) * 16384 * SURFACE_GPU_BYTES > STRIP_BYTES);
        assert_eq!(strip_rows(800, 600, 16384), 600);
        assert_eq!(strip_rows(800, 600, 100), 100);
        assert_eq!(strip_rows(u32::MAX, 5, 16384), 1);
    }
}
