// Overlay lines (control net, bounding-box frame): world-space segments from
// a storage buffer, pulled slightly towards the camera so that lines lying on
// the surface are not hidden by it.

struct LineVertex {
    pos: vec4<f32>,
    color: vec4<f32>,
}

struct LineFrame {
    view_proj: mat4x4<f32>,
    // x: depth pull in clip-space units of w.
    bias: vec4<f32>,
}

@group(0) @binding(0) var<storage, read> lv: array<LineVertex>;
@group(0) @binding(1) var<uniform> lf: LineFrame;

struct VOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VOut {
    let v = lv[vi];
    var out: VOut;
    var p = lf.view_proj * vec4<f32>(v.pos.xyz, 1.0);
    p.z = max(p.z - lf.bias.x * p.w, 0.0);
    out.clip = p;
    out.color = v.color;
    return out;
}

@fragment
fn fs_main(in: VOut) -> @location(0) vec4<f32> {
    return in.color;
}
