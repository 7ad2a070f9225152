//! Shared helpers of the GPU tests (the `gpu` binary, and the GPU schedule's
//! emulation in `cpu`): the harness (adapter or visible skip, [`harness`]),
//! seeded random inputs, and the f32-vs-f64 tolerance.
#![allow(dead_code)]

#[allow(unused_imports)]
pub use super::harness;
#[allow(unused_imports)] // each test binary uses its own subset
pub use super::seeds::{cases, rel_err, rng, FIXED_SEEDS};
#[allow(unused_imports)]
pub use super::via_door::{self, curve_schedule, grid_schedule, job_of, ViaDoor};

use rand::rngs::StdRng;
use rand::Rng;
use subdiv::boundary::AxisStep;
use subdiv::error::Error;
use subdiv::gpu::RunOptions;
use subdiv::mask::{Mask1, Mask2};
use subdiv::plan::{plan_curve, plan_grid, CurvePlan, GridPlan};
use subdiv::{Boundary, Scheme};

/// Every boundary rule.
pub const EVERY_BOUNDARY: [Boundary; 4] = [
    Boundary::Periodic,
    Boundary::Trim,
    Boundary::Extrapolate,
    Boundary::Reflect,
];

/// Uniform values in [−1, 1].
pub fn random_values(rng: &mut StdRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.gen_range(-1.0..=1.0)).collect()
}

/// Options of every comparison run: NaN-poisoned outputs, all levels back.
pub fn poisoned_all() -> RunOptions {
    RunOptions {
        download: subdiv::gpu::Download::All,
        poison: true,
        ..RunOptions::default()
    }
}

/// The smallest curve `plan_curve` accepts.
pub fn min_curve(scheme: &Scheme, levels: usize, b: Boundary) -> usize {
    match plan_curve(1, 1, scheme, levels, b) {
        Ok(_) => 1,
        Err(Error::TooFewPoints { min, .. }) => min,
        Err(e) => panic!("planning a 1-point curve: {e}"),
    }
}

/// The smallest `(rows, cols)` `plan_grid` accepts.
pub fn min_grid(scheme: &Scheme, levels: usize, b: Boundary) -> (usize, usize) {
    let min_of = |rows: usize, cols: usize| match plan_grid(rows, cols, 1, scheme, levels, b) {
        Ok(_) => 1,
        Err(Error::TooFewPoints { min, .. }) => min,
        Err(e) => panic!("planning a {rows}×{cols} grid: {e}"),
    };
    (min_of(1, 64), min_of(64, 1))
}

const U: f64 = f32::EPSILON as f64 / 2.0; // unit roundoff of f32, 2^-24

/// `max_p Σ_t |a_{p + r·t}|`: the step's ∞-norm as an operator on sequences.
pub fn norm1(m: &Mask1) -> f64 {
    let mut s = vec![0.0; m.arity];
    for (k, c) in m.coeffs.iter().enumerate() {
        s[(m.lo + k as i64).rem_euclid(m.arity as i64) as usize] += c.abs();
    }
    s.into_iter().fold(0.0, f64::max)
}

/// `max_{p1,p2} Σ |a|` of a 2D mask, over each phase pair.
pub fn norm2(m: &Mask2) -> f64 {
    let r = m.arity as i64;
    let mut s = vec![0.0; m.arity * m.arity];
    for k1 in 0..m.rows {
        for k2 in 0..m.cols {
            let p1 = (m.lo[0] + k1 as i64).rem_euclid(r) as usize;
            let p2 = (m.lo[1] + k2 as i64).rem_euclid(r) as usize;
            s[p1 * m.arity + p2] += m.coeffs[k1 * m.cols + k2].abs();
        }
    }
    s.into_iter().fold(0.0, f64::max)
}

fn ghost(s: &AxisStep) -> f64 {
    (1 + 2 * s.ghost_lo.max(s.ghost_hi)) as f64
}

/// The tolerance on `‖gpu − ref‖∞ / ‖ref‖∞` after the levels `(T_k, S_k, G_k)`:
///
/// In f32 (unit roundoff u = 2⁻²⁴) an output of level k is a sum of at most
/// T_k products of an f32 tap (itself rounded once) and an input, so its
/// error is at most (T_k + 2)·u·S_k·G_k·‖f_{k−1}‖∞, where S_k = max_p Σ|a| is
/// the step's ∞-norm and G_k bounds the size of extrapolated ghost points,
/// (1 + 2g)^axes for g ghosts (1 for periodic and trim). An error made at
/// level k passes through the later steps, growing by at most Π_{j>k} S_j; the
/// input's own rounding (u) passes through all of them. So
///
///   ‖gpu − ref‖∞ ≤ u·(Π_j S_j + Σ_k (T_k + 2)·S_k·G_k·Π_{j>k} S_j)·‖f‖∞,
///
/// about (T + 3)·u ≈ 3e-7…1e-6 per level for the masks here. Intermediate
/// levels and the output have comparable magnitudes for these schemes, but
/// random data can make the output smaller than its inputs by a small factor
/// (smoothing), so the test allows 4× the bound relative to the output's max.
pub fn tolerance(levels: &[(f64, f64, f64)]) -> f64 {
    let mut err = 1.0; // input rounding, in units of u·‖f‖
    for &(t, s, g) in levels {
        err = err * s + (t + 2.0) * s * g;
    }
    4.0 * U * err
}

/// [`tolerance`] of a curve plan.
pub fn curve_tolerance(plan: &CurvePlan) -> f64 {
    let lv: Vec<_> = plan
        .masks
        .iter()
        .zip(&plan.steps)
        .map(|(m, s)| {
            let (_, n_t, _) = subdiv::gpu::taps_1d(m);
            (n_t as f64, norm1(m), ghost(s))
        })
        .collect();
    tolerance(&lv)
}

/// [`tolerance`] of a grid plan.
pub fn grid_tolerance(plan: &GridPlan) -> f64 {
    let lv: Vec<_> = plan
        .masks
        .iter()
        .zip(&plan.steps)
        .map(|(m, [sr, sc])| {
            let (_, [nr, nc], _) = subdiv::gpu::taps_2d(m);
            ((nr * nc) as f64, norm2(m), ghost(sr) * ghost(sc))
        })
        .collect();
    tolerance(&lv)
}

/// Asserts `rel_err ≤ tol`, failing on NaN too.
pub fn assert_close(what: &str, gpu: &[f64], reference: &[f64], tol: f64) {
    let e = rel_err(gpu, reference);
    if std::env::var("SUBDIV_SHOW_ERR").is_ok() {
        eprintln!("ERR {:.3} {e:.2e} {tol:.2e} {what}", e / tol);
    }
    assert!(
        e <= tol,
        "{what}: relative error {e:e} over tolerance {tol:e} ({} vs {} values)",
        gpu.len(),
        reference.len()
    );
}

/// A random 1D mask of `arity` with `len` coefficients from exponent `lo`,
/// every phase summing to 1, some coefficients negative, its centre
/// `a'(1)/a(1)` inside its support (extrapolate and reflect refuse masks
/// centred outside it, and a clock-seeded draw must not make a test flaky).
pub fn random_mask1(rng: &mut StdRng, arity: usize, lo: i64, len: usize) -> Mask1 {
    for _ in 0..1000 {
        let m = random_mask1_once(rng, arity, lo, len);
        let c = m.centre();
        if c >= lo as f64 && c <= m.hi() as f64 {
            return m;
        }
    }
    panic!("no random mask of {len} taps from {lo} centred inside its support in 1000 draws")
}

fn random_mask1_once(rng: &mut StdRng, arity: usize, lo: i64, len: usize) -> Mask1 {
    let mut c: Vec<f64> = (0..len).map(|_| rng.gen_range(-0.15..1.0)).collect();
    for p in 0..arity {
        let idx: Vec<usize> = (0..len)
            .filter(|&k| (lo + k as i64).rem_euclid(arity as i64) as usize == p)
            .collect();
        let s: f64 = idx.iter().map(|&k| c[k]).sum();
        if s.abs() < 0.2 {
            // Keep the phase well away from cancelling: shift it to sum to 1.
            let d = (1.0 - s) / idx.len() as f64;
            idx.iter().for_each(|&k| c[k] += d);
        } else {
            idx.iter().for_each(|&k| c[k] /= s);
        }
    }
    let m = Mask1::new(arity, lo, c).expect("valid mask");
    m.check_sum_rules().expect("sum rules");
    m
}

/// A random non-separable 2D mask, every phase pair summing to 1, centred
/// inside its support along both axes (see [`random_mask1`]).
pub fn random_mask2(
    rng: &mut StdRng,
    arity: usize,
    lo: [i64; 2],
    rows: usize,
    cols: usize,
) -> Mask2 {
    for _ in 0..1000 {
        let m = random_mask2_once(rng, arity, lo, rows, cols);
        let (c, hi) = (m.centre(), m.hi());
        if (0..2).all(|a| c[a] >= lo[a] as f64 && c[a] <= hi[a] as f64) {
            return m;
        }
    }
    panic!("no random {rows}×{cols} mask centred inside its support in 1000 draws")
}

fn random_mask2_once(
    rng: &mut StdRng,
    arity: usize,
    lo: [i64; 2],
    rows: usize,
    cols: usize,
) -> Mask2 {
    let r = arity as i64;
    let mut c: Vec<f64> = (0..rows * cols).map(|_| rng.gen_range(-0.1..1.0)).collect();
    for pp in 0..arity * arity {
        let idx: Vec<usize> = (0..rows * cols)
            .filter(|&k| {
                let p1 = (lo[0] + (k / cols) as i64).rem_euclid(r) as usize;
                let p2 = (lo[1] + (k % cols) as i64).rem_euclid(r) as usize;
                p1 * arity + p2 == pp
            })
            .collect();
        assert!(!idx.is_empty(), "mask too small for arity {arity}");
        let s: f64 = idx.iter().map(|&k| c[k]).sum();
        if s.abs() < 0.2 {
            let d = (1.0 - s) / idx.len() as f64;
            idx.iter().for_each(|&k| c[k] += d);
        } else {
            idx.iter().for_each(|&k| c[k] /= s);
        }
    }
    let m = Mask2::new(arity, lo, rows, cols, c).expect("valid mask");
    m.check_sum_rules().expect("sum rules");
    assert!(
        m.rank1_factors().is_none(),
        "random mask came out separable"
    );
    m
}

/// Asserts that every backend's refusal in `errs` (the reference first)
/// is the kind `want` accepts and reads exactly as the reference's.
pub fn all_same(what: &str, errs: &[(String, Error)], want: impl Fn(&Error) -> bool) {
    let first = errs[0].1.to_string();
    for (backend, e) in errs {
        assert!(want(e), "{what}: {backend} gave {e:?}");
        assert_eq!(
            e.to_string(),
            first,
            "{what}: {backend} differs from the reference"
        );
    }
}
