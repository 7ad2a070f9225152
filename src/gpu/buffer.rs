//! [`GpuBuffer`]: a refined level that stays on the GPU.

use super::context::{GpuContext, Scopes};
use super::pass::Shape;
use crate::data::{Curve, Grid};
use crate::error::{Error, Result};

/// One level of a refinement, left on the GPU: f32 values, the `dim`
/// components of a point interleaved, grids row-major — the layout of
/// [`Curve::data`] and [`Grid::data`].
///
/// The wgpu buffer has `STORAGE | VERTEX | COPY_SRC | COPY_DST` usage so a
/// renderer can draw from it directly; it may be larger than the level
/// (ping-pong buffers are sized for the largest level they hold), so use
/// [`GpuBuffer::byte_len`], not the buffer's size.
#[derive(Debug, Clone)]
pub struct GpuBuffer {
    buffer: wgpu::Buffer,
    shape: Shape,
    dim: usize,
    level: usize,
}

impl GpuBuffer {
    pub(crate) fn new(buffer: wgpu::Buffer, shape: Shape, dim: usize, level: usize) -> Self {
        GpuBuffer {
            buffer,
            shape,
            dim,
            level,
        }
    }

    /// The wgpu buffer.
    pub fn raw(&self) -> &wgpu::Buffer {
        &self.buffer
    }

    /// The level's extent.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Components per point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Which level this is (0: the input).
    pub fn level(&self) -> usize {
        self.level
    }

    /// f32 values in the level (points × components).
    pub fn values(&self) -> u64 {
        (self.shape.points() * self.dim) as u64
    }

    /// Bytes of the level, from offset 0 of [`GpuBuffer::raw`].
    pub fn byte_len(&self) -> u64 {
        self.values() * 4
    }

    /// Copies the level back to the host.
    pub async fn download_async(&self, ctx: &GpuContext) -> Result<Vec<f32>> {
        ctx.health()?;
        let device = ctx.device();
        let scopes = Scopes::push(device);
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(&format!("subdiv level {} readback", self.level)),
            size: self.byte_len(),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("subdiv download"),
        });
        enc.copy_buffer_to_buffer(&self.buffer, 0, &readback, 0, self.byte_len());
        ctx.queue().submit([enc.finish()]);
        scopes.pop("downloading a level").await?;
        ctx.read_f32(&readback, self.values()).await
    }

    /// Blocking [`GpuBuffer::download_async`].
    pub fn download(&self, ctx: &GpuContext) -> Result<Vec<f32>> {
        pollster::block_on(self.download_async(ctx))
    }

    /// Downloads a curve level as a [`Curve`] (f64).
    pub fn to_curve(&self, ctx: &GpuContext) -> Result<Curve> {
        match self.shape {
            Shape::Curve(_) => Ok(Curve {
                dim: self.dim,
                data: widen(&self.download(ctx)?),
            }),
            Shape::Grid(..) => Err(Error::Shape(
                "this GPU buffer holds a grid, not a curve".into(),
            )),
        }
    }

    /// Downloads a grid level as a [`Grid`] (f64).
    pub fn to_grid(&self, ctx: &GpuContext) -> Result<Grid> {
        match self.shape {
            Shape::Grid(rows, cols) => Ok(Grid {
                rows,
                cols,
                dim: self.dim,
                data: widen(&self.download(ctx)?),
            }),
            Shape::Curve(_) => Err(Error::Shape(
                "this GPU buffer holds a curve, not a grid".into(),
            )),
        }
    }
}

pub(crate) fn widen(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| f64::from(x)).collect()
}
