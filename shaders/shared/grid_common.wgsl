// Shared by render_bounds.wgsl and render_vertices.wgsl (`#import grid_common`):
// reads point (r, c) of a refined grid kept as packed f32, row-major,
// components interleaved (rows × cols × dim), and places it in data space.

struct GridParams {
    rows: u32,
    cols: u32,
    dim: u32,
    count: u32,
    // Height fields (dim 1): x = origin.x + r·step.x, y = origin.y + c·step.y.
    origin: vec4<f32>,
    step: vec4<f32>,
    // Data → world: world = data · scale + offset (per axis).
    scale: vec4<f32>,
    offset: vec4<f32>,
    // Colour-map parameter t = (z − zrange.x) · zrange.y.
    zrange: vec4<f32>,
}

@group(0) @binding(0) var<storage, read> grid: array<f32>;
@group(0) @binding(1) var<uniform> gp: GridParams;

fn data_point(r: u32, c: u32) -> vec3<f32> {
    let k = (r * gp.cols + c) * gp.dim;
    switch gp.dim {
        case 1u: {
            return vec3<f32>(gp.origin.x + f32(r) * gp.step.x, gp.origin.y + f32(c) * gp.step.y, grid[k]);
        }
        case 2u: {
            return vec3<f32>(grid[k], grid[k + 1u], 0.0);
        }
        default: {
            return vec3<f32>(grid[k], grid[k + 1u], grid[k + 2u]);
        }
    }
}
