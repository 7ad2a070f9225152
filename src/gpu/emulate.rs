//! A CPU executor of a GPU [`Schedule`]: runs in Rust exactly what the GPU
//! would run, so the schedule itself (passes, dispatch splits, interior and
//! border partitions, tap tables, parameter blocks) is tested against the
//! f64 reference without an adapter (vello keeps a CPU copy of each stage
//! for the same reason).
//!
//! What is mirrored, and from where:
//! - **Buffers** as [`GpuContext::run`](super::GpuContext::run) lays them
//!   out: the input slot and the ping-pong/intermediate slots of
//!   [`Schedule::slot_values`] values, rounded up to whole vec4s; the taps
//!   buffer of [`Schedule::taps_bytes`] bytes; one parameter block of
//!   [`Schedule::params_stride`] bytes per [`Run`], in order.
//! - **Each dispatch**: its parameters are *decoded from those bytes* (not
//!   taken from [`PassParams`]), as the kernel receives them at its dynamic
//!   offset; the tap block is the 64 KiB window at [`Pass::tap_offset`];
//!   the pipeline overrides come from the [`Pass`] and the run's border
//!   flag, as `Spec` does; and every invocation `(wid.x, wid.y, lid)` of
//!   `x × y × WORKGROUP_SIZE` runs the entry point (`main` of
//!   `shaders/shared/dispatch.wgsl` with the kernel's hooks).
//! - **Each invocation** follows `shaders/stencil1d.wgsl` /
//!   `shaders/stencil2d.wgsl` and `shaders/shared/boundary.wgsl` line by
//!   line (the functions here carry the WGSL names): u32/i32 wrapping
//!   integer arithmetic, and **f32** arithmetic (`acc += tap · f`, a product
//!   rounded then a sum rounded, no FMA), so its results obey the same f32
//!   bound as the GPU's. f32 rather than f64 because the point is to run
//!   the kernel's own arithmetic, taps rounded to f32 included; a GPU may
//!   fuse the multiply-add, which is within the same bound.
//!
//! It is stricter than a GPU where that finds schedule bugs: every pass's
//! destination is poisoned with NaN before the pass (so a cell a pass
//! forgets is NaN, not a stale value of an earlier level), every access is
//! bounds-checked (a GPU would clamp or drop it), and every value of the
//! pass's output (`0 .. Pass::out_values`) must be written exactly once —
//! a dropped or duplicated dispatch, or a wrong base, is an error naming
//! the pass and the value, not a silently wrong number.

use super::caps::{DeviceCaps, WORKGROUP_SIZE};
use super::params::{Stencil1Params, Stencil2Params};
use super::pass::{slot_index, Kernel, Pass, PassParams, Run, Slot, Spec};
use super::schedule::Schedule;
use crate::error::Result;

mod invoke;
mod tiled;

use invoke::{fail, Buf, Dst, Stencil1, Stencil2, Taps};

/// What an emulated run leaves behind.
#[derive(Debug, Clone, PartialEq)]
pub struct Emulated {
    /// `(level, values)` of every level a pass writes to a ping-pong slot
    /// ([`Schedule::written_levels`]), as read back right after that pass:
    /// [`Schedule::values`] f32s, points × components.
    pub levels: Vec<(usize, Vec<f32>)>,
    /// Invocations that ran the cell (passed the kernel's range check).
    pub cells_run: u64,
    /// Dispatches run.
    pub dispatches: usize,
}

impl Emulated {
    /// The last level written (the input's level 0 is never here).
    pub fn last(&self) -> Option<&[f32]> {
        self.levels.last().map(|(_, v)| v.as_slice())
    }
}

/// The parameter block of run `block`, decoded from the uniform bytes.
enum Decoded {
    Curve(Stencil1Params),
    Grid(Stencil2Params),
}

fn decode(kernel: Kernel, bytes: &[u8]) -> Result<Decoded> {
    let size = kernel.params_size() as usize;
    let b = bytes.get(..size).ok_or_else(|| {
        fail(format!(
            "a {size}-byte parameter block runs past the buffer"
        ))
    })?;
    Ok(match kernel {
        Kernel::Stencil1 => Decoded::Curve(bytemuck::pod_read_unaligned(b)),
        Kernel::Stencil2 => Decoded::Grid(bytemuck::pod_read_unaligned(b)),
    })
}

/// The uniform buffer of parameter blocks, as the executor uploads it.
fn params_buffer(schedule: &Schedule) -> Vec<u8> {
    let stride = schedule.params_stride as usize;
    let mut block = vec![0u8; stride * schedule.run_count()];
    for (i, r) in schedule.passes.iter().flat_map(|p| &p.runs).enumerate() {
        let b = r.params.bytes();
        block[i * stride..i * stride + b.len()].copy_from_slice(b);
    }
    block
}

fn run_dispatch(
    pass: &Pass,
    run: &Run,
    params: Decoded,
    src: &Buf,
    taps: Taps,
    dst: &mut Dst,
) -> Result<u64> {
    let o = Spec::of(pass, run);
    let mut ran = 0;
    let d = run.dispatch;
    match params {
        Decoded::Curve(q) => {
            let mut inv = Stencil1 {
                o,
                q,
                src,
                taps,
                line_in: 0,
                line_out: 0,
            };
            for y in 0..d.y {
                for x in 0..d.x {
                    for lid in 0..WORKGROUP_SIZE {
                        ran += if o.tiled {
                            inv.main_tiled(dst, [x, y], lid)?
                        } else {
                            u64::from(inv.main(dst, [x, y], lid)?)
                        };
                    }
                }
            }
        }
        Decoded::Grid(q) => {
            let inv = Stencil2 { o, q, src, taps };
            for y in 0..d.y {
                for x in 0..d.x {
                    if o.tiled {
                        ran += inv.main_tiled(dst, [x, y])?;
                        continue;
                    }
                    for lid in 0..WORKGROUP_SIZE {
                        ran += u64::from(inv.main(dst, [x, y], lid)?);
                    }
                }
            }
        }
    }
    Ok(ran)
}

/// Runs `schedule` on `input` (level 0, points × components, as f32) the
/// way the GPU would under `caps`, and returns every level a pass writes.
///
/// An [`Error::Gpu`](crate::error::Error::Gpu) names the first thing the GPU would get wrong or
/// refuse: a limit of `caps` ([`Schedule::check`]), a misaligned tap
/// offset, a kernel whose parameters do not match it, an access out of a
/// buffer, or an output value a pass leaves unwritten or writes twice.
pub fn emulate(schedule: &Schedule, caps: &DeviceCaps, input: &[f32]) -> Result<Emulated> {
    schedule.check(caps)?;
    if input.len() as u64 != schedule.values(0) {
        return Err(fail(format!(
            "the input has {} values, the schedule's level 0 {}",
            input.len(),
            schedule.values(0)
        )));
    }
    let mut slots = [
        Buf::new("the input", schedule.values(0)),
        Buf::new("slot A", schedule.slot_values[0]),
        Buf::new("slot B", schedule.slot_values[1]),
        Buf::new("the separable intermediate", schedule.slot_values[2]),
    ];
    slots[0].data[..input.len()].copy_from_slice(input);
    let mut taps = schedule.taps.clone();
    taps.resize((schedule.taps_bytes() / 4) as usize, 0.0);
    let params = params_buffer(schedule);
    let stride = schedule.params_stride as usize;
    let align = u64::from(caps.uniform_align.max(1));
    let mut out = Emulated {
        levels: Vec::new(),
        cells_run: 0,
        dispatches: 0,
    };
    let mut block = 0;
    for (n, pass) in schedule.passes.iter().enumerate() {
        let what = format!("pass {n} (level {})", pass.level);
        if pass.tap_offset % align != 0 || pass.tap_offset % 4 != 0 {
            return Err(fail(format!(
                "{what}: tap offset {} is not a multiple of the uniform alignment {align}",
                pass.tap_offset
            )));
        }
        if pass.src == pass.dst || pass.dst == Slot::Input {
            return Err(fail(format!(
                "{what} reads {:?} and writes {:?}",
                pass.src, pass.dst
            )));
        }
        let (si, di) = (slot_index(pass.src), slot_index(pass.dst));
        let (src, dst) = if si < di {
            let (a, b) = slots.split_at_mut(di);
            (&a[si], &mut b[0])
        } else {
            let (a, b) = slots.split_at_mut(si);
            (&b[0], &mut a[di])
        };
        dst.data.fill(f32::NAN);
        let len = dst.data.len();
        let mut dst = Dst {
            buf: dst,
            writes: vec![0; len],
        };
        for run in &pass.runs {
            let p = decode(pass.kernel, &params[block * stride..])?;
            let kind_ok = matches!(
                (&p, &run.params),
                (Decoded::Curve(_), PassParams::Curve(_)) | (Decoded::Grid(_), PassParams::Grid(_))
            );
            if !kind_ok {
                return Err(fail(format!(
                    "{what}: the parameters are not those of {:?}",
                    pass.kernel
                )));
            }
            let t = Taps {
                values: &taps,
                start: (pass.tap_offset / 4) as usize,
            };
            out.cells_run += run_dispatch(pass, run, p, src, t, &mut dst)?;
            out.dispatches += 1;
            block += 1;
        }
        let want = pass.out_values as usize;
        if want > len {
            return Err(fail(format!(
                "{what} writes {want} values into a {len}-value slot"
            )));
        }
        if let Some(i) = dst.writes[..want].iter().position(|&w| w != 1) {
            let w = dst.writes[i];
            return Err(fail(format!(
                "{what} wrote value {i} of {want} {w} times (want exactly once)"
            )));
        }
        if let Some(i) = dst.writes[want..].iter().position(|&w| w != 0) {
            return Err(fail(format!(
                "{what} wrote value {} past its output ({want} values)",
                want + i
            )));
        }
        if pass.dst != Slot::Mid {
            let values = schedule.values(pass.level) as usize;
            let data = dst.buf.data.get(..values).ok_or_else(|| {
                fail(format!(
                    "{what}: level {} does not fit its slot",
                    pass.level
                ))
            })?;
            out.levels.push((pass.level, data.to_vec()));
        }
    }
    Ok(out)
}
