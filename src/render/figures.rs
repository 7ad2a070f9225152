//! The papers' figures, recomputed: paper 000 Fig. 1 (Table 3 curve by
//! P(1, n, μ)), Figs. 6–8 (Table 5 surface), and paper 002's positivity,
//! monotonicity and convexity examples. Every caption states scheme,
//! parameters, boundary and levels; the shape captions also state the
//! paper's bound, computed from β0, and what the refined data actually does.
//!
//! Refinement uses the f64 reference ([`crate::reference`]).

use super::annotate::{compose_panels, Decorations};
use super::camera::{Aspect, ViewAngles};
use super::colormap::Colormap;
use super::output::{check_writable, save_png};
use super::placement::{refined_curve_axis, Axis, Spacing};
use super::plot::{curve_xy, plot_image, PlotSpec, Series, Stroke};
use super::shape;
use super::surface::{SurfaceOptions, SurfaceRenderer, SurfaceSource};
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use crate::plan::plan_curve;
use crate::reference::{refine_curve, refine_grid_levels};
use crate::{Boundary, Scheme};
use std::path::{Path, PathBuf};

/// A written figure and its caption (for listings such as the README).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// The PNG file.
    pub path: PathBuf,
    /// The caption, one line.
    pub caption: String,
}

/// Paper 000, Table 3 (SPEC §5): the monotone curve data as (x, y) points.
pub fn table3() -> Curve {
    let x = [
        0.1, 4.0, 6.5, 10.0, 15.0, 25.0, 40.0, 50.0, 62.0, 65.0, 66.0,
    ];
    let y = [1.0, 1.0, 2.0, 3.5, 5.5, 5.5, 10.0, 10.0, 12.5, 18.0, 20.0];
    let data = x.iter().zip(&y).flat_map(|(a, b)| [*a, *b]).collect();
    Curve { dim: 2, data }
}

/// Paper 000, Table 5 (SPEC §5): f on x ∈ {1, 100, 200, 300} (rows) ×
/// y ∈ {1, 100, 200, 300} (columns), as a 4×4 grid of (x, y, f) points so the
/// uneven x/y spacing is kept and refined with the heights.
#[allow(clippy::approx_constant)] // 0.6931 is the paper's datum (ln 2 to 4 places), not a constant.
pub fn table5() -> Grid {
    let f = [
        [0.6931, 9.2104, 10.5967, 11.4076],
        [9.2104, 9.9035, 10.8198, 11.5129],
        [10.5967, 10.8198, 11.2898, 11.7753],
        [11.4076, 11.5129, 11.7753, 12.1007],
    ];
    let xy = [1.0, 100.0, 200.0, 300.0];
    let mut data = Vec::with_capacity(48);
    for r in 0..4 {
        for c in 0..4 {
            data.extend([xy[r], xy[c], f[r][c]]);
        }
    }
    Grid {
        rows: 4,
        cols: 4,
        dim: 3,
        data,
    }
}

fn write(out_dir: &Path, name: &str, img: &image::RgbaImage, caption: &[String]) -> Result<Figure> {
    let path = out_dir.join(name);
    save_png(&path, img)?;
    Ok(Figure {
        path,
        caption: caption.join(" "),
    })
}

fn rgba(img: image::RgbImage) -> image::RgbaImage {
    image::DynamicImage::ImageRgb8(img).to_rgba8()
}

/// Fails before any work unless files can be created in `out_dir`.
fn check_dir(out_dir: &Path) -> Result<()> {
    check_writable(&out_dir.join(".subdiv-figure-check.png"))
}

/// Paper 000 Fig. 1: Table 3 refined by P(1, n, μ), n = 0..3, overlaid.
pub fn fig1(out_dir: &Path, mu: f64, levels: usize) -> Result<Figure> {
    check_dir(out_dir)?;
    let data = table3();
    let b = Boundary::Extrapolate;
    let mut series = vec![Series::control_polygon(
        format!("Table 3 data ({} points)", data.len()),
        curve_xy(&data, Axis::INDEX)?,
    )];
    for n in 0..=3 {
        let s = Scheme::binary(1, n, mu)?;
        let fine = refine_curve(&data, &s, levels, b)?;
        series.push(Series::refined(
            format!("P(1,{n},{mu}): {} points", fine.len()),
            curve_xy(&fine, Axis::INDEX)?,
        ));
    }
    let caption = vec![
        format!("Paper 000, Fig. 1: monotone data of Table 3 refined by P(1,n,μ), n = 0..3, μ = {mu}"),
        format!("binary schemes, {levels} levels, boundary {b} (linear ghost points; extent kept up to half-integer centres)"),
    ];
    let spec = PlotSpec {
        caption: caption.clone(),
        x_label: "x".into(),
        y_label: "y".into(),
        series,
        ..Default::default()
    };
    // The schemes differ by little at full scale: the right panel zooms on
    // the steep end, where the polygon turns hardest.
    let zoom = PlotSpec {
        caption: vec![
            "zoom on the steep end, x ∈ [56, 67]".into(),
            "same curves".into(),
        ],
        x_range: Some((56.0, 67.0)),
        y_range: Some((10.5, 20.5)),
        ..spec.clone()
    };
    let img = compose_panels(
        &[rgba(plot_image(&spec)?), rgba(plot_image(&zoom)?)],
        2,
        &[],
    )?;
    write(out_dir, "fig1_table3_P1n.png", &img, &caption)
}

/// Panel size of the surface figures.
pub const PANEL: (u32, u32) = (640, 480);

fn surface_options(net: &Grid, label: String, z_range: (f32, f32)) -> SurfaceOptions {
    SurfaceOptions {
        size: PANEL,
        angles: ViewAngles::default(),
        aspect: Some(Aspect::Box([1.0, 1.0, 0.7])),
        colormap: Colormap::Viridis,
        z_range: Some(z_range),
        control_net: Some((net.clone(), Spacing::default())),
        frame_box: true,
        decorations: Decorations {
            caption: vec![label],
            axes: Some(["x".into(), "y".into(), "f(x, y)".into()]),
            colorbar: true,
        },
        ..Default::default()
    }
}

fn z_range(g: &Grid) -> (f32, f32) {
    let z = g.data.iter().skip(2).step_by(3);
    let (lo, hi) = z.fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    (lo as f32, hi as f32)
}

/// The Table 5 net and the surface after each of `levels` levels of
/// P(1, n, μ) with boundary `extrapolate`, as panels of one picture.
pub fn table5_figure(
    r: &SurfaceRenderer<'_>,
    out_dir: &Path,
    name: &str,
    title: &str,
    n: u32,
    mu: f64,
    levels: &[usize],
) -> Result<Figure> {
    check_dir(out_dir)?;
    r.check_size(PANEL)?;
    let net = table5();
    let s = Scheme::binary(1, n, mu)?;
    let b = Boundary::Extrapolate;
    let top = levels.iter().copied().max().unwrap_or(0);
    let fine = refine_grid_levels(&net, &s, top, b)?;
    let zr = z_range(&net);
    let letter = |k: usize| (b'a' + k as u8) as char;
    let mut panels = vec![
        r.render(
            SurfaceSource::Cpu(&net),
            &surface_options(&net, "(a) control net: Table 5, 4×4".into(), zr),
        )?
        .image,
    ];
    for (k, &l) in levels.iter().enumerate() {
        let g = match l {
            0 => &net,
            _ => &fine[l - 1],
        };
        let label = format!(
            "({}) level {l}: {}×{} points",
            letter(k + 1),
            g.rows,
            g.cols
        );
        panels.push(
            r.render(SurfaceSource::Cpu(g), &surface_options(&net, label, zr))?
                .image,
        );
    }
    let caption = vec![
        format!(
            "{title}: Table 5 monotone data, bivariate P(1,{n},μ) with μ = {mu}, boundary {b}, level{} {}",
            if levels.len() == 1 { "" } else { "s" },
            levels.iter().map(|l| l.to_string()).collect::<Vec<_>>().join(", ")
        ),
        "(x, y, f) points refined together; colour by f on the control net's range; red: control net".into(),
    ];
    let cols = if panels.len() == 2 {
        2
    } else {
        2.min(panels.len())
    };
    let img = compose_panels(&panels, cols, &caption)?;
    write(out_dir, name, &img, &caption)
}

/// Paper 000 Fig. 6: the net and the surface of P(1,0,0.5) after 3 levels.
pub fn fig6(r: &SurfaceRenderer<'_>, out_dir: &Path) -> Result<Figure> {
    table5_figure(
        r,
        out_dir,
        "fig6_table5_P10_mu0.5.png",
        "Paper 000, Fig. 6",
        0,
        0.5,
        &[3],
    )
}

/// Paper 000 Fig. 7: the net and P(1,0,0.1) after levels 1, 2, 3.
pub fn fig7(r: &SurfaceRenderer<'_>, out_dir: &Path) -> Result<Figure> {
    table5_figure(
        r,
        out_dir,
        "fig7_table5_P10_mu0.1.png",
        "Paper 000, Fig. 7",
        0,
        0.1,
        &[1, 2, 3],
    )
}

/// Paper 000 Fig. 8: the net and P(1,1,0.15) after levels 1, 2, 3.
pub fn fig8(r: &SurfaceRenderer<'_>, out_dir: &Path) -> Result<Figure> {
    table5_figure(
        r,
        out_dir,
        "fig8_table5_P11_mu0.15.png",
        "Paper 000, Fig. 8",
        1,
        0.15,
        &[1, 2, 3],
    )
}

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
    let fine = refine_curve(&Curve::scalar(data.to_vec())?, &s, 1, SHAPE_BOUNDARY)?.data;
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

fn shape_panel(
    prop: Property,
    beta0: f64,
    data: &[f64],
    tag: &str,
) -> Result<(image::RgbaImage, String)> {
    let c = shape_check(prop, beta0, data)?;
    let s = Scheme::ternary(beta0)?;
    let input = Curve::scalar(data.to_vec())?;
    let plan1 = plan_curve(data.len(), 1, &s, 1, SHAPE_BOUNDARY)?;
    let ax1 = refined_curve_axis(Axis::INDEX, &plan1);
    let limit_levels = 4;
    let planl = plan_curve(data.len(), 1, &s, limit_levels, SHAPE_BOUNDARY)?;
    let limit = refine_curve(&input, &s, limit_levels, SHAPE_BOUNDARY)?;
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
    let pts1 = curve_xy(&Curve::scalar(c.refined.clone())?, ax1)?;
    let spec = PlotSpec {
        caption: caption.clone(),
        x_label: "parameter (data index)".into(),
        y_label: "f".into(),
        size: (760, 560),
        series: vec![
            Series {
                label: format!("{limit_levels} levels (≈ limit)"),
                points: curve_xy(&limit, refined_curve_axis(Axis::INDEX, &planl))?,
                stroke: Stroke::Solid(1),
                marker: 0,
                color: Some([150, 150, 150]),
            },
            Series::control_polygon(
                format!("initial data ({} points)", data.len()),
                curve_xy(&input, Axis::INDEX)?,
            ),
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
        ..Default::default()
    };
    Ok((rgba(plot_image(&spec)?), caption.join("; ")))
}

/// Paper 002's example for `prop` at β0: data that meets the condition and
/// data that breaks it, side by side.
pub fn shape_figure(out_dir: &Path, prop: Property, beta0: f64) -> Result<Figure> {
    check_dir(out_dir)?;
    let (good, bad) = shape_data(prop);
    let (a, ca) = shape_panel(prop, beta0, &good, "(a)")?;
    let (b, cb) = shape_panel(prop, beta0, &bad, "(b)")?;
    let name = match prop {
        Property::Positivity => "positivity",
        Property::Monotonicity => "monotonicity",
        Property::Convexity => "convexity",
    };
    let img = compose_panels(&[a, b], 2, &[])?;
    let path = out_dir.join(format!("paper002_{name}_beta0_{beta0}.png"));
    save_png(&path, &img)?;
    Ok(Figure {
        path,
        caption: format!("Paper 002, {name}: {ca} | {cb}"),
    })
}

/// Every figure: the curve figures always, the surface figures when a
/// renderer is given (they need a GPU adapter). Fails before any work unless
/// `out_dir` is a writable directory.
pub fn render_figures(
    out_dir: &Path,
    renderer: Option<&SurfaceRenderer<'_>>,
) -> Result<Vec<Figure>> {
    if !out_dir.is_dir() {
        return Err(Error::io(
            "write to",
            out_dir,
            std::io::Error::new(std::io::ErrorKind::NotFound, "not a directory"),
        ));
    }
    check_dir(out_dir)?;
    let mut out = vec![fig1(out_dir, 0.1, 5)?];
    // Convexity only at 2.26: the paper's convexity range is β0 ∈ [2, 2.26297].
    for (prop, beta0) in [
        (Property::Positivity, 6.0),
        (Property::Positivity, 2.26),
        (Property::Monotonicity, 6.0),
        (Property::Monotonicity, 2.26),
        (Property::Convexity, 2.26),
    ] {
        out.push(shape_figure(out_dir, prop, beta0)?);
    }
    if let Some(r) = renderer {
        out.push(fig6(r, out_dir)?);
        out.push(fig7(r, out_dir)?);
        out.push(fig8(r, out_dir)?);
    }
    Ok(out)
}
