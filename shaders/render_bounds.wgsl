// Bounding box of the grid's points in data space, by one workgroup that
// strides over all points and then reduces: the camera is framed from these
// 8 floats, the only thing read back from the grid. bounds[1].w counts the
// non-finite values met (tested on the bits: NaN comparisons are not
// reliable across drivers), so bad data is an error rather than a picture.

#import grid_common

@group(0) @binding(2) var<storage, read_write> bounds: array<vec4<f32>, 2>;

const WG: u32 = 256u;
var<workgroup> lo: array<vec3<f32>, WG>;
var<workgroup> hi: array<vec3<f32>, WG>;
var<workgroup> bad: array<u32, WG>;

fn finite(v: f32) -> bool {
    return (bitcast<u32>(v) & 0x7f800000u) != 0x7f800000u;
}

@compute @workgroup_size(256)
fn bounds_main(@builtin(local_invocation_index) li: u32) {
    var a = vec3<f32>(3.0e38);
    var b = vec3<f32>(-3.0e38);
    var n = 0u;
    for (var i = li; i < gp.count; i += WG) {
        let p = data_point(i / gp.cols, i % gp.cols);
        if finite(p.x) && finite(p.y) && finite(p.z) {
            a = min(a, p);
            b = max(b, p);
        } else {
            n += 1u;
        }
    }
    lo[li] = a;
    hi[li] = b;
    bad[li] = n;
    workgroupBarrier();
    for (var s = WG / 2u; s > 0u; s = s / 2u) {
        if li < s {
            lo[li] = min(lo[li], lo[li + s]);
            hi[li] = max(hi[li], hi[li + s]);
            bad[li] = bad[li] + bad[li + s];
        }
        workgroupBarrier();
    }
    if li == 0u {
        bounds[0] = vec4<f32>(lo[0], 0.0);
        bounds[1] = vec4<f32>(hi[0], f32(bad[0]));
    }
}
