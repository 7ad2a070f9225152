//! What the figures show, checked without reading pixels: the legend and
//! the zoom inset cover no plotted mark, an inset appears exactly when
//! points are ringed and shows them, integer ticks print as integers, the
//! surfaces' colour bar is named and the height axis has enough ticks, and
//! the captions' numbers (monotonicity of Fig. 6, gaps of Fig. 1) are those
//! of the data.

use crate::support::common;

use glam::Vec3;
use rand::Rng;
use subdiv::render::annotate::{
    decorate, enough_ticks, font_px, tick_label, LabelRole, MIN_HEIGHT_TICKS,
};
use subdiv::render::figures::{
    max_gap, shape_check, shape_data, shape_panel_spec, table5, vertical_gap, violation_inset,
    GridMonotonicity, Property,
};
use subdiv::render::plot::{plot_image_mapped, tick_px, PlotMap, PlotSpec, Series, Stroke};
use subdiv::render::plot_layout::PixelRect;
use subdiv::render::{Aspect, Bounds, Camera, Decorations, ViewAngles};
use subdiv::{reference, Boundary, Grid, Scheme};

/// Every pixel a series of `spec` passes through (its points, and its
/// segments sampled every half pixel), with the radius of what is drawn there.
fn drawn(spec: &PlotSpec, map: &PlotMap) -> Vec<((f64, f64), f64)> {
    let (lo, hi) = (map.data_lo, map.data_hi);
    let inside = |p: &(f64, f64)| p.0 >= lo.0 && p.0 <= hi.0 && p.1 >= lo.1 && p.1 <= hi.1;
    let mut out = Vec::new();
    for s in &spec.series {
        let w = match s.stroke {
            Stroke::Solid(w) => w as f64 / 2.0,
            Stroke::Dashed => 0.5,
            Stroke::None => 0.0,
        };
        for p in s.points.iter().filter(|p| inside(p)) {
            out.push((map.to_pixel(*p), s.marker as f64));
        }
        if s.stroke == Stroke::None {
            continue;
        }
        for seg in s.points.windows(2) {
            let (a, b) = (map.to_pixel(seg[0]), map.to_pixel(seg[1]));
            let n = ((b.0 - a.0).hypot(b.1 - a.1) * 2.0).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                let d = (
                    seg[0].0 + t * (seg[1].0 - seg[0].0),
                    seg[0].1 + t * (seg[1].1 - seg[0].1),
                );
                if inside(&d) {
                    out.push(((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)), w));
                }
            }
        }
    }
    for p in spec.highlight.iter().filter(|p| inside(p)) {
        out.push((map.to_pixel(*p), 1.0));
    }
    out
}

fn covers(r: &PixelRect, (p, rad): ((f64, f64), f64)) -> bool {
    p.0 + rad > r.x0 && p.0 - rad < r.x1 && p.1 + rad > r.y0 && p.1 - rad < r.y1
}

/// Draws `spec` and fails if its legend or inset covers anything plotted,
/// overlaps the other, or leaves the image.
fn assert_boxes_clear(spec: &PlotSpec, what: &str) -> PlotMap {
    let (img, map) = plot_image_mapped(spec).unwrap();
    let frame = PixelRect::at((0.0, 0.0), (img.width() as f64, img.height() as f64));
    let marks = drawn(spec, &map);
    for (name, r) in [("legend", map.legend), ("inset", map.inset)] {
        let Some(r) = r else { continue };
        assert!(
            frame.contains_rect(&r),
            "{what}: {name} {r:?} leaves the image"
        );
        if let Some(m) = marks.iter().find(|m| covers(&r, **m)) {
            panic!(
                "{what}: the {name} {r:?} covers a plotted mark at {:?}",
                m.0
            );
        }
    }
    if let (Some(l), Some(i)) = (map.legend, map.inset) {
        assert!(
            !l.overlaps(&i, 0.0),
            "{what}: legend {l:?} and inset {i:?} overlap"
        );
    }
    map
}

#[test]
fn legends_and_insets_of_the_shape_figures_cover_no_data() {
    for prop in [
        Property::Positivity,
        Property::Monotonicity,
        Property::Convexity,
    ] {
        for beta0 in [6.0, 2.26] {
            let (good, bad) = shape_data(prop);
            for (tag, data) in [("(a)", good), ("(b)", bad)] {
                let (spec, _) = shape_panel_spec(prop, beta0, &data, tag).unwrap();
                let map = assert_boxes_clear(&spec, &format!("{prop:?} β0={beta0} {tag}"));
                assert!(map.legend.is_some(), "every shape panel has a legend");
            }
        }
    }
}

/// Random curves that fill the plot, so no corner is free: the legend must
/// then go beside the plot rather than over the data.
#[test]
fn legends_of_random_curves_cover_no_data() {
    let mut rng = common::rng("legends_of_random_curves_cover_no_data");
    for case in 0..12 {
        let n = rng.gen_range(2..60);
        let curves = rng.gen_range(1..4);
        let series = (0..curves)
            .map(|k| Series {
                label: format!("curve {k} with a fairly long label"),
                points: (0..n)
                    .map(|i| (i as f64, rng.gen_range(-1.0..1.0)))
                    .collect(),
                stroke: if k % 2 == 0 {
                    Stroke::Solid(2)
                } else {
                    Stroke::Dashed
                },
                marker: rng.gen_range(0..4),
                color: None,
            })
            .collect();
        let spec = PlotSpec {
            series,
            size: (rng.gen_range(300..900), rng.gen_range(240..700)),
            ..Default::default()
        };
        let map = assert_boxes_clear(&spec, &format!("case {case}"));
        assert!(map.legend.is_some());
    }
}

#[test]
fn an_inset_zooms_on_the_ringed_points_exactly_when_there_are_some() {
    let mut ringed = 0;
    for prop in [
        Property::Positivity,
        Property::Monotonicity,
        Property::Convexity,
    ] {
        let (good, bad) = shape_data(prop);
        for data in [good, bad] {
            let c = shape_check(prop, 2.26, &data).unwrap();
            let (spec, _) = shape_panel_spec(prop, 2.26, &data, "(x)").unwrap();
            assert_eq!(spec.highlight.len(), c.failures.len());
            let (_, map) = plot_image_mapped(&spec).unwrap();
            assert_eq!(
                spec.inset.is_some(),
                !c.failures.is_empty(),
                "{prop:?} {data:?}"
            );
            assert_eq!(map.inset.is_some(), !c.failures.is_empty());
            if let Some(z) = &spec.inset {
                ringed += 1;
                let shown: Vec<_> = spec
                    .highlight
                    .iter()
                    .filter(|p| (z.x_range.0..=z.x_range.1).contains(&p.0))
                    .collect();
                assert!(!shown.is_empty(), "the inset {z:?} shows no ringed point");
                for p in shown {
                    assert!(
                        (z.y_range.0..=z.y_range.1).contains(&p.1),
                        "{p:?} outside {z:?}"
                    );
                }
                // A zoom: the inset shows less than the whole plot.
                let (lo, hi) = (map.data_lo, map.data_hi);
                assert!(z.y_range.1 - z.y_range.0 < hi.1 - lo.1);
            }
        }
    }
    assert!(ringed >= 3, "every property's bad example rings points");
}

#[test]
fn a_run_of_ringed_points_is_zoomed_from_neighbour_to_neighbour() {
    // Points at x = 0..9 on y = x; rings at 2, 3 and (a shorter run) 7.
    let pts: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, i as f64)).collect();
    let z = violation_inset(&pts, &[2, 3, 7], &[]).unwrap();
    assert_eq!(z.x_range, (1.0, 4.0));
    // y over x ∈ [1, 4] is [1, 4], a fifth of the span 3 each side.
    assert!((z.y_range.0 - 0.4).abs() < 1e-12 && (z.y_range.1 - 4.6).abs() < 1e-12);
    assert!(violation_inset(&pts, &[], &[]).is_none());
}

#[test]
fn integer_ticks_print_as_integers() {
    for k in (-3000..=3000).chain([100_000, 250_000, 1_000_000, -2_000_000, 123_456_789]) {
        let s = tick_label(k as f64);
        assert!(!s.contains('.') && !s.contains('e'), "{k} printed as {s}");
        assert_eq!(s.parse::<i64>().unwrap(), k);
    }
    assert_eq!(tick_label(-0.0), "0");
    for (v, want) in [
        (2.5, "2.5"),
        (0.125, "0.125"),
        (-0.02, "-0.02"),
        (12.75, "12.75"),
    ] {
        assert_eq!(tick_label(v), want);
    }
}

#[test]
fn height_axes_get_enough_ticks() {
    let mut rng = common::rng("height_axes_get_enough_ticks");
    let f = table5()
        .data
        .iter()
        .skip(2)
        .step_by(3)
        .copied()
        .collect::<Vec<_>>();
    let (lo, hi) = f
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
    let mut ranges = vec![(lo, hi), (0.0, 1.0), (-3.0, 7.0)];
    ranges.extend((0..50).map(|_| {
        let a = rng.gen_range(-1e3..1e3);
        (a, a + 10f64.powf(rng.gen_range(-3.0..4.0)))
    }));
    for (lo, hi) in ranges {
        let t = enough_ticks(lo, hi, MIN_HEIGHT_TICKS);
        assert!(t.len() >= MIN_HEIGHT_TICKS, "{lo}..{hi}: {t:?}");
        let eps = 1e-9 * (hi - lo);
        assert!(
            t.iter().all(|v| *v >= lo - eps && *v <= hi + eps),
            "{lo}..{hi}: {t:?}"
        );
        assert!(t.windows(2).all(|w| w[1] > w[0]));
    }
}

/// The decorations of a Table 5 surface, drawn on a blank picture: the
/// colour bar is named after the height, it and the height axis carry at
/// least [`MIN_HEIGHT_TICKS`] ticks, integer ticks have no '.', and tick
/// text is legible (≥ 12 px on the default 480-pixel panel).
#[test]
fn surface_decorations_name_the_colour_bar_and_tick_the_height() {
    let net = table5();
    let pts = net
        .data
        .chunks(3)
        .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32));
    let bounds = Bounds::of(pts);
    let size = (640, 480);
    let deco = Decorations {
        caption: vec!["a caption".into()],
        axes: Some(["x".into(), "y".into(), "f(x, y)".into()]),
        colorbar: true,
    };
    let aspect = Aspect::Box([1.0, 1.0, 0.7]);
    let cam = Camera::frame(
        &bounds,
        aspect,
        ViewAngles::default(),
        size,
        deco.margins(size.1),
    );
    let mut img = image::RgbaImage::from_pixel(size.0, size.1, image::Rgba([255; 4]));
    let (lo, hi) = (bounds.min.z as f64, bounds.max.z as f64);
    let labels = decorate(&mut img, &cam, &bounds, &deco, Some((lo, hi))).unwrap();
    let of = |r: LabelRole| labels.iter().filter(move |l| l.role == r);
    let names: Vec<_> = of(LabelRole::ColorbarName)
        .map(|l| l.text.as_str())
        .collect();
    assert_eq!(names, ["f(x, y)"]);
    assert!(of(LabelRole::ColorbarTick).count() >= MIN_HEIGHT_TICKS);
    assert!(of(LabelRole::Tick(2)).count() >= MIN_HEIGHT_TICKS);
    for l in labels
        .iter()
        .filter(|l| matches!(l.role, LabelRole::Tick(_) | LabelRole::ColorbarTick))
    {
        assert!(l.px >= 12.0, "tick text {} px", l.px);
        let v: f64 = l.text.parse().unwrap();
        if v == v.trunc() {
            assert!(!l.text.contains('.'), "integer tick {}", l.text);
        }
    }
    assert!(tick_px(600) >= 0.9 * font_px(600) && tick_px(560) >= 14.0);
    // Something was drawn: the colour bar at least.
    assert!(img.pixels().any(|p| p[0] < 200 && p[2] > 60 && p[1] > 100));
}

#[test]
fn monotonicity_of_a_grid_is_counted_per_axis() {
    // f = [[0, 1, 0.5], [1, 2, 3]]: along y (columns) 1 → 0.5 falls once by
    // 0.5; along x (rows) every step rises, the least by 1 (0 → 1, 1 → 2).
    let g = Grid::new(2, 3, 1, vec![0.0, 1.0, 0.5, 1.0, 2.0, 3.0]).unwrap();
    let m = GridMonotonicity::of(&g);
    assert_eq!(m.decreasing, [0, 1]);
    assert_eq!(m.min_step, [1.0, -0.5]);
    assert!(!m.is_monotone());
    let note = m.note("level 1");
    assert!(
        note.contains("NOT monotone")
            && note.contains("1 decreasing steps along y (min Δf = -0.500)"),
        "{note}"
    );
    let up = Grid::new(
        2,
        2,
        3,
        vec![0.0, 0.0, 1.0, 0.0, 1.0, 2.0, 1.0, 0.0, 2.0, 1.0, 1.0, 3.0],
    )
    .unwrap();
    assert!(GridMonotonicity::of(&up).is_monotone());
}

/// Fig. 6's caption numbers are those of Table 5 refined by P(1,0,0.5): the
/// f values refined alone (a scalar grid, as paper 000 does) give the same
/// decreases as the (x, y, f) points the figure refines, and they decrease.
#[test]
fn fig6_is_not_monotone_and_its_caption_counts_are_the_datas() {
    let s = Scheme::binary(1, 0, 0.5).unwrap();
    let xyz = reference::refine_grid(&table5(), &s, 3, Boundary::Extrapolate).unwrap();
    let f: Vec<f64> = table5().data.chunks(3).map(|p| p[2]).collect();
    let scalar = reference::refine_grid(
        &Grid::new(4, 4, 1, f).unwrap(),
        &s,
        3,
        Boundary::Extrapolate,
    )
    .unwrap();
    let (a, b) = (GridMonotonicity::of(&xyz), GridMonotonicity::of(&scalar));
    assert_eq!(a.decreasing, b.decreasing);
    assert!(!a.is_monotone(), "{a:?}");
    // Counted here by hand along y.
    let mut dec = 0;
    for r in 0..scalar.rows {
        for c in 0..scalar.cols - 1 {
            dec += usize::from(
                scalar.data[r * scalar.cols + c + 1] < scalar.data[r * scalar.cols + c],
            );
        }
    }
    assert_eq!(a.decreasing[1], dec);
}

#[test]
fn vertical_gaps_interpolate_the_reference_in_x() {
    // Reference y = 2x sampled at 0, 1, 2 (unsorted on purpose): the gap of
    // (0.5, 1.5) is 1.5 − 1 = 0.5, of (2, 3) it is −1; x = 3 is outside.
    let reference = [(2.0, 4.0), (0.0, 0.0), (1.0, 2.0)];
    let gap = vertical_gap(&[(0.5, 1.5), (2.0, 3.0), (3.0, 0.0)], &reference);
    assert_eq!(gap, vec![(0.5, 0.5), (2.0, -1.0)]);
    assert_eq!(max_gap(&gap), 1.0);
}
