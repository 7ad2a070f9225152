//! Text drawn straight with ab_glyph and the bundled DejaVu Sans: captions,
//! labels and 3D tick labels. (plotters' own ab_glyph path drops each glyph's
//! side bearing, which spaces letters unevenly; it is still used for the tick
//! labels and legends of 2D charts, where digits and short words suffer less.)

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use std::sync::OnceLock;

/// DejaVu Sans, bundled (its licence is in assets/fonts/LICENSE-DejaVu.txt).
pub const FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

fn font() -> &'static FontRef<'static> {
    static F: OnceLock<FontRef<'static>> = OnceLock::new();
    // The font is compiled in and known good: failing to parse it is a build defect.
    F.get_or_init(|| FontRef::try_from_slice(FONT).expect("bundled DejaVu Sans parses"))
}

/// Horizontal anchor of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HAlign {
    /// `x` is the left end.
    Left,
    /// `x` is the middle.
    Center,
    /// `x` is the right end.
    Right,
}

/// Vertical anchor of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VAlign {
    /// `y` is the top of the line (ascender).
    Top,
    /// `y` is the middle of the line.
    Center,
    /// `y` is the bottom of the line (descender).
    Bottom,
}

/// Width in pixels of `text` at size `px` (kerning included).
pub fn text_width(text: &str, px: f32) -> f32 {
    let f = font().as_scaled(PxScale::from(px));
    let mut w = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            w += f.kern(p, id);
        }
        w += f.h_advance(id);
        prev = Some(id);
    }
    w
}

/// Draws `text` at size `px` (ascender to descender) into an RGB image,
/// anchored at (`x`, `y`), blending `color` over what is there.
pub fn draw_text(
    img: &mut image::RgbImage,
    text: &str,
    (x, y): (f32, f32),
    px: f32,
    color: [u8; 3],
    (h, v): (HAlign, VAlign),
) {
    let f = font().as_scaled(PxScale::from(px));
    let w = text_width(text, px);
    let line = f.ascent() - f.descent();
    let x0 = match h {
        HAlign::Left => x,
        HAlign::Center => x - w / 2.0,
        HAlign::Right => x - w,
    };
    let top = match v {
        VAlign::Top => y,
        VAlign::Center => y - line / 2.0,
        VAlign::Bottom => y - line,
    };
    let baseline = top + f.ascent();
    let (iw, ih) = img.dimensions();
    let mut pen = x0;
    let mut prev = None;
    for c in text.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            pen += f.kern(p, id);
        }
        let glyph = id.with_scale_and_position(PxScale::from(px), point(pen, baseline));
        if let Some(o) = f.outline_glyph(glyph) {
            let b = o.px_bounds();
            o.draw(|gx, gy, cov| {
                let (px_x, px_y) = (b.min.x as i64 + gx as i64, b.min.y as i64 + gy as i64);
                if px_x < 0 || px_y < 0 || px_x >= iw as i64 || px_y >= ih as i64 {
                    return;
                }
                let p = img.get_pixel_mut(px_x as u32, px_y as u32);
                let a = cov.clamp(0.0, 1.0);
                for k in 0..3 {
                    p[k] = (p[k] as f32 * (1.0 - a) + color[k] as f32 * a).round() as u8;
                }
            });
        }
        pen += f.h_advance(id);
        prev = Some(id);
    }
}
