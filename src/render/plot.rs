//! 2D plots of curves: control polygons and refined curves with axes, ticks
//! and a legend, drawn with plotters' bitmap backend and the bundled font.
//!
//! A 2D curve (`dim` 2) is drawn as (x, y); a scalar sequence (`dim` 1) as y
//! over a uniform parameter [`Axis`](super::placement::Axis) — the index by default, or a given x
//! origin and spacing — with refined values placed by the axis the
//! refinement reports ([`crate::Refined::axes`]) so that they line up with the
//! control values they came from. Curves with other x positions per point are
//! refined as 2D curves (x, y), which is what the papers do.

use super::annotate::{font_px, plot_err, register_font, tick_label};
use super::colormap::{BACKGROUND, SERIES};
use super::output::check_writable;
pub use super::plot_layout::{clip_polyline, PlotMap};
use super::plot_layout::{inside, place_inside, polyline_marks, range, Mark, PixelRect};
use super::plot_legend::{draw_legend, legend_entries, LegendMetrics, Text};
pub use super::plot_spec::{curve_xy, Inset, PlotSpec, Series, Stroke};
use super::plot_spec::{ring_radius, Area, RED, SS};
use super::text::{draw_text, HAlign, VAlign};
use crate::error::{Error, Result};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// The largest plot side accepted, in pixels.
pub const MAX_PLOT_SIDE: u32 = 16384;

/// Tick label size in pixels on a plot `h` pixels tall: large enough to
/// read when the figure is shown at its own size.
pub fn tick_px(h: u32) -> f64 {
    font_px(h) * 0.95
}

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The colour of each series (the palette fills in those without one).
fn series_colors(spec: &PlotSpec) -> Vec<RGBColor> {
    let mut palette = SERIES.iter().cycle();
    spec.series
        .iter()
        .map(|s| {
            let [r, g, b] = s.color.unwrap_or_else(|| *palette.next().expect("cycle"));
            RGBColor(r, g, b)
        })
        .collect()
}

/// The discs (1× pixels) covered by everything plotted in `xr × yr`.
fn data_marks(
    spec: &PlotSpec,
    xr: (f64, f64),
    yr: (f64, f64),
    map: &PlotMap,
    f1: f64,
) -> Vec<Mark> {
    let mut marks = Vec::new();
    for s in &spec.series {
        let width = match s.stroke {
            Stroke::Solid(w) => w.max(1) as f64,
            Stroke::Dashed => 1.0,
            Stroke::None => 0.0,
        };
        if s.stroke != Stroke::None {
            for run in clip_polyline(&s.points, xr, yr) {
                let px: Vec<_> = run.iter().map(|&p| map.to_pixel(p)).collect();
                polyline_marks(&px, width, &mut marks);
            }
        }
        for p in s.points.iter().filter(|p| inside(**p, xr, yr)) {
            marks.push((map.to_pixel(*p), s.marker as f64 + 0.5));
        }
    }
    for p in spec.highlight.iter().filter(|p| inside(**p, xr, yr)) {
        marks.push((map.to_pixel(*p), ring_radius(f1) + 1.5));
    }
    if let Some(z) = &spec.inset {
        let (a, b) = (z.x_range, z.y_range);
        let corners = [(a.0, b.0), (a.1, b.0), (a.1, b.1), (a.0, b.1), (a.0, b.0)];
        let px: Vec<_> = corners.iter().map(|&p| map.to_pixel(p)).collect();
        polyline_marks(&px, 1.0, &mut marks);
    }
    marks
}

/// Draws the series and rings (radius `ring`, SS× pixels) of `spec` in
/// `chart`, clipped to `xr × yr`.
fn draw_data(
    chart: &mut Chart<'_, '_>,
    spec: &PlotSpec,
    colors: &[RGBColor],
    (xr, yr): ((f64, f64), (f64, f64)),
    ring: u32,
) -> Result<()> {
    for (s, &c) in spec.series.iter().zip(colors) {
        let lw = match s.stroke {
            Stroke::Solid(w) => w.max(1) * SS,
            _ => SS,
        };
        for run in clip_polyline(&s.points, xr, yr) {
            match s.stroke {
                Stroke::Solid(_) => {
                    chart
                        .draw_series(LineSeries::new(run, c.stroke_width(lw)))
                        .map_err(plot_err)?;
                }
                Stroke::Dashed => {
                    chart
                        .draw_series(DashedLineSeries::new(
                            run,
                            6 * SS,
                            4 * SS,
                            c.stroke_width(lw),
                        ))
                        .map_err(plot_err)?;
                }
                Stroke::None => {}
            }
        }
        let m = s.marker * SS;
        if m > 0 {
            let pts = s.points.iter().copied().filter(|p| inside(*p, xr, yr));
            chart
                .draw_series(pts.map(|p| Circle::new(p, m, c.filled())))
                .map_err(plot_err)?;
        }
    }
    let rings = spec
        .highlight
        .iter()
        .copied()
        .filter(|p| inside(*p, xr, yr));
    chart
        .draw_series(rings.map(|p| Circle::new(p, ring, RED.stroke_width(2 * SS))))
        .map_err(plot_err)?;
    Ok(())
}

/// Grid, axes and tick labels (integers printed as integers).
fn draw_mesh(
    chart: &mut Chart<'_, '_>,
    spec: Option<&PlotSpec>,
    tick: f64,
    labels: usize,
) -> Result<()> {
    // A tick a rounding error away from 0 (plotters' steps accumulate) is 0.
    let near0 = |r: std::ops::Range<f64>| {
        move |v: &f64| {
            tick_label(if v.abs() < 1e-9 * (r.end - r.start) {
                0.0
            } else {
                *v
            })
        }
    };
    let (xs, ys) = (chart.x_range(), chart.y_range());
    let (fx, fy) = (near0(xs), near0(ys));
    let mut mesh = chart.configure_mesh();
    mesh.light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(215, 215, 215).stroke_width(SS))
        .axis_style(BLACK.stroke_width(SS))
        .set_all_tick_mark_size(4 * SS)
        .label_style(("sans-serif", tick).into_font())
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_labels(labels)
        .y_labels(labels);
    if let Some(spec) = spec {
        mesh.x_desc(spec.x_label.as_str())
            .y_desc(spec.y_label.as_str())
            .axis_desc_style(("sans-serif", tick * 1.1).into_font());
    }
    mesh.draw().map_err(plot_err)
}

/// The zoom inset: the same data in `inset`'s ranges, in box `r`.
#[allow(clippy::too_many_arguments)]
fn draw_inset(
    root: &Area<'_>,
    r: &PixelRect,
    spec: &PlotSpec,
    inset: &Inset,
    colors: &[RGBColor],
    f1: f64,
    texts: &mut Vec<Text>,
) -> Result<()> {
    let k = SS as f64;
    let sub = root.clone().shrink(
        ((r.x0 * k) as u32, (r.y0 * k) as u32),
        ((r.width() * k) as u32, (r.height() * k) as u32),
    );
    sub.fill(&WHITE).map_err(plot_err)?;
    let (w, h) = sub.dim_in_pixel();
    sub.draw(&Rectangle::new(
        [(0, 0), (w as i32 - 1, h as i32 - 1)],
        RGBColor(90, 90, 90).stroke_width(SS),
    ))
    .map_err(plot_err)?;
    let f = f1 * k;
    let tick = 0.8 * f;
    let mut chart = ChartBuilder::on(&sub)
        .margin_top((1.6 * f) as u32)
        .margin_right((0.8 * f) as u32)
        .margin_left((0.3 * f) as u32)
        .x_label_area_size((1.6 * f) as u32)
        .y_label_area_size((3.4 * f) as u32)
        .build_cartesian_2d(
            inset.x_range.0..inset.x_range.1,
            inset.y_range.0..inset.y_range.1,
        )
        .map_err(plot_err)?;
    draw_mesh(&mut chart, None, tick, 4)?;
    draw_data(
        &mut chart,
        spec,
        colors,
        (inset.x_range, inset.y_range),
        (ring_radius(f1) * k) as u32,
    )?;
    texts.push(Text {
        text: inset.label.clone(),
        at: ((r.x0 + 0.5 * f1) as f32, (r.y0 + 0.8 * f1) as f32),
        px: (0.85 * f1) as f32,
    });
    Ok(())
}

fn build_chart<'a, 'b>(
    area: &'a Area<'b>,
    f: f64,
    xr: (f64, f64),
    yr: (f64, f64),
) -> Result<Chart<'a, 'b>> {
    ChartBuilder::on(area)
        .margin((0.8 * f) as u32)
        .x_label_area_size((2.8 * f) as u32)
        .y_label_area_size((4.4 * f) as u32)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(plot_err)
}

/// Draws `spec` into an RGB image.
pub fn plot_image(spec: &PlotSpec) -> Result<image::RgbImage> {
    plot_image_mapped(spec).map(|(img, _)| img)
}

/// Draws `spec` into an RGB image and says where data points, the legend
/// and the inset landed.
///
/// The legend (and the zoom inset, if any) go on spots of the plot area that
/// no plotted line, marker or ring touches, found from their pixels; when
/// the data leave no such spot they go in a column right of the plot.
pub fn plot_image_mapped(spec: &PlotSpec) -> Result<(image::RgbImage, PlotMap)> {
    let (w, h) = spec.size;
    if w < 64 || h < 64 || w > MAX_PLOT_SIDE || h > MAX_PLOT_SIDE {
        return Err(Error::param(
            "size",
            format!("{w}x{h}"),
            format!("plots must be 64 to {MAX_PLOT_SIDE} pixels on each side"),
        ));
    }
    let all = || spec.series.iter().flat_map(|s| s.points.iter());
    if let Some(p) = all().find(|p| !(p.0.is_finite() && p.1.is_finite())) {
        return Err(Error::NonFinite {
            location: "a plotted point".into(),
            value: format!("({}, {})", p.0, p.1),
        });
    }
    let xr = spec.x_range.unwrap_or_else(|| range(all().map(|p| p.0)));
    let yr = spec.y_range.unwrap_or_else(|| range(all().map(|p| p.1)));
    let ok = |r: (f64, f64)| r.0 < r.1 && r.0.is_finite() && r.1.is_finite();
    if !(ok(xr) && ok(yr)) {
        return Err(Error::param(
            "range",
            format!("{xr:?} × {yr:?}"),
            "plot ranges must be finite with lo < hi",
        ));
    }
    if let Some(z) = &spec.inset {
        if !(ok(z.x_range) && ok(z.y_range)) {
            return Err(Error::param(
                "inset",
                format!("{:?} × {:?}", z.x_range, z.y_range),
                "inset ranges must be finite with lo < hi",
            ));
        }
    }
    register_font();
    // plotters draws aliased lines: draw at SS× and filter down.
    let (sw, sh) = (w * SS, h * SS);
    let mut buf = vec![255u8; sw as usize * sh as usize * 3];
    let f1 = font_px(h);
    let f = f1 * SS as f64;
    let tick = tick_px(h) * SS as f64;
    let colors = series_colors(spec);
    let entries = legend_entries(spec, &colors);
    // At most 45% of the width, so that the legend fits beside the plot
    // when no spot inside is free.
    let lm = LegendMetrics::within(f1, &entries, 0.45 * w as f64);
    let legend_size = (!entries.is_empty()).then(|| lm.size(&entries));
    let gap = 0.4 * f1;
    let mut texts = Vec::new();
    let map;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (sw, sh)).into_drawing_area();
        let [r, g, b] = BACKGROUND;
        root.fill(&RGBColor(r, g, b)).map_err(plot_err)?;
        let head = (spec.caption.len() as f64 * 1.3 * f + 0.6 * f) as u32;
        let (_, body) = root.split_vertically(head);
        let mapping = |chart: &Chart<'_, '_>| {
            let px = |p: (f64, f64)| {
                let (x, y) = chart.backend_coord(&p);
                let k = SS as f64;
                ((x as f64 + 0.5) / k - 0.5, (y as f64 + 0.5) / k - 0.5)
            };
            PlotMap {
                data_lo: (xr.0, yr.0),
                data_hi: (xr.1, yr.1),
                px_lo: px((xr.0, yr.0)),
                px_hi: px((xr.1, yr.1)),
                legend: None,
                inset: None,
            }
        };
        let main;
        let mut chart = build_chart(&body, f, xr, yr)?;
        let mut m = mapping(&chart);
        let inset_size = |a: &PixelRect| (0.42 * a.width(), 0.46 * a.height());
        let area = m.area();
        let marks = data_marks(spec, xr, yr, &m, f1);
        let placed = place_inside(
            &area,
            legend_size,
            spec.inset.as_ref().map(|_| inset_size(&area)),
            &marks,
            gap,
        );
        let (legend, inset) = match placed {
            Some(p) => p,
            None => {
                // No free spot: a column right of the plot for both.
                let inset_w = spec.inset.as_ref().map_or(0.0, |_| 0.34 * w as f64);
                // The legend sits 0.8·f1 + gap right of the plot area
                // (below): the column holds that offset too, so the legend
                // ends inside the image however narrow it is.
                let col = legend_size.map_or(0.0, |s| s.0 + 0.8 * f1).max(inset_w) + 2.0 * gap;
                let (bw, _) = body.dim_in_pixel();
                main = body
                    .split_horizontally(bw.saturating_sub((col * SS as f64) as u32))
                    .0;
                chart = build_chart(&main, f, xr, yr)?;
                m = mapping(&chart);
                let a = m.area();
                let x = a.x1 + 0.8 * f1 + gap;
                let legend = legend_size.map(|s| PixelRect::at((x, a.y0), s));
                let top = legend.map_or(a.y0, |l| l.y1 + 2.0 * gap);
                let ih = (0.5 * a.height()).min(a.y1 - top);
                let inset = spec
                    .inset
                    .as_ref()
                    .map(|_| PixelRect::at((x, top), (w as f64 - x - gap, ih)));
                (legend, inset)
            }
        };
        m.legend = legend;
        m.inset = inset;
        map = m;
        draw_mesh(&mut chart, Some(spec), tick, 8)?;
        draw_data(
            &mut chart,
            spec,
            &colors,
            (xr, yr),
            (ring_radius(f1) * SS as f64) as u32,
        )?;
        if let Some(z) = &spec.inset {
            let (a, b) = (z.x_range, z.y_range);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(a.0, b.0), (a.1, b.1)],
                    RGBColor(90, 90, 90).stroke_width(SS),
                )))
                .map_err(plot_err)?;
        }
        if let Some(r) = &legend {
            draw_legend(&root, r, &entries, &lm, f1, &mut texts)?;
        }
        if let (Some(r), Some(z)) = (&inset, &spec.inset) {
            draw_inset(&root, r, spec, z, &colors, f1, &mut texts)?;
        }
        root.present().map_err(plot_err)?;
    }
    let big = image::RgbImage::from_raw(sw, sh, buf)
        .ok_or_else(|| Error::Plot("plot buffer has the wrong size".into()))?;
    let mut img = image::imageops::resize(&big, w, h, image::imageops::FilterType::Triangle);
    let fc = f1 as f32;
    for (i, line) in spec.caption.iter().enumerate() {
        let y = 0.4 * fc + i as f32 * 1.3 * fc;
        draw_text(
            &mut img,
            line,
            (0.6 * fc, y),
            fc,
            [0, 0, 0],
            (HAlign::Left, VAlign::Top),
        );
    }
    for t in &texts {
        draw_text(
            &mut img,
            &t.text,
            t.at,
            t.px,
            [0, 0, 0],
            (HAlign::Left, VAlign::Center),
        );
    }
    Ok((img, map))
}

/// Draws `spec` and saves it as PNG at `path` (checked for writability first,
/// written atomically).
pub fn plot_png(path: &Path, spec: &PlotSpec) -> Result<()> {
    plot_png_into(&mut super::output::Files::Now, path, spec)
}

/// [`plot_png`] into `files`.
pub fn plot_png_into(
    files: &mut super::output::Files<'_>,
    path: &Path,
    spec: &PlotSpec,
) -> Result<()> {
    check_writable(path)?;
    use super::limits::{check_picture, PictureKind, MAX_PICTURE_BYTES};
    check_picture(spec.size, PictureKind::Plot, MAX_PICTURE_BYTES)?;
    let img = plot_image(spec)?;
    super::output::save_png_rgb_into(files, path, &img)
}
