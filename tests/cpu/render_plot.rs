//! Curve plots (no GPU needed): text from the bundled font, the ternary curve
//! through its data points in the picture, the placement of refined points,
//! and paper 002's shape conditions.

use crate::support::common;
use crate::support::render_util;

use rand::Rng;
use render_util::tempdir;
use subdiv::render::figures::{shape_check, shape_data, Property};
use subdiv::render::plot::{
    curve_xy, plot_image, plot_image_mapped, plot_png, PlotSpec, Series, Stroke,
};
use subdiv::render::shape::{lambda, nu};
use subdiv::render::{Axis, Spacing};
use subdiv::{Backend, Boundary, Curve, Data, Error, Grid, Job, Scheme};

/// `input` refined on the reference through the door, and where the door
/// says its points sit (in input indices).
fn refined(input: impl Into<Data>, s: &Scheme, levels: usize, b: Boundary) -> (Data, Vec<Axis>) {
    let r = subdiv::refine(&Job::new(input, s.clone(), levels, b), Backend::Reference).unwrap();
    let axes = r.axes.clone();
    (r.into_last().unwrap(), axes)
}

const BLUE: [u8; 3] = [0, 0, 255];

#[test]
fn no_system_font_machinery_is_linked() {
    let lock = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock")).unwrap();
    for name in ["font-kit", "yeslogic-fontconfig-sys", "servo-fontconfig"] {
        assert!(
            !lock.contains(&format!("name = \"{name}\"")),
            "{name} is a dependency: plots would need system fonts"
        );
    }
}

#[test]
fn captions_and_labels_are_drawn() {
    let pts = vec![(0.0, 0.0), (1.0, 1.0), (2.0, 0.5)];
    let spec = |caption: Vec<String>| PlotSpec {
        caption,
        series: vec![Series::refined("a curve", pts.clone())],
        size: (400, 300),
        ..Default::default()
    };
    let with = plot_image(&spec(vec!["Some caption text".into()])).unwrap();
    let without = plot_image(&spec(vec![])).unwrap();
    let dark = |img: &image::RgbImage, y1: u32| {
        (0..y1)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y)[0] < 100)
            .count()
    };
    assert!(dark(&with, 14) > 40, "no caption glyphs drawn");
    assert_eq!(dark(&without, 6), 0);
    // Tick labels: dark pixels left of the plot area.
    let left = (0..300)
        .flat_map(|y| (0..25).map(move |x| (x, y)))
        .filter(|&(x, y)| with.get_pixel(x, y)[0] < 100)
        .count();
    assert!(left > 30, "no y tick labels");
}

fn blue_near(img: &image::RgbImage, p: (f64, f64)) -> bool {
    let (x, y) = (p.0.round() as i64, p.1.round() as i64);
    (-1..=1).any(|dy| {
        (-1..=1).any(|dx| {
            let (u, v) = (x + dx, y + dy);
            u >= 0 && v >= 0 && (u as u32) < img.width() && (v as u32) < img.height() && {
                let q = img.get_pixel(u as u32, v as u32);
                q[2] > 200 && q[0] < 90 && q[1] < 90
            }
        })
    })
}

fn curve_plot(data: &Curve, scheme: &Scheme) -> (image::RgbImage, subdiv::render::plot::PlotMap) {
    let (fine, axes) = refined(data.clone(), scheme, 4, Boundary::Extrapolate);
    let Data::Curve(fine) = fine else {
        panic!("a curve job gave a grid")
    };
    let ax = axes[0];
    // The control points are in the plot (for its ranges) but drawn invisibly.
    let spec = PlotSpec {
        size: (600, 400),
        series: vec![
            Series {
                label: String::new(),
                points: curve_xy(data, Axis::INDEX).unwrap(),
                stroke: Stroke::None,
                marker: 0,
                color: None,
            },
            Series {
                label: String::new(),
                points: curve_xy(&fine, ax).unwrap(),
                stroke: Stroke::Solid(2),
                marker: 0,
                color: Some(BLUE),
            },
        ],
        ..Default::default()
    };
    plot_image_mapped(&spec).unwrap()
}

/// The ternary scheme interpolates: in the picture, its curve passes through
/// every data point. An approximating scheme on the same zig-zag data misses
/// them, so the check can fail.
#[test]
fn ternary_curve_passes_through_its_points_in_the_picture() {
    let mut rng = common::rng("ternary_curve_passes_through");
    let n = rng.gen_range(6..12);
    let data: Vec<f64> = (0..n)
        .map(|i| if i % 2 == 0 { 0.0 } else { 1.0 } + rng.gen_range(-0.2..0.2))
        .collect();
    let c = Curve::scalar(data).unwrap();
    let (img, map) = curve_plot(&c, &Scheme::ternary(6.0).unwrap());
    for (i, p) in curve_xy(&c, Axis::INDEX).unwrap().into_iter().enumerate() {
        assert!(
            blue_near(&img, map.to_pixel(p)),
            "ternary curve misses data point {i} {p:?}"
        );
    }
    let (img, map) = curve_plot(&c, &Scheme::binary(1, 0, 0.1).unwrap());
    let hits = curve_xy(&c, Axis::INDEX)
        .unwrap()
        .into_iter()
        .skip(1)
        .take(n - 2)
        .filter(|&p| blue_near(&img, map.to_pixel(p)))
        .count();
    assert!(
        hits < (n - 2) / 2,
        "the approximating curve hits {hits} of {} interior points",
        n - 2
    );
}

/// Every scheme here reproduces linear data; placed by the refined axis,
/// refined values of f = a + b·x must be a + b·(their x).
#[test]
fn refined_points_are_placed_where_linear_data_says() {
    let mut rng = common::rng("refined_points_placement");
    let schemes = [
        Scheme::binary(1, 0, 0.1).unwrap(),
        Scheme::binary(0, 1, 0.05).unwrap(),
        Scheme::binary(2, 2, 0.0).unwrap(),
        Scheme::ternary(6.0).unwrap(),
    ];
    for s in &schemes {
        for b in [Boundary::Trim, Boundary::Extrapolate] {
            let n = rng.gen_range(14..20);
            let (a, slope) = (rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0));
            let x = Axis {
                origin: rng.gen_range(-5.0..5.0),
                step: rng.gen_range(0.2..3.0),
            };
            let f: Vec<f64> = (0..n).map(|i| a + slope * x.at(i)).collect();
            let levels = 2;
            let (fine, axes) = refined(Curve::scalar(f).unwrap(), s, levels, b);
            let Data::Curve(fine) = fine else {
                panic!("a curve job gave a grid")
            };
            let ax = axes[0].placed_on(x);
            for (k, v) in fine.data.iter().enumerate() {
                let want = a + slope * ax.at(k);
                assert!(
                    (v - want).abs() < 1e-9 * (1.0 + want.abs()),
                    "{} {b}: point {k} is {v}, placement says {want}",
                    s.describe()
                );
            }
        }
        // Grids: bilinear-free plane data, rows and columns placed independently.
        let (rows, cols) = (rng.gen_range(10..14), rng.gen_range(10..14));
        let sp = Spacing::uniform(rng.gen_range(0.5..2.0), rng.gen_range(0.5..2.0)).unwrap();
        let (p, q) = (rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0));
        let mut d = Vec::new();
        for r in 0..rows {
            for c in 0..cols {
                d.push(p * sp.x.at(r) + q * sp.y.at(c));
            }
        }
        let g = Grid::new(rows, cols, 1, d).unwrap();
        let (fine, axes) = refined(g, s, 1, Boundary::Trim);
        let Data::Grid(fine) = fine else {
            panic!("a grid job gave a curve")
        };
        let fs = sp.refined([axes[0], axes[1]]);
        for r in 0..fine.rows {
            for c in 0..fine.cols {
                let want = p * fs.x.at(r) + q * fs.y.at(c);
                assert!(
                    (fine.point(r, c)[0] - want).abs() < 1e-9,
                    "{}: grid point ({r},{c})",
                    s.describe()
                );
            }
        }
    }
}

/// λ₀ and ν₀ against the values paper 002 prints (19.76015 for β0 = 6, its
/// Table 1 and §3; 2.35647 for β0 = 2.26, §5), and their limits (SPEC §4).
#[test]
fn shape_bounds_match_the_paper() {
    assert!(
        (lambda(6.0, 0) - 19.76015).abs() < 5e-5,
        "λ0 = {}",
        lambda(6.0, 0)
    );
    assert!((nu(2.26, 0) - 2.35647).abs() < 5e-5, "ν0 = {}", nu(2.26, 0));
    assert!((lambda(6.0, 40) - 61.0 / 7.0).abs() < 1e-6);
    assert!((nu(2.26, 40) - 19.0 / 14.0).abs() < 1e-6);
}

/// Each example's "meets" data meets the paper's condition and stays
/// positive / increasing / convex after a level; its "breaks" data breaks the
/// condition and the refined data really loses the property.
#[test]
fn shape_examples_meet_and_break_as_claimed() {
    for (prop, beta0) in [
        (Property::Positivity, 6.0),
        (Property::Positivity, 2.26),
        (Property::Monotonicity, 6.0),
        (Property::Monotonicity, 2.26),
        (Property::Convexity, 2.26),
    ] {
        let (good, bad) = shape_data(prop);
        let g = shape_check(prop, beta0, &good).unwrap();
        assert!(
            g.condition_met(),
            "{prop:?} β0={beta0}: good data fails the condition: {g:?}"
        );
        assert!(
            g.failures.is_empty(),
            "{prop:?} β0={beta0}: good data lost the property at {:?}",
            g.failures
        );
        let b = shape_check(prop, beta0, &bad).unwrap();
        assert!(
            !b.condition_met(),
            "{prop:?} β0={beta0}: bad data meets the condition"
        );
        assert!(
            !b.failures.is_empty(),
            "{prop:?} β0={beta0}: bad data kept the property"
        );
        // Every reported failure is real.
        let f = &b.refined;
        for &i in &b.failures {
            let real = match prop {
                Property::Positivity => f[i] <= 0.0,
                Property::Monotonicity => {
                    (i + 1 < f.len() && f[i + 1] <= f[i]) || (i > 0 && f[i] <= f[i - 1])
                }
                Property::Convexity => (i.saturating_sub(2)..=i)
                    .any(|k| k + 2 < f.len() && f[k] - 2.0 * f[k + 1] + f[k + 2] <= 0.0),
            };
            assert!(real, "{prop:?}: reported failure at {i} is not one");
        }
    }
}

#[test]
fn plot_errors_and_files() {
    let dir = tempdir();
    let path = dir.path().join("p.png");
    let spec = PlotSpec {
        series: vec![Series::refined("x", vec![(0.0, 1.0), (1.0, 2.0)])],
        size: (300, 200),
        ..Default::default()
    };
    plot_png(&path, &spec).unwrap();
    let img = image::open(&path).unwrap();
    assert_eq!((img.width(), img.height()), (300, 200));
    let mut nan = spec.clone();
    nan.series[0].points.push((f64::NAN, 0.0));
    assert!(matches!(plot_image(&nan), Err(Error::NonFinite { .. })));
    let mut tiny = spec.clone();
    tiny.size = (10, 10);
    assert!(matches!(
        plot_image(&tiny),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(plot_png(&dir.path().join("nope/p.png"), &spec).is_err());
    let c3 = Curve::new(3, vec![0.0; 6]).unwrap();
    assert!(matches!(curve_xy(&c3, Axis::INDEX), Err(Error::Shape(_))));
}

#[test]
fn polylines_are_clipped_at_the_zoom_border() {
    use subdiv::render::plot::clip_polyline;
    let r = clip_polyline(&[(-1.0, 0.5), (2.0, 0.5)], (0.0, 1.0), (0.0, 1.0));
    assert_eq!(r, vec![vec![(0.0, 0.5), (1.0, 0.5)]]);
    // Out, in, out, in again: two runs, cut where the path crosses the border.
    let r = clip_polyline(
        &[(-1.0, 0.5), (0.5, 0.5), (0.5, 2.0), (0.5, 1.5), (0.25, 0.5)],
        (0.0, 1.0),
        (0.0, 1.0),
    );
    assert_eq!(r.len(), 2, "{r:?}");
    assert_eq!(r[0], vec![(0.0, 0.5), (0.5, 0.5), (0.5, 1.0)]);
    assert_eq!(r[1].first().copied(), Some((0.375, 1.0)));
    assert_eq!(r[1].last().copied(), Some((0.25, 0.5)));
    assert!(clip_polyline(&[(2.0, 2.0), (3.0, 3.0)], (0.0, 1.0), (0.0, 1.0)).is_empty());
}
