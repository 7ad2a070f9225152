// Bounding box of the grid's points in data space, by one workgroup that
// strides over all points and then reduces: the camera is framed from these
// 8 floats, the only thing read back from the grid.

@group(0) @binding(2) var<storage, read_write> bounds: array<vec4<f32>, 2>;

const WG: u32 = 256u;
var<workgroup> lo: array<vec3<f32>, WG>;
var<workgroup> hi: array<vec3<f32>, WG>;

@compute @workgroup_size(256)
fn bounds_main(@builtin(local_invocation_index) li: u32) {
    var a = vec3<f32>(3.0e38);
    var b = vec3<f32>(-3.0e38);
    for (var i = li; i < gp.count; i += WG) {
        let p = data_point(i / gp.cols, i % gp.cols);
        a = min(a, p);
        b = max(b, p);
    }
    lo[li] = a;
    hi[li] = b;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s / 2u) {
        if li < s {
            lo[li] = min(lo[li], lo[li + s]);
            hi[li] = max(hi[li], hi[li + s]);
        }
        workgroupBarrier();
    }
    if li == 0u {
        bounds[0] = vec4<f32>(lo[0], 0.0);
        bounds[1] = vec4<f32>(hi[0], 0.0);
    }
}
