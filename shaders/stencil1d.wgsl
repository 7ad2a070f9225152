// One refinement step of a curve by a 1D mask: g_i = Σ_l a_l f_{(i − l)/r}.
//
// One kernel for every arity. The arity r is the pipeline-overridable
// constant ARITY, so the host builds one specialised pipeline per arity from
// this one source: binary, ternary and custom masks share one code path (one
// thing to validate against the f64 reference), while the phase loops still
// get constant trip counts and the accumulators can live in registers.
//
// Each invocation owns one coarse cell q and computes all r phases
// i = r·q + p of it. It walks the union of the phases' tap windows once,
// loading each input f_{q−t} once and adding a_{p + r·t} · f_{q−t} into the
// accumulator of every phase — inputs are read once per cell. Within a phase
// terms are added with t (and so the exponent l) increasing, the reference's
// order.
//
// Boundaries follow `AxisStep` (src/boundary.rs): indices are those of the
// ghost-extended input; `periodic` wraps modulo n_in, `trim` never leaves
// 0..n_in for a kept output, and `extrapolate` computes its linear ghost
// points inline (f_{−k} = f_0 − k(f_1 − f_0), f_{n−1+k} = f_{n−1} − k(f_{n−2} − f_{n−1}))
// so no extended copy of an intermediate level is ever made.

// Twin: `Stencil1Params` in src/gpu/params.rs (48 bytes).
struct Params {
    n_in: u32,       // input points, before ghost extension
    _pad0: u32,
    n_out: u32,      // output points
    n_cells: u32,    // coarse cells, one per invocation
    first: i32,      // extended fine index of output 0
    q0: i32,         // coarse index of the first cell (floor(first / r))
    ghost_lo: i32,   // ghost points before input 0 (extrapolate)
    wrap: u32,       // 1: indices modulo n_in (periodic)
    t_min: i32,      // smallest tap offset t of any phase
    n_t: u32,        // taps per phase: t = t_min ..< t_min + n_t
    tap_offset: u32, // this level's first tap in `taps`
    _pad: u32,
}

override ARITY: u32 = 2u;
// Components per point, 1..=4: also specialised, so the component loops
// unroll and points stay in registers.
override DIM: u32 = 1u;
// Accumulators per invocation; arities above this run in groups of phases
// (each group re-reads the window). Custom files allow arity ≤ 16.
const MAX_PHASES: u32 = 16u;
// Twin: `WORKGROUP_SIZE` in src/gpu/mod.rs.
const WG: u32 = 64u;

@group(0) @binding(0) var<uniform> P: Params;
@group(0) @binding(1) var<storage, read> src: array<f32>;
@group(0) @binding(2) var<storage, read_write> dst: array<f32>;
// Per level, phase-major: taps[tap_offset + p·n_t + k] = a_{p + r·(t_min + k)} (0 outside the mask).
@group(0) @binding(3) var<storage, read> taps: array<f32>;

// Input point j, clamped into 0..n_in: only cells' discarded phases reach
// outside, and they must not read out of bounds.
fn fetch(j: i32) -> vec4<f32> {
    let jj = u32(clamp(j, 0, i32(P.n_in) - 1));
    let b = jj * DIM;
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < DIM; c++) {
        v[c] = src[b + c];
    }
    return v;
}

// j mod n in 0..n. Only non-negative operands meet `%`: signed remainder
// of a negative number came out differently on the GL backend.
fn modulo(j: i32, n: i32) -> i32 {
    if (j >= 0 && j < n) {
        return j;
    }
    var k = j;
    if (k < 0) {
        k += n * ((n - 1 - k) / n);
    }
    return i32(u32(k) % u32(n));
}

// Point j of the extended input.
fn load(j_ext: i32) -> vec4<f32> {
    let n = i32(P.n_in);
    if (P.wrap != 0u) {
        return fetch(modulo(j_ext, n));
    }
    let j = j_ext - P.ghost_lo;
    if (j < 0) {
        let f0 = fetch(0);
        return f0 - f32(-j) * (fetch(1) - f0);
    }
    if (j >= n) {
        let f = fetch(n - 1);
        return f - f32(j - n + 1) * (fetch(n - 2) - f);
    }
    return fetch(j);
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
    let q = P.q0 + i32(cell);
    for (var g = 0u; g < ARITY; g += MAX_PHASES) {
        let np = min(ARITY - g, MAX_PHASES);
        var acc: array<vec4<f32>, MAX_PHASES>;
        for (var k = 0u; k < P.n_t; k++) {
            let f = load(q - (P.t_min + i32(k)));
            for (var p = 0u; p < np; p++) {
                acc[p] += taps[P.tap_offset + (g + p) * P.n_t + k] * f;
            }
        }
        for (var p = 0u; p < np; p++) {
            let o = i32(ARITY) * q + i32(g + p) - P.first;
            if (o >= 0 && o < i32(P.n_out)) {
                store(u32(o), acc[p]);
            }
        }
    }
}
