//! Reading results back from the GPU: buffers, and textures whose rows are
//! padded to [`wgpu::COPY_BYTES_PER_ROW_ALIGNMENT`] (256 bytes) in the copy.

use crate::error::{Error, Result};

/// Bytes per row of an RGBA8 image of `width` pixels once padded for a
/// texture-to-buffer copy.
pub fn padded_bytes_per_row(width: u32) -> u32 {
    let a = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    (width * 4).div_ceil(a) * a
}

/// Drops the padding at the end of each of `height` rows of `padded` bytes,
/// keeping `width * 4` bytes of each.
pub fn unpad_rows(data: &[u8], width: u32, height: u32, padded: u32) -> Vec<u8> {
    let (row, padded, height) = (width as usize * 4, padded as usize, height as usize);
    let mut out = Vec::with_capacity(row * height);
    for y in 0..height {
        out.extend_from_slice(&data[y * padded..y * padded + row]);
    }
    out
}

/// Waits for the device to finish everything submitted so far.
pub(crate) fn wait(device: &wgpu::Device) -> Result<()> {
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map(drop)
        .map_err(|e| Error::Gpu(format!("waiting for the GPU failed: {e}")))
}

/// Maps `buf` (MAP_READ) and copies its first `size` bytes out.
fn map_read(device: &wgpu::Device, buf: &wgpu::Buffer, size: u64) -> Result<Vec<u8>> {
    let slice = buf.slice(..size);
    let (tx, rx) = std::sync::mpsc::channel();
    slice.map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    wait(device)?;
    rx.recv()
        .map_err(|_| Error::Gpu("the read-back never completed".into()))?
        .map_err(|e| Error::Gpu(format!("cannot map the read-back buffer: {e}")))?;
    let bytes = slice
        .get_mapped_range()
        .map_err(|e| Error::Gpu(format!("cannot read the mapped buffer: {e}")))?
        .to_vec();
    buf.unmap();
    Ok(bytes)
}

/// Copies the first `size` bytes of `src` (which needs COPY_SRC) to the CPU.
pub(crate) fn read_buffer(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    src: &wgpu::Buffer,
    size: u64,
) -> Result<Vec<u8>> {
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read-back"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
    queue.submit([enc.finish()]);
    map_read(device, &staging, size)
}

/// Copies an RGBA8 texture (which needs COPY_SRC) of `width × height` to an image.
pub(crate) fn read_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    tex: &wgpu::Texture,
    width: u32,
    height: u32,
) -> Result<image::RgbaImage> {
    let padded = padded_bytes_per_row(width);
    let size = padded as u64 * height as u64;
    let staging = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("image read-back"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = device.create_command_encoder(&Default::default());
    enc.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: tex,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
    );
    queue.submit([enc.finish()]);
    let bytes = map_read(device, &staging, size)?;
    image::RgbaImage::from_raw(width, height, unpad_rows(&bytes, width, height, padded))
        .ok_or_else(|| Error::Gpu("read-back image has the wrong size".into()))
}
