//! Kernel time from GPU timestamp queries, where the device has them.
//!
//! The host's clock around a submission and the wait for it measures more
//! than the kernels: recording and submitting the commands, the driver's
//! scheduling, and the wake-up of the waiting thread. Where the adapter
//! offers [`wgpu::Features::TIMESTAMP_QUERY`] (and [`super::ContextOptions::timestamps`]
//! is on), the device writes a timestamp at the beginning of the first
//! compute pass of a run and one at the end of its last pass; their
//! difference times [`wgpu::Queue::get_timestamp_period`] is the kernels'
//! time on the device. The barriers between passes are inside that span, as
//! they are part of running the schedule; the submission and the wait are
//! not. Both clocks are read on every timed run ([`PassTime`]), so a caller
//! can compare them.

use super::context::GpuContext;
use crate::error::{Error, Result};

/// How long one run of a schedule's passes took, by both clocks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassTime {
    /// The host's clock, from just before the submission to the end of the
    /// wait for it, in seconds.
    pub host_s: f64,
    /// The device's timestamps, from the beginning of the first pass to the
    /// end of the last one, in seconds; `None` where the context has no
    /// timestamp queries, the schedule has no pass, or the device wrote
    /// timestamps that do not increase.
    pub device_s: Option<f64>,
}

impl PassTime {
    /// The device's time where there is one, else the host's.
    pub fn kernel_s(&self) -> f64 {
        self.device_s.unwrap_or(self.host_s)
    }

    /// How [`PassTime::kernel_s`] was measured: `"timestamp"` or `"host"`.
    pub fn timer(&self) -> &'static str {
        if self.device_s.is_some() {
            "timestamp"
        } else {
            "host"
        }
    }
}

/// Two timestamps (the beginning of the first of `passes` compute passes and
/// the end of the last) and the buffers that bring them back.
pub(super) struct PassTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    passes: usize,
}

/// Bytes of the two resolved timestamps (`wgpu::QUERY_SIZE` each).
const TIMESTAMP_BYTES: u64 = 2 * wgpu::QUERY_SIZE as u64;

impl PassTimer {
    /// A timer for `passes` compute passes recorded in order, where `ctx`
    /// has timestamp queries and there is a pass to time.
    pub(super) fn new(ctx: &GpuContext, passes: usize) -> Option<PassTimer> {
        if !ctx.timestamps() || passes == 0 {
            return None;
        }
        let device = ctx.device();
        let set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("subdiv pass timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: TIMESTAMP_BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(PassTimer {
            set,
            resolve: buffer(
                "subdiv timestamps (resolved)",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            read: buffer(
                "subdiv timestamps (readback)",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            passes,
        })
    }

    /// The timestamp writes of pass `i` (0-based, in recording order): the
    /// first pass writes the start, the last one the end.
    pub(super) fn writes(&self, i: usize) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let begin = (i == 0).then_some(0);
        let end = (i + 1 == self.passes).then_some(1);
        (begin.is_some() || end.is_some()).then_some(wgpu::ComputePassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: begin,
            end_of_pass_write_index: end,
        })
    }

    /// Records the copy of the timestamps to the host-readable buffer,
    /// after every pass.
    pub(super) fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        enc.resolve_query_set(&self.set, 0..2, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, TIMESTAMP_BYTES);
    }

    /// The span between the two timestamps in seconds, once the submission
    /// that wrote them has finished; `None` where it is not positive (a
    /// device whose clock did not advance says nothing about the kernels).
    pub(super) fn seconds(&self, ctx: &GpuContext) -> Result<Option<f64>> {
        let slice = self.read.slice(..);
        pollster::block_on(ctx.map_read(&slice, "the timestamps"))?;
        let ticks = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading the timestamps failed: {e}")))?;
            let t: Vec<u64> = bytemuck::pod_collect_to_vec(&view);
            t[1].checked_sub(t[0]).filter(|&d| d > 0)
        };
        self.read.unmap();
        let ns_per_tick = f64::from(ctx.queue().get_timestamp_period());
        Ok(ticks.map(|t| t as f64 * ns_per_tick * 1e-9))
    }
}

impl GpuContext {
    /// How this context's kernels are timed: `"timestamp"` or `"host"`.
    pub(crate) fn kernel_timer(&self) -> &'static str {
        if self.timestamps() {
            "timestamp"
        } else {
            "host"
        }
    }
}
