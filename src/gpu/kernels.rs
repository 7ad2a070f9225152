//! The compute kernels on the device: their bind-group layouts and pipelines
//! (the kernels and their specialisations as data, [`Kernel`] and [`Spec`],
//! are in `pass.rs`).
//!
//! Shader modules, bind-group layouts and pipeline layouts are built once when
//! the [`super::GpuContext`] opens. Pipelines are specialised per [`Spec`]
//! (the WGSL overrides: arity, taps per phase, components, border or
//! interior), built the first time a spec is used and cached for the life
//! of the context.

use super::caps::TAP_BLOCK_VEC4;
use super::pass::{Kernel, Spec};
use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::Mutex;

/// One kernel's module and layouts.
struct KernelObjects {
    module: wgpu::ShaderModule,
    bind_group_layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
}

/// Modules, layouts and the per-specialisation pipeline cache of both kernels.
pub(crate) struct Kernels {
    kernels: [KernelObjects; 2],
    pipelines: Mutex<HashMap<Spec, wgpu::ComputePipeline>>,
}

fn storage(binding: u32, read_only: bool, min_bytes: u64) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: NonZeroU64::new(min_bytes),
        },
        count: None,
    }
}

fn build(device: &wgpu::Device, kernel: Kernel) -> KernelObjects {
    let name = kernel.file();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(kernel.wgsl().into()),
    });
    let bind_group_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(&format!("{name} bind group layout")),
        entries: &[
            // Per-pass parameters: one uniform buffer, a dynamic offset per pass.
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: NonZeroU64::new(kernel.params_size()),
                },
                count: None,
            },
            // The 1D kernel's data are vec4 arrays, the 2D kernel's f32 arrays.
            storage(1, true, kernel.data_stride()),
            storage(2, false, kernel.data_stride()),
            // The taps: a uniform block per pass (constant offsets in the
            // unrolled loops are scalar loads), bound at the pass's offset.
            wgpu::BindGroupLayoutEntry {
                binding: 3,
                visibility: wgpu::ShaderStages::COMPUTE,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: true,
                    min_binding_size: NonZeroU64::new(u64::from(TAP_BLOCK_VEC4) * 16),
                },
                count: None,
            },
        ],
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(&format!("{name} pipeline layout")),
        bind_group_layouts: &[Some(&bind_group_layout)],
        immediate_size: 0,
    });
    KernelObjects {
        module,
        bind_group_layout,
        pipeline_layout,
    }
}

impl Kernels {
    /// Builds both kernels' modules and layouts (errors surface in the caller's error scope).
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        Kernels {
            kernels: [
                build(device, Kernel::Stencil1),
                build(device, Kernel::Stencil2),
            ],
            pipelines: Mutex::new(HashMap::new()),
        }
    }

    /// The bind-group layout of `kernel`.
    pub(crate) fn bind_group_layout(&self, kernel: Kernel) -> &wgpu::BindGroupLayout {
        &self.kernels[kernel.index()].bind_group_layout
    }

    /// The pipeline specialised for `spec`, built on first use.
    pub(crate) fn pipeline(&self, device: &wgpu::Device, spec: Spec) -> wgpu::ComputePipeline {
        let mut cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        cache
            .entry(spec)
            .or_insert_with(|| {
                let k = &self.kernels[spec.kernel.index()];
                let constants = spec.constants();
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(&format!(
                        "{} arity {} taps {:?} D={}{}{}{}",
                        spec.kernel.file(),
                        spec.arity,
                        spec.n_t,
                        spec.dim,
                        if spec.border { " border" } else { "" },
                        if spec.vec { " vec4" } else { "" },
                        if spec.tiled { " tiled" } else { "" }
                    )),
                    layout: Some(&k.pipeline_layout),
                    module: &k.module,
                    entry_point: Some(spec.entry_point()),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        zero_initialize_workgroup_memory: false,
                    },
                    cache: None,
                })
            })
            .clone()
    }

    /// Forgets every cached pipeline (after a failed run, in case one was invalid).
    pub(crate) fn clear(&self) {
        self.pipelines
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .clear();
    }
}
