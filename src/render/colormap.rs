//! Colours: the viridis colormap and the palette of plots and renders.
//!
//! Viridis (van der Walt & Smith, CC0) is sampled at nine evenly spaced stops
//! and interpolated linearly: close enough to the real map for figures, and
//! the same table feeds the GPU shader and the CPU-drawn colour bar.

/// Nine viridis stops, sRGB in [0, 1], from t = 0 to t = 1.
pub const VIRIDIS: [[f32; 3]; 9] = [
    [0.267, 0.005, 0.329],
    [0.283, 0.141, 0.458],
    [0.230, 0.322, 0.546],
    [0.173, 0.449, 0.558],
    [0.128, 0.567, 0.551],
    [0.158, 0.684, 0.502],
    [0.369, 0.789, 0.383],
    [0.678, 0.864, 0.190],
    [0.993, 0.906, 0.144],
];

/// Colour of a surface coloured by height.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Colormap {
    /// One flat colour ([`SURFACE_COLOR`]).
    #[default]
    None,
    /// Viridis, from the lowest height (dark blue) to the highest (yellow).
    Viridis,
}

impl std::str::FromStr for Colormap {
    type Err = crate::error::Error;
    fn from_str(s: &str) -> crate::error::Result<Self> {
        match s {
            "none" => Ok(Colormap::None),
            "viridis" => Ok(Colormap::Viridis),
            _ => Err(crate::error::Error::param(
                "colormap",
                s,
                "use none or viridis",
            )),
        }
    }
}

impl std::fmt::Display for Colormap {
    /// `none` or `viridis`, as [`std::str::FromStr`] reads them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Colormap::None => "none",
            Colormap::Viridis => "viridis",
        })
    }
}

/// Viridis at `t` ∈ [0, 1] (clamped), sRGB in [0, 1].
pub fn viridis(t: f32) -> [f32; 3] {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * 8.0;
    let i = (x.floor() as usize).min(7);
    let f = x - i as f32;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    [
        a[0] + (b[0] - a[0]) * f,
        a[1] + (b[1] - a[1]) * f,
        a[2] + (b[2] - a[2]) * f,
    ]
}

/// The flat surface colour (a muted steel blue), sRGB in [0, 1].
pub const SURFACE_COLOR: [f32; 3] = [0.62, 0.75, 0.92];

/// Background of renders and plots: white, as in a paper.
pub const BACKGROUND: [u8; 3] = [255, 255, 255];

/// Colour of the control-net overlay (dark red).
pub const NET_COLOR: [f32; 3] = [0.75, 0.10, 0.10];

/// Colour of the bounding-box frame (light grey).
pub const FRAME_COLOR: [f32; 3] = [0.62, 0.62, 0.62];

/// Line colours of plotted series, in order (Tableau 10, colour-blind safe).
pub const SERIES: [[u8; 3]; 8] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];
