// Where an extended index lands on one axis: the WGSL twin of the boundary
// table `boundary::land` (src/boundary.rs), imported by both stencil kernels.
// The EXT_* mode codes come from `#import constants`, which the host
// generates from `Extension::code`, so the two cannot drift apart.
//
// Indices are those of the ghost-extended input (`AxisStep`): j_ext −
// ghost_lo is the input index. `periodic` (EXT_WRAP) takes it modulo n;
// `trim` and `extrapolate` (EXT_LINEAR) compute linear ghosts inline,
// f_{−k} = f_0 − k(f_1 − f_0) and f_{n−1+k} = f_{n−1} − k(f_{n−2} − f_{n−1})
// (trim keeps only outputs that never reach one); `reflect` (EXT_MIRROR)
// mirrors about the end samples, again and again when the stencil is wider
// than the input (period 2(n − 1)). No extended copy of a level is made.

// The value at an extended index is F(a) − k·(F(b) − F(a)); k = 0 (just
// F(a)) inside the input, when wrapping and when mirroring.
struct Landing {
    a: i32,
    b: i32,
    k: f32,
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

// x mirrored into 0..n about 0 and n − 1 (0 when n = 1).
fn mirror(x: i32, n: i32) -> i32 {
    if (x >= 0 && x < n) {
        return x;
    }
    if (n < 2) {
        return 0;
    }
    let p = 2 * (n - 1);
    let y = modulo(x, p);
    return select(y, p - y, y >= n);
}

fn land(j_ext: i32, n: i32, ghost_lo: i32, mode: u32) -> Landing {
    if (mode == EXT_WRAP) {
        let j = modulo(j_ext, n);
        return Landing(j, j, 0.0);
    }
    let j = j_ext - ghost_lo;
    if (j >= 0 && j < n) {
        return Landing(j, j, 0.0);
    }
    if (mode == EXT_MIRROR) {
        let m = mirror(j, n);
        return Landing(m, m, 0.0);
    }
    // Linear ghosts. Clamped: a one-point trim axis, or a cell's discarded
    // phases, may get here and must not read out of bounds.
    if (j < 0) {
        return Landing(0, min(1, n - 1), f32(-j));
    }
    return Landing(n - 1, max(n - 2, 0), f32(j - n + 1));
}
