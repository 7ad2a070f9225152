//! Text and 2D marks on rendered surfaces: captions, axis ticks with labels
//! along the bounding box, and a colour bar — drawn on the CPU with plotters
//! and the bundled DejaVu Sans (no system fonts needed).

use super::camera::{Bounds, Camera};
use super::colormap::viridis;
use super::text::{draw_text, HAlign, VAlign, FONT};
use crate::error::{Error, Result};
use glam::{Vec2, Vec3};
use plotters::prelude::*;
use std::sync::Once;

/// A text drawn over a picture (returned by [`decorate`], so that what was
/// written can be checked without reading pixels).
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The text.
    pub text: String,
    /// Its anchor in pixels.
    pub at: (f32, f32),
    /// Its size in pixels.
    pub px: f32,
    /// How it hangs from the anchor.
    pub align: (HAlign, VAlign),
    /// What it labels.
    pub role: LabelRole,
}

/// What a [`Label`] is for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LabelRole {
    /// A caption line.
    Caption,
    /// A tick value on data axis 0, 1 or 2 (x, y, height).
    Tick(usize),
    /// The name of data axis 0, 1 or 2.
    AxisName(usize),
    /// A tick value of the colour bar.
    ColorbarTick,
    /// The colour bar's name (what its colours stand for).
    ColorbarName,
}

/// Tick labels on decorated surfaces are this many times the caption size.
pub const TICK_SCALE: f64 = 0.95;

/// The fewest ticks on the height axis and the colour bar.
pub const MIN_HEIGHT_TICKS: usize = 5;

/// Draws `labels` in black over an RGB buffer of `w × h`.
fn draw_labels(rgb: Vec<u8>, w: u32, h: u32, labels: &[Label]) -> Result<image::RgbImage> {
    let mut img = image::RgbImage::from_raw(w, h, rgb)
        .ok_or_else(|| Error::Plot("annotation buffer has the wrong size".into()))?;
    for l in labels {
        draw_text(&mut img, &l.text, l.at, l.px, [0, 0, 0], l.align);
    }
    Ok(img)
}

/// Caption lines at the top left, size `f`.
fn caption_labels(caption: &[String], f: f64, out: &mut Vec<Label>) {
    for (i, line) in caption.iter().enumerate() {
        out.push(Label {
            text: line.clone(),
            at: ((0.6 * f) as f32, (0.4 * f + i as f64 * 1.3 * f) as f32),
            px: f as f32,
            align: (HAlign::Left, VAlign::Top),
            role: LabelRole::Caption,
        });
    }
}

/// Registers [`FONT`] as plotters' "sans-serif" (once per process).
pub fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is compiled in and known good; a failure here is a build defect.
        let ok = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT).is_ok();
        debug_assert!(ok, "bundled font failed to load");
    });
}

/// Text height in pixels that reads well on an image `h` pixels tall.
pub fn font_px(h: u32) -> f64 {
    (h as f64 / 36.0).clamp(11.0, 30.0)
}

pub(crate) fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::Plot(e.to_string())
}

/// Round tick values covering `[lo, hi]`, about `target` of them (1-2-5 steps).
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step - 1e-9).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// At least `min` round ticks covering `[lo, hi]` (1-2-5 steps, as few
/// more as it takes), so that a short axis still reads.
pub fn enough_ticks(lo: f64, hi: f64, min: usize) -> Vec<f64> {
    let mut t = nice_ticks(lo, hi, min.saturating_sub(1).max(1));
    for target in min..min + 8 {
        if t.len() >= min {
            break;
        }
        t = nice_ticks(lo, hi, target);
    }
    t
}

/// A tick label: integers as integers, else few digits, no trailing zeros,
/// no "-0".
pub fn tick_label(v: f64) -> String {
    if v == v.trunc() && v.abs() < 1e9 {
        // `as i64` also turns -0.0 into 0.
        return format!("{}", v as i64);
    }
    let a = v.abs();
    let s = if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let d = (3 - a.log10().floor() as i32).clamp(0, 4) as usize;
        let s = format!("{v:.d$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    };
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// What to draw over a rendered surface.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Decorations {
    /// Caption lines, top left.
    pub caption: Vec<String>,
    /// Axis names (x, y, z) for the ticks; `None` draws no ticks.
    pub axes: Option<[String; 3]>,
    /// A viridis colour bar of the surface's height range, right side (only
    /// drawn when the surface uses the colour map).
    pub colorbar: bool,
}

impl Decorations {
    /// Pixels the surface must keep free (left, top, right, bottom) for these
    /// decorations on an image `h` pixels tall.
    pub fn margins(&self, h: u32) -> [f32; 4] {
        let f = font_px(h) as f32;
        let top = if self.caption.is_empty() {
            0.5 * f
        } else {
            (self.caption.len() as f32 * 1.3 + 0.6) * f
        };
        let side = if self.axes.is_some() {
            3.5 * f
        } else {
            0.5 * f
        };
        let right = if self.colorbar { side + 5.0 * f } else { side };
        [
            side,
            top,
            right,
            if self.axes.is_some() {
                2.5 * f
            } else {
                0.5 * f
            },
        ]
    }
}

/// Draws `deco` onto `img`, using `cam` to place ticks along `bounds`, and a
/// colour bar for the height range `colorbar` if given (named after the
/// height axis, "height" without axis names). Returns the texts drawn.
pub fn decorate(
    img: &mut image::RgbaImage,
    cam: &Camera,
    bounds: &Bounds,
    deco: &Decorations,
    colorbar: Option<(f64, f64)>,
) -> Result<Vec<Label>> {
    if deco.caption.is_empty() && deco.axes.is_none() && colorbar.is_none() {
        return Ok(Vec::new());
    }
    let (w, h) = img.dimensions();
    let mut rgb: Vec<u8> = img.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
    let f = font_px(h);
    let mut labels = Vec::new();
    caption_labels(&deco.caption, f, &mut labels);
    {
        let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        if let Some(names) = &deco.axes {
            draw_axes(&area, cam, bounds, names, f, &mut labels)?;
        }
        if let Some((lo, hi)) = colorbar {
            let name = deco.axes.as_ref().map_or("height", |a| a[2].as_str());
            draw_colorbar(&area, (w, h), lo, hi, name, f, &mut labels)?;
        }
        area.present().map_err(plot_err)?;
    }
    let done = draw_labels(rgb, w, h, &labels)?;
    for (p, c) in img.pixels_mut().zip(done.pixels()) {
        *p = image::Rgba([c[0], c[1], c[2], 255]);
    }
    Ok(labels)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

fn px(v: Vec2) -> (i32, i32) {
    (v.x.round() as i32, v.y.round() as i32)
}

/// Ticks along one bottom edge per horizontal axis (the edge lowest on screen)
/// and the left-most vertical edge, labels pushed away from the box.
fn draw_axes(
    area: &Area<'_>,
    cam: &Camera,
    b: &Bounds,
    names: &[String; 3],
    f: f64,
    labels: &mut Vec<Label>,
) -> Result<()> {
    let proj = |p: Vec3| cam.project(p).map(|(q, _)| q);
    let Some(centre) = proj((b.min + b.max) * 0.5) else {
        return Ok(());
    };
    let (lo, hi) = (b.min, b.max);
    for axis in 0..3 {
        if hi[axis] - lo[axis] <= 0.0 {
            continue;
        }
        // The four box edges parallel to `axis`, as (start, end) in data space.
        let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);
        let mut edges = Vec::new();
        for a in [lo[o1], hi[o1]] {
            for c in [lo[o2], hi[o2]] {
                let mut s = lo;
                s[o1] = a;
                s[o2] = c;
                let mut e = s;
                s[axis] = lo[axis];
                e[axis] = hi[axis];
                if axis == 2 || s.z == lo.z {
                    edges.push((s, e));
                }
            }
        }
        let score = |(s, e): &(Vec3, Vec3)| {
            let m = proj((*s + *e) * 0.5).unwrap_or(centre);
            if axis == 2 {
                -m.x
            } else {
                m.y
            }
        };
        let Some(&(s, e)) = edges.iter().max_by(|a, b| score(a).total_cmp(&score(b))) else {
            continue;
        };
        let (Some(ps), Some(pe)) = (proj(s), proj(e)) else {
            continue;
        };
        let mid = (ps + pe) * 0.5;
        // No more ticks than fit the edge's length on screen with a line
        // of text between them (a flat box would pile them into a blot).
        let room = ((pe - ps).length() as f64 / (1.4 * f)).floor() as usize + 1;
        let out = (mid - centre).normalize_or_zero();
        // Height gets more ticks: it is the axis the figures are read by.
        let ticks = if axis == 2 {
            enough_ticks(lo[axis] as f64, hi[axis] as f64, MIN_HEIGHT_TICKS)
        } else {
            nice_ticks(lo[axis] as f64, hi[axis] as f64, 4)
        };
        let ticks = if ticks.len() > room {
            nice_ticks(
                lo[axis] as f64,
                hi[axis] as f64,
                room.saturating_sub(1).max(1),
            )
            .into_iter()
            .take(room.max(1))
            .collect()
        } else {
            ticks
        };
        for t in &ticks {
            let mut p = s;
            p[axis] = *t as f32;
            let Some(q) = proj(p) else { continue };
            let tip = q + out * (0.4 * f as f32);
            area.draw(&PathElement::new(vec![px(q), px(tip)], BLACK))
                .map_err(plot_err)?;
            let at = q + out * (1.3 * f as f32);
            let align = (
                if out.x > 0.35 {
                    HAlign::Left
                } else if out.x < -0.35 {
                    HAlign::Right
                } else {
                    HAlign::Center
                },
                if out.y > 0.35 {
                    VAlign::Top
                } else if out.y < -0.35 {
                    VAlign::Bottom
                } else {
                    VAlign::Center
                },
            );
            labels.push(Label {
                text: tick_label(*t),
                at: (at.x, at.y),
                px: (f * TICK_SCALE) as f32,
                align,
                role: LabelRole::Tick(axis),
            });
        }
        // The height's name goes above its edge: beside it, it would run
        // into the tick labels, which are longer there.
        let at = if axis == 2 {
            let top = if ps.y < pe.y { ps } else { pe };
            top + Vec2::new(0.0, -1.4 * f as f32)
        } else {
            mid + out * (2.9 * f as f32)
        };
        labels.push(Label {
            text: names[axis].clone(),
            at: (at.x, at.y),
            px: f as f32,
            align: (HAlign::Center, VAlign::Center),
            role: LabelRole::AxisName(axis),
        });
    }
    Ok(())
}

/// The colour bar, its ticks and its name (`name`: what the colours stand for).
#[allow(clippy::too_many_arguments)]
fn draw_colorbar(
    area: &Area<'_>,
    (w, h): (u32, u32),
    lo: f64,
    hi: f64,
    name: &str,
    f: f64,
    labels: &mut Vec<Label>,
) -> Result<()> {
    let (bw, x1) = ((0.9 * f) as i32, w as i32 - (3.8 * f) as i32);
    let x0 = x1 - bw;
    let (y0, y1) = ((h as f64 * 0.25) as i32, (h as f64 * 0.75) as i32);
    for y in y0..=y1 {
        let t = (y1 - y) as f32 / (y1 - y0).max(1) as f32;
        let c = viridis(t).map(|v| (v * 255.0).round() as u8);
        area.draw(&Rectangle::new(
            [(x0, y), (x1, y + 1)],
            RGBColor(c[0], c[1], c[2]).filled(),
        ))
        .map_err(plot_err)?;
    }
    area.draw(&Rectangle::new([(x0, y0), (x1, y1 + 1)], BLACK))
        .map_err(plot_err)?;
    labels.push(Label {
        text: name.to_string(),
        at: (((x0 + x1) / 2) as f32, (y0 as f64 - 0.7 * f) as f32),
        px: f as f32,
        align: (HAlign::Center, VAlign::Bottom),
        role: LabelRole::ColorbarName,
    });
    let ticks = if hi > lo {
        enough_ticks(lo, hi, MIN_HEIGHT_TICKS)
    } else {
        vec![lo]
    };
    for t in ticks {
        let frac = if hi > lo { (t - lo) / (hi - lo) } else { 0.5 };
        let y = y1 - (frac * (y1 - y0) as f64).round() as i32;
        area.draw(&PathElement::new(
            vec![(x1, y), (x1 + (0.3 * f) as i32, y)],
            BLACK,
        ))
        .map_err(plot_err)?;
        labels.push(Label {
            text: tick_label(t),
            at: ((x1 as f64 + 0.45 * f) as f32, y as f32),
            px: (f * TICK_SCALE) as f32,
            align: (HAlign::Left, VAlign::Center),
            role: LabelRole::ColorbarTick,
        });
    }
    Ok(())
}

/// Pastes equally sized `panels` into a grid of `cols` columns under a
/// caption (drawn in a font sized for one panel's height).
pub fn compose_panels(
    panels: &[image::RgbaImage],
    cols: usize,
    caption: &[String],
) -> Result<image::RgbaImage> {
    let Some(first) = panels.first() else {
        return Err(Error::Plot("a figure needs at least one panel".into()));
    };
    let (pw, ph) = first.dimensions();
    if panels.iter().any(|p| p.dimensions() != (pw, ph)) {
        return Err(Error::Plot("figure panels differ in size".into()));
    }
    let cols = cols.clamp(1, panels.len());
    let rows = panels.len().div_ceil(cols);
    let f = font_px(ph);
    let head = if caption.is_empty() {
        0
    } else {
        (caption.len() as f64 * 1.3 * f + 0.8 * f) as u32
    };
    let (w, h) = (pw * cols as u32, head + ph * rows as u32);
    let mut out = image::RgbaImage::from_pixel(w, h, image::Rgba([255, 255, 255, 255]));
    for (k, p) in panels.iter().enumerate() {
        let (x, y) = (
            (k % cols) as i64 * pw as i64,
            head as i64 + (k / cols) as i64 * ph as i64,
        );
        image::imageops::overlay(&mut out, p, x, y);
    }
    if !caption.is_empty() {
        let rgb: Vec<u8> = out.pixels().flat_map(|p| [p[0], p[1], p[2]]).collect();
        let mut labels = Vec::new();
        caption_labels(caption, f, &mut labels);
        let done = draw_labels(rgb, w, h, &labels)?;
        for (p, c) in out.pixels_mut().zip(done.pixels()) {
            *p = image::Rgba([c[0], c[1], c[2], 255]);
        }
    }
    Ok(out)
}
