//! Where a plot's legend and zoom inset go: on a spot that no plotted mark
//! covers, found from the marks' pixels, or beside the plot when the data
//! leave no such spot. Kept apart from the drawing so that the placement can
//! be checked without looking at pixels.

/// A rectangle in image pixels (x right, y down), `x0 ≤ x1`, `y0 ≤ y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelRect {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y1: f64,
}

impl PixelRect {
    /// The rectangle at `(x, y)` (upper left) of size `(w, h)`.
    pub fn at((x, y): (f64, f64), (w, h): (f64, f64)) -> PixelRect {
        PixelRect {
            x0: x,
            y0: y,
            x1: x + w,
            y1: y + h,
        }
    }

    /// Width.
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }

    /// Height.
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }

    /// Distance from `p` to the rectangle (0 inside).
    pub fn distance(&self, p: (f64, f64)) -> f64 {
        let dx = (self.x0 - p.0).max(p.0 - self.x1).max(0.0);
        let dy = (self.y0 - p.1).max(p.1 - self.y1).max(0.0);
        dx.hypot(dy)
    }

    /// Whether the two rectangles, each grown by `gap`/2, overlap.
    pub fn overlaps(&self, o: &PixelRect, gap: f64) -> bool {
        self.x0 < o.x1 + gap && o.x0 < self.x1 + gap && self.y0 < o.y1 + gap && o.y0 < self.y1 + gap
    }

    /// Whether `o` lies inside this rectangle.
    pub fn contains_rect(&self, o: &PixelRect) -> bool {
        o.x0 >= self.x0 && o.x1 <= self.x1 && o.y0 >= self.y0 && o.y1 <= self.y1
    }
}

/// A plotted mark as a disc in pixels: centre and radius.
pub type Mark = ((f64, f64), f64);

/// Discs covering the polyline `pts` (pixels) drawn `width` pixels wide: one
/// every pixel along each segment, so no line can cross a free spot unseen.
pub fn polyline_marks(pts: &[(f64, f64)], width: f64, out: &mut Vec<Mark>) {
    let r = width / 2.0 + 0.5;
    if let [p] = pts {
        out.push((*p, r));
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let steps = len.ceil().max(1.0) as usize;
        for k in 0..=steps {
            let t = k as f64 / steps as f64;
            out.push(((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)), r));
        }
    }
}

/// Whether `r` is clear of every mark and every rectangle of `taken` by `gap`.
pub fn is_free(r: &PixelRect, gap: f64, marks: &[Mark], taken: &[PixelRect]) -> bool {
    taken.iter().all(|t| !r.overlaps(t, gap))
        && marks.iter().all(|(p, rad)| r.distance(*p) > rad + gap)
}

/// The first spot of size `size` inside `area` that is clear of `marks` and
/// `taken` by `gap`: the four corners first (upper left, upper right, lower
/// right, lower left), then a scan from the top in steps of a tenth of the
/// slack. `None` when there is no such spot (or `size` does not fit).
pub fn free_spot(
    area: &PixelRect,
    size: (f64, f64),
    gap: f64,
    marks: &[Mark],
    taken: &[PixelRect],
) -> Option<PixelRect> {
    let (sx, sy) = (
        area.width() - size.0 - 2.0 * gap,
        area.height() - size.1 - 2.0 * gap,
    );
    if sx < 0.0 || sy < 0.0 {
        return None;
    }
    let (x0, y0) = (area.x0 + gap, area.y0 + gap);
    let corners = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)];
    let scan = (0..=10).flat_map(|j| (0..=10).map(move |i| (i as f64 / 10.0, j as f64 / 10.0)));
    corners
        .into_iter()
        .chain(scan)
        .map(|(fx, fy)| PixelRect::at((x0 + fx * sx, y0 + fy * sy), size))
        .find(|r| is_free(r, gap, marks, taken))
}

pub(crate) fn range(pts: impl Iterator<Item = f64>) -> (f64, f64) {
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

pub(crate) fn inside(p: (f64, f64), xr: (f64, f64), yr: (f64, f64)) -> bool {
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

/// Where data coordinates land in a plot image, and where the legend and
/// the inset went.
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
    /// The legend box in pixels (`None`: no labelled series).
    pub legend: Option<PixelRect>,
    /// The zoom inset's box in pixels (`None`: no inset asked for).
    pub inset: Option<PixelRect>,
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

    /// The plot area in pixels.
    pub fn area(&self) -> PixelRect {
        PixelRect {
            x0: self.px_lo.0.min(self.px_hi.0),
            y0: self.px_lo.1.min(self.px_hi.1),
            x1: self.px_lo.0.max(self.px_hi.0),
            y1: self.px_lo.1.max(self.px_hi.1),
        }
    }
}

/// The legend's and the inset's boxes: on free spots of the plot area if
/// there are some, else `None` (they then go beside the plot).
pub(crate) fn place_inside(
    area: &PixelRect,
    legend: Option<(f64, f64)>,
    inset: Option<(f64, f64)>,
    marks: &[Mark],
    gap: f64,
) -> Option<(Option<PixelRect>, Option<PixelRect>)> {
    let l = match legend {
        Some(s) => Some(free_spot(area, s, gap, marks, &[])?),
        None => None,
    };
    let taken: Vec<PixelRect> = l.into_iter().collect();
    let i = match inset {
        Some(s) => Some(free_spot(area, s, gap, marks, &taken)?),
        None => None,
    };
    Some((l, i))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_through_the_corner_pushes_the_spot_elsewhere() {
        let area = PixelRect::at((0.0, 0.0), (100.0, 100.0));
        let mut marks = Vec::new();
        // A diagonal from upper left to lower right: the other two corners stay free.
        polyline_marks(&[(0.0, 0.0), (100.0, 100.0)], 2.0, &mut marks);
        let r = free_spot(&area, (20.0, 10.0), 2.0, &marks, &[]).unwrap();
        assert_eq!((r.x0, r.y0), (78.0, 2.0), "upper right: {r:?}");
        let r2 = free_spot(&area, (20.0, 10.0), 2.0, &marks, &[r]).unwrap();
        assert!(!r2.overlaps(&r, 2.0));
        assert!(is_free(&r2, 2.0, &marks, &[r]));
        // Too big for the free triangles: no spot.
        assert!(free_spot(&area, (70.0, 70.0), 2.0, &marks, &[]).is_none());
    }
}
