//! Values worked out by hand from the contract (SPEC §1–§3 in our words in
//! the crate docs), independent of any of our code: every expected number
//! below was derived from the formulas in the comments, with exact rational
//! arithmetic, never taken from a backend's output. Each case is checked on
//! the f64 reference, the fast CPU backend (f64 and f32, fused and
//! level by level) and the GPU (f32, NaN-poisoned buffers).
//!
//! Conventions used throughout (SPEC §1, §3):
//! - one step: `g_i = Σ_j a_{i − r·j} f_j` (2D: `g_{i1,i2} = Σ a_{i1−r·j1, i2−r·j2} f_{j1,j2}`,
//!   the first index is the row and goes with `z1`);
//! - periodic: `j` taken modulo N, outputs `g_0 ..= g_{rN−1}`;
//! - trim: keep the `g_i` for which every `j` with `lo ≤ i − r·j ≤ hi` is in `0..N`;
//! - extrapolate (the crate's definition, `subdiv::Boundary::Extrapolate` and
//!   `subdiv::boundary::extend_linear`): the input is extended linearly,
//!   `f_{−k} = f_0 − k(f_1 − f_0)`, `f_{N−1+k} = f_{N−1} + k(f_{N−1} − f_{N−2})`,
//!   and the kept outputs are the `g_i` with `(i − τ)/r ∈ [0, N − 1]`, where
//!   `τ = Σ_l l·a_l / r` is the mask's centre; in 2D per axis, with each
//!   axis's factor's centre.
//!
//! Tolerances (relative to the largest expected magnitude): f64 `1e-13`
//! (the exact rationals rounded once, plus a few roundings per tap); fast
//! CPU f32 `2e-6` per level (tests/cpu/fast_cpu.rs, `subdiv::cpu`); GPU f32
//! `1e-5` per level (the bench's documented GPU tolerance, a loose cover of
//! the ~1e-6 per level of SPEC §6).

use crate::support::cpu_door;
use crate::support::via_door;
use subdiv::cpu::CpuOptions;
use subdiv::gpu::{GpuContext, RunOptions};

use crate::support::harness;
use subdiv::scheme::CustomMasks;
use subdiv::{reference, Boundary, Curve, Grid, Mask1, Scheme};
use via_door::ViaDoor;

/// `n / d` as f64.
fn q(n: i64, d: i64) -> f64 {
    n as f64 / d as f64
}

/// P(1,0,1/10) (SPEC §2.1): `q = ((1+z)/2)^4 · (8μz² + (2−16μ)z + 8μ)` with
/// μ = 1/10, i.e. `(1+z)^4/16 · (4/5 z² + 2/5 z + 4/5)`:
///
/// ```text
/// (1,4,6,4,1) * (4,2,4)/5 = (4, 18, 36, 44, 36, 18, 4)/5,  /16:
/// a_0..a_6 = (4, 18, 36, 44, 36, 18, 4)/80 = 1/20, 9/40, 9/20, 11/20, 9/20, 9/40, 1/20
/// ```
///
/// lo = 0, hi = 6 (m + 3n + 6 = 7 taps). Sum rules: even taps
/// (4+36+36+4)/80 = 1, odd (18+44+18)/80 = 1. Centre
/// τ = Σ l·a_l / 2 = (18 + 72 + 132 + 144 + 90 + 24)/80/2 = 6/2 = 3.
fn p10() -> Scheme {
    Scheme::binary(1, 0, 0.1).unwrap()
}

/// The 4-point curve of every curve case: f = (1, 3, 7, 2), D = 1.
fn curve4() -> Curve {
    Curve::new(1, vec![1.0, 3.0, 7.0, 2.0]).unwrap()
}

/// An arity-2 custom mask with lo = −3 and no symmetry (a mirrored or
/// shifted mask gives other values): exponents −3..=1,
/// `c_{−3}, c_{−2}, c_{−1}, c_0, c_1 = 1/4, 1/4, 1/2, 3/4, 1/4`.
/// Sum rules: even exponents (−2, 0): 1/4 + 3/4 = 1; odd (−3, −1, 1):
/// 1/4 + 1/2 + 1/4 = 1. Centre τ = (−3/4 − 2/4 − 1/2 + 0 + 1/4)/2 = −3/4.
fn custom_lo3() -> Scheme {
    let m = Mask1::new(2, -3, vec![0.25, 0.25, 0.5, 0.75, 0.25]).unwrap();
    Scheme::Custom(CustomMasks::Curve(vec![m]))
}

/// One hand-worked curve case.
struct CurveCase {
    what: &'static str,
    scheme: Scheme,
    boundary: Boundary,
    levels: usize,
    want: Vec<f64>,
}

fn curve_cases() -> Vec<CurveCase> {
    use Boundary::*;
    vec![
        // Periodic, one level, N = 4 → 8 points g_0..g_7. Output i reads
        // a_l f_{(i−l)/2 mod 4} for l ≡ i (mod 2):
        //   g_0 = a_0 f_0 + a_2 f_3 + a_4 f_2 + a_6 f_1 = (4·1 + 36·2 + 36·7 + 4·3)/80 = 340/80 = 17/4
        //   g_1 = a_1 f_0 + a_3 f_3 + a_5 f_2           = (18·1 + 44·2 + 18·7)/80     = 232/80 = 29/10
        //   g_2 = a_0 f_1 + a_2 f_0 + a_4 f_3 + a_6 f_2 = (4·3 + 36·1 + 36·2 + 4·7)/80 = 148/80 = 37/20
        //   g_3 = a_1 f_1 + a_3 f_0 + a_5 f_3           = (54 + 44 + 36)/80           = 134/80 = 67/40
        //   g_4 = a_0 f_2 + a_2 f_1 + a_4 f_0 + a_6 f_3 = (28 + 108 + 36 + 8)/80      = 180/80 = 9/4
        //   g_5 = a_1 f_2 + a_3 f_1 + a_5 f_0           = (126 + 132 + 18)/80         = 276/80 = 69/20
        //   g_6 = a_0 f_3 + a_2 f_2 + a_4 f_1 + a_6 f_0 = (8 + 252 + 108 + 4)/80      = 372/80 = 93/20
        //   g_7 = a_1 f_3 + a_3 f_2 + a_5 f_1           = (36 + 308 + 54)/80          = 398/80 = 199/40
        CurveCase {
            what: "P(1,0,1/10) periodic, 1 level",
            scheme: p10(),
            boundary: Periodic,
            levels: 1,
            want: vec![
                q(17, 4),
                q(29, 10),
                q(37, 20),
                q(67, 40),
                q(9, 4),
                q(69, 20),
                q(93, 20),
                q(199, 40),
            ],
        },
        // Periodic, two levels: the same step on the 8 points above (mod 8),
        // e.g. g'_0 = (4·17/4 + 36·199/40 + 36·93/20 + 4·69/20)/80... worked
        // the same way for all 16 (exact rationals).
        CurveCase {
            what: "P(1,0,1/10) periodic, 2 levels",
            scheme: p10(),
            boundary: Periodic,
            levels: 2,
            want: vec![
                q(3773, 800),
                q(3791, 800),
                q(3623, 800),
                q(263, 64),
                q(2847, 800),
                q(1187, 400),
                q(1947, 800),
                q(131, 64),
                q(59, 32),
                q(59, 32),
                q(65, 32),
                q(153, 64),
                q(461, 160),
                q(69, 20),
                q(641, 160),
                q(285, 64),
            ],
        },
        // Trim, one level: L = 7, lo = 0, so i = L−2 ..= 2N−1 = 5..=7
        // (2N − L + 2 = 3 points): i = 5 reads j = 0,1,2; i = 7 reads j = 1,2,3;
        // i = 4 would read j = −1 and i = 8 j = 4. The values are g_5, g_6, g_7
        // of the periodic step (no wrapped input is read): 69/20, 93/20, 199/40.
        CurveCase {
            what: "P(1,0,1/10) trim, 1 level",
            scheme: p10(),
            boundary: Trim,
            levels: 1,
            want: vec![q(69, 20), q(93, 20), q(199, 40)],
        },
        // Trim, two levels: 3 points → 2·3 − 7 + 2 = 1 point, i = 5:
        //   g_5 = a_1 h_2 + a_3 h_1 + a_5 h_0 with h = (69/20, 93/20, 199/40)
        //       = (18·199/40 + 44·93/20 + 18·69/20)/80 = (3582/40 + 8184/40 + 2484/40)/80
        //       = 14250/3200 = 285/64.
        CurveCase {
            what: "P(1,0,1/10) trim, 2 levels",
            scheme: p10(),
            boundary: Trim,
            levels: 2,
            want: vec![q(285, 64)],
        },
        // Extrapolate, one level: τ = 3, keep i = ⌈3⌉ ..= ⌊3 + 2·3⌋ = 3..=9
        // (7 points). Ghosts: f_{−1} = 1 − 2 = −1, f_{−2} = −3, f_4 = 2 − 5 = −3, f_5 = −8.
        //   g_3 = a_1 f_1 + a_3 f_0 + a_5 f_{−1} = (54 + 44 − 18)/80 = 1
        //   g_4 = a_0 f_2 + a_2 f_1 + a_4 f_0 + a_6 f_{−1} = (28 + 108 + 36 − 4)/80 = 168/80 = 21/10
        //   g_5..g_7 = 69/20, 93/20, 199/40 (all inputs real, as in trim)
        //   g_8 = a_0 f_4 + a_2 f_3 + a_4 f_2 + a_6 f_1 = (−12 + 72 + 252 + 12)/80 = 324/80 = 81/20
        //   g_9 = a_1 f_4 + a_3 f_3 + a_5 f_2 = (−54 + 88 + 126)/80 = 160/80 = 2
        // (g_3 = f_0 and g_9 = f_3: the mask is symmetric about τ and the
        // ghosts continue the end segments linearly.)
        CurveCase {
            what: "P(1,0,1/10) extrapolate, 1 level",
            scheme: p10(),
            boundary: Extrapolate,
            levels: 1,
            want: vec![
                1.0,
                q(21, 10),
                q(69, 20),
                q(93, 20),
                q(199, 40),
                q(81, 20),
                2.0,
            ],
        },
        // Extrapolate, two levels: the same rule on the 7 points above,
        // i = 3..=3 + 2·6 = 15 (13 points), ghosts of (1, 21/10, …, 81/20, 2).
        CurveCase {
            what: "P(1,0,1/10) extrapolate, 2 levels",
            scheme: p10(),
            boundary: Extrapolate,
            levels: 2,
            want: vec![
                1.0,
                q(25, 16),
                q(69, 32),
                q(139, 50),
                q(2733, 800),
                q(3199, 800),
                q(285, 64),
                q(753, 160),
                q(751, 160),
                q(703, 160),
                q(243, 64),
                q(95, 32),
                2.0,
            ],
        },
        // Custom lo = −3, periodic, one level: output i reads c_l f_{(i−l)/2}
        // for l ∈ −3..=1, l ≡ i (mod 2):
        //   g_0 = c_{−2} f_1 + c_0 f_0 = 3/4 + 3/4 = 3/2
        //   g_1 = c_{−3} f_2 + c_{−1} f_1 + c_1 f_0 = 7/4 + 3/2 + 1/4 = 7/2
        //   g_2 = c_{−2} f_2 + c_0 f_1 = 7/4 + 9/4 = 4
        //   g_3 = c_{−3} f_3 + c_{−1} f_2 + c_1 f_1 = 1/2 + 7/2 + 3/4 = 19/4
        //   g_4 = c_{−2} f_3 + c_0 f_2 = 1/2 + 21/4 = 23/4
        //   g_5 = c_{−3} f_0 + c_{−1} f_3 + c_1 f_2 = 1/4 + 1 + 7/4 = 3   (f_4 = f_0)
        //   g_6 = c_{−2} f_0 + c_0 f_3 = 1/4 + 3/2 = 7/4                  (f_4 = f_0)
        //   g_7 = c_{−3} f_1 + c_{−1} f_0 + c_1 f_3 = 3/4 + 1/2 + 1/2 = 7/4 (f_5 = f_1, f_4 = f_0)
        CurveCase {
            what: "custom lo=−3 periodic, 1 level",
            scheme: custom_lo3(),
            boundary: Periodic,
            levels: 1,
            want: vec![1.5, 3.5, 4.0, q(19, 4), q(23, 4), 3.0, q(7, 4), q(7, 4)],
        },
        // Custom lo = −3, trim: i needs j ∈ [⌈(i−1)/2⌉, ⌊(i+3)/2⌋] ⊂ 0..4, i.e.
        // i ∈ [hi − r + 1, rN + lo − 1] = [0, 4]: g_0..g_4 of the periodic step
        // above (they read no wrapped input): 3/2, 7/2, 4, 19/4, 23/4. Note
        // the kept outputs start at i = 0 although lo = −3.
        CurveCase {
            what: "custom lo=−3 trim, 1 level",
            scheme: custom_lo3(),
            boundary: Trim,
            levels: 1,
            want: vec![1.5, 3.5, 4.0, q(19, 4), q(23, 4)],
        },
        // Custom lo = −3, trim, two levels: 5 points → i = 0..=2·5 − 4 = 6, on
        // h = (3/2, 7/2, 4, 19/4, 23/4):
        //   g_0 = c_{−2} h_1 + c_0 h_0 = 7/8 + 9/8 = 2
        //   g_1 = c_{−3} h_2 + c_{−1} h_1 + c_1 h_0 = 1 + 7/4 + 3/8 = 25/8
        //   g_2 = c_{−2} h_2 + c_0 h_1 = 1 + 21/8 = 29/8
        //   g_3 = c_{−3} h_3 + c_{−1} h_2 + c_1 h_1 = 19/16 + 2 + 7/8 = 65/16
        //   g_4 = c_{−2} h_3 + c_0 h_2 = 19/16 + 3 = 67/16
        //   g_5 = c_{−3} h_4 + c_{−1} h_3 + c_1 h_2 = 23/16 + 19/8 + 1 = 77/16
        //   g_6 = c_{−2} h_4 + c_0 h_3 = 23/16 + 57/16 = 5
        CurveCase {
            what: "custom lo=−3 trim, 2 levels",
            scheme: custom_lo3(),
            boundary: Trim,
            levels: 2,
            want: vec![
                2.0,
                q(25, 8),
                q(29, 8),
                q(65, 16),
                q(67, 16),
                q(77, 16),
                5.0,
            ],
        },
        // Custom lo = −3, extrapolate: τ = −3/4, keep i = ⌈−3/4⌉ ..= ⌊−3/4 + 6⌋
        // = 0..=5. g_0..g_4 read real inputs only (as in trim); g_5 reads
        // f_4 = 2 + (2 − 7) = −3: g_5 = c_{−3} f_4 + c_{−1} f_3 + c_1 f_2
        // = −3/4 + 1 + 7/4 = 2.
        CurveCase {
            what: "custom lo=−3 extrapolate, 1 level",
            scheme: custom_lo3(),
            boundary: Extrapolate,
            levels: 1,
            want: vec![1.5, 3.5, 4.0, q(19, 4), q(23, 4), 2.0],
        },
    ]
}

/// The 4×5 grid of the 2D cases: `f_{j1,j2} = u_{j1}·v_{j2} + t_{j2}` with
/// u = (1, 2, 0, 3), v = (2, −1, 1, 0, 3), t = (0, 1, 4, 9, 16) (rank 2, so
/// a transposed or mirrored kernel gives other values):
///
/// ```text
/// 2  0  5  9 19
/// 4 −1  6  9 22
/// 0  1  4  9 16
/// 6 −2  7  9 25
/// ```
fn grid45() -> Grid {
    let (u, v, t) = (
        [1.0, 2.0, 0.0, 3.0],
        [2.0, -1.0, 1.0, 0.0, 3.0],
        [0.0, 1.0, 4.0, 9.0, 16.0],
    );
    let data = (0..4)
        .flat_map(|i| (0..5).map(move |j| u[i] * v[j] + t[j]))
        .collect();
    Grid::new(4, 5, 1, data).unwrap()
}

/// One hand-worked grid case: expected rows × cols, row-major.
struct GridCase {
    what: &'static str,
    boundary: Boundary,
    shape: (usize, usize),
    want: Vec<f64>,
}

/// Bivariate P(1,0,1/10) (SPEC §2.2): `q(z1, z2) = α(z1)·γ(z1)·γ(z2)`, the
/// product of the 7-tap `a(z1)` above along the rows (axis 0, lo = 0,
/// τ = 3) and `b(z2) = γ_μ(z2) = (1+z)^3/8 · (4/5 z² + 2/5 z + 4/5)` along
/// the columns: `(1,3,3,1) * (4,2,4)/5 = (4,14,22,22,14,4)/5`, /8:
/// `b_0..b_5 = (4, 14, 22, 22, 14, 4)/40`, lo = 0, τ_b = (14 + 44 + 66 + 56
/// + 20)/40/2 = 5/2. Each output is `g_{i1,i2} = Σ a_{i1−2j1} b_{i2−2j2} f_{j1,j2}`.
fn grid_cases() -> Vec<GridCase> {
    vec![
        // Trim per axis: rows (N = 4, L = 7) keep i1 = 5..=7; columns
        // (N = 5, L = 6) keep i2 = L−2 ..= 2N−1 = 4..=9: 3 × 6. Worked entry
        // (i1, i2) = (5, 4): rows j1 ∈ {0,1,2} with a_5, a_3, a_1; columns
        // j2 ∈ {0,1,2} with b_4, b_2, b_0:
        //   column sums s_{j1} = (14 f_{j1,0} + 22 f_{j1,1} + 4 f_{j1,2})/40
        //     = (28 + 0 + 20)/40 = 6/5, (56 − 22 + 24)/40 = 29/20, (0 + 22 + 16)/40 = 19/20
        //   g = (18·6/5 + 44·29/20 + 18·19/20)/80 = (432 + 1276 + 342)/1600 = 2050/1600 = 41/32.
        GridCase {
            what: "bivariate P(1,0,1/10) trim, 4×5",
            boundary: Boundary::Trim,
            shape: (3, 6),
            want: vec![
                q(41, 32),
                q(39, 20),
                q(743, 200),
                q(4837, 800),
                q(7049, 800),
                q(9979, 800),
                q(49, 40),
                q(39, 20),
                q(367, 100),
                q(1189, 200),
                q(1733, 200),
                q(2443, 200),
                q(197, 160),
                q(39, 20),
                q(147, 40),
                q(953, 160),
                q(1389, 160),
                q(1959, 160),
            ],
        },
        // Extrapolate per axis: rows keep i1 = 3..=3 + 2·3 = 9 (7 rows, τ = 3);
        // columns keep i2 = ⌈5/2⌉ ..= ⌊5/2 + 2·4⌋ = 3..=10 (8 columns; half-integer τ:
        // r(N−1) points). Ghosts extend each axis linearly (the two
        // extensions commute: a corner ghost is 4f_00 − 2f_01 − 2f_10 + f_11
        // either way). Worked entry (i1, i2) = (3, 3): rows j1 ∈ {1, 0, −1}
        // with a_1, a_3, a_5; columns j2 ∈ {1, 0, −1} with b_1, b_3, b_5:
        //   row values at column −1 (ghost): f_{j1,−1} = 2f_{j1,0} − f_{j1,1}:
        //     row 0: 4, row 1: 9, row −1 (ghost row): 2·4 − 9 = −1;
        //   column sums s_{j1} = (14 f_{j1,1} + 22 f_{j1,0} + 4 f_{j1,−1})/40:
        //     j1 = 1: (−14 + 88 + 36)/40 = 11/4;  j1 = 0: (0 + 44 + 16)/40 = 3/2;
        //     j1 = −1 (ghost row, = 2·row 0 − row 1): 2·3/2 − 11/4 = 1/4;
        //   g = (18·11/4 + 44·3/2 + 18·1/4)/80 = (49.5 + 66 + 4.5)/80 = 120/80 = 3/2.
        GridCase {
            what: "bivariate P(1,0,1/10) extrapolate, 4×5",
            boundary: Boundary::Extrapolate,
            shape: (7, 8),
            want: vec![
                q(3, 2),
                q(6, 5),
                q(39, 20),
                q(73, 20),
                q(59, 10),
                q(43, 5),
                q(121, 10),
                q(33, 2),
                q(31, 16),
                q(103, 80),
                q(39, 20),
                q(93, 25),
                q(2423, 400),
                q(3531, 400),
                q(5001, 400),
                q(1383, 80),
                q(61, 32),
                q(41, 32),
                q(39, 20),
                q(743, 200),
                q(4837, 800),
                q(7049, 800),
                q(9979, 800),
                q(2757, 160),
                q(13, 8),
                q(49, 40),
                q(39, 20),
                q(367, 100),
                q(1189, 200),
                q(1733, 200),
                q(2443, 200),
                q(669, 40),
                q(53, 32),
                q(197, 160),
                q(39, 20),
                q(147, 40),
                q(953, 160),
                q(1389, 160),
                q(1959, 160),
                q(537, 32),
                q(39, 16),
                q(111, 80),
                q(39, 20),
                q(19, 5),
                q(499, 80),
                q(727, 80),
                q(1037, 80),
                q(291, 16),
                4.0,
                q(17, 10),
                q(39, 20),
                q(81, 20),
                q(34, 5),
                q(99, 10),
                q(72, 5),
                21.0,
            ],
        },
    ]
}

/// `‖got − want‖∞ / ‖want‖∞`, after checking the lengths agree.
fn rel_err(got: &[f64], want: &[f64], ctx: &str) -> f64 {
    assert_eq!(got.len(), want.len(), "{ctx}: {got:?}");
    let m = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .fold(0.0f64, |e, (x, y)| e.max((x - y).abs()))
        / m
}

fn assert_close(got: &[f64], want: &[f64], tol: f64, ctx: &str) {
    let e = rel_err(got, want, ctx);
    assert!(
        e <= tol,
        "{ctx}: error {e:.2e} over {tol:.0e}\n got  {got:?}\n want {want:?}"
    );
}

fn cpu_options() -> [CpuOptions; 2] {
    [
        CpuOptions::default(),
        CpuOptions {
            fuse: false,
            separable: false,
            ..CpuOptions::default()
        },
    ]
}

fn curves_on_the_reference_and_the_cpu() {
    let c = curve4();
    for k in curve_cases() {
        let (s, b, l) = (&k.scheme, k.boundary, k.levels);
        let r = reference::refine_curve(&c, s, l, b).unwrap();
        assert_close(&r.data, &k.want, 1e-13, &format!("reference, {}", k.what));
        for o in cpu_options() {
            let ctx = format!("cpu {o:?}, {}", k.what);
            let g = cpu_door::refine_curve_f64(&c, s, l, b, &o).unwrap();
            assert_close(&g.data, &k.want, 1e-13, &format!("f64 {ctx}"));
            let g = cpu_door::refine_curve_f32(&c, s, l, b, &o).unwrap();
            let g: Vec<f64> = g.data.iter().map(|&x| f64::from(x)).collect();
            assert_close(&g, &k.want, 2e-6 * l as f64, &format!("f32 {ctx}"));
        }
    }
}

fn grids_on_the_reference_and_the_cpu() {
    let g = grid45();
    for k in grid_cases() {
        let r = reference::refine_grid(&g, &p10(), 1, k.boundary).unwrap();
        assert_eq!((r.rows, r.cols), k.shape, "reference, {}", k.what);
        assert_close(&r.data, &k.want, 1e-13, &format!("reference, {}", k.what));
        for o in cpu_options() {
            let ctx = format!("cpu {o:?}, {}", k.what);
            let x = cpu_door::refine_grid_f64(&g, &p10(), 1, k.boundary, &o).unwrap();
            assert_eq!((x.rows, x.cols), k.shape, "{ctx}");
            assert_close(&x.data, &k.want, 1e-13, &format!("f64 {ctx}"));
            let x = cpu_door::refine_grid_f32(&g, &p10(), 1, k.boundary, &o).unwrap();
            assert_eq!((x.rows, x.cols), k.shape, "{ctx}");
            let v: Vec<f64> = x.data.iter().map(|&x| f64::from(x)).collect();
            assert_close(&v, &k.want, 2e-6, &format!("f32 {ctx}"));
        }
    }
}

fn gpu_options() -> [RunOptions; 2] {
    [
        RunOptions {
            poison: true,
            ..RunOptions::default()
        },
        RunOptions {
            poison: true,
            fuse: false,
            separable: false,
            ..RunOptions::default()
        },
    ]
}

fn curves_and_grids_on_the_gpu(ctx: &GpuContext) {
    let c = curve4();
    for k in curve_cases() {
        for o in gpu_options() {
            let got = ctx
                .refine_curve_last(&c, &k.scheme, k.levels, k.boundary, &o)
                .unwrap();
            let tol = 1e-5 * k.levels as f64;
            assert_close(&got.data, &k.want, tol, &format!("gpu {o:?}, {}", k.what));
        }
    }
    let g = grid45();
    for k in grid_cases() {
        for o in gpu_options() {
            let got = ctx.refine_grid_last(&g, &p10(), 1, k.boundary, &o).unwrap();
            let ctxs = format!("gpu {o:?}, {}", k.what);
            assert_eq!((got.rows, got.cols), k.shape, "{ctxs}");
            assert_close(&got.data, &k.want, 1e-5, &ctxs);
        }
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu(
            "curves_on_the_reference_and_the_cpu",
            curves_on_the_reference_and_the_cpu,
        ),
        harness::cpu(
            "grids_on_the_reference_and_the_cpu",
            grids_on_the_reference_and_the_cpu,
        ),
        harness::gpu("curves_and_grids_on_the_gpu", curves_and_grids_on_the_gpu),
    ];
    harness::module(module_path!(), tests)
}
