//! A headless wgpu device for rendering when the caller has none.
//!
//! The renderer itself only borrows a `wgpu::Device` and `wgpu::Queue`
//! ([`super::SurfaceRenderer::new`]); this helper opens them on its own for
//! the CLI and the tests until the crate's shared GPU context provides them.

use crate::error::{Error, Result};

/// An adapter with its device and queue, opened without any window.
#[derive(Debug)]
pub struct Headless {
    /// The adapter the device was opened on.
    pub adapter: wgpu::Adapter,
    /// The logical device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl Headless {
    /// "name (backend, device type)" of the adapter, for logs.
    pub fn describe(&self) -> String {
        let i = self.adapter.get_info();
        format!("{} ({:?}, {:?})", i.name, i.backend, i.device_type)
    }
}

/// Opens the adapter the refinement context would ([`crate::gpu::GpuContext`]:
/// `WGPU_ADAPTER_NAME`, `WGPU_POWER_PREF`, `WGPU_BACKEND`) and a device
/// with that adapter's own limits, so that large images and grids are not
/// refused below what the hardware allows.
///
/// Fails with [`Error::NoRenderAdapter`] (which says how to install lavapipe)
/// when there is no adapter, or when it cannot run vertex shaders that read
/// storage buffers (the renderer draws straight from the grid's buffer).
pub fn open_headless() -> Result<Headless> {
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    // The same choice as the refinement context's, so both draw on one adapter.
    let adapter = pollster::block_on(crate::gpu::pick_adapter(&instance)).map_err(|e| {
        Error::NoRenderAdapter(match e {
            Error::NoAdapter(why) => why,
            e => e.to_string(),
        })
    })?;
    let caps = adapter.get_downlevel_capabilities();
    if !caps
        .flags
        .contains(wgpu::DownlevelFlags::VERTEX_STORAGE | wgpu::DownlevelFlags::COMPUTE_SHADERS)
    {
        let i = adapter.get_info();
        return Err(Error::NoRenderAdapter(format!(
            "the only adapter, {} ({:?}), cannot read storage buffers in vertex shaders or run compute shaders",
            i.name, i.backend
        )));
    }
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("subdiv render"),
        required_features: wgpu::Features::empty(),
        required_limits: adapter.limits(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::MemoryUsage,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| Error::Gpu(format!("cannot open a device on the adapter: {e}")))?;
    Ok(Headless {
        adapter,
        device,
        queue,
    })
}
