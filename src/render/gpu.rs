//! The renderer's GPU objects: shaders, pipelines, uniform layouts, targets,
//! and error capture (wgpu reports validation errors asynchronously; they are
//! turned into [`Error::Gpu`] instead of the default panic).

use super::camera::Camera;
use super::colormap::{Colormap, SURFACE_COLOR, VIRIDIS};
use super::placement::Spacing;
use crate::error::{Error, Result};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// View-space direction towards the key light (up, left, towards the viewer).
pub const KEY_LIGHT: [f32; 3] = [-0.35, 0.55, 0.76];
/// Weight of the key light.
pub const KEY_WEIGHT: f32 = 0.65;
/// View-space direction towards the fill light (right, slightly below).
pub const FILL_LIGHT: [f32; 3] = [0.6, -0.25, 0.45];
/// Weight of the fill light.
pub const FILL_WEIGHT: f32 = 0.3;
/// Ambient weight.
pub const AMBIENT: f32 = 0.3;

/// The shade factor of a surface whose view-space unit normal is `n`
/// (two-sided: `n` is the normal facing the camera): what the fragment shader
/// multiplies the base colour by before clamping to 1.
pub fn lambert(n: Vec3) -> f32 {
    let k = Vec3::from(KEY_LIGHT).normalize();
    let f = Vec3::from(FILL_LIGHT).normalize();
    AMBIENT + KEY_WEIGHT * n.dot(k).max(0.0) + FILL_WEIGHT * n.dot(f).max(0.0)
}

/// The flat colour and colour-map table as the shader's uniform wants them.
pub(crate) fn base_color(cm: Colormap) -> [f32; 4] {
    match cm {
        Colormap::None => [SURFACE_COLOR[0], SURFACE_COLOR[1], SURFACE_COLOR[2], 0.0],
        Colormap::Viridis => [0.0, 0.0, 0.0, 1.0],
    }
}

/// The viridis table as uniform rows.
pub(crate) fn cmap_table() -> [[f32; 4]; 9] {
    VIRIDIS.map(|c| [c[0], c[1], c[2], 1.0])
}

/// Samples per pixel of the render targets.
pub const MSAA: u32 = 4;
/// Colour format of the targets: plain unorm, so shader values are the PNG's.
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

const BOUNDS_WGSL: &str = include_str!("../../shaders/render_bounds.wgsl");
const VERTICES_WGSL: &str = include_str!("../../shaders/render_vertices.wgsl");
const SURFACE_WGSL: &str = include_str!("../../shaders/render_surface.wgsl");
const LINES_WGSL: &str = include_str!("../../shaders/render_lines.wgsl");

/// Runs `f` with validation and out-of-memory errors captured; the first one
/// becomes [`Error::Gpu`].
pub(crate) fn checked<T>(device: &wgpu::Device, f: impl FnOnce() -> Result<T>) -> Result<T> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let val = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let out = f();
    let v = pollster::block_on(val.pop());
    let o = pollster::block_on(oom.pop());
    if let Some(e) = v.or(o) {
        return Err(Error::Gpu(e.to_string()));
    }
    out
}

/// Mirror of `GridParams` in render_grid_common.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct GridParams {
    pub rows: u32,
    pub cols: u32,
    pub dim: u32,
    pub count: u32,
    pub origin: [f32; 4],
    pub step: [f32; 4],
    pub scale: [f32; 4],
    pub offset: [f32; 4],
    pub zrange: [f32; 4],
}

impl GridParams {
    pub fn new(rows: u32, cols: u32, dim: u32, s: &Spacing) -> Self {
        GridParams {
            rows,
            cols,
            dim,
            count: rows * cols,
            origin: [s.x.origin as f32, s.y.origin as f32, 0.0, 0.0],
            step: [s.x.step as f32, s.y.step as f32, 0.0, 0.0],
            scale: [1.0; 4],
            offset: [0.0; 4],
            zrange: [0.0; 4],
        }
    }
}

/// Mirror of `Vertex` in render_vertices.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct Vertex {
    pub pos: [f32; 4],
    pub nrm: [f32; 4],
}

/// Mirror of `Frame` in render_surface.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct Frame {
    pub view_proj: [[f32; 4]; 4],
    pub view: [[f32; 4]; 4],
    pub base: [f32; 4],
    pub light0: [f32; 4],
    pub light1: [f32; 4],
    pub ambient: [f32; 4],
    pub dims: [u32; 4],
    pub cmap: [[f32; 4]; 9],
}

impl Frame {
    pub fn new(cam: &Camera, cm: Colormap, cols: u32) -> Self {
        let l = |d: [f32; 3], w: f32| Vec3::from(d).normalize().extend(w).into();
        Frame {
            view_proj: cam.view_proj().to_cols_array_2d(),
            view: cam.view.to_cols_array_2d(),
            base: base_color(cm),
            light0: l(KEY_LIGHT, KEY_WEIGHT),
            light1: l(FILL_LIGHT, FILL_WEIGHT),
            ambient: [AMBIENT, 0.0, 0.0, 0.0],
            dims: [cols, 0, 0, 0],
            cmap: cmap_table(),
        }
    }
}

/// Mirror of `LineVertex` in render_lines.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct LineVertex {
    pub pos: [f32; 4],
    pub color: [f32; 4],
}

/// Mirror of `LineFrame` in render_lines.wgsl.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(crate) struct LineFrame {
    pub view_proj: [[f32; 4]; 4],
    pub bias: [f32; 4],
}

/// The four pipelines, compiled once per renderer.
#[derive(Debug)]
pub(crate) struct Pipelines {
    pub bounds: wgpu::ComputePipeline,
    pub vertices: wgpu::ComputePipeline,
    pub surface: wgpu::RenderPipeline,
    pub lines: wgpu::RenderPipeline,
}

fn module(d: &wgpu::Device, label: &str, src: &str) -> wgpu::ShaderModule {
    d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(src.into()),
    })
}

fn compute(
    d: &wgpu::Device,
    label: &str,
    m: &wgpu::ShaderModule,
    entry: &str,
) -> wgpu::ComputePipeline {
    d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: None,
        module: m,
        entry_point: Some(entry),
        compilation_options: Default::default(),
        cache: None,
    })
}

fn render(
    d: &wgpu::Device,
    label: &str,
    m: &wgpu::ShaderModule,
    topology: wgpu::PrimitiveTopology,
) -> wgpu::RenderPipeline {
    d.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: None,
        vertex: wgpu::VertexState {
            module: m,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState {
            topology,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::LessEqual),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: MSAA,
            mask: !0,
            alpha_to_coverage_enabled: false,
        },
        fragment: Some(wgpu::FragmentState {
            module: m,
            entry_point: Some("fs_main"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format: COLOR_FORMAT,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

impl Pipelines {
    pub fn new(d: &wgpu::Device) -> Self {
        // `#import grid_common` (shaders/shared/grid_common.wgsl).
        let b = module(
            d,
            "render_bounds",
            &crate::gpu::prelude::assembled(BOUNDS_WGSL),
        );
        let v = module(
            d,
            "render_vertices",
            &crate::gpu::prelude::assembled(VERTICES_WGSL),
        );
        let s = module(d, "render_surface", SURFACE_WGSL);
        let l = module(d, "render_lines", LINES_WGSL);
        Pipelines {
            bounds: compute(d, "bounds", &b, "bounds_main"),
            vertices: compute(d, "vertices", &v, "vertices_main"),
            surface: render(d, "surface", &s, wgpu::PrimitiveTopology::TriangleList),
            lines: render(d, "lines", &l, wgpu::PrimitiveTopology::LineList),
        }
    }
}

/// The multisampled colour and depth targets and the single-sample resolve texture.
pub(crate) struct Targets {
    color: wgpu::TextureView,
    depth: wgpu::TextureView,
    resolve_view: wgpu::TextureView,
    pub resolve: wgpu::Texture,
}

impl Targets {
    pub fn new(d: &wgpu::Device, w: u32, h: u32) -> Self {
        let tex = |label, samples, format, usage| {
            d.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let ra = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let color = tex("msaa colour", MSAA, COLOR_FORMAT, ra);
        let depth = tex("msaa depth", MSAA, DEPTH_FORMAT, ra);
        let resolve = tex(
            "resolved",
            1,
            COLOR_FORMAT,
            ra | wgpu::TextureUsages::COPY_SRC,
        );
        Targets {
            color: color.create_view(&Default::default()),
            depth: depth.create_view(&Default::default()),
            resolve_view: resolve.create_view(&Default::default()),
            resolve,
        }
    }

    /// A render pass that clears to white and depth 1 and resolves into `resolve`.
    pub fn begin<'e>(&'e self, enc: &'e mut wgpu::CommandEncoder) -> wgpu::RenderPass<'e> {
        enc.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("surface"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &self.color,
                depth_slice: None,
                resolve_target: Some(&self.resolve_view),
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::WHITE),
                    store: wgpu::StoreOp::Discard,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        })
    }
}
