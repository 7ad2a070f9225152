//! What a plot shows, as data: its series ([`Series`], [`Stroke`]), the
//! whole picture ([`PlotSpec`], [`Inset`]), and the drawing constants that
//! the plot and its legend share. Drawn by [`super::plot`].

use super::placement::Axis;
use crate::data::Curve;
use crate::error::{Error, Result};
use plotters::coord::Shift;
use plotters::prelude::*;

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
    /// A zoom on part of the data, drawn in a box of its own (its range is
    /// outlined in the plot).
    pub inset: Option<Inset>,
}

/// A zoomed view of part of a plot: the same series and rings, drawn in
/// a box placed where it covers no data.
#[derive(Debug, Clone, PartialEq)]
pub struct Inset {
    /// The x range shown.
    pub x_range: (f64, f64),
    /// The y range shown.
    pub y_range: (f64, f64),
    /// A line of text at the box's top (what is zoomed, by how much).
    pub label: String,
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
            inset: None,
        }
    }
}

/// Supersampling factor of plots.
pub(crate) const SS: u32 = 2;

pub(crate) type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;

pub(crate) const RED: RGBColor = RGBColor(214, 39, 40);

/// Radius in pixels (1×) of the rings around highlighted points.
pub(crate) fn ring_radius(f1: f64) -> f64 {
    0.55 * f1
}
