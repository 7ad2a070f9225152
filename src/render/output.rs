//! Output files: checked for writability before any work, written atomically.
//!
//! Every picture and mesh is written to a temporary file in the target's own
//! directory and renamed over the target only when complete, so an error
//! midway never leaves a partial or empty file behind.

use crate::error::{Error, Result};
use image::codecs::png::PngEncoder;
use image::{ExtendedColorType, ImageEncoder};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The directory a file `path` lands in (`.` for a bare file name).
fn parent_dir(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Fails with [`Error::Io`] unless `path` could be written now: its directory
/// exists, a file can be created in it, and `path` is not itself a directory.
/// Call it before rendering so a bad `--output` fails before any work is done.
pub fn check_writable(path: &Path) -> Result<()> {
    let dir = parent_dir(path);
    if !dir.is_dir() {
        return Err(Error::io(
            "write",
            path,
            std::io::Error::new(
                std::io::ErrorKind::NotFound,
                format!("directory {} does not exist", crate::error::echo_path(&dir)),
            ),
        ));
    }
    if path.is_dir() {
        return Err(Error::io(
            "write",
            path,
            std::io::Error::new(std::io::ErrorKind::IsADirectory, "it is a directory"),
        ));
    }
    tempfile::NamedTempFile::new_in(&dir)
        .map(drop)
        .map_err(|e| Error::io("write", path, e))
}

/// Writes `path` atomically (see [`crate::io::write_atomic`]): nothing is left
/// behind if `fill` fails.
pub fn write_atomic(path: &Path, fill: impl FnOnce(&mut dyn Write) -> Result<()>) -> Result<()> {
    crate::io::write_atomic(path, fill)
}

/// Where the files of one render go: each written atomically on its own
/// ([`Files::Now`]), or staged into one set ([`Files::Staged`]) that the
/// caller commits, so that a picture and its mesh are replaced together or
/// not at all ([`crate::io::Staged`]).
pub enum Files<'a> {
    /// Each file renamed into place as soon as it is complete.
    Now,
    /// Each file staged; nothing is visible until the set is committed.
    Staged(&'a mut crate::io::Staged),
}

impl Files<'_> {
    /// Writes (or stages) `path` through `fill`.
    pub fn put(
        &mut self,
        path: &Path,
        fill: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        match self {
            Files::Now => write_atomic(path, fill),
            Files::Staged(s) => s.add(path, fill),
        }
    }
}

/// Saves an RGBA image as PNG, atomically, encoding straight into the file
/// (no copy of the image is made).
pub fn save_png(path: &Path, img: &image::RgbaImage) -> Result<()> {
    save_png_into(&mut Files::Now, path, img)
}

/// [`save_png`] into `files`.
pub fn save_png_into(files: &mut Files<'_>, path: &Path, img: &image::RgbaImage) -> Result<()> {
    let color = ExtendedColorType::Rgba8;
    save_raw(files, path, img.as_raw(), img.dimensions(), color)
}

/// Saves an RGB image as PNG, atomically (as [`save_png`]).
pub fn save_png_rgb(path: &Path, img: &image::RgbImage) -> Result<()> {
    save_png_rgb_into(&mut Files::Now, path, img)
}

/// [`save_png_rgb`] into `files`.
pub fn save_png_rgb_into(files: &mut Files<'_>, path: &Path, img: &image::RgbImage) -> Result<()> {
    let color = ExtendedColorType::Rgb8;
    save_raw(files, path, img.as_raw(), img.dimensions(), color)
}

fn save_raw(
    files: &mut Files<'_>,
    path: &Path,
    raw: &[u8],
    (w, h): (u32, u32),
    color: ExtendedColorType,
) -> Result<()> {
    files.put(path, |out| {
        PngEncoder::new(out)
            .write_image(raw, w, h, color)
            .map_err(|e| match e {
                image::ImageError::IoError(e) => Error::io("write", path, e),
                e => Error::Plot(format!("PNG encoding failed: {e}")),
            })
    })
}

/// A written figure and its caption (for listings such as the README).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The PNG file.
    pub path: PathBuf,
    /// The caption, one line.
    pub caption: String,
}

/// `img` with an opaque alpha channel, as [`save_png`] and the panels take it.
pub(crate) fn rgba(img: image::RgbImage) -> image::RgbaImage {
    image::DynamicImage::ImageRgb8(img).to_rgba8()
}

/// Fails before any work unless files can be created in `out_dir`.
pub(crate) fn check_dir(out_dir: &Path) -> Result<()> {
    check_writable(&out_dir.join(".subdiv-figure-check.png"))
}
