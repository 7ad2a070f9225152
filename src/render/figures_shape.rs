//! Paper 002's shape examples (positivity, monotonicity, convexity of the
//! ternary 4-point scheme): data that meets the paper's sufficient condition
//! and data that breaks it, refined one level, with the points where the
//! property fails ringed and zoomed on. Re-exported by [`super::figures`].

use super::annotate::{compose_panels, tick_label};
use super::door::reference_curve;
use super::output::{check_dir, rgba, save_png, Figure};
use super::placement::Axis;
use super::plot::{curve_xy, plot_image, Inset, PlotSpec, Series, Stroke};
use super::shape;
use crate::boundary::Boundary;
use crate::data::Curve;
use crate::error::Result;
use crate::scheme::Scheme;
use std::path::Path;

/// Which shape property of paper 002 an example is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Property {
    /// `f_i > 0`, condition `P < λ_n`.
    Positivity,
    /// `f_{i+1} > f_i`, condition `Q < 9/2`.
    Monotonicity,
    /// `d_i > 0`, condition `R < ν_n`.
    Convexity,
}

/// The outcome of one shape example.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeCheck {
    /// The paper's ratio of the data (`P`, `Q` or `R`), `None` if the data
    /// lacks the property altogether.
    pub ratio: Option<f64>,
    /// The bound it is compared with (`λ_0`, `9/2` or `ν_0`).
    pub bound: f64,
    /// Indices of the one-level refined polygon where the property fails.
    pub failures: Vec<usize>,
    /// The one-level refined polygon.
    pub refined: Vec<f64>,
    /// Where its points sit, in input indices.
    pub axis: Axis,
}

impl ShapeCheck {
    /// Whether the paper's sufficient condition holds.
    pub fn condition_met(&self) -> bool {
        self.ratio.is_some_and(|r| r < self.bound)
    }
}

/// The ternary scheme's boundary in the shape examples: `trim`, so that every
/// refined value depends on the data alone (linear ghost points would bend
/// convex data at the ends and say nothing about the paper's conditions).
pub const SHAPE_BOUNDARY: Boundary = Boundary::Trim;

/// One ternary level from β0 on `data`, checked for `prop`.
pub fn shape_check(prop: Property, beta0: f64, data: &[f64]) -> Result<ShapeCheck> {
    let s = Scheme::ternary(beta0)?;
    let (fine, axis) = reference_curve(&Curve::scalar(data.to_vec())?, &s, 1, SHAPE_BOUNDARY)?;
    let fine = fine.data;
    let (ratio, bound, failures) = match prop {
        Property::Positivity => (
            shape::positivity_ratio(data),
            shape::lambda(beta0, 0),
            shape::nonpositive(&fine),
        ),
        Property::Monotonicity => (
            shape::monotonicity_ratio(data),
            shape::MONOTONE_BOUND,
            shape::nonincreasing(&fine),
        ),
        Property::Convexity => (
            shape::convexity_ratio(data),
            shape::nu(beta0, 0),
            shape::nonconvex(&fine),
        ),
    };
    Ok(ShapeCheck {
        ratio,
        bound,
        failures,
        refined: fine,
        axis,
    })
}

/// The example data: (meets the condition, breaks it) for each property.
pub fn shape_data(prop: Property) -> (Vec<f64>, Vec<f64>) {
    match prop {
        Property::Positivity => (
            vec![2.0, 1.0, 0.5, 0.3, 1.5, 4.0, 3.0, 1.0, 2.0],
            vec![1.0, 1.2, 0.9, 0.02, 0.02, 0.8, 1.1, 1.0],
        ),
        Property::Monotonicity => (
            vec![0.0, 0.5, 1.2, 2.0, 3.5, 5.0, 7.5, 9.0, 10.0],
            vec![0.0, 1.0, 1.02, 1.04, 5.0, 9.0, 9.02, 9.04, 10.0],
        ),
        Property::Convexity => (
            vec![4.0, 2.2, 1.0, 0.3, 0.0, 0.2, 0.9, 2.1, 4.0],
            vec![4.0, 2.0, 0.01, 0.0, 0.01, 2.0, 4.0],
        ),
    }
}

/// A zoom on the largest run of ringed points: `failures` index `pts` (a
/// run allows gaps of one point); the x range reaches one point past each
/// end, the y range covers every point of `pts` and `others` in it, with a
/// fifth of its span to spare. `None` when nothing is ringed.
pub fn violation_inset(
    pts: &[(f64, f64)],
    failures: &[usize],
    others: &[&[(f64, f64)]],
) -> Option<Inset> {
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &i in failures.iter().filter(|&&i| i < pts.len()) {
        match runs.last_mut() {
            Some(r) if i <= r.1 + 2 => r.1 = i,
            _ => runs.push((i, i)),
        }
    }
    let &(lo, hi) = runs.iter().rev().max_by_key(|r| r.1 - r.0)?;
    let x0 = pts[lo.saturating_sub(1)].0;
    let x1 = pts[(hi + 1).min(pts.len() - 1)].0;
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 0.5, x0 + 0.5)
    };
    let ys = std::iter::once(pts)
        .chain(others.iter().copied())
        .flat_map(|s| s.iter())
        .filter(|p| (x0..=x1).contains(&p.0))
        .map(|p| p.1);
    let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    let span = (y1 - y0).max(1e-9 * y0.abs().max(y1.abs()).max(1.0));
    let pad = 0.2 * span;
    let (y0, y1) = (y0 - pad, y1 + pad);
    Some(Inset {
        x_range: (x0, x1),
        y_range: (y0, y1),
        label: format!(
            "zoom on the ringed points, x ∈ [{}, {}]",
            tick_label(x0),
            tick_label(x1)
        ),
    })
}

/// The plot of one shape example (panel `tag` of [`shape_figure`]): the
/// data, one refined level with the points where the property fails
/// ringed and zoomed on in an inset, and 4 levels as an approximate limit
/// (a wide light band under the others, so that both stay visible where
/// they coincide). Returns the spec and its caption in one line.
pub fn shape_panel_spec(
    prop: Property,
    beta0: f64,
    data: &[f64],
    tag: &str,
) -> Result<(PlotSpec, String)> {
    let c = shape_check(prop, beta0, data)?;
    let s = Scheme::ternary(beta0)?;
    let input = Curve::scalar(data.to_vec())?;
    let limit_levels = 4;
    let (limit, limit_axis) = reference_curve(&input, &s, limit_levels, SHAPE_BOUNDARY)?;
    let (name, sym, bname, holds) = match prop {
        Property::Positivity => ("positivity", "P", "λ₀", "positive"),
        Property::Monotonicity => ("monotonicity", "Q", "9/2", "increasing"),
        Property::Convexity => ("convexity", "R", "ν₀", "strictly convex"),
    };
    let g1 = shape::gamma_for_level(beta0, 0);
    let cond = match c.ratio {
        Some(r) => format!(
            "{sym}⁰ = {r:.4} {} {bname} = {:.4} (γ₁ = {g1:.6}): condition {}",
            if r < c.bound { "<" } else { "≥" },
            c.bound,
            if r < c.bound { "met" } else { "not met" }
        ),
        None => format!("the data is not {holds}: {sym}⁰ undefined"),
    };
    let found = if c.failures.is_empty() {
        format!("after 1 level: all {} points {holds}", c.refined.len())
    } else {
        format!(
            "after 1 level: not {holds} at the {} ringed point(s)",
            c.failures.len()
        )
    };
    let caption = vec![
        format!("{tag}: {name}, ternary 4-point, β0 = {beta0}, boundary {SHAPE_BOUNDARY}"),
        cond,
        found,
    ];
    let pts1 = curve_xy(&Curve::scalar(c.refined.clone())?, c.axis)?;
    let limit_pts = curve_xy(&limit, limit_axis)?;
    let data_pts = curve_xy(&input, Axis::INDEX)?;
    let inset = violation_inset(&pts1, &c.failures, &[&limit_pts, &data_pts]);
    let spec = PlotSpec {
        caption: caption.clone(),
        x_label: "parameter (data index)".into(),
        y_label: "f".into(),
        size: (760, 560),
        series: vec![
            Series {
                label: format!("{limit_levels} levels (≈ limit)"),
                points: limit_pts,
                stroke: Stroke::Solid(7),
                marker: 0,
                color: Some([200, 200, 200]),
            },
            Series::control_polygon(format!("initial data ({} points)", data.len()), data_pts),
            Series {
                label: format!("1 level ({} points)", c.refined.len()),
                points: pts1.clone(),
                stroke: Stroke::Solid(2),
                marker: 3,
                color: Some([31, 119, 180]),
            },
        ],
        highlight: c.failures.iter().map(|&i| pts1[i]).collect(),
        highlight_label: if c.failures.is_empty() {
            String::new()
        } else {
            format!("not {holds}")
        },
        inset,
        ..Default::default()
    };
    Ok((spec, caption.join("; ")))
}

/// The name of `prop` in file names and titles.
fn prop_name(prop: Property) -> &'static str {
    match prop {
        Property::Positivity => "positivity",
        Property::Monotonicity => "monotonicity",
        Property::Convexity => "convexity",
    }
}

/// Paper 002's example for `prop` at β0: data that meets the condition and
/// data that breaks it, side by side under a title.
pub fn shape_figure(out_dir: &Path, prop: Property, beta0: f64) -> Result<Figure> {
    check_dir(out_dir)?;
    let (good, bad) = shape_data(prop);
    let (sa, ca) = shape_panel_spec(prop, beta0, &good, "(a)")?;
    let (sb, cb) = shape_panel_spec(prop, beta0, &bad, "(b)")?;
    let name = prop_name(prop);
    let title = vec![format!(
        "Paper 002, {name}: the ternary 4-point scheme with β0 = {beta0}, 1 level, boundary {SHAPE_BOUNDARY}: (a) data meeting the paper's sufficient condition, (b) data breaking it"
    )];
    let img = compose_panels(&[rgba(plot_image(&sa)?), rgba(plot_image(&sb)?)], 2, &title)?;
    let path = out_dir.join(format!("paper002_{name}_beta0_{beta0}.png"));
    save_png(&path, &img)?;
    Ok(Figure {
        path,
        caption: format!("{}: {ca} | {cb}", title[0]),
    })
}
