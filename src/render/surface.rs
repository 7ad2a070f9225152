//! Offscreen rendering of refined grids as lit surfaces.
//!
//! The grid is read where it lies: a GPU storage buffer of packed f32
//! (rows × cols × dim, row-major, components interleaved) — the form the GPU
//! refiner leaves it in — or CPU data uploaded once into such a buffer. Two
//! compute kernels find its bounding box (8 floats read back, to frame the
//! camera) and write world positions and normals; the render pass draws two
//! triangles per cell from that buffer with 4× MSAA and a depth buffer, plus
//! optional overlay lines, and resolves into the texture that is read back.
//!
//! `dim` 1 is a height field placed by [`Spacing`], `dim` 2 a flat grid of
//! (x, y) points, `dim` 3 a grid of 3D points.

use super::annotate::{decorate, Decorations};
use super::camera::{Aspect, Bounds, Camera, ViewAngles};
use super::colormap::{Colormap, FRAME_COLOR, NET_COLOR};
use super::gpu::{self, Frame, GridParams, LineFrame, LineVertex, Pipelines};
pub use super::gpu::{lambert, AMBIENT, FILL_LIGHT, FILL_WEIGHT, KEY_LIGHT, KEY_WEIGHT};
use super::limits::{self, PictureKind};
use super::placement::Spacing;
use super::readback::{read_buffer, read_texture};
use crate::data::Grid;
use crate::error::{Error, Result};
use glam::{Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

/// A refined grid already on the GPU.
#[derive(Debug, Clone, Copy)]
pub struct GridBuffer<'a> {
    /// Packed f32, `rows * cols * dim` values from offset 0; needs STORAGE usage.
    pub buffer: &'a wgpu::Buffer,
    /// Rows (array axis 0).
    pub rows: usize,
    /// Columns.
    pub cols: usize,
    /// Components per point, 1..=3.
    pub dim: usize,
}

/// The grid to draw.
#[derive(Debug, Clone, Copy)]
pub enum SurfaceSource<'a> {
    /// CPU data (uploaded as f32).
    Cpu(&'a Grid),
    /// Data already in a GPU buffer: nothing goes through the CPU.
    Gpu(GridBuffer<'a>),
}

/// How to draw a surface.
#[derive(Debug, Clone, PartialEq)]
pub struct SurfaceOptions {
    /// Image width and height in pixels.
    pub size: (u32, u32),
    /// Camera direction and field of view.
    pub angles: ViewAngles,
    /// Axis scaling; `None` picks [`SurfaceOptions::auto_aspect`].
    pub aspect: Option<Aspect>,
    /// x/y placement of height-field (dim 1) data.
    pub spacing: Spacing,
    /// Flat colour or colour map by height.
    pub colormap: Colormap,
    /// Heights mapped to the ends of the colour map; `None`: the surface's own
    /// range (fix it to compare several pictures).
    pub z_range: Option<(f32, f32)>,
    /// The control net drawn over the surface as lines, with its own spacing
    /// (used when its dim is 1).
    pub control_net: Option<(Grid, Spacing)>,
    /// Draw the bounding box's twelve edges in grey.
    pub frame_box: bool,
    /// Caption, axis ticks and colour bar drawn over the picture.
    pub decorations: Decorations,
    /// Pixels kept free of the surface at (left, top, right, bottom); `None`
    /// makes room for the decorations.
    pub margins: Option<[f32; 4]>,
    /// Bound on the picture's modelled CPU memory; `None`:
    /// [`limits::MAX_PICTURE_BYTES`]. A larger picture is refused before any work.
    pub memory_budget: Option<u64>,
    /// Rows per GPU strip; `None` picks the most that fit
    /// [`limits::STRIP_BYTES`] (see [`limits::strip_rows`]).
    pub strip_rows: Option<u32>,
}

impl Default for SurfaceOptions {
    fn default() -> Self {
        SurfaceOptions {
            size: (800, 600),
            angles: ViewAngles::default(),
            aspect: None,
            spacing: Spacing::default(),
            colormap: Colormap::None,
            z_range: None,
            control_net: None,
            frame_box: true,
            decorations: Decorations::default(),
            margins: None,
            memory_budget: None,
            strip_rows: None,
        }
    }
}

impl SurfaceOptions {
    /// Height fields get a box of matplotlib-like proportions (x:y as the data,
    /// height 0.6 of the longer side) so small heights over a wide domain
    /// still show their shape; point grids keep their true geometry.
    pub fn auto_aspect(dim: usize, bounds: &Bounds) -> Aspect {
        if dim == 1 {
            let s = bounds.max - bounds.min;
            let (sx, sy) = (s.x.abs().max(1e-30), s.y.abs().max(1e-30));
            let m = sx.max(sy);
            Aspect::Box([sx / m, sy / m, 0.6])
        } else {
            Aspect::Equal
        }
    }
}

/// A rendered surface: the image and the camera that made it (so callers can
/// project data points to pixels, e.g. for labels or checks).
#[derive(Debug, Clone)]
pub struct Rendered {
    /// RGBA pixels, row 0 at the top.
    pub image: image::RgbaImage,
    /// The camera used.
    pub camera: Camera,
    /// The surface's bounding box in data coordinates (the control net excluded).
    pub bounds: Bounds,
    /// The box the camera framed: the surface's and the control net's.
    pub frame_bounds: Bounds,
}

/// Draws grids with a borrowed device and queue; build once, render many.
#[derive(Debug)]
pub struct SurfaceRenderer<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    pipes: Pipelines,
}

/// The indices `0, s, 2s, …` of `n` points, and the last one unless the
/// samples must stay evenly spaced (`uniform`).
fn kept(n: usize, s: usize, uniform: bool) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).step_by(s.max(1)).collect();
    if !uniform && v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// The row and column strides `(sr, sc)` at which a `rows × cols` grid of
/// `per_point` bytes a point fits in `limit` bytes: `(1, 1)` when it fits
/// whole. The picture holds far fewer pixels than such a grid has points,
/// so the surface is drawn from every `sr`-th row and `sc`-th column, the
/// last ones included. A height field (`uniform`) keeps evenly spaced
/// samples: a stride that divides the axis's `n − 1` intervals where one
/// lies within twice the least stride that fits (the last row or column
/// is then kept), else the least stride (the last `< s` rows or columns
/// are then left out of the drawing).
fn thinning(
    rows: usize,
    cols: usize,
    per_point: u64,
    limit: u64,
    uniform: bool,
) -> Result<(usize, usize)> {
    let fits = |sr: usize, sc: usize| {
        let (r, c) = (kept(rows, sr, uniform), kept(cols, sc, uniform));
        r.len() >= 2 && c.len() >= 2 && r.len() as u64 * c.len() as u64 * per_point <= limit
    };
    // A stride of at least `s` for an axis of `n` points.
    let stride = |n: usize, s: usize| -> usize {
        if !uniform || n < 2 {
            return s;
        }
        (s..=2 * s).find(|d| (n - 1) % d == 0).unwrap_or(s)
    };
    for s in 1..=rows.max(cols) {
        let (sr, sc) = (stride(rows, s), stride(cols, s));
        if fits(sr, sc) {
            return Ok((sr, sc));
        }
        if !fits(s, s) && kept(rows, s, uniform).len() < 2 {
            break;
        }
    }
    Err(Error::Shape(format!(
        "a {rows}×{cols} surface cannot be drawn: even thinned to 2×2 points its vertices exceed the device's {limit}-byte buffer limit"
    )))
}

fn check_grid(rows: usize, cols: usize, dim: usize) -> Result<()> {
    if rows < 2 || cols < 2 {
        return Err(Error::Shape(format!(
            "a surface needs at least 2×2 points, the grid is {rows}×{cols}"
        )));
    }
    if !(1..=3).contains(&dim) {
        return Err(Error::Shape(format!(
            "a surface is drawn from 1 (height), 2 (x, y) or 3 (x, y, z) components per point, got {dim}"
        )));
    }
    Ok(())
}

impl<'a> SurfaceRenderer<'a> {
    /// Compiles the pipelines on `device`.
    pub fn new(device: &'a wgpu::Device, queue: &'a wgpu::Queue) -> Result<Self> {
        let pipes = gpu::checked(device, || Ok(Pipelines::new(device)))?;
        Ok(SurfaceRenderer {
            device,
            queue,
            pipes,
        })
    }

    /// The device and queue this renderer draws with.
    pub fn device_queue(&self) -> (&'a wgpu::Device, &'a wgpu::Queue) {
        (self.device, self.queue)
    }

    /// Fails with [`Error::TextureTooLarge`] if the device cannot hold an
    /// image of `size`, or an invalid parameter for an empty size.
    pub fn check_size(&self, size: (u32, u32)) -> Result<()> {
        check_image_size(self.device, size)
    }

    /// Renders `src` as `opts` says.
    pub fn render(&self, src: SurfaceSource<'_>, opts: &SurfaceOptions) -> Result<Rendered> {
        self.check_size(opts.size)?;
        let budget = opts.memory_budget.unwrap_or(limits::MAX_PICTURE_BYTES);
        limits::check_picture(opts.size, PictureKind::Surface, budget)?;
        let uploaded;
        let read;
        // A grid with more points than the device can bind as vertices is
        // drawn from every s-th row and column (see `thinning`).
        let per_point =
            |dim: usize| (std::mem::size_of::<gpu::Vertex>() as u64).max(dim as u64 * 4);
        let src = match src {
            SurfaceSource::Gpu(b) => {
                check_grid(b.rows, b.cols, b.dim)?;
                let need = b.rows as u64 * b.cols as u64 * per_point(b.dim);
                if need > self.binding_limit() {
                    let n = (b.rows * b.cols * b.dim) as u64;
                    let bytes = read_buffer(self.device, self.queue, b.buffer, n * 4)?;
                    let f: &[f32] =
                        bytemuck::try_cast_slice(&bytes).map_err(|e| Error::Gpu(e.to_string()))?;
                    let data = f.iter().map(|&v| v as f64).collect();
                    read = Grid::new(b.rows, b.cols, b.dim, data)?;
                    SurfaceSource::Cpu(&read)
                } else {
                    src
                }
            }
            src => src,
        };
        let thinned_opts;
        let (opts, gb) = match src {
            SurfaceSource::Cpu(g) => {
                check_grid(g.rows, g.cols, g.dim)?;
                let (sr, sc) = thinning(
                    g.rows,
                    g.cols,
                    per_point(g.dim),
                    self.binding_limit(),
                    g.dim == 1,
                )?;
                let rows = kept(g.rows, sr, g.dim == 1);
                let cols = kept(g.cols, sc, g.dim == 1);
                let mut f: Vec<f32> = Vec::with_capacity(rows.len() * cols.len() * g.dim);
                for &i in &rows {
                    for &j in &cols {
                        let at = (i * g.cols + j) * g.dim;
                        f.extend(g.data[at..at + g.dim].iter().map(|&v| v as f32));
                    }
                }
                let opts = if (sr, sc) == (1, 1) {
                    opts
                } else {
                    let mut o = opts.clone();
                    o.spacing.x.step *= sr as f64;
                    o.spacing.y.step *= sc as f64;
                    thinned_opts = o;
                    &thinned_opts
                };
                self.check_binding(f.len() as u64 * 4)?;
                uploaded = self
                    .device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("grid (uploaded)"),
                        contents: bytemuck::cast_slice(&f),
                        usage: wgpu::BufferUsages::STORAGE,
                    });
                let gb = GridBuffer {
                    buffer: &uploaded,
                    rows: rows.len(),
                    cols: cols.len(),
                    dim: g.dim,
                };
                (opts, gb)
            }
            SurfaceSource::Gpu(b) => (opts, b),
        };
        gpu::checked(self.device, || self.render_buffer(gb, opts))
    }

    /// The most bytes one storage buffer of this device may bind.
    fn binding_limit(&self) -> u64 {
        let l = self.device.limits();
        l.max_storage_buffer_binding_size.min(l.max_buffer_size)
    }

    fn check_binding(&self, bytes: u64) -> Result<()> {
        let limit = self.binding_limit();
        if bytes > limit {
            return Err(Error::DeviceLimit {
                limit_name: "max_storage_buffer_binding_size".into(),
                requested: bytes,
                limit,
            });
        }
        Ok(())
    }

    fn render_buffer(&self, g: GridBuffer<'_>, opts: &SurfaceOptions) -> Result<Rendered> {
        check_grid(g.rows, g.cols, g.dim)?;
        let count = g.rows as u64 * g.cols as u64;
        let need = count * g.dim as u64 * 4;
        if g.buffer.size() < need {
            return Err(Error::Shape(format!(
                "the grid buffer holds {} bytes, a {}×{}×{} grid of f32 needs {need}",
                g.buffer.size(),
                g.rows,
                g.cols,
                g.dim
            )));
        }
        self.check_binding(need)?;
        self.check_binding(count * std::mem::size_of::<gpu::Vertex>() as u64)?;
        let tris = (g.rows as u64 - 1) * (g.cols as u64 - 1) * 6;
        if count * g.dim as u64 >= u32::MAX as u64 || tris >= u32::MAX as u64 {
            return Err(Error::Shape(format!(
                "a {}×{} grid is too large to draw in one pass",
                g.rows, g.cols
            )));
        }
        let d = self.device;
        let mut params = GridParams::new(g.rows as u32, g.cols as u32, g.dim as u32, &opts.spacing);

        let bounds = self.bounds(g.buffer, &params)?;
        let net = opts
            .control_net
            .as_ref()
            .map(|(n, s)| net_points(n, s))
            .transpose()?;
        let all = match &net {
            Some(pts) => Bounds::of(pts.iter().copied().chain([bounds.min, bounds.max])),
            None => bounds,
        };
        let aspect = opts
            .aspect
            .unwrap_or_else(|| SurfaceOptions::auto_aspect(g.dim, &all));
        let margins = opts
            .margins
            .unwrap_or_else(|| opts.decorations.margins(opts.size.1));
        let cam = Camera::frame(&all, aspect, opts.angles, opts.size, margins);

        params.scale = cam.model.scale.extend(0.0).into();
        params.offset = cam.model.offset.extend(0.0).into();
        let (z0, z1) = opts.z_range.unwrap_or((bounds.min.z, bounds.max.z));
        let zspan = z1 - z0;
        params.zrange = [z0, if zspan > 0.0 { 1.0 / zspan } else { 0.0 }, 0.0, 0.0];
        let vbuf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("surface vertices"),
            size: count * std::mem::size_of::<gpu::Vertex>() as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let pbuf = uniform(d, "grid params", bytemuck::bytes_of(&params));
        let vbg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("vertices"),
            layout: &self.pipes.vertices.get_bind_group_layout(0),
            entries: &[entry(0, g.buffer), entry(1, &pbuf), entry(2, &vbuf)],
        });

        let frame = Frame::new(&cam, opts.colormap, g.cols as u32);
        let mut lines = Vec::new();
        if opts.frame_box {
            box_lines(&all, &cam, &mut lines);
        }
        if let Some((n, _)) = &opts.control_net {
            net_lines(n, net.as_deref().unwrap_or(&[]), &cam, &mut lines);
        }
        let lbuf = (!lines.is_empty()).then(|| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("lines"),
                contents: bytemuck::cast_slice(&lines),
                usage: wgpu::BufferUsages::STORAGE,
            })
        });

        // The vertices once, then the picture in strips of whole rows, each
        // drawn with the projection narrowed to its rows (see `strip_matrix`).
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut cp = enc.begin_compute_pass(&Default::default());
            cp.set_pipeline(&self.pipes.vertices);
            cp.set_bind_group(0, &vbg, &[]);
            cp.dispatch_workgroups((g.cols as u32).div_ceil(8), (g.rows as u32).div_ceil(8), 1);
        }
        self.queue.submit([enc.finish()]);
        let (w, h) = opts.size;
        let limit = d.limits().max_texture_dimension_2d;
        let sh = opts
            .strip_rows
            .unwrap_or_else(|| limits::strip_rows(w, h, limit))
            .clamp(1, h.min(limit));
        let targets = gpu::Targets::new(d, w, sh);
        let mut image = image::RgbaImage::new(w, h);
        let row_bytes = w as usize * 4;
        let mut y0 = 0;
        while y0 < h {
            let strip = strip_matrix(y0, sh, h);
            let mut f = frame;
            f.view_proj = (strip * cam.view_proj()).to_cols_array_2d();
            let fbuf = uniform(d, "frame", bytemuck::bytes_of(&f));
            let sbg = d.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("surface"),
                layout: &self.pipes.surface.get_bind_group_layout(0),
                entries: &[entry(0, &vbuf), entry(1, &fbuf)],
            });
            let line_bg = lbuf.as_ref().map(|lbuf| {
                let lf = LineFrame {
                    view_proj: (strip * cam.view_proj()).to_cols_array_2d(),
                    bias: [2e-3, 0.0, 0.0, 0.0],
                };
                let lfbuf = uniform(d, "line frame", bytemuck::bytes_of(&lf));
                d.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("lines"),
                    layout: &self.pipes.lines.get_bind_group_layout(0),
                    entries: &[entry(0, lbuf), entry(1, &lfbuf)],
                })
            });
            let mut enc = d.create_command_encoder(&Default::default());
            {
                let mut rp = targets.begin(&mut enc);
                rp.set_pipeline(&self.pipes.surface);
                rp.set_bind_group(0, &sbg, &[]);
                rp.draw(0..tris as u32, 0..1);
                if let Some(bg) = &line_bg {
                    rp.set_pipeline(&self.pipes.lines);
                    rp.set_bind_group(0, bg, &[]);
                    rp.draw(0..lines.len() as u32, 0..1);
                }
            }
            self.queue.submit([enc.finish()]);
            let part = read_texture(d, self.queue, &targets.resolve, w, sh)?;
            // The last strip may reach past the bottom: keep the rows inside.
            let rows = sh.min(h - y0) as usize;
            let at = y0 as usize * row_bytes;
            image.as_mut()[at..at + rows * row_bytes]
                .copy_from_slice(&part.as_raw()[..rows * row_bytes]);
            y0 += sh;
        }
        let bar = (opts.decorations.colorbar && opts.colormap == Colormap::Viridis)
            .then_some((z0 as f64, z1 as f64));
        decorate(&mut image, &cam, &all, &opts.decorations, bar)?;
        Ok(Rendered {
            image,
            camera: cam,
            bounds,
            frame_bounds: all,
        })
    }

    /// The data-space bounding box of the grid, computed on the GPU.
    fn bounds(&self, grid: &wgpu::Buffer, params: &GridParams) -> Result<Bounds> {
        let d = self.device;
        let out = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bounds"),
            size: 32,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let pbuf = uniform(d, "grid params", bytemuck::bytes_of(params));
        let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("bounds"),
            layout: &self.pipes.bounds.get_bind_group_layout(0),
            entries: &[entry(0, grid), entry(1, &pbuf), entry(2, &out)],
        });
        let mut enc = d.create_command_encoder(&Default::default());
        {
            let mut cp = enc.begin_compute_pass(&Default::default());
            cp.set_pipeline(&self.pipes.bounds);
            cp.set_bind_group(0, &bg, &[]);
            cp.dispatch_workgroups(1, 1, 1);
        }
        self.queue.submit([enc.finish()]);
        let bytes = read_buffer(d, self.queue, &out, 32)?;
        let v: &[f32] = bytemuck::cast_slice(&bytes);
        let b = Bounds {
            min: Vec3::new(v[0], v[1], v[2]),
            max: Vec3::new(v[4], v[5], v[6]),
        };
        if v[7] > 0.0 {
            return Err(Error::NonFinite {
                location: format!("the grid to render ({} of its points)", v[7]),
                value: "NaN or infinity".into(),
            });
        }
        if !(b.min.is_finite() && b.max.is_finite()) || b.min.cmpgt(b.max).any() {
            return Err(Error::NonFinite {
                location: "the grid to render (its bounding box is not finite)".into(),
                value: format!("{:?}..{:?}", b.min, b.max),
            });
        }
        Ok(b)
    }
}

/// The clip-space map that shows rows `y0 .. y0 + rows` of an image `height`
/// rows tall on a target `rows` tall: NDC y is scaled by `height / rows`
/// about the strip's centre, x, z and w are kept, so each pixel of the strip
/// samples the same scene point as in the whole picture. One strip of the
/// whole height is the identity.
fn strip_matrix(y0: u32, rows: u32, height: u32) -> Mat4 {
    if y0 == 0 && rows == height {
        return Mat4::IDENTITY;
    }
    let (h, r) = (height as f32, rows as f32);
    let s = h / r;
    let centre = 1.0 - (2.0 * y0 as f32 + r) / h;
    Mat4::from_cols(
        Vec4::X,
        Vec4::new(0.0, s, 0.0, 0.0),
        Vec4::Z,
        Vec4::new(0.0, -s * centre, 0.0, 1.0),
    )
}

/// [`Error::TextureTooLarge`] unless `device` can hold an image of `size`.
pub fn check_image_size(device: &wgpu::Device, size: (u32, u32)) -> Result<()> {
    limits::check_not_empty(size)?;
    let (w, h) = size;
    let limit = device.limits().max_texture_dimension_2d;
    if w > limit || h > limit {
        return Err(Error::TextureTooLarge {
            width: w,
            height: h,
            limit,
        });
    }
    Ok(())
}

fn uniform(d: &wgpu::Device, label: &str, bytes: &[u8]) -> wgpu::Buffer {
    d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytes,
        usage: wgpu::BufferUsages::UNIFORM,
    })
}

fn entry(binding: u32, buf: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buf.as_entire_binding(),
    }
}

/// The control net's points in data space, as the shader would place them.
fn net_points(net: &Grid, s: &Spacing) -> Result<Vec<Vec3>> {
    check_grid(net.rows.max(2), net.cols.max(2), net.dim)?;
    let mut pts = Vec::with_capacity(net.rows * net.cols);
    for r in 0..net.rows {
        for c in 0..net.cols {
            let p = net.point(r, c);
            pts.push(match net.dim {
                1 => Vec3::new(s.x.at(r) as f32, s.y.at(c) as f32, p[0] as f32),
                2 => Vec3::new(p[0] as f32, p[1] as f32, 0.0),
                _ => Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32),
            });
        }
    }
    Ok(pts)
}

fn push_segment(out: &mut Vec<LineVertex>, cam: &Camera, a: Vec3, b: Vec3, color: [f32; 3]) {
    let c = [color[0], color[1], color[2], 1.0];
    for p in [a, b] {
        out.push(LineVertex {
            pos: cam.model.apply(p).extend(1.0).into(),
            color: c,
        });
    }
}

/// Rows and columns of the net as segments, plus a small cross at each point.
fn net_lines(net: &Grid, pts: &[Vec3], cam: &Camera, out: &mut Vec<LineVertex>) {
    let at = |r: usize, c: usize| pts[r * net.cols + c];
    for r in 0..net.rows {
        for c in 0..net.cols {
            if c + 1 < net.cols {
                push_segment(out, cam, at(r, c), at(r, c + 1), NET_COLOR);
            }
            if r + 1 < net.rows {
                push_segment(out, cam, at(r, c), at(r + 1, c), NET_COLOR);
            }
        }
    }
    // Crosses sized in world units (2% of the box), mapped back to data space.
    let s = 0.02 / cam.model.scale;
    for &p in pts {
        for axis in [Vec3::X, Vec3::Y, Vec3::Z] {
            let d = axis * s;
            push_segment(out, cam, p - d, p + d, NET_COLOR);
        }
    }
}

fn box_lines(b: &Bounds, cam: &Camera, out: &mut Vec<LineVertex>) {
    let c = b.corners();
    // Corner k has bit 0 = x max, bit 1 = y max, bit 2 = z max: edges join corners one bit apart.
    for i in 0..8usize {
        for bit in [1usize, 2, 4] {
            if i & bit == 0 {
                push_segment(out, cam, c[i], c[i | bit], FRAME_COLOR);
            }
        }
    }
}
