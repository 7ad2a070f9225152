//! The papers' figures, recomputed: paper 000 Fig. 1 (Table 3 curve by
//! P(1, n, μ)), Figs. 6–8 (Table 5 surface), and paper 002's positivity,
//! monotonicity and convexity examples. Every caption states scheme,
//! parameters, boundary and levels; the shape captions also state the
//! paper's bound, computed from β0, and what the refined data actually does.
//!
//! Refinement uses the f64 reference ([`crate::reference`]).

use super::annotate::{compose_panels, Decorations};
use super::camera::{Aspect, ViewAngles};
use super::colormap::{Colormap, SERIES};
use super::door::{reference_curve, reference_grid_levels};
pub use super::output::Figure;
use super::output::{check_dir, rgba, save_png};
use super::placement::{Axis, Spacing};
use super::plot::{curve_xy, plot_image, PlotSpec, Series, Stroke};
use super::surface::{SurfaceOptions, SurfaceRenderer, SurfaceSource};
use crate::boundary::Boundary;
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};
use crate::scheme::Scheme;
use std::path::Path;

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

/// `y` of the polyline `pts` (sorted by x) at `x`, linear between its
/// points; `None` outside its x range.
pub fn y_at(pts: &[(f64, f64)], x: f64) -> Option<f64> {
    let i = pts.partition_point(|p| p.0 < x);
    let b = *pts.get(i)?;
    if b.0 == x {
        return Some(b.1);
    }
    let a = *pts.get(i.checked_sub(1)?)?;
    Some(a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1))
}

/// The vertical gap of `curve` to `reference` at each of `curve`'s x:
/// `(x, y − y_ref(x))`, with `reference` sorted by x and interpolated
/// linearly; points outside its x range are left out.
pub fn vertical_gap(curve: &[(f64, f64)], reference: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut r = reference.to_vec();
    r.sort_by(|a, b| a.0.total_cmp(&b.0));
    curve
        .iter()
        .filter_map(|&(x, y)| y_at(&r, x).map(|y0| (x, y - y0)))
        .collect()
}

/// The largest |gap| of [`vertical_gap`] (0 when there is none).
pub fn max_gap(gap: &[(f64, f64)]) -> f64 {
    gap.iter().map(|p| p.1.abs()).fold(0.0, f64::max)
}

/// Paper 000 Fig. 1: Table 3 refined by P(1, n, μ), n = 0..3. At full scale
/// the four curves lie within a line width of each other, so panel (a)
/// draws them as nested bands (n = 0 widest, n = 3 on top) and panel (b)
/// plots what the figure exists for: each curve's vertical gap to P(1,0,μ).
pub fn fig1(out_dir: &Path, mu: f64, levels: usize) -> Result<Figure> {
    check_dir(out_dir)?;
    let data = table3();
    let b = Boundary::Extrapolate;
    // The gaps are measured against P(1,0,μ) refined two levels further, so
    // that interpolating it linearly adds 1/16 of the error it would at `levels`.
    let reference = curve_xy(
        &reference_curve(&data, &Scheme::binary(1, 0, mu)?, levels + 2, b)?.0,
        Axis::INDEX,
    )?;
    let mut series = vec![Series::control_polygon(
        format!("Table 3 data ({} points)", data.len()),
        curve_xy(&data, Axis::INDEX)?,
    )];
    let mut gaps = vec![Series {
        label: format!("P(1,0,{mu}) (reference, 0)"),
        points: vec![(0.0, 0.0), (70.0, 0.0)],
        stroke: Stroke::Solid(1),
        marker: 0,
        color: Some(SERIES[0]),
    }];
    let mut widest = 0.0f64;
    for n in 0..=3u32 {
        let s = Scheme::binary(1, n, mu)?;
        let fine = curve_xy(&reference_curve(&data, &s, levels, b)?.0, Axis::INDEX)?;
        let gap = vertical_gap(&fine, &reference);
        let g = max_gap(&gap);
        widest = widest.max(g);
        series.push(Series {
            label: format!("P(1,{n},{mu}): {} points", fine.len()),
            points: fine,
            stroke: Stroke::Solid(8 - 2 * n),
            marker: 0,
            color: Some(SERIES[n as usize]),
        });
        if n > 0 {
            gaps.push(Series {
                label: format!("P(1,{n},{mu}) − P(1,0,{mu}): max |Δy| = {g:.3}"),
                points: gap,
                stroke: Stroke::Solid(2),
                marker: 0,
                color: Some(SERIES[n as usize]),
            });
        }
    }
    let caption = vec![
        format!("Paper 000, Fig. 1: monotone data of Table 3 refined by P(1,n,μ), n = 0..3, μ = {mu}"),
        format!("binary schemes, {levels} levels, boundary {b} (linear ghost points; extent kept up to half-integer centres)"),
    ];
    let mut head = caption.clone();
    head.push(format!(
        "(a) the curves differ by at most {widest:.3} in y and coincide at this scale (nested bands); (b) shows the differences"
    ));
    let spec = PlotSpec {
        caption: head,
        x_label: "x".into(),
        y_label: "y".into(),
        series,
        ..Default::default()
    };
    let diff = PlotSpec {
        caption: vec![
            format!("(b) vertical gap of each curve to P(1,0,{mu}) at the same x"),
            format!(
                "P(1,0,{mu}) refined {} levels, interpolated linearly in x",
                levels + 2
            ),
            String::new(),
        ],
        x_label: "x".into(),
        y_label: format!("y − y of P(1,0,{mu})"),
        series: gaps,
        x_range: Some((
            reference.first().map_or(0.0, |p| p.0) - 2.0,
            reference.last().map_or(70.0, |p| p.0) + 2.0,
        )),
        ..Default::default()
    };
    let img = compose_panels(
        &[rgba(plot_image(&spec)?), rgba(plot_image(&diff)?)],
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

/// How far a grid of (x, y, f) points is from monotone in f along each grid
/// axis (axis 0: rows, x in Table 5; axis 1: columns, y).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridMonotonicity {
    /// Steps between neighbours along each axis where f decreases.
    pub decreasing: [usize; 2],
    /// The smallest step of f along each axis (negative: a decrease).
    pub min_step: [f64; 2],
}

impl GridMonotonicity {
    /// Of the last component of every point of `g`.
    pub fn of(g: &Grid) -> GridMonotonicity {
        let at = |i: usize, j: usize| g.data[(i * g.cols + j) * g.dim + g.dim - 1];
        let mut m = GridMonotonicity {
            decreasing: [0, 0],
            min_step: [f64::INFINITY; 2],
        };
        for i in 0..g.rows {
            for j in 0..g.cols {
                for (axis, next) in [(0, (i + 1, j)), (1, (i, j + 1))] {
                    if next.0 < g.rows && next.1 < g.cols {
                        let d = at(next.0, next.1) - at(i, j);
                        m.decreasing[axis] += usize::from(d < 0.0);
                        m.min_step[axis] = m.min_step[axis].min(d);
                    }
                }
            }
        }
        m
    }

    /// Whether f never decreases along either axis.
    pub fn is_monotone(&self) -> bool {
        self.decreasing == [0, 0]
    }

    /// One caption line: monotone, or where and by how much it is not.
    pub fn note(&self, what: &str) -> String {
        if self.is_monotone() {
            return format!("{what} is monotone: f never decreases along x or y");
        }
        let part = |axis: usize, name: &str| {
            format!(
                "{} decreasing steps along {name} (min Δf = {:.3})",
                self.decreasing[axis], self.min_step[axis]
            )
        };
        format!("{what} is NOT monotone: {}, {}", part(0, "x"), part(1, "y"))
    }
}

/// The Table 5 net and the surface after each of `levels` levels of
/// P(1, n, μ) with boundary `extrapolate`, as panels of one picture. The
/// caption says whether the finest surface is monotone; `claim`, if given,
/// is what the paper says of it, quoted beside that finding.
#[allow(clippy::too_many_arguments)]
pub fn table5_figure(
    r: &SurfaceRenderer<'_>,
    out_dir: &Path,
    name: &str,
    title: &str,
    n: u32,
    mu: f64,
    levels: &[usize],
    claim: Option<&str>,
) -> Result<Figure> {
    check_dir(out_dir)?;
    r.check_size(PANEL)?;
    let net = table5();
    let s = Scheme::binary(1, n, mu)?;
    let b = Boundary::Extrapolate;
    let top = levels.iter().copied().max().unwrap_or(0);
    let fine = reference_grid_levels(&net, &s, top, b)?;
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
    let finest = match top {
        0 => &net,
        _ => &fine[top - 1],
    };
    let mono = GridMonotonicity::of(finest);
    let mut caption = caption;
    caption.push(mono.note(&format!("level {top}")));
    if let Some(c) = claim {
        caption.push(if mono.is_monotone() {
            format!("as {c}")
        } else {
            format!("although {c}: the claim is contradicted (`subdiv analyze --paper 000`)")
        });
    }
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
        Some("paper 000 presents it as monotonicity preserving"),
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
        None,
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
        None,
    )
}

pub use super::figures_shape::*;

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
