//! The GPU schedule run on the CPU (`subdiv::gpu::emulate`) against the f64
//! reference, with no adapter: every boundary, curves D = 1..4 and grids,
//! binary m = 0..3, ternary, bivariate and custom masks with `lo ≠ 0`,
//! fused and level by level, separable and general 2D, dispatch splits
//! forced by tiny `max_workgroups_per_dim` and jobs over the real limit of
//! 65,535 workgroups per dimension. The emulator computes in f32 like the
//! kernels, so the bound is the GPU tests' documented f32 tolerance
//! (`tests/support/gpu_common.rs`), with the fused-pass slack of
//! `tests/gpu/gpu_fuse.rs`.
//! Last, broken schedules (a dispatch dropped, a wrong base, a wrong tap, a
//! wrong border flag or boundary code) must be caught: the tests can fail.

use crate::support::gpu_common;

use gpu_common::{
    cases, curve_tolerance, grid_tolerance, min_curve, min_grid, random_mask1, random_mask2,
    random_values, rel_err,
};
use rand::rngs::StdRng;
use rand::Rng;
use subdiv::fuse::{self, FuseLimits};
use subdiv::gpu::{emulate, DeviceCaps, PassParams, Schedule};
use subdiv::plan::{plan_curve, plan_grid, CurvePlan, GridPlan};
use subdiv::reference;
use subdiv::scheme::CustomMasks;
use subdiv::{Boundary, Curve, Grid, Scheme};

const BOUNDS: [Boundary; 4] = [
    Boundary::Periodic,
    Boundary::Trim,
    Boundary::Extrapolate,
    Boundary::Reflect,
];

/// Slack for passes that fuse several levels (see `FUSED_SLACK` in
/// tests/gpu/gpu_fuse.rs for why: the composite's taps per output are not
/// bounded by the levels' sum).
const FUSED_SLACK: f64 = 8.0;

/// The limits of a typical discrete GPU (wgpu's defaults, 256-byte uniform
/// offsets).
fn real_caps() -> DeviceCaps {
    DeviceCaps {
        max_storage_binding: 1 << 31,
        max_buffer: 1 << 32,
        max_workgroups_per_dim: 65_535,
        uniform_align: 256,
        workgroup_storage: 16_384,
        workgroup_tiles: false,
    }
}

/// A device with at most `max` workgroups per dimension, so every pass over
/// more than `64·max` cells splits into several dispatches.
fn tiny_caps(max: u32) -> DeviceCaps {
    DeviceCaps {
        max_workgroups_per_dim: max,
        uniform_align: 64,
        ..real_caps()
    }
}

/// What the cases of one test ran through: each must be non-zero, so the
/// splits and partitions the test names were really exercised.
#[derive(Default, Debug)]
struct Seen {
    split_passes: usize,
    border_runs: usize,
    interior_runs: usize,
    fused_passes: usize,
    vec_passes: usize,
    separable: usize,
    tiled_runs: usize,
}

impl Seen {
    fn add(&mut self, s: &Schedule) {
        for p in &s.passes {
            let ranges = p.runs.iter().filter(|r| r.border).count();
            if p.runs.len() > 2 || (ranges == 0 && p.runs.len() > 1) {
                self.split_passes += 1;
            }
            self.border_runs += ranges;
            self.interior_runs += p.runs.len() - ranges;
            self.fused_passes += usize::from(p.levels.len() > 1);
            self.vec_passes += usize::from(p.vec);
            self.separable += usize::from(p.dst == subdiv::gpu::Slot::Mid);
            self.tiled_runs += p.runs.iter().filter(|r| r.tiled).count();
        }
    }
}

fn to_f32(v: &[f64]) -> Vec<f32> {
    v.iter().map(|&x| x as f32).collect()
}

/// Emulates `sched` on `input` and compares every level it writes with
/// `want[level − 1]`: `Err` with the reason when anything differs.
fn compare(
    sched: &Schedule,
    caps: &DeviceCaps,
    input: &[f64],
    want: &[Vec<f64>],
    tol: f64,
) -> Result<(), String> {
    let run = emulate(sched, caps, &to_f32(input)).map_err(|e| e.to_string())?;
    if run.levels.is_empty() != want.is_empty() {
        return Err(format!("{} levels written", run.levels.len()));
    }
    if run.levels.last().map(|l| l.0) != Some(want.len()) {
        return Err("the last level is not written".into());
    }
    for (k, got) in &run.levels {
        let got: Vec<f64> = got.iter().map(|&x| f64::from(x)).collect();
        let e = rel_err(&got, &want[k - 1]);
        // NaN (an unwritten, poisoned value) fails this comparison too.
        if e.is_nan() || e > tol {
            return Err(format!("level {k}: relative error {e:e} over {tol:e}"));
        }
    }
    Ok(())
}

fn slack(sched: &Schedule) -> f64 {
    if sched.passes.iter().any(|p| p.levels.len() > 1) {
        FUSED_SLACK
    } else {
        1.0
    }
}

/// A curve job: its plan, input and the reference's levels.
struct CurveJob {
    plan: CurvePlan,
    n: usize,
    input: Vec<f64>,
    want: Vec<Vec<f64>>,
}

fn curve_job(
    rng: &mut StdRng,
    s: &Scheme,
    levels: usize,
    b: Boundary,
    n: usize,
    dim: usize,
) -> CurveJob {
    let plan = plan_curve(n, dim, s, levels, b).expect("plan");
    let input = random_values(rng, n * dim);
    let c = Curve::new(dim, input.clone()).unwrap();
    let want = reference::refine_curve_levels(&c, s, levels, b)
        .expect("reference")
        .into_iter()
        .map(|c| c.data)
        .collect();
    CurveJob {
        plan,
        n,
        input,
        want,
    }
}

impl CurveJob {
    /// The schedule with groups of at most `group` levels (GPU fusion limits).
    fn schedule(&self, group: usize, caps: &DeviceCaps) -> Schedule {
        let groups = fuse::fused_curve_passes_within(&self.plan, group, &FuseLimits::GPU);
        Schedule::for_curve_passes(&self.plan, &groups, self.n, caps).expect("schedule")
    }

    fn check(&self, sched: &Schedule, caps: &DeviceCaps) -> Result<(), String> {
        let tol = slack(sched) * curve_tolerance(&self.plan);
        compare(sched, caps, &self.input, &self.want, tol)
    }
}

/// A grid job: its plan, input and the reference's levels.
struct GridJob {
    plan: GridPlan,
    shape: (usize, usize),
    input: Vec<f64>,
    want: Vec<Vec<f64>>,
}

fn grid_job(
    rng: &mut StdRng,
    s: &Scheme,
    levels: usize,
    b: Boundary,
    (rows, cols): (usize, usize),
    dim: usize,
) -> GridJob {
    let plan = plan_grid(rows, cols, dim, s, levels, b).expect("plan");
    let input = random_values(rng, rows * cols * dim);
    let g = Grid::new(rows, cols, dim, input.clone()).unwrap();
    let want = reference::refine_grid_levels(&g, s, levels, b)
        .expect("reference")
        .into_iter()
        .map(|g| g.data)
        .collect();
    GridJob {
        plan,
        shape: (rows, cols),
        input,
        want,
    }
}

impl GridJob {
    fn schedule(&self, group: usize, separable: bool, caps: &DeviceCaps) -> Schedule {
        let factors = if separable {
            fuse::rank1_levels(&self.plan)
        } else {
            vec![None; self.plan.masks.len()]
        };
        let groups = fuse::fused_grid_passes_within(&self.plan, &factors, group, &FuseLimits::GPU);
        let (r, c) = self.shape;
        Schedule::for_grid_passes(&self.plan, &groups, r, c, caps).expect("schedule")
    }

    fn check(&self, sched: &Schedule, caps: &DeviceCaps) -> Result<(), String> {
        let tol = slack(sched) * grid_tolerance(&self.plan);
        compare(sched, caps, &self.input, &self.want, tol)
    }
}

fn curve_schemes(rng: &mut StdRng) -> Vec<(String, Scheme)> {
    let mut v: Vec<(String, Scheme)> = (0..=3)
        .map(|m| {
            let n = rng.gen_range(0..=1);
            let mu = rng.gen_range(-0.05..0.1);
            (
                format!("binary P({m},{n},{mu})"),
                Scheme::binary(m, n, mu).unwrap(),
            )
        })
        .collect();
    let beta0 = rng.gen_range(1.5..8.0);
    v.push((
        format!("ternary β0={beta0}"),
        Scheme::ternary(beta0).unwrap(),
    ));
    v.push((
        "custom binary lo=-3".into(),
        Scheme::Custom(CustomMasks::Curve(vec![random_mask1(rng, 2, -3, 7)])),
    ));
    v.push((
        "custom ternary lo=-4, two levels".into(),
        Scheme::Custom(CustomMasks::Curve(vec![
            random_mask1(rng, 3, -4, 9),
            random_mask1(rng, 3, 2, 8),
        ])),
    ));
    v
}

fn grid_schemes(rng: &mut StdRng) -> Vec<(String, Scheme)> {
    let m = rng.gen_range(0..=3);
    let mu = rng.gen_range(-0.05..0.1);
    let beta0 = rng.gen_range(1.5..8.0);
    vec![
        (
            format!("bivariate P({m},1,{mu})"),
            Scheme::binary(m, 1, mu).unwrap(),
        ),
        (
            format!("ternary tensor β0={beta0}"),
            Scheme::ternary(beta0).unwrap(),
        ),
        (
            "custom 1D lo=-2 (tensor)".into(),
            Scheme::Custom(CustomMasks::Curve(vec![random_mask1(rng, 2, -2, 6)])),
        ),
        (
            "custom 2D lo=(-2,-1)".into(),
            Scheme::Custom(CustomMasks::Grid(vec![random_mask2(
                rng,
                2,
                [-2, -1],
                5,
                6,
            )])),
        ),
    ]
}

#[test]
fn curve_schedules_match_the_reference() {
    let mut seen = Seen::default();
    cases("emulate_curves", 2, |mut rng| {
        for (name, s) in curve_schemes(&mut rng) {
            for b in BOUNDS {
                let levels = rng.gen_range(1..=3);
                // Over 64 cells, so one workgroup per dimension splits.
                let n = min_curve(&s, levels, b).max(rng.gen_range(40..160));
                let dim = rng.gen_range(1..=4);
                let job = curve_job(&mut rng, &s, levels, b, n, dim);
                for group in [1, levels] {
                    for caps in [real_caps(), tiny_caps(rng.gen_range(1..=2))] {
                        let sched = job.schedule(group, &caps);
                        seen.add(&sched);
                        let what = format!(
                            "{name}, {b}, {levels} levels, n={n}, D={}, group {group}, {} wg/dim",
                            job.plan.dim, caps.max_workgroups_per_dim
                        );
                        job.check(&sched, &caps)
                            .unwrap_or_else(|e| panic!("{what}: {e}"));
                    }
                }
            }
        }
    });
    eprintln!("{seen:?}");
    assert!(seen.split_passes > 0 && seen.fused_passes > 0 && seen.vec_passes > 0);
    assert!(seen.border_runs > 0 && seen.interior_runs > 0);
}

/// A one-level curve job long enough has an interior range and, except
/// under trim (which keeps only outputs whose window lies inside the
/// input), a border range; at the shortest input the plan accepts, the
/// stencil is about as wide as the input, so border cells dominate.
#[test]
fn border_partitions_are_exercised_at_every_boundary() {
    cases("emulate_borders", 2, |mut rng| {
        let s = Scheme::binary(3, 1, rng.gen_range(0.0..0.08)).unwrap();
        for b in BOUNDS {
            for n in [min_curve(&s, 1, b), 97] {
                let job = curve_job(&mut rng, &s, 1, b, n, 1);
                let caps = tiny_caps(1);
                let sched = job.schedule(1, &caps);
                let p = &sched.passes[0];
                if n == 97 {
                    if b != Boundary::Trim {
                        assert!(p.runs.iter().any(|r| r.border), "{b}: no border run");
                    }
                    assert!(p.runs.iter().any(|r| !r.border), "{b}: no interior run");
                }
                job.check(&sched, &caps)
                    .unwrap_or_else(|e| panic!("{b}, n={n}: {e}"));
            }
        }
    });
}

#[test]
fn grid_schedules_match_the_reference() {
    let mut seen = Seen::default();
    cases("emulate_grids", 1, |mut rng| {
        for (name, s) in grid_schemes(&mut rng) {
            for b in BOUNDS {
                let levels = rng.gen_range(1..=2);
                let (r0, c0) = min_grid(&s, levels, b);
                // Columns over 64 cells in some cases, so x splits too; an
                // even count in others, so the packed column pass runs.
                let rows = r0.max(rng.gen_range(3..9));
                let cols = c0.max(
                    *[rng.gen_range(3..12), 70, 8]
                        .get(rng.gen_range(0..3))
                        .unwrap(),
                );
                let dim = rng.gen_range(1..=3);
                let job = grid_job(&mut rng, &s, levels, b, (rows, cols), dim);
                // Both paths plain and through workgroup tiles.
                for (separable, tiles) in
                    [(true, false), (true, true), (false, false), (false, true)]
                {
                    for group in [1, levels] {
                        let caps = DeviceCaps {
                            workgroup_tiles: tiles,
                            ..[real_caps(), tiny_caps(rng.gen_range(1..=3))][rng.gen_range(0..2)]
                        };
                        let sched = job.schedule(group, separable, &caps);
                        seen.add(&sched);
                        let what = format!(
                            "{name}, {b}, {levels} levels, {rows}×{cols}×{dim}, separable {separable}, tiles {tiles}, group {group}, {} wg/dim",
                            caps.max_workgroups_per_dim
                        );
                        job.check(&sched, &caps)
                            .unwrap_or_else(|e| panic!("{what}: {e}"));
                    }
                }
            }
        }
    });
    eprintln!("{seen:?}");
    assert!(seen.split_passes > 0 && seen.fused_passes > 0 && seen.separable > 0);
    assert!(seen.border_runs > 0 && seen.interior_runs > 0 && seen.tiled_runs > 0);
}

/// Arities past `MAX_PHASES` accumulators run in phase groups: a 1D custom
/// mask of arity 17 and a 2D one of arity 5 (25 phase pairs).
#[test]
fn phase_groups_match_the_reference() {
    cases("emulate_phase_groups", 1, |mut rng| {
        let s1 = Scheme::Custom(CustomMasks::Curve(vec![random_mask1(
            &mut rng, 17, -20, 40,
        )]));
        let s2 = Scheme::Custom(CustomMasks::Grid(vec![random_mask2(
            &mut rng,
            5,
            [-3, -2],
            8,
            7,
        )]));
        for b in BOUNDS {
            let caps = tiny_caps(1);
            let n = min_curve(&s1, 1, b).max(9);
            let job = curve_job(&mut rng, &s1, 1, b, n, 3);
            job.check(&job.schedule(1, &caps), &caps)
                .unwrap_or_else(|e| panic!("arity 17, {b}: {e}"));
            let (r0, c0) = min_grid(&s2, 1, b);
            let job = grid_job(&mut rng, &s2, 1, b, (r0.max(4), c0.max(5)), 2);
            job.check(&job.schedule(1, false, &caps), &caps)
                .unwrap_or_else(|e| panic!("arity 5 2D, {b}: {e}"));
        }
    });
}

/// With the real limit: a grid of 65,600 rows (y over 65,535 in every
/// pass, separable and general) and a curve of over 65,535 × 64 cells
/// (x over the limit).
#[test]
fn jobs_over_65535_workgroups_per_dimension_split() {
    let mut rng = gpu_common::rng("emulate_65535");
    let caps = real_caps();
    let s = Scheme::binary(0, 0, rng.gen_range(0.0..0.08)).unwrap();
    for b in [Boundary::Periodic, Boundary::Reflect] {
        let job = grid_job(&mut rng, &s, 1, b, (65_600, 3), 1);
        for separable in [true, false] {
            let sched = job.schedule(1, separable, &caps);
            assert!(
                sched
                    .passes
                    .iter()
                    .all(|p| p.runs.iter().any(|r| r.dispatch.slow_base >= 65_535)),
                "{b}: a pass did not split along y"
            );
            job.check(&sched, &caps)
                .unwrap_or_else(|e| panic!("{b}, separable {separable}: {e}"));
        }
    }
    let n = 65_535 * 64 + 1000;
    let job = curve_job(&mut rng, &s, 1, Boundary::Periodic, n, 1);
    let sched = job.schedule(1, &caps);
    assert!(sched.passes[0]
        .runs
        .iter()
        .any(|r| r.dispatch.fast_base > 0));
    job.check(&sched, &caps).expect("curve over the x limit");
}

/// The tests above can fail: each broken copy of a good schedule is caught
/// (by the emulator's own checks or by the comparison with the reference).
#[test]
fn broken_schedules_are_caught() {
    let mut rng = gpu_common::rng("emulate_mutations");
    let caps = tiny_caps(1);
    let s = Scheme::binary(1, 1, rng.gen_range(0.0..0.08)).unwrap();
    let job = curve_job(&mut rng, &s, 2, Boundary::Reflect, 200, 2);
    let good = job.schedule(1, &caps);
    job.check(&good, &caps)
        .expect("the unbroken schedule passes");
    let caught = |what: &str, bad: &Schedule| {
        assert_ne!(bad, &good, "{what}: not a mutation");
        let e = job.check(bad, &caps).expect_err(what);
        eprintln!("{what}: caught: {e}");
    };
    for (p, pass) in good.passes.iter().enumerate() {
        for r in 0..pass.runs.len() {
            let mut bad = good.clone();
            bad.passes[p].runs.remove(r);
            caught(&format!("pass {p}, dispatch {r} dropped"), &bad);
        }
        for (r, run) in pass.runs.iter().enumerate() {
            let PassParams::Curve(q) = run.params else {
                panic!("a curve pass with grid parameters")
            };
            let mut bad = good.clone();
            let mut wrong = q;
            if q.fast_base > 0 {
                wrong.fast_base -= 64;
            } else {
                wrong.cell_base += 1;
            }
            bad.passes[p].runs[r].params = PassParams::Curve(wrong);
            caught(&format!("pass {p}, dispatch {r}: wrong base"), &bad);
            if run.border {
                let mut bad = good.clone();
                bad.passes[p].runs[r].border = false;
                caught(
                    &format!("pass {p}, dispatch {r}: border run as interior"),
                    &bad,
                );
                let mut bad = good.clone();
                let wrong = subdiv::gpu::Stencil1Params { mode: 0, ..q };
                bad.passes[p].runs[r].params = PassParams::Curve(wrong);
                caught(
                    &format!("pass {p}, dispatch {r}: extrapolated, not mirrored"),
                    &bad,
                );
            }
        }
        let mut bad = good.clone();
        let at = (pass.tap_offset / 4) as usize + 1;
        bad.taps[at] += 0.01;
        caught(&format!("pass {p}: a tap off by 0.01"), &bad);
    }
    // A grid: the separable column pass loses a line dispatch, and a
    // general pass's row base is off by one.
    let job = grid_job(&mut rng, &s, 1, Boundary::Periodic, (5, 70), 2);
    for separable in [true, false] {
        let good = job.schedule(1, separable, &caps);
        job.check(&good, &caps)
            .expect("the unbroken grid schedule passes");
        let mut bad = good.clone();
        bad.passes[0].runs.pop();
        assert!(job.check(&bad, &caps).is_err(), "a dropped grid dispatch");
        let mut bad = good.clone();
        match &mut bad.passes[0].runs[0].params {
            PassParams::Grid(q) => q.base_y += 1,
            PassParams::Curve(q) => q.slow_base += 1,
        }
        assert!(job.check(&bad, &caps).is_err(), "a wrong grid base");
    }
}

/// Fused reflect groups (whole-sample symmetric masks, src/fuse.rs) as the
/// GPU schedules them: one pass with mirrored ghosts, against the
/// reference level by level.
#[test]
fn fused_reflect_schedules_match_the_reference() {
    cases("emulate_fused_reflect", 2, |mut rng| {
        let b = Boundary::Reflect;
        let curve = [
            Scheme::binary(1, 0, rng.gen_range(0.0..0.08)).unwrap(),
            Scheme::ternary(rng.gen_range(1.5..8.0)).unwrap(),
        ];
        for s in &curve {
            let n = min_curve(s, 2, b) + rng.gen_range(0..80);
            let dim = rng.gen_range(1..=4);
            let job = curve_job(&mut rng, s, 2, b, n, dim);
            let caps = tiny_caps(1);
            let sched = job.schedule(2, &caps);
            assert_eq!(sched.passes.len(), 1, "not fused: {s:?}");
            job.check(&sched, &caps)
                .unwrap_or_else(|e| panic!("{s:?}, n={n}: {e}"));
        }
        let s = Scheme::binary(1, 1, rng.gen_range(0.0..0.08)).unwrap();
        let (r0, c0) = min_grid(&s, 2, b);
        let job = grid_job(&mut rng, &s, 2, b, (r0 + 1, c0 + 3), 2);
        for separable in [true, false] {
            let caps = tiny_caps(2);
            let sched = job.schedule(2, separable, &caps);
            // General 2D composites fuse only where the cost model and the
            // GPU's table limits allow; separable ones always do.
            if separable {
                let fused = sched.passes.iter().all(|p| p.levels.len() == 2);
                assert!(fused, "not fused");
            }
            job.check(&sched, &caps)
                .unwrap_or_else(|e| panic!("grid, separable {separable}: {e}"));
        }
    });
}
