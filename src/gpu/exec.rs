//! Recording a [`Schedule`] into one submission and collecting its results.

use super::buffer::GpuBuffer;
use super::context::{GpuContext, Scopes};
use super::schedule::{Schedule, Slot};
use crate::error::{Error, Result};

/// Which levels come back to the host after a run.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum Download {
    /// Only the last level (the input when there are no levels).
    #[default]
    Last,
    /// Every level `1..=K`.
    All,
    /// These levels (1-based; 0 is the input), in increasing order.
    Levels(Vec<usize>),
    /// None: keep the result on the GPU ([`GpuRun::buffer`]).
    Nothing,
}

/// Options of one GPU run.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct RunOptions {
    /// Which levels to download.
    pub download: Download,
    /// Fill the output buffers with NaN before running, so an element a kernel
    /// fails to write shows up (as [`Error::Gpu`] on download). For tests.
    pub poison: bool,
    /// Plan with at most this many workgroups per dispatch dimension (capped
    /// by the device's limit), to exercise split dispatches on small jobs.
    pub max_workgroups_per_dim: Option<u32>,
}

/// What a run returns: the downloaded levels (f32, interleaved) and the last
/// level on the GPU.
#[derive(Debug, Clone)]
pub struct GpuRun {
    /// `(level, values)` for every level asked for, in increasing order.
    pub levels: Vec<(usize, Vec<f32>)>,
    /// The last level, still on the GPU.
    pub buffer: GpuBuffer,
}

fn wanted_levels(d: &Download, k: usize) -> Result<Vec<usize>> {
    Ok(match d {
        Download::Last => vec![k],
        Download::All => (1..=k).collect(),
        Download::Nothing => vec![],
        Download::Levels(v) => {
            if let Some(&bad) = v.iter().find(|&&l| l > k) {
                return Err(Error::param(
                    "download level",
                    bad,
                    format!("the run has levels 0..={k}"),
                ));
            }
            let mut v = v.clone();
            v.sort_unstable();
            v.dedup();
            v
        }
    })
}

fn check_finite(level: usize, v: &[f32], dim: usize) -> Result<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(Error::Gpu(format!(
            "level {level}: point {}, component {} came back as {} — an f32 overflow \
             (|value| > 3.4e38) or an element the kernel did not write; use --backend cpu",
            i / dim,
            i % dim,
            v[i]
        )));
    }
    Ok(())
}

fn slot_index(s: Slot) -> usize {
    match s {
        Slot::Input => 0,
        Slot::A => 1,
        Slot::B => 2,
    }
}

impl GpuContext {
    /// A buffer holding `bytes`. Not `create_buffer_init`: that maps at
    /// creation and panics when the device is lost; a queued write on a lost
    /// device is an error the caller's scope catches.
    fn upload(&self, label: &str, bytes: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
        let b = self.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes.len() as u64,
            usage: usage | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.queue().write_buffer(&b, 0, bytes);
        b
    }

    /// Runs every pass of `schedule` on `input` (level 0, f32, interleaved) in
    /// one submission; intermediate levels never leave the GPU.
    pub async fn run_async(
        &self,
        schedule: &Schedule,
        input: &[f32],
        opts: &RunOptions,
    ) -> Result<GpuRun> {
        let k_last = schedule.levels();
        if input.len() as u64 != schedule.values(0) {
            return Err(Error::Shape(format!(
                "the schedule expects {} input values, got {}",
                schedule.values(0),
                input.len()
            )));
        }
        let wanted = wanted_levels(&opts.download, k_last)?;
        // A schedule planned for other caps must still fit this device.
        schedule.check(&self.caps())?;
        self.health()?;
        let device = self.device();
        let scopes = Scopes::push(device);
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::VERTEX
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let mut slots: [Option<wgpu::Buffer>; 3] = [None, None, None];
        slots[0] = Some(self.upload(
            "subdiv level 0 (input)",
            bytemuck::cast_slice(input),
            storage,
        ));
        for (i, &values) in schedule.slot_values.iter().enumerate() {
            if values == 0 {
                continue;
            }
            let b = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(if i == 0 {
                    "subdiv ping (odd levels)"
                } else {
                    "subdiv pong (even levels)"
                }),
                size: values * 4,
                usage: storage,
                mapped_at_creation: false,
            });
            if opts.poison {
                let nan = vec![f32::NAN; values as usize];
                self.queue().write_buffer(&b, 0, bytemuck::cast_slice(&nan));
            }
            slots[i + 1] = Some(b);
        }
        let mut readbacks = Vec::with_capacity(wanted.len());
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("subdiv refinement"),
        });
        let readback = |level: usize| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("subdiv level {level} readback")),
                size: schedule.values(level) * 4,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        if wanted.first() == Some(&0) {
            let rb = readback(0);
            enc.copy_buffer_to_buffer(
                slots[0].as_ref().expect("input"),
                0,
                &rb,
                0,
                schedule.values(0) * 4,
            );
            readbacks.push((0, rb));
        }
        if !schedule.passes.is_empty() {
            let kernel = schedule.kernel;
            let taps = self.upload(
                "subdiv taps (all levels)",
                bytemuck::cast_slice(if schedule.taps.is_empty() {
                    &[0.0f32]
                } else {
                    &schedule.taps
                }),
                wgpu::BufferUsages::STORAGE,
            );
            let stride = schedule.params_stride as usize;
            let mut block = vec![0u8; stride * schedule.passes.len()];
            for (i, p) in schedule.passes.iter().enumerate() {
                let b = p.params.bytes();
                block[i * stride..i * stride + b.len()].copy_from_slice(b);
            }
            let params = self.upload(
                "subdiv pass parameters",
                &block,
                wgpu::BufferUsages::UNIFORM,
            );
            let layout = self.kernels().bind_group_layout(kernel);
            let mut groups: Vec<((Slot, Slot), wgpu::BindGroup)> = Vec::new();
            for p in &schedule.passes {
                if groups.iter().any(|(k, _)| *k == (p.src, p.dst)) {
                    continue;
                }
                let src = slots[slot_index(p.src)].as_ref().expect("source slot");
                let dst = slots[slot_index(p.dst)].as_ref().expect("destination slot");
                let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&format!("subdiv {:?} -> {:?}", p.src, p.dst)),
                    layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &params,
                                offset: 0,
                                size: wgpu::BufferSize::new(kernel.params_size()),
                            }),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: src.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: dst.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: taps.as_entire_binding(),
                        },
                    ],
                });
                groups.push(((p.src, p.dst), bg));
            }
            for (i, p) in schedule.passes.iter().enumerate() {
                let pipeline =
                    self.kernels()
                        .pipeline(device, kernel, p.arity, schedule.dim as u32);
                let bg = &groups
                    .iter()
                    .find(|(k, _)| *k == (p.src, p.dst))
                    .expect("bind group")
                    .1;
                {
                    let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some(&format!("subdiv level {}", p.level)),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(&pipeline);
                    pass.set_bind_group(0, bg, &[(i * stride) as u32]);
                    pass.dispatch_workgroups(p.dispatch.x, p.dispatch.y, 1);
                }
                if wanted.binary_search(&p.level).is_ok() {
                    let rb = readback(p.level);
                    let dst = slots[slot_index(p.dst)].as_ref().expect("destination slot");
                    enc.copy_buffer_to_buffer(dst, 0, &rb, 0, schedule.values(p.level) * 4);
                    readbacks.push((p.level, rb));
                }
            }
        }
        self.queue().submit([enc.finish()]);
        if let Err(e) = scopes.pop("running the refinement").await {
            // A failed pipeline must not stay cached.
            self.kernels().clear();
            // A lost device explains every error after it; say that instead.
            self.health()?;
            return Err(e);
        }
        let mut levels = Vec::with_capacity(readbacks.len());
        for (level, rb) in readbacks {
            let v = self.read_f32(&rb, schedule.values(level)).await?;
            check_finite(level, &v, schedule.dim)?;
            levels.push((level, v));
        }
        self.health()?;
        let last = slots[slot_index(Slot::of_level(k_last))]
            .take()
            .expect("last level slot");
        Ok(GpuRun {
            levels,
            buffer: GpuBuffer::new(last, schedule.shapes[k_last], schedule.dim, k_last),
        })
    }

    /// Blocking [`GpuContext::run_async`].
    pub fn run(&self, schedule: &Schedule, input: &[f32], opts: &RunOptions) -> Result<GpuRun> {
        pollster::block_on(self.run_async(schedule, input, opts))
    }
}
