//! Low-rank 2D masks (`Stencil2::LowRank`): the plan's choice, and every
//! backend that runs it — the fast CPU backend in f64 and f32, the GPU
//! schedule on the CPU emulator, and the GPU (lavapipe) — against the f64
//! reference (which applies the full mask) on fresh random low-rank custom
//! masks: rank 2 and 3, arity 2 and 3, levels whose ranks differ (so fused
//! composites grow in rank), awkward grid sizes, every boundary, fused and
//! level by level, D = 1..=3, with NaN-poisoned outputs and scratch.
//!
//! Tolerances: f64, `1e-11` relative (the terms come from an SVD, so the
//! summation differs from the reference's by a few ulps of the terms'
//! sizes); f32, the GPU tests' documented bound
//! (`tests/support/gpu_common.rs`) taken for the row-and-column passes the
//! low-rank pass really runs — `k` terms of `taps_r + taps_c` taps, norm
//! `Σ_k ‖u_k‖·‖v_k‖` — with the fused-pass slack of tests/gpu/gpu_fuse.rs
//! when a pass covers several levels.

use crate::support::gpu_common;

use gpu_common::*;
use rand::rngs::StdRng;
use rand::Rng;
use subdiv::cpu::{GridProgram, Scratch};
use subdiv::fuse::{Pass2, Stencil2};
use subdiv::gpu::{emulate, DeviceCaps, Download, GpuContext, Schedule};
use subdiv::job::{Job, Options};
use subdiv::lowrank::{compose_terms, low_rank_terms, numerical_rank, MAX_TERMS};
use subdiv::mask::{Mask1, Mask2};
use subdiv::plan::{GridPlan, Passes, Plan, Steps, Target};
use subdiv::reference;
use subdiv::scheme::CustomMasks;
use subdiv::{Boundary, Grid, Scheme};

const BOUNDS: [Boundary; 4] = EVERY_BOUNDARY;

/// See `FUSED_SLACK` in tests/gpu/gpu_fuse.rs.
const FUSED_SLACK: f64 = 8.0;

/// A random mask of exactly `rank` separable terms `Σ c_k·u_k ⊗ v_k`, every
/// factor a random mask whose phases sum to 1 and `Σ c_k = 1`, so the sum
/// rules hold; boxes of `arity + rank ..= arity + rank + 3` coefficients
/// from a random `lo`.
fn low_rank_mask(rng: &mut StdRng, arity: usize, rank: usize) -> Mask2 {
    let lo = [rng.gen_range(-3..=1), rng.gen_range(-3..=1)];
    // Factors whose phases sum to 1 span at most `len − arity + 1`
    // dimensions, so `rank` independent ones need `len ≥ arity + rank − 1`;
    // one more keeps the mask short of full rank.
    let len = [
        rng.gen_range(arity + rank..=arity + rank + 3),
        rng.gen_range(arity + rank..=arity + rank + 3),
    ];
    let mut c: Vec<f64> = (0..rank).map(|_| rng.gen_range(-0.5..1.0)).collect();
    let shift = (1.0 - c.iter().sum::<f64>()) / rank as f64;
    c.iter_mut().for_each(|x| *x += shift);
    let terms: Vec<(Mask1, Mask1)> = c
        .iter()
        .map(|&ck| {
            let u = random_mask1(rng, arity, lo[0], len[0]);
            let v = random_mask1(rng, arity, lo[1], len[1]);
            (u.scale(ck), v)
        })
        .collect();
    let m = compose_terms(&terms);
    m.check_sum_rules().expect("sum rules");
    assert_eq!(
        numerical_rank(&m),
        Some(rank),
        "random terms are independent"
    );
    m
}

/// A scheme of 1 or 2 random low-rank level masks (ranks 2 and 3 mixed).
fn low_rank_scheme(rng: &mut StdRng, arity: usize) -> (String, Scheme) {
    let ranks: Vec<usize> = (0..rng.gen_range(1..=2))
        .map(|_| rng.gen_range(2..=3))
        .collect();
    let masks = ranks
        .iter()
        .map(|&k| low_rank_mask(rng, arity, k))
        .collect();
    (
        format!("arity {arity}, ranks {ranks:?}"),
        Scheme::Custom(CustomMasks::Grid(masks)),
    )
}

fn options(fuse: bool, separable: bool) -> Options {
    Options {
        fuse,
        separable,
        ..Options::default()
    }
}

fn plan_of(g: &Grid, s: &Scheme, levels: usize, b: Boundary, o: Options, t: Target) -> Plan {
    let job = Job::new(g.clone(), s.clone(), levels, b).with_options(o);
    Plan::new(&job, t).expect("plan")
}

fn grid_passes(plan: &Plan) -> (&GridPlan, &[Pass2]) {
    match (&plan.steps, &plan.passes) {
        (Steps::Grid(g), Passes::Grid(p)) => (g, p),
        _ => panic!("a grid plan"),
    }
}

fn low_rank_count(passes: &[Pass2]) -> usize {
    passes
        .iter()
        .filter(|p| matches!(p.stencil, Stencil2::LowRank { .. }))
        .count()
}

/// The f32 bound of `tests/support/gpu_common.rs` for the passes as run: a
/// low-rank level's `(T, S)` are those of its terms' row and column passes.
fn f32_tolerance(plan: &GridPlan, passes: &[Pass2]) -> f64 {
    let lv: Vec<(f64, f64, f64)> = plan
        .masks
        .iter()
        .zip(&plan.steps)
        .map(|(m, [sr, sc])| {
            let g = ((1 + 2 * sr.ghost_lo.max(sr.ghost_hi))
                * (1 + 2 * sc.ghost_lo.max(sc.ghost_hi))) as f64;
            let (_, [nr, nc], _) = subdiv::gpu::taps_2d(m);
            let plain = ((nr * nc) as f64, norm2(m));
            let (t, s) = match low_rank_terms(m, MAX_TERMS) {
                Some(terms) => {
                    let s: f64 = terms.iter().map(|(u, v)| norm1(u) * norm1(v)).sum();
                    ((terms.len() * (nr + nc)) as f64, s)
                }
                None => plain,
            };
            (t.max(plain.0), s.max(plain.1), g)
        })
        .collect();
    let fused = passes.iter().any(|p| p.levels.len() > 1);
    tolerance(&lv) * if fused { FUSED_SLACK } else { 1.0 }
}

/// One random job: scheme, boundary, levels, an awkward grid just over the
/// smallest the boundary accepts, and its reference result.
struct Case {
    what: String,
    scheme: Scheme,
    b: Boundary,
    levels: usize,
    grid: Grid,
    want: Vec<f64>,
}

fn case(rng: &mut StdRng, arity: usize, b: Boundary) -> Case {
    let (name, scheme) = low_rank_scheme(rng, arity);
    let levels = if arity == 3 {
        rng.gen_range(1..=2)
    } else {
        rng.gen_range(1..=3)
    };
    let (r0, c0) = min_grid(&scheme, levels, b);
    let (rows, cols) = (r0 + rng.gen_range(0..5), c0 + rng.gen_range(0..5));
    let dim = rng.gen_range(1..=3);
    let grid = Grid::new(rows, cols, dim, random_values(rng, rows * cols * dim)).unwrap();
    let want = reference::refine_grid(&grid, &scheme, levels, b)
        .expect("reference")
        .data;
    Case {
        what: format!("{name}, {b}, {levels} levels, {rows}×{cols}, D={dim}"),
        scheme,
        b,
        levels,
        grid,
        want,
    }
}

/// Runs `passes` on the CPU in `T` twice, the second time into a NaN-filled
/// output with NaN-poisoned scratch, and returns that second result.
fn cpu_run<T: subdiv::cpu::Float>(dim: usize, passes: &[Pass2], input: &[f64]) -> Vec<f64> {
    let prog = GridProgram::<T>::from_passes(dim, passes).expect("program");
    let x: Vec<T> = input.iter().map(|&v| T::from_f64(v)).collect();
    let (mut out, mut scratch) = (Vec::new(), Scratch::default());
    prog.run(&x, &mut out, &mut scratch).unwrap();
    out.fill(T::from_f64(f64::NAN));
    scratch.poison(T::from_f64(f64::NAN));
    prog.run(&x, &mut out, &mut scratch).unwrap();
    out.iter().map(|v| v.to_f64()).collect()
}

fn plan_picks_low_rank_for_w6_and_general_for_full_rank() {
    let w6 = subdiv::bench::w6_scheme().unwrap();
    let g = Grid::new(512, 512, 1, vec![0.0; 512 * 512]).unwrap();
    for t in [Target::Cpu, Target::Gpu] {
        let plan = plan_of(&g, &w6, 3, Boundary::Periodic, options(true, true), t);
        let (_, p) = grid_passes(&plan);
        assert!(
            p.iter()
                .all(|p| matches!(p.stencil, Stencil2::LowRank { .. })),
            "{t:?}: W6 runs low-rank: {:?}",
            p.iter().map(|p| p.levels.clone()).collect::<Vec<_>>()
        );
        // `--no-separable` turns low-rank passes off too.
        let plan = plan_of(&g, &w6, 3, Boundary::Periodic, options(true, false), t);
        let (_, p) = grid_passes(&plan);
        assert!(p.iter().all(|p| matches!(p.stencil, Stencil2::General(_))));
    }
    let mut rng = rng("lowrank_full_rank_plan");
    let full = Scheme::Custom(CustomMasks::Grid(vec![random_mask2(
        &mut rng,
        2,
        [0, 0],
        7,
        7,
    )]));
    let Scheme::Custom(CustomMasks::Grid(m)) = &full else {
        unreachable!()
    };
    assert!(
        numerical_rank(&m[0]).unwrap() > MAX_TERMS - 2,
        "random 7×7 is high-rank"
    );
    assert!(low_rank_terms(&m[0], MAX_TERMS).is_none());
    let g = Grid::new(40, 40, 1, vec![0.0; 1600]).unwrap();
    for t in [Target::Cpu, Target::Gpu] {
        let plan = plan_of(&g, &full, 3, Boundary::Periodic, options(true, true), t);
        let (_, p) = grid_passes(&plan);
        assert!(p.iter().all(|p| matches!(p.stencil, Stencil2::General(_))));
    }
}

fn w6_composite_terms_reproduce_the_fused_mask() {
    let w6 = subdiv::bench::w6_scheme().unwrap();
    let g = Grid::new(64, 64, 1, vec![0.0; 64 * 64]).unwrap();
    let plan = plan_of(
        &g,
        &w6,
        3,
        Boundary::Periodic,
        options(true, true),
        Target::Cpu,
    );
    let (lv, p) = grid_passes(&plan);
    for pass in p {
        let want = lv.masks[pass.levels.clone()]
            .iter()
            .skip(1)
            .fold(lv.masks[pass.levels.start].clone(), |a, m| a.then(m));
        let got = pass.stencil.composite();
        assert_eq!(
            (got.rows, got.cols, got.lo),
            (want.rows, want.cols, want.lo)
        );
        let e = rel_err(&got.coeffs, &want.coeffs);
        assert!(e < 1e-13, "levels {:?}: {e:e}", pass.levels);
    }
}

/// Runs `f` on fresh cases (arity 2 and 3, every boundary, fused and level
/// by level) with the plan for `target`: `f(case, fuse, levels, passes, rng)`.
fn each_case(
    test: &str,
    n: usize,
    target: Target,
    mut f: impl FnMut(&Case, bool, &GridPlan, &[Pass2], &mut StdRng),
) {
    cases(test, n, |mut rng| {
        for arity in [2, 3] {
            for b in BOUNDS {
                let c = case(&mut rng, arity, b);
                for fuse in [true, false] {
                    let o = options(fuse, true);
                    let plan = plan_of(&c.grid, &c.scheme, c.levels, b, o, target);
                    let (lv, p) = grid_passes(&plan);
                    f(&c, fuse, lv, p, &mut rng);
                }
            }
        }
    });
}

fn cpu_f64_and_f32_match_reference() {
    let mut seen = [0usize; 2];
    each_case("lowrank_cpu", 3, Target::Cpu, |c, fuse, lv, p, _| {
        seen[0] += low_rank_count(p);
        seen[1] += p.iter().filter(|p| p.levels.len() > 1).count();
        let w = format!("{}, fuse {fuse}", c.what);
        let f64s = cpu_run::<f64>(c.grid.dim, p, &c.grid.data);
        let e = rel_err(&f64s, &c.want);
        assert!(e <= 1e-11, "f64: {e:e}: {w}");
        let f32s = cpu_run::<f32>(c.grid.dim, p, &c.grid.data);
        assert_close(&format!("f32: {w}"), &f32s, &c.want, f32_tolerance(lv, p));
    });
    assert!(
        seen[0] > 0 && seen[1] > 0,
        "low-rank and fused passes ran: {seen:?}"
    );
}

/// The CPU backend through the door on W6 at an awkward size against the
/// reference, every boundary.
fn cpu_door_runs_w6() {
    let w6 = subdiv::bench::w6_scheme().unwrap();
    let mut rng = rng("lowrank_w6_door");
    for b in BOUNDS {
        let (rows, cols) = (13 + rng.gen_range(0..4), 9 + rng.gen_range(0..4));
        let g = Grid::new(rows, cols, 2, random_values(&mut rng, rows * cols * 2)).unwrap();
        let want = reference::refine_grid(&g, &w6, 3, b).unwrap();
        let job = subdiv::Job::new(g, w6.clone(), 3, b);
        let got = subdiv::refine(&job, subdiv::Backend::Cpu)
            .unwrap()
            .into_last()
            .unwrap();
        let e = rel_err(got.values(), &want.data);
        assert!(e <= 1e-11, "W6 {b} {rows}×{cols}: {e:e}");
    }
}

/// The limits of a typical discrete GPU; `max` workgroups per dimension
/// (small ones split every pass into several dispatches).
fn caps(max: u32, align: u32) -> DeviceCaps {
    DeviceCaps {
        max_storage_binding: 1 << 31,
        max_buffer: 1 << 32,
        max_workgroups_per_dim: max,
        uniform_align: align,
        workgroup_storage: 16_384,
        workgroup_tiles: false,
    }
}

fn emulated_schedule_matches_reference() {
    let (mut seen, mut tiled) = (0, 0);
    each_case("lowrank_emulate", 2, Target::Gpu, |c, fuse, lv, p, rng| {
        let caps = DeviceCaps {
            // Half the cases through workgroup tiles.
            workgroup_tiles: rng.gen_bool(0.5),
            ..if rng.gen_bool(0.5) {
                caps(65_535, 256)
            } else {
                caps(rng.gen_range(1..=3), 64)
            }
        };
        let (r, cl) = (c.grid.rows, c.grid.cols);
        let sched = Schedule::for_grid_passes(lv, p, r, cl, &caps).expect("schedule");
        seen += sched.passes.iter().filter(|p| p.terms > 1).count();
        tiled += low_rank_tiled_runs(&sched);
        let x: Vec<f32> = c.grid.data.iter().map(|&v| v as f32).collect();
        let run = emulate(&sched, &caps, &x).expect("emulation");
        let got: Vec<f64> = run
            .last()
            .expect("a level")
            .iter()
            .map(|&v| v as f64)
            .collect();
        let w = format!("emulated {}, fuse {fuse}", c.what);
        assert_close(&w, &got, &c.want, f32_tolerance(lv, p));
    });
    assert!(seen > 0, "the schedules had low-rank passes");
    assert!(tiled > 0, "the schedules had tiled low-rank runs");
}

/// Runs of low-rank passes through `main_tiled`.
fn low_rank_tiled_runs(s: &Schedule) -> usize {
    s.passes
        .iter()
        .filter(|p| p.terms > 1)
        .flat_map(|p| &p.runs)
        .filter(|r| r.tiled)
        .count()
}

fn gpu_matches_reference(ctx: &GpuContext) {
    let (mut seen, mut tiled) = (0, 0);
    each_case("lowrank_gpu", 1, Target::Gpu, |c, fuse, lv, p, _| {
        // Plain, and through workgroup tiles.
        for gpu_tiles in [false, true] {
            let o = subdiv::gpu::RunOptions {
                download: Download::Last,
                poison: true,
                fuse,
                separable: true,
                gpu_tiles,
                ..subdiv::gpu::RunOptions::default()
            };
            let caps = o.caps(ctx.caps());
            let sched = grid_schedule(lv, c.grid.rows, c.grid.cols, &caps, &o).unwrap();
            seen += sched.passes.iter().filter(|p| p.terms > 1).count();
            tiled += low_rank_tiled_runs(&sched);
            let run = ctx
                .refine_grid(&c.grid, &c.scheme, c.levels, c.b, &o)
                .expect("gpu");
            let got = &run.levels.last().expect("last level").1.data;
            let w = format!("gpu {}, fuse {fuse}, tiles {gpu_tiles}", c.what);
            assert_close(&w, got, &c.want, f32_tolerance(lv, p));
        }
    });
    assert!(seen > 0, "the GPU schedules had low-rank passes");
    assert!(tiled > 0, "the GPU schedules had tiled low-rank runs");
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu(
            "plan_picks_low_rank_for_w6_and_general_for_full_rank",
            plan_picks_low_rank_for_w6_and_general_for_full_rank,
        ),
        harness::cpu(
            "w6_composite_terms_reproduce_the_fused_mask",
            w6_composite_terms_reproduce_the_fused_mask,
        ),
        harness::cpu(
            "cpu_f64_and_f32_match_reference",
            cpu_f64_and_f32_match_reference,
        ),
        harness::cpu("cpu_door_runs_w6", cpu_door_runs_w6),
        harness::cpu(
            "emulated_schedule_matches_reference",
            emulated_schedule_matches_reference,
        ),
        harness::gpu("gpu_matches_reference", gpu_matches_reference),
    ];
    harness::module(module_path!(), tests)
}
