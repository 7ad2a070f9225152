//! The `reflect` boundary (docs/contract.md, "Boundaries › reflect") on every
//! backend, plus `extrapolate` and 2D `trim` with custom masks whose `lo ≠ 0`.
//!
//! Three independent witnesses: values worked out by hand from the contract
//! (working in the comments), a plain implementation written here from the
//! contract's *other* formulation (periodic refinement of the explicitly
//! mirrored sequence `f_0 … f_{N−1} f_{N−2} … f_1`, then the kept range), and
//! the f64 reference. Fresh random data every run (the seed is printed).
//! Tolerances: 1e-12 relative on the f64 CPU paths, the documented f32 bound
//! of `tests/support/gpu_common.rs` on the GPU.

use crate::support::cpu_door;
use crate::support::gpu_common;

use gpu_common::{curve_tolerance, grid_tolerance, harness, random_mask1, random_mask2, ViaDoor};
use rand::rngs::StdRng;
use rand::Rng;
use subdiv::cpu::CpuOptions;
use subdiv::gpu::GpuContext;
use subdiv::gpu::{Download, RunOptions};
use subdiv::mask::{Mask1, Mask2};
use subdiv::plan::{plan_curve, plan_grid};
use subdiv::reference;
use subdiv::scheme::CustomMasks;
use subdiv::{Boundary, Curve, Error, Grid, Scheme};

const TOL: f64 = 1e-12;

fn rel(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "lengths differ");
    let m = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(1e-300);
    a.iter().zip(b).fold(0.0f64, |e, (x, y)| {
        assert!(x.is_finite(), "non-finite output");
        e.max((x - y).abs())
    }) / m
}

fn close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel(got, want);
    assert!(e <= tol, "{what}: relative error {e:e} > {tol:e}");
}

// ---------------------------------------------------------------------------
// The plain implementation: mirror explicitly, refine periodically, keep.
// ---------------------------------------------------------------------------

/// `f_0 … f_{n−1} f_{n−2} … f_1` (period 2(n − 1)), as point indices.
fn mirrored(n: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    v.extend((1..n - 1).rev());
    v
}

/// The kept range `⌈τ⌉ ..= ⌊τ + r(n − 1)⌋` with τ the centre of mass of `a`
/// over exponents from `lo`.
fn kept(a: &[f64], lo: i64, r: usize, n: usize) -> (i64, i64) {
    let s: f64 = a.iter().sum();
    let t: f64 = a
        .iter()
        .enumerate()
        .map(|(k, c)| (lo + k as i64) as f64 * c)
        .sum::<f64>()
        / s;
    let first = (t - 1e-9).ceil() as i64;
    let last = (t + (r * (n - 1)) as f64 + 1e-9).floor() as i64;
    (first, last)
}

/// One reflect step of `dim`-component points.
fn plain_step(f: &[f64], dim: usize, m: &Mask1) -> Vec<f64> {
    let n = f.len() / dim;
    let ext = mirrored(n);
    let p = ext.len() as i64;
    let r = m.arity as i64;
    let (a, b) = kept(&m.coeffs, m.lo, m.arity, n);
    let mut out = Vec::new();
    for i in a..=b {
        let mut g = vec![0.0; dim];
        for (k, &c) in m.coeffs.iter().enumerate() {
            let d = i - (m.lo + k as i64);
            if d % r == 0 {
                let src = ext[(d / r).rem_euclid(p) as usize];
                for (x, y) in g.iter_mut().zip(&f[src * dim..(src + 1) * dim]) {
                    *x += c * y;
                }
            }
        }
        out.extend(g);
    }
    out
}

/// One reflect step of a grid: mirror both axes, refine, keep per axis.
fn plain_grid_step(
    f: &[f64],
    rows: usize,
    cols: usize,
    dim: usize,
    m: &Mask2,
) -> (usize, usize, Vec<f64>) {
    let (er, ec) = (mirrored(rows), mirrored(cols));
    let (pr, pc) = (er.len() as i64, ec.len() as i64);
    let r = m.arity as i64;
    // Marginals give each axis' centre of mass.
    let mut u = vec![0.0; m.rows];
    let mut v = vec![0.0; m.cols];
    for (k, &c) in m.coeffs.iter().enumerate() {
        u[k / m.cols] += c;
        v[k % m.cols] += c;
    }
    let (a1, b1) = kept(&u, m.lo[0], m.arity, rows);
    let (a2, b2) = kept(&v, m.lo[1], m.arity, cols);
    let mut out = Vec::new();
    for i1 in a1..=b1 {
        for i2 in a2..=b2 {
            let mut g = vec![0.0; dim];
            for k1 in 0..m.rows {
                let d1 = i1 - (m.lo[0] + k1 as i64);
                if d1 % r != 0 {
                    continue;
                }
                let s1 = er[(d1 / r).rem_euclid(pr) as usize];
                for k2 in 0..m.cols {
                    let d2 = i2 - (m.lo[1] + k2 as i64);
                    if d2 % r != 0 {
                        continue;
                    }
                    let s2 = ec[(d2 / r).rem_euclid(pc) as usize];
                    let c = m.coeffs[k1 * m.cols + k2];
                    let src = (s1 * cols + s2) * dim;
                    for (x, y) in g.iter_mut().zip(&f[src..src + dim]) {
                        *x += c * y;
                    }
                }
            }
            out.extend(g);
        }
    }
    ((b1 - a1 + 1) as usize, (b2 - a2 + 1) as usize, out)
}

fn plain_curve(c: &Curve, s: &Scheme, levels: usize) -> Vec<f64> {
    let mut f = c.data.clone();
    for m in s.curve_masks(levels).unwrap() {
        f = plain_step(&f, c.dim, &m);
    }
    f
}

fn plain_grid(g: &Grid, s: &Scheme, levels: usize) -> Grid {
    let (mut rows, mut cols, mut f) = (g.rows, g.cols, g.data.clone());
    for m in s.grid_masks(levels).unwrap() {
        (rows, cols, f) = plain_grid_step(&f, rows, cols, g.dim, &m);
    }
    Grid::new(rows, cols, g.dim, f).unwrap()
}

// ---------------------------------------------------------------------------
// Hand-worked cases.
// ---------------------------------------------------------------------------

fn cubic_bspline() -> Scheme {
    // q_{1,0,0} = z(1 + z)⁴/8: 0, 1, 4, 6, 4, 1, 0 over 8, exponents 0..=6, τ = 3.
    Scheme::binary(1, 0, 0.0).unwrap()
}

fn curve1(v: &[f64]) -> Curve {
    Curve::new(1, v.to_vec()).unwrap()
}

/// All f64 paths of one curve job: reference, plain (reflect only), fast CPU.
fn every_cpu_curve(c: &Curve, s: &Scheme, levels: usize, b: Boundary) -> Vec<Vec<f64>> {
    let mut v = vec![reference::refine_curve(c, s, levels, b).unwrap().data];
    if b == Boundary::Reflect {
        v.push(plain_curve(c, s, levels));
    }
    for fuse in [true, false] {
        let o = CpuOptions {
            fuse,
            ..CpuOptions::default()
        };
        v.push(
            cpu_door::refine_curve_f64(c, s, levels, b, &o)
                .unwrap()
                .data,
        );
    }
    v
}

fn cubic_bspline_by_hand() {
    // N = 3, f = (0, 8, 16), kept i = ⌈3⌉ ..= ⌊3 + 2·2⌋ = 3..=7 (five points):
    //   g_3 = (6f_0 + f_1 + f_{−1})/8, f_{−1} = f_1: (0 + 8 + 8)/8 = 2
    //   g_4 = (4f_0 + 4f_1)/8 = 4;  g_5 = (f_0 + 6f_1 + f_2)/8 = (0 + 48 + 16)/8 = 8
    //   g_6 = (4f_1 + 4f_2)/8 = 12; g_7 = (f_1 + 6f_2 + f_3)/8, f_3 = f_1: (8 + 96 + 8)/8 = 14
    let want = [2.0, 4.0, 8.0, 12.0, 14.0];
    for got in every_cpu_curve(
        &curve1(&[0.0, 8.0, 16.0]),
        &cubic_bspline(),
        1,
        Boundary::Reflect,
    ) {
        assert_eq!(got, want);
    }
    // Extrapolate on the same points: ghosts f_{−1} = 2f_0 − f_1 = −8,
    // f_3 = 2f_2 − f_1 = 24, so linear data come back exactly: 0, 4, 8, 12, 16.
    for got in every_cpu_curve(
        &curve1(&[0.0, 8.0, 16.0]),
        &cubic_bspline(),
        1,
        Boundary::Extrapolate,
    ) {
        assert_eq!(got, [0.0, 4.0, 8.0, 12.0, 16.0]);
    }
    // A hat f = (0, 8, 0): reflect g_3 = (0 + 8 + 8)/8 = 2, g_4 = 4, g_5 = 48/8 = 6,
    // g_6 = 4, g_7 = 2; extrapolate (ghosts −8, −8) g_3 = (0 + 8 − 8)/8 = 0, …, g_7 = 0.
    let hat = curve1(&[0.0, 8.0, 0.0]);
    for got in every_cpu_curve(&hat, &cubic_bspline(), 1, Boundary::Reflect) {
        assert_eq!(got, [2.0, 4.0, 6.0, 4.0, 2.0]);
    }
    for got in every_cpu_curve(&hat, &cubic_bspline(), 1, Boundary::Extrapolate) {
        assert_eq!(got, [0.0, 4.0, 6.0, 4.0, 0.0]);
    }
}

fn chaikin_and_short_inputs_by_hand() {
    // Chaikin q_{0,0,0} = z(1 + z)³/4: 0, 1, 3, 3, 1, 0 over 4, τ = 5/2.
    // N = 3 keeps i = 3 ..= ⌊5/2 + 4⌋ = 6, r(N − 1) = 4 points:
    //   g_3 = (3f_0 + f_1)/4, g_4 = (f_0 + 3f_1)/4, g_5 = (3f_1 + f_2)/4, g_6 = (f_1 + 3f_2)/4
    // (the mirrored terms meet zero coefficients). f = (0, 4, 8) → 1, 3, 5, 7.
    let s = Scheme::binary(0, 0, 0.0).unwrap();
    for got in every_cpu_curve(&curve1(&[0.0, 4.0, 8.0]), &s, 1, Boundary::Reflect) {
        assert_eq!(got, [1.0, 3.0, 5.0, 7.0]);
    }
    // N = 2, cubic B-spline, f = (8, 16): the mirror has period 2, f_{−1} = f_1 = 16,
    // f_2 = f_0 = 8. Kept i = 3..=5:
    //   g_3 = (6·8 + 16 + 16)/8 = 10, g_4 = (4·8 + 4·16)/8 = 12, g_5 = (8 + 6·16 + 8)/8 = 14.
    for got in every_cpu_curve(
        &curve1(&[8.0, 16.0]),
        &cubic_bspline(),
        1,
        Boundary::Reflect,
    ) {
        assert_eq!(got, [10.0, 12.0, 14.0]);
    }
    // N = 2 with a 9-tap mask (m = 3, τ = 4): output 4 reads f_{−2} … f_2, so the
    // mirror folds twice (f_{−2} = f_2 = f_0). q_{3,0,0} = α³·γ₀ = z(1 + z)⁶/32:
    // a = (0, 1, 6, 15, 20, 15, 6, 1, 0)/32 over exponents 0..=8. Output 4 reads the
    // even exponents l = 4 − 2j: f_0 at j = 0, ±2 and f_1 at j = ±1, so
    //   g_4 = (a_4 + a_0 + a_8) f_0 + (a_2 + a_6) f_1 = (20 f_0 + 12 f_1)/32.
    // With f = (64, 0): g_4 = 40.
    let s3 = Scheme::binary(3, 0, 0.0).unwrap();
    let got = reference::refine_curve(&curve1(&[64.0, 0.0]), &s3, 1, Boundary::Reflect).unwrap();
    assert_eq!(got.data[0], 40.0);
    for got in every_cpu_curve(&curve1(&[64.0, 0.0]), &s3, 1, Boundary::Reflect) {
        assert_eq!(got.len(), 3);
        assert_eq!(got[0], 40.0);
    }
    // One point is refused with the minimum size, on the reference and the plan.
    for e in [
        reference::refine_curve(&curve1(&[1.0]), &s, 1, Boundary::Reflect).unwrap_err(),
        plan_curve(1, 1, &s, 1, Boundary::Reflect).unwrap_err(),
    ] {
        assert!(matches!(e, Error::TooFewPoints { min: 2, .. }), "{e}");
    }
}

fn trim_2d_custom_lo_by_hand() {
    // Bilinear interpolation: (z⁻¹ + 2 + z)/2 ⊗ the same, exponents −1..=1 per axis
    // (lo = [−1, −1]). Trim keeps i with every j, −1 ≤ i − 2j ≤ 1, in 0..2:
    // i = 0 (j = 0), 1 (j = 0, 1), 2 (j = 1); i = −1 needs j = −1, i = 3 needs j = 2.
    // So a 2×2 grid gives 3×3: the corners, the edge midpoints, the centre mean.
    let hat = Mask1::new(2, -1, vec![0.5, 1.0, 0.5]).unwrap();
    let m = Mask2::outer(&hat, &hat);
    assert_eq!(m.lo, [-1, -1]);
    let s = Scheme::Custom(CustomMasks::Grid(vec![m]));
    let g = Grid::new(2, 2, 1, vec![0.0, 4.0, 8.0, 12.0]).unwrap();
    let want = [0.0, 2.0, 4.0, 4.0, 6.0, 8.0, 8.0, 10.0, 12.0];
    let r = reference::refine_grid(&g, &s, 1, Boundary::Trim).unwrap();
    assert_eq!((r.rows, r.cols), (3, 3));
    assert_eq!(r.data, want);
    for sep in [true, false] {
        let o = CpuOptions {
            separable: sep,
            ..CpuOptions::default()
        };
        let c = cpu_door::refine_grid_f64(&g, &s, 1, Boundary::Trim, &o).unwrap();
        assert_eq!((c.rows, c.cols), (3, 3));
        assert_eq!(c.data, want);
    }
}

// ---------------------------------------------------------------------------
// Random data on every backend and path.
// ---------------------------------------------------------------------------

/// Curve schemes: binary m = 0..3 (integer τ for odd m, half-integer for
/// even), ternary (non-stationary), and custom masks with lo ≠ 0.
fn curve_schemes(rng: &mut StdRng) -> Vec<(String, Scheme)> {
    let mut v = vec![];
    for m in 0..=3u32 {
        let n = rng.gen_range(0..=1);
        let mu = rng.gen_range(-0.05..0.1);
        v.push((
            format!("P({m},{n},{mu:.3})"),
            Scheme::binary(m, n, mu).unwrap(),
        ));
    }
    let b0 = rng.gen_range(-1.9..8.0);
    v.push((format!("ternary β0={b0:.3}"), Scheme::ternary(b0).unwrap()));
    let lo = rng.gen_range(-6..=3);
    v.push((
        format!("custom arity 2, lo {lo}"),
        Scheme::Custom(CustomMasks::Curve(vec![random_mask1(rng, 2, lo, 7)])),
    ));
    let lo = rng.gen_range(-8..=0);
    v.push((
        format!("custom arity 3, lo {lo}"),
        Scheme::Custom(CustomMasks::Curve(vec![random_mask1(rng, 3, lo, 8)])),
    ));
    v
}

fn grid_schemes(rng: &mut StdRng) -> Vec<(String, Scheme)> {
    let mut v = vec![];
    for m in [0u32, 1] {
        v.push((
            format!("bivariate P({m},1,0.02)"),
            Scheme::binary(m, 1, 0.02).unwrap(),
        ));
    }
    v.push(("ternary β0=3".into(), Scheme::ternary(3.0).unwrap()));
    let lo = [rng.gen_range(-4..=2), rng.gen_range(-4..=2)];
    v.push((
        format!("custom non-separable, lo {lo:?}"),
        Scheme::Custom(CustomMasks::Grid(vec![random_mask2(rng, 2, lo, 5, 4)])),
    ));
    v
}

fn values(rng: &mut StdRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.gen_range(-1.0..1.0)).collect()
}

fn cpu_opts() -> Vec<CpuOptions> {
    vec![
        CpuOptions::default(),
        CpuOptions {
            fuse: false,
            separable: false,
            threads: Some(1),
            ..CpuOptions::default()
        },
    ]
}

fn curves_on_cpu_paths() {
    let mut rng = gpu_common::rng("reflect_curves_cpu");
    let mut multi = 0;
    for (name, s) in curve_schemes(&mut rng) {
        for n in [2, 3, rng.gen_range(4..40)] {
            let levels = rng.gen_range(1..=3);
            let dim = rng.gen_range(1..=4);
            let what = format!("{name}, n={n}, D={dim}, {levels} levels");
            let c = Curve::new(dim, values(&mut rng, n * dim)).unwrap();
            let want = reference::refine_curve(&c, &s, levels, Boundary::Reflect).unwrap();
            close(
                &format!("plain vs reference: {what}"),
                &plain_curve(&c, &s, levels),
                &want.data,
                TOL,
            );
            let each = reference::refine_curve_levels(&c, &s, levels, Boundary::Reflect).unwrap();
            assert_eq!(each.last().unwrap().data, want.data, "{what}");
            for o in cpu_opts() {
                let got =
                    cpu_door::refine_curve_f64(&c, &s, levels, Boundary::Reflect, &o).unwrap();
                close(
                    &format!("fast CPU {o:?}: {what}"),
                    &got.data,
                    &want.data,
                    TOL,
                );
            }
            // Streamed under the smallest budget the job accepts: many small tiles.
            let o = CpuOptions::default();
            let mut none = |_: usize, _: &[f64]| Ok(());
            let b = Boundary::Reflect;
            let budget =
                match subdiv::stream::refine_curve_tiled(&c, &s, levels, b, 0, &o, &mut none) {
                    Err(Error::MemoryBudget { needed, .. }) => needed,
                    other => panic!("{what}: a zero budget must be refused, got {other:?}"),
                };
            let mut out = vec![f64::NAN; want.data.len()];
            let mut tiles = 0;
            let mut sink = |p0: usize, v: &[f64]| {
                out[p0 * dim..p0 * dim + v.len()].copy_from_slice(v);
                tiles += 1;
                Ok(())
            };
            subdiv::stream::refine_curve_tiled(&c, &s, levels, b, budget, &o, &mut sink)
                .unwrap_or_else(|e| panic!("{what}: {e}"));
            multi += usize::from(tiles > 1);
            close(
                &format!("streamed ({tiles} tiles): {what}"),
                &out,
                &want.data,
                TOL,
            );
        }
    }
    assert!(
        multi >= 10,
        "only {multi} streamed jobs ran in several tiles"
    );
}

fn grids_on_cpu_paths() {
    let mut rng = gpu_common::rng("reflect_grids_cpu");
    let mut banded = 0;
    for (name, s) in grid_schemes(&mut rng) {
        for (rows, cols) in [(2, 3), (3, 2), (rng.gen_range(2..12), rng.gen_range(2..12))] {
            let levels = if s.arity() == 3 {
                1
            } else {
                rng.gen_range(1..=2)
            };
            let dim = rng.gen_range(1..=3);
            let what = format!("{name}, {rows}×{cols}, D={dim}, {levels} levels");
            let g = Grid::new(rows, cols, dim, values(&mut rng, rows * cols * dim)).unwrap();
            let want = reference::refine_grid(&g, &s, levels, Boundary::Reflect).unwrap();
            let p = plain_grid(&g, &s, levels);
            assert_eq!((p.rows, p.cols), (want.rows, want.cols), "{what}");
            close(
                &format!("plain vs reference: {what}"),
                &p.data,
                &want.data,
                TOL,
            );
            for o in cpu_opts() {
                let got = cpu_door::refine_grid_f64(&g, &s, levels, Boundary::Reflect, &o).unwrap();
                assert_eq!((got.rows, got.cols), (want.rows, want.cols), "{what}");
                close(
                    &format!("fast CPU {o:?}: {what}"),
                    &got.data,
                    &want.data,
                    TOL,
                );
            }
            // Streamed in bands: the smallest budget the job accepts.
            let need = match subdiv::stream::TiledJob::new(
                &g,
                &s,
                levels,
                Boundary::Reflect,
                0,
                8,
                &CpuOptions::default(),
            ) {
                Err(Error::MemoryBudget { needed, .. }) => needed,
                other => panic!("{what}: a zero budget must be refused, got {other:?}"),
            };
            let job = subdiv::stream::TiledJob::new(
                &g,
                &s,
                levels,
                Boundary::Reflect,
                need,
                8,
                &CpuOptions::default(),
            )
            .unwrap();
            let mut out = Vec::new();
            job.run::<f64>(&g, &mut |_, band| {
                out.extend_from_slice(band);
                Ok(())
            })
            .unwrap();
            close(
                &format!("streamed ({} bands): {what}", job.bands()),
                &out,
                &want.data,
                TOL,
            );
            banded += usize::from(job.bands() > 1);
        }
    }
    assert!(
        banded >= 6,
        "only {banded} streamed grids ran in several bands"
    );
}

/// Extrapolate and trim with custom masks whose `lo ≠ 0`, on the fast CPU
/// backend against the independent reference.
fn extrapolate_and_trim_custom_lo_on_cpu() {
    let mut rng = gpu_common::rng("custom_lo_cpu");
    for b in [Boundary::Extrapolate, Boundary::Trim] {
        for (name, s) in grid_schemes(&mut rng) {
            let levels = 1;
            let min = |r, c| match plan_grid(r, c, 1, &s, levels, b) {
                Ok(_) => 0,
                Err(Error::TooFewPoints { min, .. }) => min,
                Err(e) => panic!("{e}"),
            };
            let (r0, c0) = (min(0, 64).max(1), min(64, 0).max(1));
            let (rows, cols) = (r0 + rng.gen_range(0..5), c0 + rng.gen_range(0..5));
            let g = Grid::new(rows, cols, 2, values(&mut rng, rows * cols * 2)).unwrap();
            let want = reference::refine_grid(&g, &s, levels, b).unwrap();
            for o in cpu_opts() {
                let got = cpu_door::refine_grid_f64(&g, &s, levels, b, &o).unwrap();
                close(
                    &format!("{name}, {b}, {rows}×{cols}, {o:?}"),
                    &got.data,
                    &want.data,
                    TOL,
                );
            }
        }
        for (name, s) in curve_schemes(&mut rng) {
            let n = 12 + rng.gen_range(0..9);
            let c = Curve::new(3, values(&mut rng, n * 3)).unwrap();
            let want = reference::refine_curve(&c, &s, 2, b).unwrap();
            for o in cpu_opts() {
                let got = cpu_door::refine_curve_f64(&c, &s, 2, b, &o).unwrap();
                close(
                    &format!("{name}, {b}, n={n}, {o:?}"),
                    &got.data,
                    &want.data,
                    TOL,
                );
            }
        }
    }
}

fn gpu_opts(fuse: bool, separable: bool, tile: Option<u64>) -> RunOptions {
    RunOptions {
        download: Download::All,
        poison: true,
        fuse,
        separable,
        max_tile_values: tile,
        ..RunOptions::default()
    }
}

fn curves_on_the_gpu(ctx: &GpuContext) {
    let mut rng = gpu_common::rng("reflect_curves_gpu");
    for (name, s) in curve_schemes(&mut rng) {
        for n in [2, 3, rng.gen_range(4..30)] {
            let levels = rng.gen_range(1..=3);
            let dim = rng.gen_range(1..=4);
            let what = format!("{name}, n={n}, D={dim}, {levels} levels");
            let c = Curve::new(dim, values(&mut rng, n * dim)).unwrap();
            let plan = plan_curve(n, dim, &s, levels, Boundary::Reflect).unwrap();
            let tol = curve_tolerance(&plan);
            let want = reference::refine_curve_levels(&c, &s, levels, Boundary::Reflect).unwrap();
            for fuse in [true, false] {
                // Level by level, every level downloaded.
                let run = ctx
                    .refine_curve(
                        &c,
                        &s,
                        levels,
                        Boundary::Reflect,
                        &gpu_opts(fuse, true, None),
                    )
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(run.levels.len(), levels, "{what}");
                for (k, got) in &run.levels {
                    let w = &want[k - 1].data;
                    close(
                        &format!("GPU fuse {fuse}, level {k}: {what}"),
                        &got.data,
                        w,
                        tol,
                    );
                }
                // Tiled with forced small tiles.
                let out = (plan.output_len(n) * dim) as u64;
                let mut limit = (out / 4).max(dim as u64 * 4);
                let tiled = loop {
                    match ctx.refine_curve_last(
                        &c,
                        &s,
                        levels,
                        Boundary::Reflect,
                        &gpu_opts(fuse, true, Some(limit)),
                    ) {
                        Ok(t) => break t,
                        Err(e) if e.to_string().contains("one-point tile") => limit *= 2,
                        Err(e) => panic!("{what}: {e}"),
                    }
                };
                close(
                    &format!("GPU tiled ≤ {limit}: {what}"),
                    &tiled.data,
                    &want.last().unwrap().data,
                    tol,
                );
            }
        }
    }
}

fn grids_on_the_gpu(ctx: &GpuContext) {
    let mut rng = gpu_common::rng("reflect_grids_gpu");
    let mut schemes = grid_schemes(&mut rng);
    for b in [Boundary::Extrapolate, Boundary::Trim] {
        let lo = [rng.gen_range(-4..=2), rng.gen_range(-4..=2)];
        schemes.push((
            format!("custom non-separable lo {lo:?}, {b}"),
            Scheme::Custom(CustomMasks::Grid(vec![random_mask2(&mut rng, 2, lo, 4, 5)])),
        ));
    }
    for (name, s) in schemes {
        let b = if name.ends_with("extrapolate") {
            Boundary::Extrapolate
        } else if name.ends_with("trim") {
            Boundary::Trim
        } else {
            Boundary::Reflect
        };
        for (rows, cols) in [(2, 3), (rng.gen_range(5..10), rng.gen_range(5..10))] {
            let levels = if s.arity() == 3 { 1 } else { 2 };
            let (rows, cols) = if b == Boundary::Trim {
                (rows + 4, cols + 4)
            } else {
                (rows, cols)
            };
            let dim = rng.gen_range(1..=3);
            let what = format!("{name}, {b}, {rows}×{cols}, D={dim}");
            let g = Grid::new(rows, cols, dim, values(&mut rng, rows * cols * dim)).unwrap();
            let plan =
                plan_grid(rows, cols, dim, &s, levels, b).unwrap_or_else(|e| panic!("{what}: {e}"));
            let tol = grid_tolerance(&plan);
            let want = reference::refine_grid(&g, &s, levels, b).unwrap();
            for (fuse, sep) in [(true, true), (false, false)] {
                let got = ctx
                    .refine_grid_last(&g, &s, levels, b, &gpu_opts(fuse, sep, None))
                    .unwrap();
                close(
                    &format!("GPU fuse {fuse} sep {sep}: {what}"),
                    &got.data,
                    &want.data,
                    tol,
                );
                let out = (want.data.len()) as u64;
                let mut limit = (out / 4).max(dim as u64 * 16);
                let tiled = loop {
                    match ctx.refine_grid_last(&g, &s, levels, b, &gpu_opts(fuse, sep, Some(limit)))
                    {
                        Ok(t) => break t,
                        Err(e) if e.to_string().contains("one-point tile") => limit *= 2,
                        Err(e) => panic!("{what}: {e}"),
                    }
                };
                close(
                    &format!("GPU tiled ≤ {limit}: {what}"),
                    &tiled.data,
                    &want.data,
                    tol,
                );
            }
        }
    }
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu("cubic_bspline_by_hand", cubic_bspline_by_hand),
        harness::cpu(
            "chaikin_and_short_inputs_by_hand",
            chaikin_and_short_inputs_by_hand,
        ),
        harness::cpu("trim_2d_custom_lo_by_hand", trim_2d_custom_lo_by_hand),
        harness::cpu("curves_on_cpu_paths", curves_on_cpu_paths),
        harness::cpu("grids_on_cpu_paths", grids_on_cpu_paths),
        harness::cpu(
            "extrapolate_and_trim_custom_lo_on_cpu",
            extrapolate_and_trim_custom_lo_on_cpu,
        ),
        harness::gpu("curves_on_the_gpu", curves_on_the_gpu),
        harness::gpu("grids_on_the_gpu", grids_on_the_gpu),
    ];
    harness::module(module_path!(), tests)
}
