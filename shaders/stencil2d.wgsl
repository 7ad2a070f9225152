// One refinement step of a grid by a general (non-separable) 2D mask:
// g_{i1,i2} = Σ a_{l1,l2} f_{(i1 − l1)/r, (i2 − l2)/r}; axis 0 (rows) goes with z1.
//
// Like stencil1d.wgsl, one source for every mask: the host specialises it per
// pass through the overrides ARITY, N_T_R, N_T_C, DIM and BORDER, so the
// loops have constant trip counts, the accumulators live in registers and
// the taps are uniform loads at constant offsets. Each invocation owns one
// coarse cell (q1, q2) and computes all r×r phase pairs of it: it walks the
// union tap window once, loads each input once and adds it into every phase
// pair's accumulator. Up to MAX_PHASES phase pairs (arity ≤ 4) fit in one
// group; larger arities run several groups, each re-reading the window.
//
// Boundaries per axis as in `AxisStep`, through the shared boundary table
// (shaders/shared/boundary.wgsl): wrap (periodic), stay inside (trim),
// linear ghosts (extrapolate) or mirror (reflect), inline — first along
// columns, then along rows, the order the reference extends in, so corner
// ghosts are the same bilinear extension. Cells whose window lies inside
// the input run with BORDER = false, without that logic; the frame of
// border cells runs as up to two BORDER = true dispatches.

#import constants
#import boundary
#import taps
#import dispatch

// Twin: `Stencil2Params` in src/gpu/params.rs (96 bytes).
//
// A dispatch runs `run_r × run_c` cells: run index k on an axis is cell
// `base + k`, plus `jump` once k reaches `split` (so one dispatch can cover
// both ends of an axis).
struct Params {
    rows_in: u32,
    cols_in: u32,
    rows_out: u32,
    cols_out: u32,
    first_r: i32,    // extended fine index of output row 0
    first_c: i32,
    q0_r: i32,       // coarse index of cell 0, per axis
    q0_c: i32,
    ghost_lo_r: i32, // ghost rows/columns before input 0 (extrapolate, reflect)
    ghost_lo_c: i32,
    mode_r: u32,     // EXT_*: how rows / columns outside the input land
    mode_c: u32,
    t_min_r: i32,    // smallest tap offset per axis
    t_min_c: i32,
    run_r: u32,      // cells this dispatch runs, per axis
    run_c: u32,
    base_r: u32,
    base_c: u32,
    split_r: u32,
    split_c: u32,
    jump_r: u32,
    jump_c: u32,
    base_x: u32,     // first run column / row of this dispatch
    base_y: u32,
}

override ARITY: u32 = 2u;
// Tap offsets per axis.
override N_T_R: u32 = 4u;
override N_T_C: u32 = 4u;
// Components per point, 1..=4.
override DIM: u32 = 1u;
// false: every cell of the dispatch reads only inside the input.
override BORDER: bool = true;
// Phase pairs per group (MAX_PHASES: constants): a constant, so the phase loops unroll.
override NPH: u32 = ARITY * ARITY;
override NP: u32 = min(NPH, MAX_PHASES);
// `main_tiled`: the tile's row stride (points) and the loads per invocation
// that fill it. The host only tiles when N_T_R · TW · DIM ≤ TILE_VALUES.
override TW: u32 = WG + N_T_C - 1u;
override LOADS: u32 = (N_T_R * TW + WG - 1u) / WG;

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;
// This pass's taps (`taps`, shared):
//   tap ((p1·r + p2)·N_T_R + k1)·N_T_C + k2 = a_{p1 + r·(t_min_r + k1), p2 + r·(t_min_c + k2)}
//   (0 outside the mask).

// A private copy of P, made once per invocation: llvmpipe reloads uniform
// fields at every use otherwise (measured: a quarter of the kernel time).
var<private> Q: Params;

fn fetch(row: i32, col: i32) -> vec4<f32> {
    let b = (u32(row) * Q.cols_in + u32(col)) * DIM;
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < DIM; c++) {
        v[c] = src[b + c];
    }
    return v;
}

fn along_cols(row: i32, c: Landing) -> vec4<f32> {
    let x = fetch(row, c.a);
    if (c.k == 0.0) {
        return x;
    }
    return x - c.k * (fetch(row, c.b) - x);
}

fn load(j1: i32, j2: i32) -> vec4<f32> {
    if (!BORDER) {
        return fetch(j1 - Q.ghost_lo_r, j2 - Q.ghost_lo_c);
    }
    let r = land(j1, i32(Q.rows_in), Q.ghost_lo_r, Q.mode_r);
    let c = land(j2, i32(Q.cols_in), Q.ghost_lo_c, Q.mode_c);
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

fn run_cell(run_r: u32, run_c: u32) {
    let q1 = Q.q0_r + i32(Q.base_r + run_r + select(0u, Q.jump_r, run_r >= Q.split_r));
    let q2 = Q.q0_c + i32(Q.base_c + run_c + select(0u, Q.jump_c, run_c >= Q.split_c));
    for (var g = 0u; g < NPH; g += NP) {
        var acc: Acc;
        for (var k1 = 0u; k1 < N_T_R; k1++) {
            let j1 = q1 - (Q.t_min_r + i32(k1));
            for (var k2 = 0u; k2 < N_T_C; k2++) {
                add_tap(&acc, g, k1 * N_T_C + k2, load(j1, q2 - (Q.t_min_c + i32(k2))));
            }
        }
        store_pairs(q1, q2, g, &acc);
    }
}

// The accumulators of phase pairs g ..< g + NP of a cell.
alias Acc = array<vec4<f32>, MAX_PHASES>;

// Adds the input f of tap t = k1·N_T_C + k2 into every phase pair of the group.
fn add_tap(acc: ptr<function, Acc>, g: u32, t: u32, f: vec4<f32>) {
    for (var p = 0u; p < NP; p++) {
        if (g + p < NPH) {
            (*acc)[p] += tap(t + (g + p) * N_T_R * N_T_C) * f;
        }
    }
}

// Stores phase pairs g ..< g + NP of cell (q1, q2) that fall in the output.
fn store_pairs(q1: i32, q2: i32, g: u32, acc: ptr<function, Acc>) {
    let r = i32(ARITY);
    for (var p = 0u; p < NP; p++) {
        let pp = g + p;
        let o1 = r * q1 + i32(pp / ARITY) - Q.first_r;
        let o2 = r * q2 + i32(pp % ARITY) - Q.first_c;
        if (pp < NPH && o1 >= 0 && o1 < i32(Q.rows_out) && o2 >= 0 && o2 < i32(Q.cols_out)) {
            store(u32(o1) * Q.cols_out + u32(o2), (*acc)[p]);
        }
    }
}

// The hooks of the entry point (`#import dispatch`): x runs cell
// columns, y cell rows.
fn fast_items() -> u32 {
    return Q.run_c;
}

fn first_item() -> vec2<u32> {
    return vec2<u32>(Q.base_x, Q.base_y);
}

fn run_item(col: u32, row: u32) {
    run_cell(row, col);
}

// The input window of a workgroup of `main_tiled`: tile point (k1, x) is
// input row q1 − t_min_r − k1, column x of the workgroup's span, value
// (k1·TW + x)·DIM + c. Only `main_tiled` uses it, so the plain kernel's
// pipelines declare no workgroup memory.
var<workgroup> T: array<f32, TILE_VALUES>;

@compute @workgroup_size(WG)
fn main_tiled(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    Q = P;
    // Interior runs have no jumps (split past every run index).
    let c0 = Q.base_x + wid.x * WG;
    let n = min(WG, Q.run_c - c0);
    let q1 = Q.q0_r + i32(Q.base_r + Q.base_y + wid.y);
    let q2_0 = Q.q0_c + i32(Q.base_c + c0);
    // Tile column x is input column j2_lo + x; cell c0 + i's tap k2 reads
    // tile column i + N_T_C − 1 − k2.
    let j2_lo = q2_0 - Q.t_min_c - i32(N_T_C - 1u) - Q.ghost_lo_c;
    let width = n + N_T_C - 1u;
    // A constant trip count keeps the barrier below in uniform control flow.
    for (var m = 0u; m < LOADS; m++) {
        let i = lid + m * WG;
        if (i < N_T_R * width) {
            let k1 = i / width;
            let x = i % width;
            let j1 = q1 - (Q.t_min_r + i32(k1)) - Q.ghost_lo_r;
            let b = (u32(j1) * Q.cols_in + u32(j2_lo + i32(x))) * DIM;
            let t = (k1 * TW + x) * DIM;
            for (var c = 0u; c < DIM; c++) {
                T[t + c] = src[b + c];
            }
        }
    }
    workgroupBarrier();
    if (lid >= n) {
        return;
    }
    let q2 = q2_0 + i32(lid);
    for (var g = 0u; g < NPH; g += NP) {
        var acc: Acc;
        for (var k1 = 0u; k1 < N_T_R; k1++) {
            for (var k2 = 0u; k2 < N_T_C; k2++) {
                let tb = (k1 * TW + lid + N_T_C - 1u - k2) * DIM;
                var f = vec4<f32>(0.0);
                for (var c = 0u; c < DIM; c++) {
                    f[c] = T[tb + c];
                }
                add_tap(&acc, g, k1 * N_T_C + k2, f);
            }
        }
        store_pairs(q1, q2, g, &acc);
    }
}
