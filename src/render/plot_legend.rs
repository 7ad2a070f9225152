//! A plot's legend: its entries (one per labelled series, and the ringed
//! points), its size from the label widths, and its drawing. The legend is
//! drawn by hand rather than by plotters so that its box is known exactly
//! and can be placed where it covers no data ([`super::plot_layout`]).

use super::annotate::plot_err;
use super::plot_layout::PixelRect;
use super::plot_spec::{ring_radius, Area, PlotSpec, Stroke, RED, SS};
use super::text::text_width;
use crate::error::Result;
use plotters::prelude::*;

/// One legend line: its sample and its text.
pub(crate) struct Entry {
    label: String,
    color: RGBColor,
    stroke: Stroke,
    marker: u32,
    ring: bool,
}

pub(crate) fn legend_entries(spec: &PlotSpec, colors: &[RGBColor]) -> Vec<Entry> {
    let mut out: Vec<Entry> = spec
        .series
        .iter()
        .zip(colors)
        .filter(|(s, _)| !s.label.is_empty())
        .map(|(s, &c)| Entry {
            label: s.label.clone(),
            color: c,
            stroke: s.stroke,
            marker: s.marker,
            ring: false,
        })
        .collect();
    if !spec.highlight.is_empty() && !spec.highlight_label.is_empty() {
        out.push(Entry {
            label: spec.highlight_label.clone(),
            color: RED,
            stroke: Stroke::None,
            marker: 0,
            ring: true,
        });
    }
    out
}

/// Legend geometry at 1×: padding, sample length, row height, text size.
pub(crate) struct LegendMetrics {
    pad: f64,
    sample: f64,
    row: f64,
    text: f64,
}

impl LegendMetrics {
    pub(crate) fn new(f1: f64) -> Self {
        LegendMetrics {
            pad: 0.5 * f1,
            sample: 1.6 * f1,
            row: 1.35 * f1,
            text: 0.9 * f1,
        }
    }

    /// [`LegendMetrics::new`], scaled down (to half size at most) so that
    /// the legend of `entries` is at most `max_w` pixels wide: a narrow
    /// picture with long labels keeps its legend inside the image.
    pub(crate) fn within(f1: f64, entries: &[Entry], max_w: f64) -> Self {
        let m = Self::new(f1);
        let w = m.size(entries).0;
        if w <= max_w {
            return m;
        }
        let k = (max_w / w).max(0.5);
        LegendMetrics {
            pad: m.pad * k,
            sample: m.sample * k,
            row: m.row * k,
            text: m.text * k,
        }
    }

    pub(crate) fn size(&self, entries: &[Entry]) -> (f64, f64) {
        let text = entries
            .iter()
            .map(|e| text_width(&e.label, self.text as f32) as f64)
            .fold(0.0, f64::max);
        (
            3.0 * self.pad + self.sample + text,
            entries.len() as f64 * self.row + self.pad,
        )
    }
}

/// Text drawn at 1× once the supersampled picture is filtered down.
pub(crate) struct Text {
    pub(crate) text: String,
    pub(crate) at: (f32, f32),
    pub(crate) px: f32,
}

pub(crate) fn draw_legend(
    root: &Area<'_>,
    r: &PixelRect,
    entries: &[Entry],
    m: &LegendMetrics,
    f1: f64,
    texts: &mut Vec<Text>,
) -> Result<()> {
    let k = SS as f64;
    let s = |v: f64| (v * k).round() as i32;
    root.draw(&Rectangle::new(
        [(s(r.x0), s(r.y0)), (s(r.x1), s(r.y1))],
        WHITE.mix(0.92).filled(),
    ))
    .map_err(plot_err)?;
    root.draw(&Rectangle::new(
        [(s(r.x0), s(r.y0)), (s(r.x1), s(r.y1))],
        RGBColor(180, 180, 180).stroke_width(SS),
    ))
    .map_err(plot_err)?;
    for (i, e) in entries.iter().enumerate() {
        let y = r.y0 + m.pad + (i as f64 + 0.5) * m.row - 0.25 * m.pad;
        let (x0, x1) = (r.x0 + m.pad, r.x0 + m.pad + m.sample);
        let c = e.color;
        match e.stroke {
            Stroke::Solid(w) => {
                root.draw(&PathElement::new(
                    vec![(s(x0), s(y)), (s(x1), s(y))],
                    c.stroke_width(w.max(1) * SS),
                ))
                .map_err(plot_err)?;
            }
            Stroke::Dashed => {
                root.draw(&plotters::element::DashedPathElement::new(
                    vec![(s(x0), s(y)), (s(x1), s(y))],
                    5 * SS,
                    3 * SS,
                    c.stroke_width(SS),
                ))
                .map_err(plot_err)?;
            }
            Stroke::None => {}
        }
        let mid = (s((x0 + x1) / 2.0), s(y));
        if e.marker > 0 {
            root.draw(&Circle::new(mid, e.marker * SS, c.filled()))
                .map_err(plot_err)?;
        }
        if e.ring {
            let rad = (ring_radius(f1) * k) as u32;
            root.draw(&Circle::new(mid, rad, c.stroke_width(2 * SS)))
                .map_err(plot_err)?;
        }
        texts.push(Text {
            text: e.label.clone(),
            at: ((x1 + m.pad) as f32, y as f32),
            px: m.text as f32,
        });
    }
    Ok(())
}
