// One refinement step of a curve by a 1D mask: g_i = Σ_l a_l f_{(i − l)/r}.
//
// One source for every mask. The host specialises it per pass through the
// pipeline-overridable constants ARITY (phases), N_T (taps per phase), DIM
// (components) and BORDER, so every loop below has a constant trip count:
// the compiler unrolls them, the accumulators live in registers and every
// tap is a load at a constant offset of a uniform block (no per-invocation
// gather). Binary, ternary, fused and custom masks share this one code path,
// which is the one validated against the f64 reference.
//
// Each invocation owns one coarse cell q and computes all r phases
// i = r·q + p of it. It walks the union of the phases' tap windows once,
// loading each input f_{q−t} once and adding a_{p + r·t} · f_{q−t} into the
// accumulator of every phase — inputs are read once per cell. Within a phase
// terms are added with t (and so the exponent l) increasing, the reference's
// order.
//
// Boundaries follow `AxisStep` (src/boundary.rs) through the shared boundary
// table (shaders/shared/boundary.wgsl): indices are those of the
// ghost-extended input, and wrapped, ghost and mirrored points are computed
// inline, so no extended copy of an intermediate level is ever made. The
// host runs the cells whose whole window lies inside the input with
// BORDER = false, which drops that logic (and its integer division) from
// the hot loop, and only the few cells near the ends with BORDER = true.
//
// `main_tiled` (interior runs of the passes along a grid's columns, when the
// schedule asks for workgroup tiles) is built for real GPUs: each
// invocation runs CELLS consecutive cells of its line, first copying the
// window they read (CELLS + N_T − 1 inputs per term read) into its column
// of the workgroup's tile, so each input is loaded once per workgroup
// instead of once per tap; the workgroup's lines are neighbours, so the
// loads of a tile row coalesce. Its emulator twin is
// `Stencil1::main_tiled` (src/gpu/emulate/tiled.rs).

#import constants
#import boundary
#import taps
#import dispatch

// Twin: `Stencil1Params` in src/gpu/params.rs (80 bytes).
//
// The kernel refines `n_batch` independent lines at once. Point j of line b
// starts at value `b·in_batch + j·in_point` of `src` (components contiguous);
// output o of line b at `b·out_batch + o·out_point` of `dst`. A curve is one
// line with point stride DIM; the separable grid passes are the rows
// (stride DIM) or the columns (stride cols·DIM) of a row-major grid.
//
// A dispatch runs `n_run` cells of every line: run index k is cell
// `cell_base + k`, plus `jump` once k reaches `split` (so one border
// dispatch covers both ends of a line).
struct Params {
    n_in: u32,       // input points per line, before ghost extension
    n_batch: u32,    // lines
    n_out: u32,      // output points per line
    n_run: u32,      // cells per line this dispatch runs
    first: i32,      // extended fine index of output 0
    q0: i32,         // coarse index of cell 0 (floor(first / r))
    ghost_lo: i32,   // ghost points before input 0 (extrapolate, reflect)
    mode: u32,       // EXT_*: how indices outside the input land
    t_min: i32,      // smallest tap offset t of any phase
    cell_base: u32,  // cell of run index 0
    split: u32,      // run indices from here on skip `jump` cells
    jump: u32,
    lines_fast: u32, // 1: neighbouring invocations take neighbouring lines
    in_point: u32,   // value strides, see above
    in_batch: u32,
    out_point: u32,
    out_batch: u32,
    fast_base: u32,  // first fast / slow index of this dispatch
    slow_base: u32,
    term_stride: u32, // values between the terms' copies of the lines (TERMS > 1)
}

override ARITY: u32 = 2u;
// Taps per phase: t = t_min ..< t_min + N_T.
override N_T: u32 = 4u;
// Components per point, 1..=4.
override DIM: u32 = 1u;
// false: every cell of the dispatch reads only inside the input.
override BORDER: bool = true;
// true: every point is one aligned vec4 (DIM = 4, all strides multiples of
// 4), moved as a whole — llvmpipe's vec4 accesses cost about what a scalar
// does. Four one-component lines side by side run this way too.
override VEC: bool = false;
// Terms of a low-rank pass (at most MAX_TERMS): the taps hold TERMS tables
// of ARITY·N_T, term after term. SUM (the row pass): term s reads its own
// lines, `s·term_stride` values on, and all terms add into one output. Not
// SUM (the column pass): every term reads the same lines and writes its own
// copy, `s·term_stride` values on. TERMS = 1 is the plain stencil either way.
override TERMS: u32 = 1u;
override SUM: bool = false;
// MAX_PHASES (constants): accumulators per invocation; arities above it run
// in groups of phases (each group re-reads the window).
// Phases per group: a constant, so the phase loops unroll.
override NP: u32 = min(ARITY, MAX_PHASES);
// `main_tiled`: consecutive cells per invocation, the terms whose lines a
// cell reads (each its own with SUM, else one set), and the tile rows per
// term. The host only tiles when READ_TERMS · TROWS · WG ≤ TILE_VALUES / 4.
override CELLS: u32 = 1u;
override READ_TERMS: u32 = select(1u, TERMS, SUM);
override TROWS: u32 = CELLS + N_T - 1u;

@group(0) @binding(0) var<uniform> P: Params;
// The data as vec4s; value i is src[i / 4][i % 4].
@group(0) @binding(1) var<storage, read> src: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> dst: array<vec4<f32>>;
// This pass's taps (`taps`, shared), phase-major:
// tap p·N_T + k = a_{p + r·(t_min + k)} (0 outside the mask).

// A private copy of P, made once per invocation: llvmpipe reloads uniform
// fields at every use otherwise (measured: a quarter of the kernel time).
var<private> Q: Params;

// The first value of this invocation's line in `src` and in `dst`.
var<private> line_in: u32;
var<private> line_out: u32;

// Input point j, which must be in 0..n_in.
fn fetch(j: i32) -> vec4<f32> {
    let b = line_in + u32(j) * Q.in_point;
    if (VEC) {
        return src[b / 4u];
    }
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < DIM; c++) {
        let i = b + c;
        v[c] = src[i / 4u][i % 4u];
    }
    return v;
}

// Point j of the extended input, for cells near the ends.
fn load_border(j_ext: i32) -> vec4<f32> {
    let at = land(j_ext, i32(Q.n_in), Q.ghost_lo, Q.mode);
    let x = fetch(at.a);
    if (at.k == 0.0) {
        return x;
    }
    return x - at.k * (fetch(at.b) - x);
}

fn load(j_ext: i32) -> vec4<f32> {
    if (BORDER) {
        return load_border(j_ext);
    }
    return fetch(j_ext - Q.ghost_lo);
}

fn store(o: u32, v: vec4<f32>) {
    let b = line_out + o * Q.out_point;
    if (VEC) {
        dst[b / 4u] = v;
        return;
    }
    for (var c = 0u; c < DIM; c++) {
        let i = b + c;
        dst[i / 4u][i % 4u] = v[c];
    }
}

fn run_cell(line: u32, run: u32) {
    let cell = Q.cell_base + run + select(0u, Q.jump, run >= Q.split);
    let q = Q.q0 + i32(cell);
    line_in = line * Q.in_batch;
    line_out = line * Q.out_batch;
    // The plain stencil and the summing row pass stay inline here: with
    // that loop in a function of its own, llvmpipe ran W7's kernels about
    // 25 % slower (12 alternated rounds, kernel medians 16.7 against
    // 13.1 ms), presumably keeping the accumulators out of registers.
    if (!SUM && TERMS > 1u) {
        for (var g = 0u; g < ARITY; g += NP) {
            split_terms(line, q, g);
        }
        return;
    }
    for (var g = 0u; g < ARITY; g += NP) {
        var acc: array<vec4<f32>, MAX_PHASES>;
        for (var s = 0u; s < TERMS; s++) {
            line_in = line * Q.in_batch + select(0u, s * Q.term_stride, SUM);
            for (var k = 0u; k < N_T; k++) {
                let f = load(q - (Q.t_min + i32(k)));
                for (var p = 0u; p < NP; p++) {
                    if (g + p < ARITY) {
                        acc[p] += tap((s * ARITY + g + p) * N_T + k) * f;
                    }
                }
            }
        }
        for (var p = 0u; p < NP; p++) {
            let o = i32(ARITY) * q + i32(g + p) - Q.first;
            if (g + p < ARITY && o >= 0 && o < i32(Q.n_out)) {
                store(u32(o), acc[p]);
            }
        }
    }
}

// Phases g ..< g + NP of cell q for every term, each into its own copy of
// the output lines (s·term_stride on): the terms read the same inputs, so
// each is loaded once for all of them.
fn split_terms(line: u32, q: i32, g: u32) {
    var acc: SplitAcc;
    for (var k = 0u; k < N_T; k++) {
        split_add(&acc, g, k, load(q - (Q.t_min + i32(k))));
    }
    split_store(line, q, g, &acc);
}

// The accumulators of `split_terms`: acc[s·NP + p] is term s, phase g + p.
alias SplitAcc = array<vec4<f32>, MAX_TERMS * MAX_PHASES>;

// Adds tap k's input f into every term's phases g ..< g + NP.
fn split_add(acc: ptr<function, SplitAcc>, g: u32, k: u32, f: vec4<f32>) {
    for (var s = 0u; s < TERMS; s++) {
        for (var p = 0u; p < NP; p++) {
            if (g + p < ARITY) {
                (*acc)[s * NP + p] += tap((s * ARITY + g + p) * N_T + k) * f;
            }
        }
    }
}

// Stores every term's phases g ..< g + NP of cell q, each into its own
// copy of the output lines.
fn split_store(line: u32, q: i32, g: u32, acc: ptr<function, SplitAcc>) {
    for (var s = 0u; s < TERMS; s++) {
        line_out = line * Q.out_batch + s * Q.term_stride;
        for (var p = 0u; p < NP; p++) {
            let o = i32(ARITY) * q + i32(g + p) - Q.first;
            if (g + p < ARITY && o >= 0 && o < i32(Q.n_out)) {
                store(u32(o), (*acc)[s * NP + p]);
            }
        }
    }
}

// The hooks of the entry point (`#import dispatch`): x runs the fast
// index (cells, or lines when lines_fast), y the slow one.
fn first_item() -> vec2<u32> {
    return vec2<u32>(Q.fast_base, Q.slow_base);
}

fn run_item(f: u32, s: u32) {
    let fast_lines = Q.lines_fast != 0u;
    // select, not if: lanes do not diverge on a uniform choice.
    run_cell(select(s, f, fast_lines), select(f, s, fast_lines));
}

fn fast_items() -> u32 {
    return select(Q.n_run, Q.n_batch, Q.lines_fast != 0u);
}

// The windows of `main_tiled`'s invocations: input `k` of term `s`'s
// window of invocation `lid` at (s·TROWS + k)·WG + lid, so a tile row is
// WG neighbouring lines. Only `main_tiled` uses it, so the plain kernel's
// pipelines declare no workgroup memory.
var<workgroup> T: array<vec4<f32>, TILE_VALUES / 4u>;
var<private> LID: u32;

// Tap k's input of the block's cell c in term s's window.
fn tile_in(s: u32, c: u32, k: u32) -> vec4<f32> {
    return T[(s * TROWS + c + N_T - 1u - k) * WG + LID];
}

@compute @workgroup_size(WG)
fn main_tiled(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    Q = P;
    LID = lid;
    // Each invocation reads back only its own column: no barrier.
    let line = Q.fast_base + wid.x * WG + lid;
    if (line >= Q.n_batch) {
        return;
    }
    // Interior runs have no jumps (split past every run index).
    let run0 = (Q.slow_base + wid.y) * CELLS;
    let n = min(CELLS, Q.n_run - run0);
    let q0 = Q.q0 + i32(Q.cell_base + run0);
    // Window row k is input q0 − t_min − (N_T − 1) + k.
    let j0 = q0 - Q.t_min - i32(N_T - 1u);
    for (var s = 0u; s < READ_TERMS; s++) {
        line_in = line * Q.in_batch + s * Q.term_stride;
        for (var k = 0u; k < TROWS; k++) {
            if (k < n + N_T - 1u) {
                T[(s * TROWS + k) * WG + lid] = load(j0 + i32(k));
            }
        }
    }
    for (var c = 0u; c < CELLS; c++) {
        if (c < n) {
            tiled_cell(line, q0 + i32(c), c);
        }
    }
}

// `run_cell` and `split_terms` with the inputs from the tile: the same
// arithmetic in the same order. (The summing loop is written out as in
// `run_cell`, which keeps it inline for llvmpipe's sake.)
fn tiled_cell(line: u32, q: i32, c: u32) {
    for (var g = 0u; g < ARITY; g += NP) {
        if (!SUM && TERMS > 1u) {
            var acc: SplitAcc;
            for (var k = 0u; k < N_T; k++) {
                split_add(&acc, g, k, tile_in(0u, c, k));
            }
            split_store(line, q, g, &acc);
        } else {
            var acc: array<vec4<f32>, MAX_PHASES>;
            for (var s = 0u; s < TERMS; s++) {
                for (var k = 0u; k < N_T; k++) {
                    let f = tile_in(select(0u, s, SUM), c, k);
                    for (var p = 0u; p < NP; p++) {
                        if (g + p < ARITY) {
                            acc[p] += tap((s * ARITY + g + p) * N_T + k) * f;
                        }
                    }
                }
            }
            line_out = line * Q.out_batch;
            for (var p = 0u; p < NP; p++) {
                let o = i32(ARITY) * q + i32(g + p) - Q.first;
                if (g + p < ARITY && o >= 0 && o < i32(Q.n_out)) {
                    store(u32(o), acc[p]);
                }
            }
        }
    }
}
