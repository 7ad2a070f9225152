//! The device's write bandwidth, measured with `shaders/fill.wgsl`: the
//! GPU-side roofline `subdiv bench` divides the kernels' output bandwidth by.

use super::caps::WORKGROUP_SIZE;
use super::context::{GpuContext, Scopes};
use crate::error::Result;
use bytemuck::{Pod, Zeroable};
use std::time::Instant;

/// WGSL source of the fill kernel (`shaders/fill.wgsl`).
pub const FILL_WGSL: &str = include_str!("../../shaders/fill.wgsl");

/// vec4 stores per invocation (twin of `STORES` in the WGSL).
pub const FILL_STORES: u32 = 8;

/// Parameters of `shaders/fill.wgsl`; twin of its `struct Params`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct FillParams {
    /// vec4s to write.
    pub n: u32,
    /// Invocations in the dispatch.
    pub stride: u32,
    /// The value written.
    pub value: f32,
    /// Padding.
    pub _pad: u32,
}

const _: () = assert!(std::mem::size_of::<FillParams>() == 16);

/// A measured fill rate, by both clocks ([`super::timing`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct FillRate {
    /// Bytes per second by the host's clock around each submission and its wait.
    pub(crate) host: f64,
    /// Bytes per second by the device's timestamps around the fill pass,
    /// where the context has them (and every run's timestamps advanced).
    pub(crate) device: Option<f64>,
}

impl GpuContext {
    /// Bytes per second the device writes when it fills a buffer of
    /// `bytes` (capped at the largest storage binding), median of `runs`
    /// fills after one warm-up; each fill is one submission, waited for.
    pub(crate) fn fill_rate(&self, bytes: u64, runs: usize) -> Result<FillRate> {
        let caps = self.caps();
        let max = caps.max_storage_binding.min(caps.max_buffer);
        let bytes = bytes.clamp(16, max) / 16 * 16;
        let n = bytes / 16;
        let device = self.device();
        let scopes = Scopes::push(device);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("fill.wgsl"),
            source: wgpu::ShaderSource::Wgsl(super::prelude::assembled(FILL_WGSL).into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("fill.wgsl pipeline"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let dst = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("subdiv fill target"),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let per_group = u64::from(WORKGROUP_SIZE * FILL_STORES);
        let groups = n.div_ceil(per_group).max(1);
        let x = groups.min(u64::from(caps.max_workgroups_per_dim));
        let y = groups.div_ceil(x);
        let params = FillParams {
            n: n as u32,
            stride: (x * y * u64::from(WORKGROUP_SIZE)) as u32,
            value: 1.0,
            _pad: 0,
        };
        let ubuf = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("subdiv fill parameters"),
            size: 16,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.queue()
            .write_buffer(&ubuf, 0, bytemuck::bytes_of(&params));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("subdiv fill bind group"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: ubuf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: dst.as_entire_binding(),
                },
            ],
        });
        pollster::block_on(scopes.pop("preparing the fill kernel"))?;
        let timer = super::timing::PassTimer::new(self, 1);
        let mut times = Vec::with_capacity(runs.max(1));
        let mut device_times = Vec::with_capacity(runs.max(1));
        for i in 0..=runs.max(1) {
            let scopes = Scopes::push(device);
            let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("subdiv fill"),
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("subdiv fill"),
                    timestamp_writes: timer.as_ref().and_then(|t| t.writes(0)),
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(x as u32, y as u32, 1);
            }
            if let Some(t) = &timer {
                t.resolve(&mut enc);
            }
            let t = Instant::now();
            self.queue().submit([enc.finish()]);
            self.wait()?;
            let dt = t.elapsed().as_secs_f64();
            pollster::block_on(scopes.pop("filling a buffer"))?;
            let device_dt = match &timer {
                Some(t) => t.seconds(self)?,
                None => None,
            };
            if i > 0 {
                times.push(dt);
                device_times.push(device_dt);
            }
        }
        let device = device_times
            .into_iter()
            .collect::<Option<Vec<f64>>>()
            .map(|mut v| bytes as f64 / crate::stats::median(&mut v));
        Ok(FillRate {
            host: bytes as f64 / crate::stats::median(&mut times),
            device,
        })
    }
}
