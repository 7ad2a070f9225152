//! The compute kernels: WGSL sources, their bind-group layouts and pipelines.
//!
//! Shader modules, bind-group layouts and pipeline layouts are built once when
//! the [`super::GpuContext`] opens. Pipelines are specialised per [`Spec`]
//! (the WGSL overrides: arity, taps per phase, components, border or
//! interior), built the first time a spec is used and cached for the life
//! of the context.

use super::params::{Stencil1Params, Stencil2Params};
use super::schedule::{Pass, Run};
use std::collections::HashMap;
use std::num::NonZeroU64;
use std::sync::{Mutex, OnceLock};

/// WGSL source of the 1D stencil kernel (`shaders/stencil1d.wgsl`).
pub const STENCIL1D_WGSL: &str = include_str!("../../shaders/stencil1d.wgsl");
/// WGSL source of the general 2D mask kernel (`shaders/stencil2d.wgsl`).
pub const STENCIL2D_WGSL: &str = include_str!("../../shaders/stencil2d.wgsl");

/// Which kernel a pass runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Curves: `shaders/stencil1d.wgsl`.
    Stencil1,
    /// Grids, any 2D mask: `shaders/stencil2d.wgsl`.
    Stencil2,
}

impl Kernel {
    /// The file under `shaders/` that holds the kernel.
    pub fn file(self) -> &'static str {
        match self {
            Kernel::Stencil1 => "stencil1d.wgsl",
            Kernel::Stencil2 => "stencil2d.wgsl",
        }
    }

    /// The WGSL source as written (with its `#import` lines).
    pub fn source(self) -> &'static str {
        match self {
            Kernel::Stencil1 => STENCIL1D_WGSL,
            Kernel::Stencil2 => STENCIL2D_WGSL,
        }
    }

    /// The WGSL the device compiles: [`Kernel::source`] with its imports
    /// resolved ([`super::prelude::assemble`]), built once.
    pub fn wgsl(self) -> &'static str {
        static CACHE: [OnceLock<String>; 2] = [OnceLock::new(), OnceLock::new()];
        CACHE[self.index()].get_or_init(|| super::prelude::assembled(self.source()))
    }

    /// Size in bytes of the kernel's uniform parameter block.
    pub fn params_size(self) -> u64 {
        match self {
            Kernel::Stencil1 => std::mem::size_of::<Stencil1Params>() as u64,
            Kernel::Stencil2 => std::mem::size_of::<Stencil2Params>() as u64,
        }
    }

    /// Bytes of one element of the kernel's data arrays.
    fn data_stride(self) -> u64 {
        match self {
            Kernel::Stencil1 => 16,
            Kernel::Stencil2 => 4,
        }
    }

    fn index(self) -> usize {
        match self {
            Kernel::Stencil1 => 0,
            Kernel::Stencil2 => 1,
        }
    }
}

/// What a pipeline is specialised for: the values of the kernel's overrides.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Spec {
    /// The kernel.
    pub kernel: Kernel,
    /// `ARITY`.
    pub arity: u32,
    /// `N_T` (1D; `[n_t, 1]`) or `N_T_R`, `N_T_C` (2D).
    pub n_t: [u32; 2],
    /// `DIM`.
    pub dim: u32,
    /// `BORDER`.
    pub border: bool,
    /// `VEC` (1D kernel only: points are whole aligned vec4s).
    pub vec: bool,
    /// `TERMS` (1D kernel only: the terms of a low-rank pass; 1 otherwise).
    pub terms: u32,
    /// `SUM` (1D kernel only: the terms add into one output).
    pub sum: bool,
    /// The entry point `main_tiled` (interior runs only) rather than `main`.
    pub tiled: bool,
    /// `CELLS` (1D kernel only: the cells each invocation of `main_tiled`
    /// runs; 1 otherwise).
    pub cells: u32,
}

impl Spec {
    /// The specialisation `run` of `pass` needs: every backend that runs a
    /// schedule (the device and the emulator) takes it from here.
    pub fn of(pass: &Pass, run: &Run) -> Spec {
        Spec {
            kernel: pass.kernel,
            arity: pass.arity,
            n_t: pass.n_t,
            dim: pass.dim,
            border: run.border,
            vec: pass.vec,
            terms: pass.terms,
            sum: pass.sum,
            tiled: run.tiled,
            cells: run.block,
        }
    }

    /// The WGSL entry point this specialisation runs.
    pub fn entry_point(&self) -> &'static str {
        if self.tiled {
            "main_tiled"
        } else {
            "main"
        }
    }

    /// The override values, by WGSL name.
    pub fn constants(&self) -> Vec<(&'static str, f64)> {
        let mut c = vec![
            ("ARITY", f64::from(self.arity)),
            ("DIM", f64::from(self.dim)),
            ("BORDER", if self.border { 1.0 } else { 0.0 }),
        ];
        match self.kernel {
            Kernel::Stencil1 => {
                c.push(("N_T", f64::from(self.n_t[0])));
                c.push(("VEC", if self.vec { 1.0 } else { 0.0 }));
                c.push(("TERMS", f64::from(self.terms)));
                c.push(("SUM", if self.sum { 1.0 } else { 0.0 }));
                c.push(("CELLS", f64::from(self.cells)));
            }
            Kernel::Stencil2 => {
                c.push(("N_T_R", f64::from(self.n_t[0])));
                c.push(("N_T_C", f64::from(self.n_t[1])));
            }
        }
        c
    }
}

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
                    min_binding_size: NonZeroU64::new(u64::from(super::TAP_BLOCK_VEC4) * 16),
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
