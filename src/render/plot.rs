//! 2D plots of curves: control polygons and refined curves with axes, ticks
//! and a legend, drawn with plotters' bitmap backend and the bundled font.
//!
//! A 2D curve (`dim` 2) is drawn as (x, y); a scalar sequence (`dim` 1) as y
//! over a uniform parameter [`Axis`] — the index by default, or a given x
//! origin and spacing — with refined values placed by
//! [`super::placement::refined_curve_axis`] so that they line up with the
//! control values they came from. Curves with other x positions per point are
//! refined as 2D curves (x, y), which is what the papers do.

use super::annotate::{font_px, plot_err, register_font};
use super::colormap::{BACKGROUND, SERIES};
use super::output::{check_writable, save_png_rgb};
use super::placement::Axis;
use super::text::{draw_text, HAlign, VAlign};
use crate::data::Curve;
use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::Path;

/// How a series is stroked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stroke {
    /// A solid line of the given width in pixels.
    Solid(u32),
    /// A thin dashed line (control polygons).
    Dashed,
    /// No line (markers only).
    None,
}

/// One curve in a plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (empty: not in the legend).
    pub label: String,
    /// The points, in order.
    pub points: Vec<(f64, f64)>,
    /// Line style.
    pub stroke: Stroke,
    /// Radius in pixels of a filled circle at each point (0: none).
    pub marker: u32,
    /// Colour; `None` takes the next from the palette.
    pub color: Option<[u8; 3]>,
}

/// (x, y) of each point: a 2D curve as it is, a scalar sequence over `x`.
pub fn curve_xy(curve: &Curve, x: Axis) -> Result<Vec<(f64, f64)>> {
    match curve.dim {
        1 => Ok(curve
            .data
            .iter()
            .enumerate()
            .map(|(i, &y)| (x.at(i), y))
            .collect()),
        2 => Ok(curve.data.chunks(2).map(|p| (p[0], p[1])).collect()),
        d => Err(Error::Shape(format!(
            "plots draw scalar sequences (1 component) or 2D curves (2 components), got {d}; export 3D curves with --mesh FILE.obj"
        ))),
    }
}

impl Series {
    /// A control polygon: thin dashed grey-black line with markers.
    pub fn control_polygon(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            stroke: Stroke::Dashed,
            marker: 3,
            color: Some([60, 60, 60]),
        }
    }

    /// A refined curve: a solid line, colour from the palette.
    pub fn refined(label: impl Into<String>, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            stroke: Stroke::Solid(2),
            marker: 0,
            color: None,
        }
    }
}

/// A whole picture of one or more curves.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Caption lines above the plot (scheme, parameters, boundary, levels).
    pub caption: Vec<String>,
    /// x axis name.
    pub x_label: String,
    /// y axis name.
    pub y_label: String,
    /// Image size in pixels.
    pub size: (u32, u32),
    /// The curves, drawn in order (later on top).
    pub series: Vec<Series>,
    /// Points ringed in red (e.g. where a shape property fails).
    pub highlight: Vec<(f64, f64)>,
    /// Legend entry for the ringed points.
    pub highlight_label: String,
    /// Shown x range (a zoom); `None`: all points with a margin.
    pub x_range: Option<(f64, f64)>,
    /// Shown y range; `None`: all points with a margin.
    pub y_range: Option<(f64, f64)>,
}

impl Default for PlotSpec {
    fn default() -> Self {
        PlotSpec {
            caption: Vec::new(),
            x_label: "x".into(),
            y_label: "y".into(),
            size: (900, 600),
            series: Vec::new(),
            highlight: Vec::new(),
            highlight_label: String::new(),
            x_range: None,
            y_range: None,
        }
    }
}

/// Supersampling factor of plots.
const SS: u32 = 2;
/// Length of a legend's line sample at SS×.
const LEGEND: i32 = 20 * SS as i32;

/// The largest plot side accepted, in pixels.
pub const MAX_PLOT_SIDE: u32 = 16384;

fn range(pts: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = pts.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        (hi - lo) * 0.05
    } else {
        lo.abs().max(1.0) * 0.05
    };
    (lo - pad, hi + pad)
}

fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
    (xr.0..=xr.1).contains(&p.0) && (yr.0..=yr.1).contains(&p.1)
}

/// The parts of a polyline inside the rectangle `xr × yr`, each segment cut
/// at the border (Liang–Barsky), so zoomed plots show no clamped lines.
pub fn clip_polyline(pts: &[(f64, f64)], xr: (f64, f64), yr: (f64, f64)) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (p, q) in [
            (-dx, a.0 - xr.0),
            (dx, xr.1 - a.0),
            (-dy, a.1 - yr.0),
            (dy, yr.1 - a.1),
        ] {
            if p == 0.0 {
                if q < 0.0 {
                    visible = false;
                }
            } else {
                let t = q / p;
                if p < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !visible || t0 > t1 {
            if !cur.is_empty() {
                runs.push(std::mem::take(&mut cur));
            }
            continue;
        }
        let at = |t: f64| (a.0 + t * dx, a.1 + t * dy);
        if cur.is_empty() || t0 > 0.0 {
            if !cur.is_empty() {
                runs.push(std::mem::take(&mut cur));
            }
            cur.push(at(t0));
        }
        cur.push(at(t1));
        if t1 < 1.0 {
            runs.push(std::mem::take(&mut cur));
        }
    }
    if pts.len() == 1 && inside(pts[0], xr, yr) {
        cur.push(pts[0]);
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// The corner of the plot with the fewest points under where a legend
/// would go (a third of the width, a quarter of the height).
fn legend_corner(spec: &PlotSpec, xr: (f64, f64), yr: (f64, f64)) -> SeriesLabelPosition {
    let (w, h) = (xr.1 - xr.0, yr.1 - yr.0);
    let count = |left: bool, upper: bool| {
        spec.series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|p| {
                let fx = (p.0 - xr.0) / w;
                let fy = (p.1 - yr.0) / h;
                (if left { fx < 0.36 } else { fx > 0.64 })
                    && (if upper { fy > 0.72 } else { fy < 0.28 })
            })
            .count()
    };
    [
        (SeriesLabelPosition::UpperLeft, true, true),
        (SeriesLabelPosition::UpperRight, false, true),
        (SeriesLabelPosition::LowerRight, false, false),
        (SeriesLabelPosition::LowerLeft, true, false),
    ]
    .into_iter()
    .min_by_key(|(_, l, u)| count(*l, *u))
    .map_or(SeriesLabelPosition::UpperLeft, |c| c.0)
}

/// Where data coordinates land in a plot image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotMap {
    /// Data (x, y) of the plot area's lower-left corner.
    pub data_lo: (f64, f64),
    /// Data (x, y) of its upper-right corner.
    pub data_hi: (f64, f64),
    /// Pixel (x, y) of the lower-left corner (y down).
    pub px_lo: (f64, f64),
    /// Pixel (x, y) of the upper-right corner.
    pub px_hi: (f64, f64),
}

impl PlotMap {
    /// The pixel (x right, y down) of data point `p`.
    pub fn to_pixel(&self, p: (f64, f64)) -> (f64, f64) {
        let f = |v: f64, lo: f64, hi: f64, a: f64, b: f64| a + (v - lo) / (hi - lo) * (b - a);
        (
            f(
                p.0,
                self.data_lo.0,
                self.data_hi.0,
                self.px_lo.0,
                self.px_hi.0,
            ),
            f(
                p.1,
                self.data_lo.1,
                self.data_hi.1,
                self.px_lo.1,
                self.px_hi.1,
            ),
        )
    }
}

/// Draws `spec` into an RGB image.
pub fn plot_image(spec: &PlotSpec) -> Result<image::RgbImage> {
    plot_image_mapped(spec).map(|(img, _)| img)
}

/// Draws `spec` into an RGB image and says where data points landed.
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
    register_font();
    // plotters draws aliased lines: draw at SS× and filter down.
    let (sw, sh) = (w * SS, h * SS);
    let mut buf = vec![255u8; sw as usize * sh as usize * 3];
    let map;
    {
        let root = BitMapBackend::with_buffer(&mut buf, (sw, sh)).into_drawing_area();
        let [r, g, b] = BACKGROUND;
        root.fill(&RGBColor(r, g, b)).map_err(plot_err)?;
        let f = font_px(h) * SS as f64;
        let head = (spec.caption.len() as f64 * 1.3 * f + 0.6 * f) as u32;
        let (_, body) = root.split_vertically(head);
        let xr = spec.x_range.unwrap_or_else(|| range(all().map(|p| p.0)));
        let yr = spec.y_range.unwrap_or_else(|| range(all().map(|p| p.1)));
        if !(xr.0 < xr.1
            && yr.0 < yr.1
            && xr.0.is_finite()
            && xr.1.is_finite()
            && yr.0.is_finite()
            && yr.1.is_finite())
        {
            return Err(Error::param(
                "range",
                format!("{xr:?} × {yr:?}"),
                "plot ranges must be finite with lo < hi",
            ));
        }
        let mut chart = ChartBuilder::on(&body)
            .margin((0.8 * f) as u32)
            .x_label_area_size((2.6 * f) as u32)
            .y_label_area_size((4.2 * f) as u32)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(plot_err)?;
        let px = |p: (f64, f64)| {
            let (x, y) = chart.backend_coord(&p);
            let k = SS as f64;
            ((x as f64 + 0.5) / k - 0.5, (y as f64 + 0.5) / k - 0.5)
        };
        map = PlotMap {
            data_lo: (xr.0, yr.0),
            data_hi: (xr.1, yr.1),
            px_lo: px((xr.0, yr.0)),
            px_hi: px((xr.1, yr.1)),
        };
        let label_font = ("sans-serif", f * 0.85).into_font();
        chart
            .configure_mesh()
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215).stroke_width(SS))
            .axis_style(BLACK.stroke_width(SS))
            .set_all_tick_mark_size(4 * SS)
            .x_desc(spec.x_label.as_str())
            .y_desc(spec.y_label.as_str())
            .label_style(label_font.clone())
            .axis_desc_style(("sans-serif", f).into_font())
            .x_labels(8)
            .y_labels(8)
            .draw()
            .map_err(plot_err)?;
        let mut palette = SERIES.iter().cycle();
        let mut any_label = false;
        for s in &spec.series {
            let [r, g, b] = s.color.unwrap_or_else(|| *palette.next().expect("cycle"));
            let c = RGBColor(r, g, b);
            let mut runs = clip_polyline(&s.points, xr, yr);
            if runs.is_empty() {
                runs.push(Vec::new()); // keeps the legend entry of a series outside a zoom
            }
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|p| inside(*p, xr, yr))
                .collect();
            let lw = match s.stroke {
                Stroke::Solid(w) => w.max(1) * SS,
                _ => SS,
            };
            let labelled = !s.label.is_empty();
            any_label |= labelled;
            match s.stroke {
                Stroke::Solid(_) => {
                    for (k, run) in runs.into_iter().enumerate() {
                        let a = chart
                            .draw_series(LineSeries::new(run, c.stroke_width(lw)))
                            .map_err(plot_err)?;
                        if labelled && k == 0 {
                            a.label(s.label.as_str()).legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + LEGEND, y)], c.stroke_width(lw))
                            });
                        }
                    }
                }
                Stroke::Dashed => {
                    for (k, run) in runs.into_iter().enumerate() {
                        let a = chart
                            .draw_series(DashedLineSeries::new(
                                run,
                                6 * SS,
                                4 * SS,
                                c.stroke_width(lw),
                            ))
                            .map_err(plot_err)?;
                        if labelled && k == 0 {
                            a.label(s.label.as_str()).legend(move |(x, y)| {
                                plotters::element::DashedPathElement::new(
                                    vec![(x, y), (x + LEGEND, y)],
                                    5 * SS,
                                    3 * SS,
                                    c.stroke_width(lw),
                                )
                            });
                        }
                    }
                }
                Stroke::None => {}
            }
            let m = s.marker * SS;
            if m > 0 {
                let a = chart
                    .draw_series(pts.iter().map(|&p| Circle::new(p, m, c.filled())))
                    .map_err(plot_err)?;
                if labelled && s.stroke == Stroke::None {
                    a.label(s.label.as_str())
                        .legend(move |(x, y)| Circle::new((x + LEGEND / 2, y), m, c.filled()));
                }
            }
        }
        if !spec.highlight.is_empty() {
            let red = RGBColor(214, 39, 40);
            let rad = (0.55 * f) as u32;
            let a = chart
                .draw_series(
                    spec.highlight
                        .iter()
                        .map(|&p| Circle::new(p, rad, red.stroke_width(2 * SS))),
                )
                .map_err(plot_err)?;
            if !spec.highlight_label.is_empty() {
                any_label = true;
                a.label(spec.highlight_label.as_str())
                    .legend(move |(x, y)| {
                        Circle::new((x + LEGEND / 2, y), rad, red.stroke_width(2 * SS))
                    });
            }
        }
        if any_label {
            chart
                .configure_series_labels()
                .position(legend_corner(spec, xr, yr))
                .legend_area_size(LEGEND + 8 * SS as i32)
                .margin(8 * SS)
                .background_style(WHITE.mix(0.85))
                .border_style(RGBColor(180, 180, 180))
                .label_font(label_font)
                .draw()
                .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    let big = image::RgbImage::from_raw(sw, sh, buf)
        .ok_or_else(|| Error::Plot("plot buffer has the wrong size".into()))?;
    let mut img = image::imageops::resize(&big, w, h, image::imageops::FilterType::Triangle);
    let f = font_px(h) as f32;
    for (i, line) in spec.caption.iter().enumerate() {
        let y = 0.4 * f + i as f32 * 1.3 * f;
        draw_text(
            &mut img,
            line,
            (0.6 * f, y),
            f,
            [0, 0, 0],
            (HAlign::Left, VAlign::Top),
        );
    }
    Ok((img, map))
}

/// Draws `spec` and saves it as PNG at `path` (checked for writability first,
/// written atomically).
pub fn plot_png(path: &Path, spec: &PlotSpec) -> Result<()> {
    check_writable(path)?;
    use super::limits::{check_picture, PictureKind, MAX_PICTURE_BYTES};
    check_picture(spec.size, PictureKind::Plot, MAX_PICTURE_BYTES)?;
    let img = plot_image(spec)?;
    save_png_rgb(path, &img)
}
