// One refinement step of a grid by a general (non-separable) 2D mask:
// g_{i1,i2} = Σ a_{l1,l2} f_{(i1 − l1)/r, (i2 − l2)/r}; axis 0 (rows) goes with z1.
//
// Like stencil1d.wgsl, one source for every arity through the override
// constant ARITY (one specialised pipeline per arity). Each invocation owns one
// coarse cell (q1, q2) and computes all r×r phase pairs of it: it walks the
// union tap window once, loads each input once and adds it into every phase
// pair's accumulator. Up to MAX_PHASES phase pairs (arity ≤ 4) fit in one
// group; larger arities run several groups, each re-reading the window.
//
// Boundaries per axis as in `AxisStep`: wrap modulo the axis length
// (periodic), stay inside (trim) or extrapolate linear ghosts inline — first
// along columns, then along rows, the order `reference::step_grid` extends in,
// so corner ghosts are the same bilinear extension.

// Twin: `Stencil2Params` in src/gpu/params.rs (80 bytes).
struct Params {
    rows_in: u32,
    cols_in: u32,
    _pad0: u32,
    n_cells: u32,    // cell_rows × cell_cols, one per invocation
    rows_out: u32,
    cols_out: u32,
    cell_cols: u32,  // cells along axis 1
    tap_offset: u32, // this level's first tap in `taps`
    first_r: i32,    // extended fine index of output row 0
    first_c: i32,
    q0_r: i32,       // coarse index of the first cell, per axis
    q0_c: i32,
    ghost_lo_r: i32, // ghost rows/columns before input 0 (extrapolate)
    ghost_lo_c: i32,
    wrap_r: u32,     // 1: wrap modulo the axis length (periodic)
    wrap_c: u32,
    t_min_r: i32,    // smallest tap offset per axis
    t_min_c: i32,
    n_t_r: u32,      // tap offsets per axis
    n_t_c: u32,
}

override ARITY: u32 = 2u;
// Components per point, 1..=4: also specialised, so the component loops
// unroll and points stay in registers.
override DIM: u32 = 1u;
const MAX_PHASES: u32 = 16u;
// Twin: `WORKGROUP_SIZE` in src/gpu/mod.rs.
const WG: u32 = 64u;

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;
// Per level: taps[tap_offset + ((p1·r + p2)·n_t_r + k1)·n_t_c + k2]
//   = a_{p1 + r·(t_min_r + k1), p2 + r·(t_min_c + k2)} (0 outside the mask).
@group(0) @binding(3) var<storage, read> taps: array<f32>;

// j mod n in 0..n. Only non-negative operands meet `%`: signed remainder
// of a negative number came out differently on the GL backend.
fn modulo(j: i32, n: i32) -> i32 {
    var k = j;
    if (k < 0) {
        k += n * ((n - 1 - k) / n);
    }
    return i32(u32(k) % u32(n));
}

// Where an extended index lands on one axis: the value is
// F(a) − k·(F(b) − F(a)); k = 0 inside the input or when wrapping.
struct Axis {
    a: i32,
    b: i32,
    k: f32,
}

fn resolve(j_ext: i32, n: i32, ghost_lo: i32, wrap: u32) -> Axis {
    if (wrap != 0u) {
        let j = modulo(j_ext, n);
        return Axis(j, j, 0.0);
    }
    let j = j_ext - ghost_lo;
    // min(…, n − 1) keeps b in range for one-point trim axes, whose
    // discarded phases may still get here.
    if (j < 0) {
        return Axis(0, min(1, n - 1), f32(-j));
    }
    if (j >= n) {
        return Axis(n - 1, max(n - 2, 0), f32(j - n + 1));
    }
    return Axis(j, j, 0.0);
}

fn fetch(row: i32, col: i32) -> vec4<f32> {
    let b = (u32(row) * P.cols_in + u32(col)) * DIM;
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < DIM; c++) {
        v[c] = src[b + c];
    }
    return v;
}

fn along_cols(row: i32, c: Axis) -> vec4<f32> {
    let x = fetch(row, c.a);
    if (c.k == 0.0) {
        return x;
    }
    return x - c.k * (fetch(row, c.b) - x);
}

fn load(j1: i32, j2: i32) -> vec4<f32> {
    let r = resolve(j1, i32(P.rows_in), P.ghost_lo_r, P.wrap_r);
    let c = resolve(j2, i32(P.cols_in), P.ghost_lo_c, P.wrap_c);
    let x = along_cols(r.a, c);
    if (r.k == 0.0) {
        return x;
    }
    return x - r.k * (along_cols(r.b, c) - x);
}

fn store(o: u32, v: vec4<f32>) {
    let b = o * DIM;
    for (var c = 0u; c < DIM; c++) {
        dst[b + c] = v[c];
    }
}

@compute @workgroup_size(WG)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    // Dispatches over the per-dimension limit are split into rows of workgroups.
    let cell = (wid.y * nwg.x + wid.x) * WG + lid;
    if (cell >= P.n_cells) {
        return;
    }
    let q1 = P.q0_r + i32(cell / P.cell_cols);
    let q2 = P.q0_c + i32(cell % P.cell_cols);
    let r = i32(ARITY);
    let nph = ARITY * ARITY;
    let block = P.n_t_r * P.n_t_c;
    for (var g = 0u; g < nph; g += MAX_PHASES) {
        let np = min(nph - g, MAX_PHASES);
        var acc: array<vec4<f32>, MAX_PHASES>;
        for (var k1 = 0u; k1 < P.n_t_r; k1++) {
            let j1 = q1 - (P.t_min_r + i32(k1));
            for (var k2 = 0u; k2 < P.n_t_c; k2++) {
                let f = load(j1, q2 - (P.t_min_c + i32(k2)));
                let t = P.tap_offset + k1 * P.n_t_c + k2;
                for (var p = 0u; p < np; p++) {
                    acc[p] += taps[t + (g + p) * block] * f;
                }
            }
        }
        for (var p = 0u; p < np; p++) {
            let pp = g + p;
            let o1 = r * q1 + i32(pp / ARITY) - P.first_r;
            let o2 = r * q2 + i32(pp % ARITY) - P.first_c;
            if (o1 >= 0 && o1 < i32(P.rows_out) && o2 >= 0 && o2 < i32(P.cols_out)) {
                store(u32(o1) * P.cols_out + u32(o2), acc[p]);
            }
        }
    }
}
