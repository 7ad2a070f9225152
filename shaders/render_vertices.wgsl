// World-space positions and normals of every grid point, straight from the
// refined grid's buffer. Normals are the cross product of central differences
// along rows and columns (one-sided at the edges), taken in world space so
// they match the stretched box the picture shows.

#import grid_common

struct Vertex {
    // xyz world position, w the colour-map parameter in [0, 1].
    pos: vec4<f32>,
    nrm: vec4<f32>,
}

@group(0) @binding(2) var<storage, read_write> verts: array<Vertex>;

fn world(r: u32, c: u32) -> vec3<f32> {
    return data_point(r, c) * gp.scale.xyz + gp.offset.xyz;
}

@compute @workgroup_size(8, 8)
fn vertices_main(@builtin(global_invocation_id) g: vec3<u32>) {
    let r = g.y;
    let c = g.x;
    if r >= gp.rows || c >= gp.cols {
        return;
    }
    let r0 = select(r - 1u, 0u, r == 0u);
    let r1 = min(r + 1u, gp.rows - 1u);
    let c0 = select(c - 1u, 0u, c == 0u);
    let c1 = min(c + 1u, gp.cols - 1u);
    let du = world(r1, c) - world(r0, c);
    let dv = world(r, c1) - world(r, c0);
    let n = cross(du, dv);
    let l = length(n);
    var nrm = vec3<f32>(0.0, 0.0, 1.0);
    if l > 1e-30 {
        nrm = n / l;
    }
    let z = data_point(r, c).z;
    let t = clamp((z - gp.zrange.x) * gp.zrange.y, 0.0, 1.0);
    verts[r * gp.cols + c] = Vertex(vec4<f32>(world(r, c), t), vec4<f32>(nrm, 0.0));
}
