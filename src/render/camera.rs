//! The perspective camera: data → world box → view → clip, auto-framed.
//!
//! Data coordinates are first mapped into a world box centred at the origin
//! whose longest side is 2 ([`ModelBox`]): with [`Aspect::Equal`] all axes are
//! scaled alike (true geometry), with [`Aspect::Box`] each axis gets its own
//! scale (like matplotlib's box aspect: height fields whose heights are tiny
//! next to their extent still show their shape). The camera then orbits the
//! origin at `azimuth` (degrees in the x–y plane from +x, counter-clockwise
//! seen from +z) and `elevation` (degrees above the x–y plane), with +z up,
//! at the smallest distance at which the whole box fits a given pixel rectangle
//! of the image; the projected box is centred in that rectangle.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// An axis-aligned box in data coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Smallest x, y, z.
    pub min: Vec3,
    /// Largest x, y, z.
    pub max: Vec3,
}

impl Bounds {
    /// The smallest box holding `points` (an empty iterator gives the unit box at 0).
    pub fn of(points: impl IntoIterator<Item = Vec3>) -> Bounds {
        let mut b: Option<Bounds> = None;
        for p in points {
            b = Some(match b {
                None => Bounds { min: p, max: p },
                Some(b) => Bounds {
                    min: b.min.min(p),
                    max: b.max.max(p),
                },
            });
        }
        b.unwrap_or(Bounds {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
        })
    }

    /// The eight corners.
    pub fn corners(&self) -> [Vec3; 8] {
        let (a, b) = (self.min, self.max);
        [
            Vec3::new(a.x, a.y, a.z),
            Vec3::new(b.x, a.y, a.z),
            Vec3::new(a.x, b.y, a.z),
            Vec3::new(b.x, b.y, a.z),
            Vec3::new(a.x, a.y, b.z),
            Vec3::new(b.x, a.y, b.z),
            Vec3::new(a.x, b.y, b.z),
            Vec3::new(b.x, b.y, b.z),
        ]
    }
}

/// How data axes are scaled into the world box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Aspect {
    /// One scale for all axes: true geometry.
    Equal,
    /// Relative side lengths (x, y, z) of the box the data is stretched to fill.
    Box([f32; 3]),
}

/// The affine map data → world: `world = data * scale + offset`, per axis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelBox {
    /// Per-axis scale.
    pub scale: Vec3,
    /// Per-axis offset.
    pub offset: Vec3,
}

impl ModelBox {
    /// Centres `b` at the origin with its longest world side 2, per `aspect`.
    /// A flat axis (zero extent) keeps the scale of the others.
    pub fn fit(b: &Bounds, aspect: Aspect) -> ModelBox {
        let span = b.max - b.min;
        let longest = span.max_element();
        // A degenerate box (one point) gets unit scale rather than a division by zero.
        let tiny = if longest > 0.0 { longest * 1e-6 } else { 1.0 };
        let scale = match aspect {
            Aspect::Equal => Vec3::splat(2.0 / longest.max(tiny)),
            Aspect::Box(r) => {
                let r = Vec3::from(r).max(Vec3::splat(1e-6));
                let r = r / r.max_element();
                let eq = 2.0 / longest.max(tiny);
                Vec3::new(
                    if span.x > tiny {
                        2.0 * r.x / span.x
                    } else {
                        eq
                    },
                    if span.y > tiny {
                        2.0 * r.y / span.y
                    } else {
                        eq
                    },
                    if span.z > tiny {
                        2.0 * r.z / span.z
                    } else {
                        eq
                    },
                )
            }
        };
        let centre = (b.min + b.max) * 0.5;
        ModelBox {
            scale,
            offset: -centre * scale,
        }
    }

    /// Maps a data point into the world.
    pub fn apply(&self, p: Vec3) -> Vec3 {
        p * self.scale + self.offset
    }
}

/// Where the camera looks from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewAngles {
    /// Degrees in the x–y plane from +x, counter-clockwise seen from above.
    pub azimuth: f32,
    /// Degrees above the x–y plane, clamped to ±89.
    pub elevation: f32,
    /// Vertical field of view in degrees.
    pub fov_y: f32,
}

impl Default for ViewAngles {
    /// matplotlib's default 3D view (azimuth −60°, elevation 30°), 30° field of view.
    fn default() -> Self {
        ViewAngles {
            azimuth: -60.0,
            elevation: 30.0,
            fov_y: 30.0,
        }
    }
}

/// A framed camera for one image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Data → world.
    pub model: ModelBox,
    /// World → view (right-handed, camera looking down −z).
    pub view: Mat4,
    /// View → clip (depth 0..1), with the framing shift folded in.
    pub proj: Mat4,
    /// Camera position in world coordinates.
    pub eye: Vec3,
    /// Image size in pixels.
    pub size: (u32, u32),
}

impl Camera {
    /// Frames the world box of `bounds` (under `aspect`) for an image of
    /// `size` pixels, fitting it inside the image less `margins` pixels
    /// (left, top, right, bottom).
    pub fn frame(
        bounds: &Bounds,
        aspect: Aspect,
        angles: ViewAngles,
        size: (u32, u32),
        margins: [f32; 4],
    ) -> Camera {
        let model = ModelBox::fit(bounds, aspect);
        let world = bounds.corners().map(|c| model.apply(c));
        let radius = world.iter().map(|c| c.length()).fold(1e-3, f32::max);
        let (az, el) = (
            angles.azimuth.to_radians(),
            angles.elevation.clamp(-89.0, 89.0).to_radians(),
        );
        let dir = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        let (w, h) = (size.0.max(1) as f32, size.1.max(1) as f32);
        let fov = angles.fov_y.clamp(5.0, 120.0).to_radians();
        // Target rectangle in NDC (y up) from the pixel margins.
        let [ml, mt, mr, mb] = margins;
        let (x0, x1) = (-1.0 + 2.0 * ml / w, 1.0 - 2.0 * mr / w);
        let (y0, y1) = (-1.0 + 2.0 * mb / h, 1.0 - 2.0 * mt / h);
        let (hw, hh) = (((x1 - x0) / 2.0).max(0.05), ((y1 - y0) / 2.0).max(0.05));
        let setup = |d: f32| {
            let eye = dir * d;
            let view = Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Z);
            // Near and far from the corners' depths, so the camera may come closer
            // than the bounding sphere (flat or thin boxes) without clipping the box.
            let depths = world.map(|c| -(view * c.extend(1.0)).z);
            let dmin = depths.iter().copied().fold(f32::MAX, f32::min);
            let dmax = depths.iter().copied().fold(f32::MIN, f32::max);
            let near = (dmin * 0.9).max(d * 1e-3);
            let far = (dmax * 1.1).max(near * 2.0);
            let proj = Mat4::perspective_rh(fov, w / h, near, far);
            let (mut lo, mut hi) = (Vec2::splat(f32::MAX), Vec2::splat(f32::MIN));
            for c in &world {
                let p = proj * view * c.extend(1.0);
                let n = Vec2::new(p.x, p.y) / p.w;
                lo = lo.min(n);
                hi = hi.max(n);
            }
            (eye, view, proj, lo, hi, dmin > d * 1e-3)
        };
        // Projected size shrinks as the camera backs off: bisect for the tightest
        // fit with every corner in front of the camera.
        let fits = |d: f32| {
            let (.., lo, hi, in_front) = setup(d);
            in_front && (hi.x - lo.x) / 2.0 <= hw && (hi.y - lo.y) / 2.0 <= hh
        };
        let (mut lo_d, mut hi_d) = (radius * 1e-2, radius / (fov / 2.0).sin().min(0.5) * 8.0);
        while !fits(hi_d) {
            hi_d *= 2.0;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo_d + hi_d);
            if fits(mid) {
                hi_d = mid;
            } else {
                lo_d = mid;
            }
        }
        let (eye, view, proj, lo, hi, _) = setup(hi_d);
        let shift = Vec2::new((x0 + x1) / 2.0, (y0 + y1) / 2.0) - (lo + hi) / 2.0;
        let proj = Mat4::from_translation(Vec3::new(shift.x, shift.y, 0.0)) * proj;
        Camera {
            model,
            view,
            proj,
            eye,
            size,
        }
    }

    /// World → clip.
    pub fn view_proj(&self) -> Mat4 {
        self.proj * self.view
    }

    /// Where a data point lands in the image: pixel (x right, y down) and
    /// depth in 0..1, or `None` behind the camera.
    pub fn project(&self, data: Vec3) -> Option<(Vec2, f32)> {
        let p: Vec4 = self.view_proj() * self.model.apply(data).extend(1.0);
        if p.w <= 0.0 {
            return None;
        }
        let n = p / p.w;
        Some((
            Vec2::new(
                (n.x + 1.0) * 0.5 * self.size.0 as f32,
                (1.0 - n.y) * 0.5 * self.size.1 as f32,
            ),
            n.z,
        ))
    }
}
