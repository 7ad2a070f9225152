//! The render-specific flags of `subdiv render`, to be flattened beside the
//! refine flags (scheme, levels, boundary, input, grid) by the binary.
//!
//! Overlays: `--overlay SCHEME` (repeatable) draws the same input refined by
//! further schemes in the same picture, written as the papers write them:
//! `P(m,n,mu)` for the binary family, `T(beta0)` for the ternary scheme (e.g.
//! `--overlay 'P(1,1,0.1)' --overlay 'T(6)'`); `--overlay-mu 0,0.05,0.2`
//! repeats the main binary scheme at further tensions. Overlays apply to
//! curve plots; surfaces are one per picture.

use super::camera::ViewAngles;
use super::colormap::Colormap;
use super::placement::{Axis, Spacing};
use crate::error::{Error, Result};
use crate::scheme::Scheme;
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

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}x{}", self.width, self.height)
    }
}

/// `DX` or `DX,DY` (finite, non-zero).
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

/// The flags of `subdiv render` beyond those of `subdiv refine`.
#[derive(Debug, Clone, PartialEq, clap::Args)]
pub struct RenderArgs {
    /// Camera azimuth in degrees, in the x–y plane from +x (surfaces).
    #[arg(long, default_value_t = -60.0, allow_negative_numbers = true)]
    pub azimuth: f32,
    /// Camera elevation in degrees above the x–y plane (surfaces).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true)]
    pub elevation: f32,
    /// Image size in pixels, WxH.
    #[arg(long, default_value = "800x600", value_parser = clap::value_parser!(Size))]
    pub size: Size,
    /// Draw the input control net (surfaces) over the refined surface.
    #[arg(long)]
    pub control_net: bool,
    /// Colour the surface by height: none or viridis (the flag alone: viridis).
    #[arg(long, default_value = "none", num_args = 0..=1, default_missing_value = "viridis", value_parser = clap::value_parser!(Colormap))]
    pub colormap: Colormap,
    /// Also plot the input refined by this scheme, P(m,n,mu) or T(beta0); repeatable (curves).
    #[arg(long, value_name = "SCHEME", value_parser = clap::value_parser!(SchemeSpec))]
    pub overlay: Vec<SchemeSpec>,
    /// Also plot the main binary scheme at these tensions, e.g. 0,0.05,0.2 (curves).
    #[arg(long, value_name = "MU,...", value_parser = clap::value_parser!(MuList))]
    pub overlay_mu: Option<MuList>,
    /// Spacing of height-field rows and columns (DX,DY), or of a scalar sequence's points (DX).
    #[arg(long, value_name = "DX,DY", value_parser = clap::value_parser!(SpacingArg))]
    pub spacing: Option<SpacingArg>,
    /// Coordinates of the first row/column (X0,Y0), or of a scalar sequence's first point (X0).
    #[arg(long, value_name = "X0,Y0", value_parser = parse_origin, allow_hyphen_values = true)]
    pub origin: Option<(f64, f64)>,
    /// Also write the refined surface (.ply binary or .obj) or curve (.obj polyline).
    #[arg(long, value_name = "FILE")]
    pub mesh: Option<PathBuf>,
    /// An extra caption line (the scheme, parameters, boundary and levels are always stated).
    #[arg(long)]
    pub title: Option<String>,
    /// Leave out the bounding-box frame and axis ticks (surfaces).
    #[arg(long)]
    pub no_axes: bool,
    /// The picture to write (PNG).
    #[arg(long, value_name = "FILE.png")]
    pub output: PathBuf,
}

fn parse_origin(s: &str) -> Result<(f64, f64)> {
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

impl RenderArgs {
    /// Camera angles from `--azimuth` and `--elevation`.
    pub fn angles(&self) -> ViewAngles {
        ViewAngles {
            azimuth: self.azimuth,
            elevation: self.elevation,
            ..ViewAngles::default()
        }
    }

    /// `--size` as a tuple.
    pub fn size(&self) -> (u32, u32) {
        (self.size.width, self.size.height)
    }

    /// Placement of the input height field's rows and columns.
    pub fn spacing(&self) -> Spacing {
        let (x0, y0) = self.origin.unwrap_or((0.0, 0.0));
        let (dx, dy) = self.spacing.map_or((1.0, 1.0), |s| (s.dx, s.dy));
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
        self.spacing().x
    }

    /// Every extra scheme to overlay: `--overlay` then `--overlay-mu` applied
    /// to `main` (which must then be binary).
    pub fn overlay_schemes(&self, main: &Scheme) -> Result<Vec<Scheme>> {
        let mut out: Vec<Scheme> = self.overlay.iter().map(|s| s.0.clone()).collect();
        if let Some(MuList(mus)) = &self.overlay_mu {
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

    /// Checks the arguments that clap's parsers let through: the camera
    /// angles must be finite.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [("azimuth", self.azimuth), ("elevation", self.elevation)] {
            if !v.is_finite() {
                return Err(Error::param(name, v, "give a finite angle in degrees"));
            }
        }
        Ok(())
    }

    /// Fails before any work unless `--output` (and `--mesh`) can be written.
    pub fn check_outputs(&self) -> Result<()> {
        super::output::check_writable(&self.output)?;
        if let Some(m) = &self.mesh {
            super::output::check_writable(m)?;
        }
        Ok(())
    }
}
