//! What `subdiv render` draws, as a plain struct: [`RenderOptions`], which
//! the binary fills from its flags and the Python package from keywords
//! (JSON through serde: every field takes the text its flag takes, read by
//! the same parsers below, and an unknown field is refused by name).
//!
//! Overlays: `overlay` (the repeatable `--overlay SCHEME`) draws the same
//! input refined by further schemes in the same picture, written as the
//! papers write them: `P(m,n,mu)` for the binary family, `T(beta0)` for the
//! ternary scheme (e.g. `--overlay 'P(1,1,0.1)' --overlay 'T(6)'`);
//! `overlay_mu` (`--overlay-mu 0,0.05,0.2`) repeats the main binary scheme
//! at further tensions. Overlays apply to curve plots; surfaces are one per
//! picture.

use super::camera::ViewAngles;
use super::colormap::Colormap;
use super::placement::{Axis, Spacing};
use crate::error::{Error, Result};
use crate::progress::ProgressFn;
use crate::scheme::Scheme;
use crate::serde_text;
use serde::{Deserialize, Deserializer};
use std::path::PathBuf;
use std::str::FromStr;

/// Image size `WxH` in pixels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

impl FromStr for Size {
    type Err = Error;
    fn from_str(s: &str) -> Result<Size> {
        let bad = || Error::param("size", s, "write the size as WxH, e.g. 800x600");
        let (w, h) = s.split_once(['x', 'X', '×']).ok_or_else(bad)?;
        let w: u32 = w.trim().parse().map_err(|_| bad())?;
        let h: u32 = h.trim().parse().map_err(|_| bad())?;
        if w == 0 || h == 0 {
            return Err(Error::param(
                "size",
                s,
                "width and height must be at least 1",
            ));
        }
        Ok(Size {
            width: w,
            height: h,
        })
    }
}

impl From<(u32, u32)> for Size {
    fn from((width, height): (u32, u32)) -> Size {
        Size { width, height }
    }
}

impl From<Size> for (u32, u32) {
    fn from(s: Size) -> (u32, u32) {
        (s.width, s.height)
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// `DX` or `DX,DY` (finite, non-zero): `--spacing`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpacingArg {
    /// Spacing of rows (grids) or of curve points (scalar sequences).
    pub dx: f64,
    /// Spacing of columns (grids); `dx` when not given.
    pub dy: f64,
}

impl FromStr for SpacingArg {
    type Err = Error;
    fn from_str(s: &str) -> Result<SpacingArg> {
        let bad = || {
            Error::param(
                "spacing",
                s,
                "write DX or DX,DY with finite, non-zero numbers",
            )
        };
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        let num = |t: &str| -> Result<f64> {
            let v: f64 = t.parse().map_err(|_| bad())?;
            if v.is_finite() && v != 0.0 {
                Ok(v)
            } else {
                Err(bad())
            }
        };
        match parts.as_slice() {
            [x] => {
                let v = num(x)?;
                Ok(SpacingArg { dx: v, dy: v })
            }
            [x, y] => Ok(SpacingArg {
                dx: num(x)?,
                dy: num(y)?,
            }),
            _ => Err(bad()),
        }
    }
}

/// A scheme written as in the papers: `P(m,n,mu)` or `T(beta0)`
/// (also `binary(m,n,mu)` and `ternary(beta0)`; μ and β0 decimals or `p/q`),
/// validated; parsed by [`crate::scheme_args`].
#[derive(Debug, Clone, PartialEq)]
pub struct SchemeSpec(pub Scheme);

impl FromStr for SchemeSpec {
    type Err = Error;
    fn from_str(s: &str) -> Result<SchemeSpec> {
        crate::scheme_args::parse_scheme("overlay", s).map(SchemeSpec)
    }
}

/// Comma-separated μ values, decimals or `p/q` ([`crate::scheme_args`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MuList(pub Vec<f64>);

impl FromStr for MuList {
    type Err = Error;
    fn from_str(s: &str) -> Result<MuList> {
        let v = crate::scheme_args::parse_real_list("overlay-mu", s)?;
        if let Some(bad) = v.iter().find(|r| !r.value.is_finite()) {
            return Err(Error::param(
                "overlay-mu",
                s,
                format!(
                    "{} is not finite; every μ must be a finite number",
                    bad.value
                ),
            ));
        }
        Ok(MuList(v.into_iter().map(|r| r.value).collect()))
    }
}

/// What `subdiv render` draws beyond what it refines (the flags of
/// `subdiv render` beyond those of `subdiv refine`; the field names are the
/// flags' with `_` for `-`, and the Python keywords).
///
/// Deserialized (e.g. from JSON) every field is optional, defaults to
/// [`RenderOptions::default`], and takes the text its flag takes (numbers
/// also as numbers, lists also as lists); an unknown field is an error
/// that names it.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RenderOptions {
    /// Camera azimuth in degrees, in the x–y plane from +x (surfaces).
    #[serde(deserialize_with = "serde_text::number")]
    pub azimuth: f32,
    /// Camera elevation in degrees above the x–y plane (surfaces).
    #[serde(deserialize_with = "serde_text::number")]
    pub elevation: f32,
    /// Image size in pixels, `(width, height)`; as text `WxH` ([`Size`]).
    #[serde(deserialize_with = "size")]
    pub size: (u32, u32),
    /// Draw the input control net (surfaces) over the refined surface.
    pub control_net: bool,
    /// Colour the surface by height (text: `none` or `viridis`; `true`:
    /// viridis, `false`: none).
    #[serde(deserialize_with = "colormap")]
    pub colormap: Colormap,
    /// Also plot the input refined by these schemes (curves); as text
    /// `P(m,n,mu)` or `T(beta0)` ([`SchemeSpec`]), one or a list.
    #[serde(deserialize_with = "overlay")]
    pub overlay: Vec<Scheme>,
    /// Also plot the main binary scheme at these tensions (curves); as
    /// text `0,0.05,0.2` ([`MuList`]) or a list.
    #[serde(deserialize_with = "overlay_mu")]
    pub overlay_mu: Option<Vec<f64>>,
    /// Spacing `(DX, DY)` of height-field rows and columns, or `DX` of a
    /// scalar sequence's points (`DY = DX` when one number is given;
    /// [`SpacingArg`]). `None`: 1.
    #[serde(deserialize_with = "spacing")]
    pub spacing: Option<(f64, f64)>,
    /// Coordinates `(X0, Y0)` of the first row/column, or `X0` of a scalar
    /// sequence's first point (text `X0` or `X0,Y0`, [`parse_origin`]).
    /// `None`: 0.
    #[serde(deserialize_with = "origin")]
    pub origin: Option<(f64, f64)>,
    /// Also write the refined surface (.ply binary or .obj) or curve (.obj polyline).
    pub mesh: Option<PathBuf>,
    /// An extra caption line (the scheme, parameters, boundary and levels are always stated).
    #[serde(deserialize_with = "serde_text::text_opt")]
    pub title: Option<String>,
    /// Leave out the bounding-box frame and axis ticks (surfaces).
    pub no_axes: bool,
    /// The picture to write (PNG); required ([`RenderOptions::validate`]).
    pub output: PathBuf,
    /// Where the refinement reports its bands or tiles when it runs tile
    /// by tile ([`crate::progress`]; not deserialized).
    #[serde(skip)]
    pub progress: ProgressFn,
}

impl Default for RenderOptions {
    /// The defaults of `subdiv render`'s flags (the binary's flags take
    /// theirs from here), with no output path.
    fn default() -> Self {
        RenderOptions {
            azimuth: -60.0,
            elevation: 30.0,
            size: (800, 600),
            control_net: false,
            colormap: Colormap::None,
            overlay: Vec::new(),
            overlay_mu: None,
            spacing: None,
            origin: None,
            mesh: None,
            title: None,
            no_axes: false,
            output: PathBuf::new(),
            progress: ProgressFn::none(),
        }
    }
}

fn size<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<(u32, u32), D::Error> {
    serde_text::with(d, |s| s.parse::<Size>().map(Into::into))
}

fn colormap<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Colormap, D::Error> {
    serde_text::with(d, |s| match s {
        "true" => Ok(Colormap::Viridis),
        "false" => Ok(Colormap::None),
        s => s.parse(),
    })
}

fn overlay<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Vec<Scheme>, D::Error> {
    serde_text::with_each(d, |s| s.parse::<SchemeSpec>().map(|s| s.0))
}

fn overlay_mu<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<Vec<f64>>, D::Error> {
    serde_text::with_opt(d, |s| s.parse::<MuList>().map(|m| m.0))
}

fn spacing<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<(f64, f64)>, D::Error> {
    serde_text::with_opt(d, |s| s.parse::<SpacingArg>().map(|a| (a.dx, a.dy)))
}

fn origin<'de, D: Deserializer<'de>>(d: D) -> std::result::Result<Option<(f64, f64)>, D::Error> {
    serde_text::with_opt(d, parse_origin)
}

/// `X0` or `X0,Y0` (finite numbers), as `--origin` reads it (`X0` alone: `Y0 = X0`).
pub fn parse_origin(s: &str) -> Result<(f64, f64)> {
    let bad = || Error::param("origin", s, "write X0 or X0,Y0 with finite numbers");
    let v: Vec<f64> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(bad)
        })
        .collect::<Result<_>>()?;
    match v.as_slice() {
        [x] => Ok((*x, *x)),
        [x, y] => Ok((*x, *y)),
        _ => Err(bad()),
    }
}

impl RenderOptions {
    /// Camera angles from `azimuth` and `elevation`.
    pub fn angles(&self) -> ViewAngles {
        ViewAngles {
            azimuth: self.azimuth,
            elevation: self.elevation,
            ..ViewAngles::default()
        }
    }

    /// Placement of the input height field's rows and columns (`spacing`
    /// and `origin`).
    pub fn placement(&self) -> Spacing {
        let (x0, y0) = self.origin.unwrap_or((0.0, 0.0));
        let (dx, dy) = self.spacing.unwrap_or((1.0, 1.0));
        Spacing {
            x: Axis {
                origin: x0,
                step: dx,
            },
            y: Axis {
                origin: y0,
                step: dy,
            },
        }
    }

    /// Parameter axis of the input scalar sequence's points.
    pub fn curve_axis(&self) -> Axis {
        self.placement().x
    }

    /// Every extra scheme to overlay: `overlay` then `overlay_mu` applied
    /// to `main` (which must then be binary).
    pub fn overlay_schemes(&self, main: &Scheme) -> Result<Vec<Scheme>> {
        let mut out: Vec<Scheme> = self.overlay.clone();
        if let Some(mus) = &self.overlay_mu {
            let Scheme::Binary { m, n, .. } = main else {
                return Err(Error::param(
                    "overlay-mu",
                    format!("{mus:?}"),
                    "tensions μ belong to the binary scheme; use --overlay for other schemes",
                ));
            };
            for &mu in mus {
                out.push(Scheme::binary(*m, *n, mu)?);
            }
        }
        Ok(out)
    }

    /// Checks what the fields' parsers let through: the camera angles must
    /// be finite, the size at least 1×1, the spacing finite and non-zero,
    /// the origin finite, the tensions finite, and an output given.
    pub fn validate(&self) -> Result<()> {
        if self.output.as_os_str().is_empty() {
            return Err(Error::param(
                "output",
                "",
                "give the picture's path (FILE.png)",
            ));
        }
        let (w, h) = self.size;
        if w == 0 || h == 0 {
            return Err(Error::param(
                "size",
                Size::from(self.size),
                "width and height must be at least 1",
            ));
        }
        if let Some((dx, dy)) = self.spacing {
            if ![dx, dy].iter().all(|v| v.is_finite() && *v != 0.0) {
                return Err(Error::param(
                    "spacing",
                    format!("{dx},{dy}"),
                    "write DX or DX,DY with finite, non-zero numbers",
                ));
            }
        }
        if let Some((x0, y0)) = self.origin {
            if !(x0.is_finite() && y0.is_finite()) {
                return Err(Error::param(
                    "origin",
                    format!("{x0},{y0}"),
                    "write X0 or X0,Y0 with finite numbers",
                ));
            }
        }
        if let Some(bad) = self.overlay_mu.iter().flatten().find(|m| !m.is_finite()) {
            return Err(Error::param(
                "overlay-mu",
                bad,
                format!("{bad} is not finite; every μ must be a finite number"),
            ));
        }
        for (name, v) in [("azimuth", self.azimuth), ("elevation", self.elevation)] {
            if !v.is_finite() {
                return Err(Error::param(name, v, "give a finite angle in degrees"));
            }
        }
        Ok(())
    }

    /// Fails before any work unless `output` (and `mesh`) can be written.
    pub fn check_outputs(&self) -> Result<()> {
        super::output::check_writable(&self.output)?;
        if let Some(m) = &self.mesh {
            super::output::check_writable(m)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn from_json(s: &str) -> std::result::Result<RenderOptions, String> {
        serde_json::from_str(s).map_err(|e| e.to_string())
    }

    /// Keywords take the flags' text (and numbers and lists), read by the
    /// flags' parsers.
    #[test]
    fn fields_read_the_flags_text() {
        let o = from_json(
            r#"{"output": "o.png", "size": "640x480", "azimuth": "-45", "elevation": 20,
                "colormap": true, "overlay": ["P(1,1,0.1)", "T(6)"], "overlay_mu": "0, 0.05,0.2",
                "spacing": "2,3", "origin": [-1, 5], "title": 7, "no_axes": true}"#,
        )
        .unwrap();
        assert_eq!(o.size, (640, 480));
        assert_eq!((o.azimuth, o.elevation), (-45.0, 20.0));
        assert_eq!(o.colormap, Colormap::Viridis);
        assert_eq!(
            o.overlay,
            [
                Scheme::binary(1, 1, 0.1).unwrap(),
                Scheme::ternary(6.0).unwrap()
            ]
        );
        assert_eq!(o.overlay_mu, Some(vec![0.0, 0.05, 0.2]));
        assert_eq!((o.spacing, o.origin), (Some((2.0, 3.0)), Some((-1.0, 5.0))));
        assert_eq!(o.title.as_deref(), Some("7"));
        assert!(o.no_axes && !o.control_net);
        let one =
            from_json(r#"{"overlay": "T(6)", "overlay_mu": [0, "1/10"], "spacing": 2}"#).unwrap();
        assert_eq!(one.overlay, [Scheme::ternary(6.0).unwrap()]);
        assert_eq!(one.overlay_mu, Some(vec![0.0, 0.1]));
        assert_eq!(one.spacing, Some((2.0, 2.0)));
        assert_eq!(from_json("{}").unwrap(), RenderOptions::default());
        assert_eq!(
            from_json(r#"{"colormap": false, "mesh": null}"#).unwrap(),
            RenderOptions::default()
        );
    }

    /// Unknown fields are named; bad values fail with the flag parsers' messages.
    #[test]
    fn errors_name_the_field_or_the_parameter() {
        let e = from_json(r#"{"sise": "1x1"}"#).unwrap_err();
        assert!(
            e.contains("unknown field `sise`") && e.contains("`size`"),
            "{e}"
        );
        for (json, want) in [
            (r#"{"size": "0x10"}"#, "invalid parameter size"),
            (r#"{"size": "640"}"#, "WxH"),
            (r#"{"overlay": "Q(1)"}"#, "overlay"),
            (r#"{"spacing": "0,1"}"#, "invalid parameter spacing"),
            (r#"{"colormap": "jet"}"#, "none or viridis"),
            (r#"{"overlay_mu": "0.1,nan"}"#, "not finite"),
            (r#"{"azimuth": "left"}"#, "\"left\""),
            (r#"{"progress": 1}"#, "unknown field `progress`"),
        ] {
            let e = from_json(json).unwrap_err();
            assert!(e.contains(want), "{json}: {e}");
        }
        let o = RenderOptions::default();
        assert!(o.validate().unwrap_err().to_string().contains("output"));
        let o = RenderOptions {
            output: "o.png".into(),
            size: (0, 3),
            ..RenderOptions::default()
        };
        assert!(o.validate().unwrap_err().to_string().contains("size"));
    }
}
