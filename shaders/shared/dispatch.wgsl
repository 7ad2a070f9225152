// The entry point of both stencil kernels (`#import dispatch`): the
// arithmetic of split dispatches, written once. Jobs over the device's
// per-dimension workgroup limit are split by the host into several
// dispatches (`Dispatch::split` in src/gpu/schedule.rs), each with its own
// first fast and slow index: a loop here would cost more than the extra
// dispatches (it keeps llvmpipe from optimising the cell). x runs the fast
// index in groups of WG invocations, y one slow index per workgroup.
//
// The importing kernel provides (WGSL resolves names module-wide, so they
// may follow the import):
//   var<private> Q: Params           the private copy of its uniform block P
//   fn first_item() -> vec2<u32>     this dispatch's first (fast, slow) index
//   fn fast_items() -> u32           the fast range; invocations past it idle
//   fn run_item(fast: u32, slow: u32)  one invocation's work
@compute @workgroup_size(WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    Q = P;
    let first = first_item();
    let f = first.x + wid.x * WG + lid;
    if (f >= fast_items()) {
        return;
    }
    run_item(f, first.y + wid.y);
}
