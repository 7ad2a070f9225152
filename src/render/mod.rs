//! Pictures and meshes of refined data: offscreen GPU renders of surfaces,
//! plots of curves, PLY/OBJ export, and the papers' figures.
//!
//! - [`surface`]: a wgpu render pipeline draws a refined grid (CPU data or an
//!   existing GPU buffer of packed f32, read in place) as a lit,
//!   depth-tested, 4× MSAA surface with normals computed on the GPU;
//!   [`camera`] frames it with glam; [`annotate`] adds captions, axis ticks
//!   and a colour bar.
//! - [`plot`]: curve plots (control polygon and refined curves, axes, ticks,
//!   legend) with plotters and the bundled DejaVu Sans (no system fonts).
//! - [`mesh`]: binary PLY and OBJ surfaces with normals, OBJ polylines.
//! - [`figures`]: paper 000 Fig. 1 and 6–8 and paper 002's shape examples
//!   ([`shape`] has the paper's conditions).
//! - [`options`] and [`job`]: what `subdiv render` draws ([`RenderOptions`],
//!   filled by the binary from its flags and by Python from keywords) and
//!   the calls that draw it.
//!
//! [`limits`] bounds a picture's memory before any work: surfaces are drawn
//! on the GPU in strips of rows, and a picture too large for the CPU side is
//! refused with the largest size that fits.
//!
//! Rendering needs a GPU adapter (lavapipe will do); plots and meshes do not.
//! Every file is checked for writability before work starts and written
//! atomically ([`output`]).

pub mod annotate;
pub mod camera;
pub mod colormap;
pub mod device;
mod door;
pub mod figures;
mod figures_shape;
mod gpu;
pub mod job;
pub mod limits;
pub mod mesh;
pub mod options;
pub mod output;
pub mod placement;
pub mod plot;
pub mod plot_layout;
mod plot_legend;
mod plot_spec;
pub mod readback;
pub mod shape;
pub mod surface;
pub mod text;

pub use annotate::Decorations;
pub use camera::{Aspect, Bounds, Camera, ViewAngles};
pub use colormap::Colormap;
pub use device::{open_headless, Headless};
pub use figures::{render_figures, Figure};
pub use options::RenderOptions;
pub use placement::{Axis, Spacing};
pub use surface::{GridBuffer, Rendered, SurfaceOptions, SurfaceRenderer, SurfaceSource};
