// The lit surface: two triangles per grid cell, vertices pulled from the
// storage buffer render_vertices.wgsl filled, two-sided Lambert shading with
// two directional lights fixed to the camera plus ambient, flat colour or a
// colour map by height.

struct Vertex {
    pos: vec4<f32>,
    nrm: vec4<f32>,
}

struct Frame {
    view_proj: mat4x4<f32>,
    view: mat4x4<f32>,
    // rgb flat colour; w > 0.5 selects the colour map.
    base: vec4<f32>,
    // View-space unit direction towards the light (xyz) and its weight (w).
    light0: vec4<f32>,
    light1: vec4<f32>,
    // x: ambient weight.
    ambient: vec4<f32>,
    // x: grid columns.
    dims: vec4<u32>,
    cmap: array<vec4<f32>, 9>,
}

@group(0) @binding(0) var<storage, read> verts: array<Vertex>;
@group(0) @binding(1) var<uniform> fr: Frame;

struct VOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) vpos: vec3<f32>,
    @location(1) vnrm: vec3<f32>,
    @location(2) t: f32,
}

@vertex
fn vs_main(@builtin(vertex_index) vi: u32) -> VOut {
    let quad = vi / 6u;
    let corner = vi % 6u;
    let cols = fr.dims.x;
    let r = quad / (cols - 1u);
    let c = quad % (cols - 1u);
    var dr = array<u32, 6>(0u, 1u, 1u, 0u, 1u, 0u);
    var dc = array<u32, 6>(0u, 0u, 1u, 0u, 1u, 1u);
    let v = verts[(r + dr[corner]) * cols + c + dc[corner]];
    var out: VOut;
    let w = vec4<f32>(v.pos.xyz, 1.0);
    out.clip = fr.view_proj * w;
    out.vpos = (fr.view * w).xyz;
    out.vnrm = (fr.view * vec4<f32>(v.nrm.xyz, 0.0)).xyz;
    out.t = v.pos.w;
    return out;
}

fn colormap(t: f32) -> vec3<f32> {
    let x = clamp(t, 0.0, 1.0) * 8.0;
    let i = min(u32(floor(x)), 7u);
    let f = x - f32(i);
    return mix(fr.cmap[i].rgb, fr.cmap[i + 1u].rgb, f);
}

@fragment
fn fs_main(in: VOut) -> @location(0) vec4<f32> {
    var n = normalize(in.vnrm);
    // Two-sided: light the side the camera sees.
    if dot(n, -in.vpos) < 0.0 {
        n = -n;
    }
    let shade = fr.ambient.x
        + fr.light0.w * max(dot(n, fr.light0.xyz), 0.0)
        + fr.light1.w * max(dot(n, fr.light1.xyz), 0.0);
    var base = fr.base.rgb;
    if fr.base.w > 0.5 {
        base = colormap(in.t);
    }
    return vec4<f32>(min(base * shade, vec3<f32>(1.0)), 1.0);
}
