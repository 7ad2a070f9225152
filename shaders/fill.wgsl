// The device's write roofline for `subdiv bench`: fills a buffer with one
// value, STORES vec4 stores per invocation. The stencil kernels write their
// outputs through the same path, so their output bandwidth divided by this
// one says how close they come to what the device can write at all.

// Twin: `FillParams` in src/gpu/fill.rs (16 bytes).
struct Params {
    n: u32,      // vec4s to write
    stride: u32, // invocations in the dispatch: store k of an invocation is k·stride further
    value: f32,
    _pad: u32,
}

// WG: the workgroup size of every kernel, from the generated prelude.
#import constants
// Twin: `FILL_STORES` in src/gpu/fill.rs.
const STORES: u32 = 8u;

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read_write> dst: array<vec4<f32>>;

@compute @workgroup_size(WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // Neighbouring invocations write neighbouring vec4s (coalesced on GPUs).
    let id = (wid.y * nwg.x + wid.x) * WG + lid;
    for (var k = 0u; k < STORES; k++) {
        let i = id + k * P.stride;
        if (i < P.n) {
            dst[i] = vec4<f32>(P.value);
        }
    }
}
