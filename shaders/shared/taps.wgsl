// The tap block both stencil kernels bind: this pass's taps as a uniform
// block of TAP_BLOCK vec4s (`#import constants`), bound at the pass's own
// offset, so the unrolled loops load each tap at a constant offset. Each
// kernel documents its own tap order.

@group(0) @binding(3) var<uniform> taps: array<vec4<f32>, TAP_BLOCK>;

fn tap(i: u32) -> f32 {
    return taps[i / 4u][i % 4u];
}
