//! Recording a [`Schedule`] into one submission and collecting its results.

use super::buffer::GpuBuffer;
use super::caps::TAP_BLOCK_VEC4;
use super::context::{GpuContext, Scopes};
use super::options::RunOptions;
use super::pass::{slot_index, Kernel, Slot, Spec};
use super::schedule::Schedule;
use super::timing::{PassTime, PassTimer};
use crate::error::{Error, Result};
use std::time::Instant;

/// A [`Schedule`] with its GPU buffers and bind groups made: the pieces of
/// a run apart, so the upload, the kernels and the download can be run (and
/// timed) separately ([`GpuContext::stage`]).
#[derive(Debug)]
pub struct StagedRun {
    ctx: GpuContext,
    schedule: Schedule,
    slots: [Option<wgpu::Buffer>; 4],
    groups: Vec<((Kernel, Slot, Slot), wgpu::BindGroup)>,
    readback: Option<wgpu::Buffer>,
    direct_map: bool,
}

impl StagedRun {
    /// The schedule it runs.
    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// Copies `input` (level 0, f32, interleaved) to the GPU and waits.
    pub fn upload_input(&self, input: &[f32]) -> Result<()> {
        self.ctx.upload_input(self, input)
    }

    /// Runs every pass in one submission and waits for it to finish.
    pub fn run_passes(&self) -> Result<()> {
        self.ctx.run_passes(self)
    }

    /// Runs every pass in one submission, waits for it, and says how long
    /// it took by the host's clock and, where the context has timestamp
    /// queries ([`super::ContextOptions::timestamps`]), by the device's.
    pub fn time_passes(&self) -> Result<PassTime> {
        self.ctx.time_passes(self)
    }

    /// Copies the last level back to the host (f32, interleaved).
    pub fn download_last(&mut self) -> Result<Vec<f32>> {
        let ctx = self.ctx.clone();
        ctx.download_last_with(self, |v| Ok(v.to_vec()))
    }

    /// Hands the last level to `f` (f32, interleaved) straight from a
    /// mapping, so a caller can copy it to where it belongs.
    pub(crate) fn download_last_with<T>(
        &mut self,
        f: impl FnOnce(&[f32]) -> Result<T>,
    ) -> Result<T> {
        let ctx = self.ctx.clone();
        ctx.download_last_with(self, f)
    }

    /// Whether downloads map the last level's own buffer (the default on
    /// devices that share memory with the host); `false` copies it into a readback
    /// buffer first, as on a discrete GPU. Ignored where the device cannot.
    pub fn set_direct_map(&mut self, on: bool) {
        self.direct_map = on && self.can_direct_map();
    }

    /// Whether the next download maps the last level's own buffer (`true`)
    /// or copies it into a readback buffer (`false`): the path that
    /// [`StagedRun::set_direct_map`] actually chose.
    pub fn direct_map(&self) -> bool {
        self.direct_map
    }

    /// Whether this run's buffers can be mapped directly at all (only on
    /// devices sharing memory with the host); where not, only the copied
    /// path exists.
    pub fn can_direct_map(&self) -> bool {
        self.slots[0]
            .as_ref()
            .is_some_and(|b| b.usage().contains(wgpu::BufferUsages::MAP_READ))
    }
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

    /// Makes the buffers of `schedule` (input, ping-pong, intermediate,
    /// taps, parameters) and its bind groups (`poison` fills the outputs
    /// with NaN, see [`RunOptions::poison`]), keeping the data buffers (and the readback
    /// buffer) of `old` that are large enough: tiles of one job reuse their
    /// buffers instead of allocating (and zeroing) new ones per tile.
    pub(crate) fn restage(
        &self,
        schedule: &Schedule,
        poison: bool,
        old: Option<StagedRun>,
    ) -> Result<StagedRun> {
        // A schedule planned for other caps must still fit this device.
        schedule.check(&self.caps())?;
        self.health()?;
        let device = self.device();
        let scopes = Scopes::push(device);
        let mut storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::VERTEX
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        if self.unified_memory() {
            storage |= wgpu::BufferUsages::MAP_READ;
        }
        let (mut kept, mut readback) = match old {
            Some(st) => (st.slots, st.readback),
            None => ([None, None, None, None], None),
        };
        let mut reuse =
            |i: usize, bytes: u64| kept[i].take().filter(|b: &wgpu::Buffer| b.size() >= bytes);
        let mut slots: [Option<wgpu::Buffer>; 4] = [None, None, None, None];
        // Sizes in whole vec4s: the 1D kernel sees its data as vec4 arrays.
        let in_bytes = (schedule.values(0).max(1) * 4).next_multiple_of(16);
        slots[0] = Some(reuse(0, in_bytes).unwrap_or_else(|| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("subdiv level 0 (input)"),
                size: in_bytes,
                usage: storage,
                mapped_at_creation: false,
            })
        }));
        const LABELS: [&str; 3] = [
            "subdiv ping",
            "subdiv pong",
            "subdiv separable intermediate",
        ];
        for (i, &values) in schedule.slot_values.iter().enumerate() {
            if values == 0 {
                continue;
            }
            let bytes = (values * 4).next_multiple_of(16);
            let b = reuse(i + 1, bytes).unwrap_or_else(|| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(LABELS[i]),
                    size: bytes,
                    usage: storage,
                    mapped_at_creation: false,
                })
            });
            if poison {
                let nan = vec![f32::NAN; values as usize];
                self.queue().write_buffer(&b, 0, bytemuck::cast_slice(&nan));
            }
            slots[i + 1] = Some(b);
        }
        let mut groups = Vec::new();
        if !schedule.passes.is_empty() {
            let mut tap_bytes = vec![0u8; schedule.taps_bytes() as usize];
            let t: &[u8] = bytemuck::cast_slice(&schedule.taps);
            tap_bytes[..t.len()].copy_from_slice(t);
            let taps = self.upload(
                "subdiv taps (all passes)",
                &tap_bytes,
                wgpu::BufferUsages::UNIFORM,
            );
            let stride = schedule.params_stride as usize;
            let mut block = vec![0u8; stride * schedule.run_count()];
            for (i, r) in schedule.passes.iter().flat_map(|p| &p.runs).enumerate() {
                let b = r.params.bytes();
                block[i * stride..i * stride + b.len()].copy_from_slice(b);
            }
            let params = self.upload(
                "subdiv dispatch parameters",
                &block,
                wgpu::BufferUsages::UNIFORM,
            );
            for p in &schedule.passes {
                let key = (p.kernel, p.src, p.dst);
                if groups.iter().any(|(k, _)| *k == key) {
                    continue;
                }
                let src = slots[slot_index(p.src)].as_ref().expect("source slot");
                let dst = slots[slot_index(p.dst)].as_ref().expect("destination slot");
                let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&format!("subdiv {:?} -> {:?}", p.src, p.dst)),
                    layout: self.kernels().bind_group_layout(p.kernel),
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &params,
                                offset: 0,
                                size: wgpu::BufferSize::new(p.kernel.params_size()),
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
                            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                                buffer: &taps,
                                offset: 0,
                                size: wgpu::BufferSize::new(u64::from(TAP_BLOCK_VEC4) * 16),
                            }),
                        },
                    ],
                });
                groups.push((key, bg));
            }
        }
        pollster::block_on(scopes.pop("preparing the refinement buffers"))?;
        let last = schedule.values(schedule.levels()).max(1) * 4;
        readback = readback.filter(|b| b.size() >= last);
        Ok(StagedRun {
            ctx: self.clone(),
            schedule: schedule.clone(),
            slots,
            groups,
            readback,
            direct_map: self.unified_memory(),
        })
    }

    /// Records the passes of `st`, copying each level in `wanted` into a
    /// new readback buffer right after the pass that writes it; `timer`
    /// stamps the first pass's beginning and the last one's end.
    pub(super) fn encode(
        &self,
        st: &StagedRun,
        enc: &mut wgpu::CommandEncoder,
        wanted: &[usize],
        timer: Option<&PassTimer>,
    ) -> Vec<(usize, wgpu::Buffer)> {
        let device = self.device();
        let schedule = &st.schedule;
        let mut readbacks = Vec::with_capacity(wanted.len());
        let mut copy = |enc: &mut wgpu::CommandEncoder, level: usize, slot: Slot| {
            let rb = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(&format!("subdiv level {level} readback")),
                size: schedule.values(level).max(1) * 4,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let src = st.slots[slot_index(slot)].as_ref().expect("slot");
            enc.copy_buffer_to_buffer(src, 0, &rb, 0, schedule.values(level) * 4);
            readbacks.push((level, rb));
        };
        if wanted.first() == Some(&0) {
            copy(enc, 0, Slot::Input);
        }
        let stride = schedule.params_stride as usize;
        let mut block = 0;
        for (i, p) in schedule.passes.iter().enumerate() {
            let bg = &st
                .groups
                .iter()
                .find(|(k, _)| *k == (p.kernel, p.src, p.dst))
                .expect("bind group")
                .1;
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(&format!("subdiv level {}", p.level)),
                    timestamp_writes: timer.and_then(|t| t.writes(i)),
                });
                for r in &p.runs {
                    let spec = Spec::of(p, r);
                    pass.set_pipeline(&self.kernels().pipeline(device, spec));
                    pass.set_bind_group(0, bg, &[(block * stride) as u32, p.tap_offset as u32]);
                    pass.dispatch_workgroups(r.dispatch.x, r.dispatch.y, 1);
                    block += 1;
                }
            }
            if p.dst != Slot::Mid && wanted.binary_search(&p.level).is_ok() {
                copy(enc, p.level, p.dst);
            }
        }
        readbacks
    }

    pub(super) fn after_submit(&self, scopes: Scopes, what: &str) -> Result<()> {
        if let Err(e) = pollster::block_on(scopes.pop(what)) {
            // A failed pipeline must not stay cached.
            self.kernels().clear();
            // A lost device explains every error after it; say that instead.
            self.health()?;
            return Err(e);
        }
        Ok(())
    }

    /// Copies `input` (level 0, f32, interleaved) to the GPU and waits.
    pub(crate) fn upload_input(&self, st: &StagedRun, input: &[f32]) -> Result<()> {
        if input.len() as u64 != st.schedule.values(0) {
            return Err(Error::Shape(format!(
                "the schedule expects {} input values, got {}",
                st.schedule.values(0),
                input.len()
            )));
        }
        let scopes = Scopes::push(self.device());
        let b = st.slots[0].as_ref().expect("input slot");
        self.queue().write_buffer(b, 0, bytemuck::cast_slice(input));
        self.queue().submit([]);
        self.after_submit(scopes, "uploading the input")?;
        self.wait()
    }

    /// Runs every pass of `st` in one submission and waits for it to finish.
    pub(crate) fn run_passes(&self, st: &StagedRun) -> Result<()> {
        let scopes = Scopes::push(self.device());
        let mut enc = self
            .device()
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("subdiv refinement"),
            });
        self.encode(st, &mut enc, &[], None);
        self.queue().submit([enc.finish()]);
        self.after_submit(scopes, "running the refinement")?;
        self.wait()
    }

    /// Hands the last level of `st` to `f` (f32, interleaved) straight from
    /// a mapping, so a caller can copy it to where it belongs: the level's
    /// own buffer where the device shares the host's memory
    /// ([`StagedRun::set_direct_map`]), else a readback buffer it is copied into.
    pub(crate) fn download_last_with<T>(
        &self,
        st: &mut StagedRun,
        f: impl FnOnce(&[f32]) -> Result<T>,
    ) -> Result<T> {
        let k = st.schedule.levels();
        let values = st.schedule.values(k);
        let device = self.device();
        if st.direct_map {
            let last = st.slots[slot_index(st.schedule.last_slot())]
                .as_ref()
                .expect("last slot");
            return pollster::block_on(self.read_f32_with(last, values, f));
        }
        let scopes = Scopes::push(device);
        let rb = st
            .readback
            .get_or_insert_with(|| {
                device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("subdiv last level readback"),
                    size: values.max(1) * 4,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                })
            })
            .clone();
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("subdiv download"),
        });
        let src = st.slots[slot_index(st.schedule.last_slot())]
            .as_ref()
            .expect("last slot");
        enc.copy_buffer_to_buffer(src, 0, &rb, 0, values * 4);
        self.queue().submit([enc.finish()]);
        self.after_submit(scopes, "downloading the last level")?;
        pollster::block_on(self.read_f32_with(&rb, values, f))
    }

    /// Runs every pass of `schedule` on `input` (level 0, f32, interleaved) in
    /// one submission; intermediate levels never leave the GPU.
    pub(crate) async fn run_async(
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
        // A schedule planned for other caps must fit this run's limits
        // (`max_tile_values`); `stage` checks the device's own.
        schedule.check(&opts.caps(self.caps()))?;
        let wanted = opts.download.levels(k_last)?;
        let written = schedule.written_levels();
        if let Some(&l) = wanted.iter().find(|&&l| l != 0 && !written.contains(&l)) {
            return Err(Error::param(
                "download level",
                l,
                "the schedule fuses it into a group of levels; plan with fuse: false",
            ));
        }
        let mut st = self.stage(schedule, opts.poison)?;
        let device = self.device();
        let scopes = Scopes::push(device);
        self.queue().write_buffer(
            st.slots[0].as_ref().expect("input slot"),
            0,
            bytemuck::cast_slice(input),
        );
        let mut enc = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("subdiv refinement"),
        });
        let readbacks = self.encode(&st, &mut enc, &wanted, None);
        self.queue().submit([enc.finish()]);
        if let Err(e) = scopes.pop("running the refinement").await {
            self.kernels().clear();
            self.health()?;
            return Err(e);
        }
        let mut levels = Vec::with_capacity(readbacks.len());
        for (level, rb) in readbacks {
            // Checked for non-finite values by the sink that receives them.
            levels.push((level, self.read_f32(&rb, schedule.values(level)).await?));
        }
        self.health()?;
        let last = st.slots[slot_index(schedule.last_slot())]
            .take()
            .expect("last level slot");
        Ok(GpuRun {
            levels,
            buffer: GpuBuffer::new(last, schedule.shapes[k_last], schedule.dim, k_last),
        })
    }

    /// Blocking `run_async`.
    pub(crate) fn run(
        &self,
        schedule: &Schedule,
        input: &[f32],
        opts: &RunOptions,
    ) -> Result<GpuRun> {
        pollster::block_on(self.run_async(schedule, input, opts))
    }
}

impl GpuContext {
    /// Runs every pass of `st` in one submission, waits for it, and returns
    /// how long that took by the host's clock and, where the context has
    /// timestamp queries, by the device's.
    pub(crate) fn time_passes(&self, st: &StagedRun) -> Result<PassTime> {
        let timer = PassTimer::new(self, st.schedule().passes.len());
        let scopes = Scopes::push(self.device());
        let mut enc = self
            .device()
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("subdiv refinement (timed)"),
            });
        self.encode(st, &mut enc, &[], timer.as_ref());
        if let Some(t) = &timer {
            t.resolve(&mut enc);
        }
        let cmd = enc.finish();
        let start = Instant::now();
        self.queue().submit([cmd]);
        self.after_submit(scopes, "running the refinement")?;
        self.wait()?;
        let host_s = start.elapsed().as_secs_f64();
        let device_s = match &timer {
            Some(t) => t.seconds(self)?,
            None => None,
        };
        Ok(PassTime { host_s, device_s })
    }
}
