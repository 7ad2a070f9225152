//! Tiled, streamed grid refinement under a memory budget against the f64
//! reference, and the streaming `.npy` writer.

use crate::support::fast_support;

use crate::support::cpu_door::to_npy;
use fast_support::*;
use rand::Rng;
use std::path::Path;
use subdiv::cpu::{CpuOptions, Float};
use subdiv::io::npy_stream::NpyStream;
use subdiv::reference;
use subdiv::stream::{Precision, TiledJob};
use subdiv::{Boundary, Data, Error, Grid, Scheme};

/// The budget error's `needed`, for a job planned with `budget`.
fn min_budget(g: &Grid, s: &Scheme, levels: usize, b: Boundary, sz: usize) -> u64 {
    match TiledJob::new(g, s, levels, b, 0, sz, &CpuOptions::default()) {
        Err(Error::MemoryBudget { needed, budget, .. }) => {
            assert_eq!(budget, 0);
            needed
        }
        other => panic!("a zero budget must be refused, got {other:?}"),
    }
}

/// Runs `job` in `T`, checking bands arrive in order and cover the output.
fn collect<T: Float>(job: &TiledJob, g: &Grid) -> (Vec<f64>, usize) {
    let (rows, cols) = job.output_shape();
    let mut out = Vec::new();
    let mut next = 0;
    let mut bands = 0;
    job.run::<T>(g, &mut |row0, band| {
        assert_eq!(row0, next, "bands out of order");
        assert_eq!(band.len() % (cols * g.dim), 0, "band of partial rows");
        next += band.len() / (cols * g.dim);
        bands += 1;
        out.extend(band.iter().map(|x| x.to_f64()));
        Ok(())
    })
    .unwrap();
    assert_eq!(next, rows, "bands do not cover the output");
    assert_eq!(bands, job.bands());
    (out, bands)
}

#[test]
fn tiled_matches_reference_on_every_scheme_and_boundary() {
    let mut rng = rng("tiled_matches_reference");
    let mut ragged = 0;
    let mut multi = 0;
    let mut jobs = 0;
    for (name, s) in grid_schemes() {
        let levels = if s.arity() == 3 { 1 } else { 2 };
        for b in BOUNDARIES {
            for dim in [1, 3] {
                let (r0, c0) = min_grid(&s, levels, b);
                let (rows, cols) = (r0 + rng.gen_range(0..4), c0 + rng.gen_range(0..3));
                let g = rand_grid(&mut rng, rows, cols, dim);
                let want = reference::refine_grid(&g, &s, levels, b).unwrap();
                let f64_min = min_budget(&g, &s, levels, b, 8);
                // A few output rows more than the least: several bands.
                let row = (want.cols * dim * 8) as u64;
                let budget = f64_min + row * rng.gen_range(0..4);
                let job =
                    TiledJob::new(&g, &s, levels, b, budget, 8, &CpuOptions::default()).unwrap();
                assert!(job.peak_bytes() <= budget, "{name} {b}: model over budget");
                assert_eq!(job.output_shape(), (want.rows, want.cols));
                let (got, bands) = collect::<f64>(&job, &g);
                let e = rel_err(&got, &want.data);
                assert!(
                    e < 1e-12,
                    "{name} {b} D={dim} {rows}×{cols} budget {budget} ({bands} bands): f64 error {e}"
                );
                jobs += 1;
                multi += usize::from(bands > 1);
                ragged += usize::from(want.rows % job.band_rows() != 0);

                let f32_min = min_budget(&g, &s, levels, b, 4);
                assert!(f32_min < f64_min);
                let job =
                    TiledJob::new(&g, &s, levels, b, f32_min, 4, &CpuOptions::default()).unwrap();
                let (got, _) = collect::<f32>(&job, &g);
                let e = rel_err(&got, &want.data);
                assert!(
                    e < 2e-6 * levels as f64 * 4.0,
                    "{name} {b} D={dim}: f32 error {e}"
                );
            }
        }
    }
    // Random sizes: most jobs, not all, need several bands at these budgets.
    assert!(
        multi * 4 > jobs * 3,
        "only {multi} of {jobs} jobs had several bands"
    );
    assert!(ragged >= 3, "only {ragged} jobs had a short last band");
}

#[test]
fn small_budget_fuses_the_last_levels_instead_of_holding_a_level() {
    let mut rng = rng("fuses_last_levels");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    for b in [Boundary::Periodic, Boundary::Trim] {
        let g = rand_grid(&mut rng, 13, 11, 2);
        let want = reference::refine_grid(&g, &s, 3, b).unwrap();
        let lv2 = reference::refine_grid(&g, &s, 2, b).unwrap();
        // Less than level 2's grid: it cannot be held, so levels 2..3 fuse.
        let budget = (lv2.data.len() * 8) as u64 - 1;
        let job = TiledJob::new(&g, &s, 3, b, budget, 8, &CpuOptions::default()).unwrap();
        assert!(
            job.prefix_levels() < 2,
            "{b}: prefix {}",
            job.prefix_levels()
        );
        let (got, bands) = collect::<f64>(&job, &g);
        assert!(bands > 1);
        let e = rel_err(&got, &want.data);
        assert!(e < 1e-12, "{b}: error {e}");
    }
    // Extrapolate does not fuse: the same budget is refused, naming both sizes.
    let g = rand_grid(&mut rng, 13, 11, 2);
    let lv2 = reference::refine_grid(&g, &s, 2, Boundary::Extrapolate).unwrap();
    let budget = (lv2.data.len() * 8) as u64 - 1;
    let e = TiledJob::new(
        &g,
        &s,
        3,
        Boundary::Extrapolate,
        budget,
        8,
        &CpuOptions::default(),
    )
    .unwrap_err();
    assert!(matches!(e, Error::MemoryBudget { needed, .. } if needed > budget));
}

#[test]
fn too_small_budget_names_both_sizes() {
    let mut rng = rng("too_small_budget");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let g = rand_grid(&mut rng, 64, 48, 1);
    let e = TiledJob::new(
        &g,
        &s,
        2,
        Boundary::Periodic,
        1000,
        4,
        &CpuOptions::default(),
    )
    .unwrap_err();
    let Error::MemoryBudget { budget, needed, .. } = &e else {
        panic!("expected a budget error, got {e}");
    };
    assert_eq!(*budget, 1000);
    // At least the f32 input copy.
    assert!(*needed >= 64 * 48 * 4, "needed {needed}");
    let msg = e.to_string();
    assert!(
        msg.contains("1000") && msg.contains(&needed.to_string()),
        "{msg}"
    );
    // One byte short of the minimum is refused, the minimum itself is not.
    let min = min_budget(&g, &s, 2, Boundary::Periodic, 4);
    assert!(TiledJob::new(
        &g,
        &s,
        2,
        Boundary::Periodic,
        min - 1,
        4,
        &CpuOptions::default()
    )
    .is_err());
    let job = TiledJob::new(
        &g,
        &s,
        2,
        Boundary::Periodic,
        min,
        4,
        &CpuOptions::default(),
    )
    .unwrap();
    assert_eq!(job.band_rows(), 1);
}

fn dir_is_empty(dir: &Path) -> bool {
    std::fs::read_dir(dir).unwrap().next().is_none()
}

fn read_grid(path: &Path) -> Grid {
    match subdiv::io::read(path, true).unwrap() {
        Data::Grid(g) => g,
        d => panic!("read back a curve: {d:?}"),
    }
}

#[test]
fn npy_stream_round_trips_f32_and_f64() {
    let mut rng = rng("npy_stream_round_trip");
    let dir = tempfile::tempdir().unwrap();
    for dim in [1, 3] {
        let (rows, cols) = (7, 5);
        let vals: Vec<f64> = (0..rows * cols * dim)
            .map(|_| rng.gen_range(-9.0..9.0))
            .collect();
        let shape = if dim == 1 {
            vec![rows, cols]
        } else {
            vec![rows, cols, dim]
        };
        let p64 = dir.path().join(format!("a{dim}.npy"));
        let mut w = NpyStream::<f64>::create(&p64, &shape).unwrap();
        for band in vals.chunks(3 * cols * dim) {
            w.push(band).unwrap();
        }
        assert!(!p64.exists(), "visible before finish");
        w.finish().unwrap();
        let g = read_grid(&p64);
        assert_eq!((g.rows, g.cols, g.dim), (rows, cols, dim));
        assert_eq!(g.data, vals);

        let p32 = dir.path().join(format!("b{dim}.npy"));
        let v32: Vec<f32> = vals.iter().map(|&x| x as f32).collect();
        let mut w = NpyStream::<f32>::create(&p32, &shape).unwrap();
        for band in v32.chunks(2 * cols * dim) {
            w.push(band).unwrap();
        }
        w.finish().unwrap();
        let g = read_grid(&p32);
        assert_eq!((g.rows, g.cols, g.dim), (rows, cols, dim));
        let want: Vec<f64> = v32.iter().map(|&x| x as f64).collect();
        assert_eq!(g.data, want);
        assert!(std::fs::metadata(&p32).unwrap().len() < std::fs::metadata(&p64).unwrap().len());
        // npyz sees the dtype too.
        let bytes = std::fs::read(&p32).unwrap();
        let npy = npyz::NpyFile::new(&bytes[..]).unwrap();
        assert_eq!(npy.header().dtype().descr(), "'<f4'");
    }
}

#[test]
fn npy_stream_leaves_nothing_on_error_or_drop() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("x.npy");
    // Too many values.
    let mut w = NpyStream::<f32>::create(&p, &[2, 3]).unwrap();
    w.push(&[1.0; 4]).unwrap();
    assert!(w.push(&[1.0; 4]).is_err());
    drop(w);
    assert!(dir_is_empty(dir.path()), "left a file after an error");
    // Too few values at finish.
    let mut w = NpyStream::<f64>::create(&p, &[2, 3]).unwrap();
    w.push(&[1.0; 5]).unwrap();
    assert!(w.finish().is_err());
    assert!(dir_is_empty(dir.path()), "left a file after a short finish");
    // Dropped midway.
    let mut w = NpyStream::<f64>::create(&p, &[2, 3]).unwrap();
    w.push(&[1.0; 3]).unwrap();
    drop(w);
    assert!(dir_is_empty(dir.path()), "left a file after a drop");
    // An existing target is kept when a stream fails.
    std::fs::write(&p, b"old").unwrap();
    let w = NpyStream::<f64>::create(&p, &[2, 3]).unwrap();
    drop(w);
    assert_eq!(std::fs::read(&p).unwrap(), b"old");
}

#[test]
fn refine_to_npy_matches_reference_and_fails_cleanly() {
    let mut rng = rng("refine_to_npy");
    let dir = tempfile::tempdir().unwrap();
    let s = Scheme::ternary(6.0).unwrap();
    let g = rand_grid(&mut rng, 9, 10, 3);
    for b in BOUNDARIES {
        let want = reference::refine_grid(&g, &s, 2, b).unwrap();
        let min = min_budget(&g, &s, 2, b, 4);
        let p = dir.path().join(format!("{b}.npy"));
        let shape = to_npy(
            Data::Grid(g.clone()),
            &s,
            2,
            b,
            min + 5000,
            &CpuOptions::default(),
            &p,
            Precision::F32,
        )
        .unwrap();
        assert_eq!(shape, vec![want.rows, want.cols]);
        let got = read_grid(&p);
        assert_eq!((got.rows, got.cols, got.dim), (want.rows, want.cols, 3));
        let e = rel_err(&got.data, &want.data);
        assert!(e < 2e-5, "{b}: f32 error {e}");
    }
    let p = dir.path().join("none.npy");
    let e = to_npy(
        Data::Grid(g.clone()),
        &s,
        2,
        Boundary::Periodic,
        100,
        &CpuOptions::default(),
        &p,
        Precision::F64,
    )
    .unwrap_err();
    assert!(matches!(e, Error::MemoryBudget { budget: 100, .. }), "{e}");
    assert!(!p.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        BOUNDARIES.len(),
        "stray files"
    );
}

#[test]
fn zero_levels_stream_the_input() {
    let mut rng = rng("zero_levels");
    let s = Scheme::binary(1, 0, 1.0 / 16.0).unwrap();
    let g = rand_grid(&mut rng, 10, 4, 2);
    let row = 4 * 2 * 8;
    let budget = (g.data.len() * 8 + 3 * row) as u64;
    let job = TiledJob::new(&g, &s, 0, Boundary::Trim, budget, 8, &CpuOptions::default()).unwrap();
    let (got, bands) = collect::<f64>(&job, &g);
    assert_eq!(got, g.data);
    assert_eq!(bands, 4);
}

#[cfg(unix)]
#[test]
fn npy_stream_gets_the_usual_file_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    // The same mode as any other output (0666 less umask), not tempfile's 0600.
    let plain = dir.path().join("plain.npy");
    subdiv::io::write(
        &plain,
        &Data::Grid(Grid::new(1, 2, 1, vec![1.0, 2.0]).unwrap()),
    )
    .unwrap();
    let p = dir.path().join("s.npy");
    let mut w = NpyStream::<f32>::create(&p, &[1, 2]).unwrap();
    w.push(&[1.0, 2.0]).unwrap();
    w.finish().unwrap();
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode(&p), mode(&plain));
    assert_ne!(
        mode(&p),
        0o600,
        "umask is unusual here; the check cannot tell"
    );
}

/// Curves streamed tile by tile under budgets that force many tiles equal
/// the reference on every scheme and boundary, tiles arriving in order; the
/// budget error's `needed` is enough; a failed stream leaves no file.
#[test]
fn curves_stream_in_tiles_like_the_reference() {
    use subdiv::stream::refine_curve_tiled;
    let mut rng = rng("curve_tiles");
    let dir = tempfile::tempdir().unwrap();
    let mut multi = 0;
    for (name, s) in curve_schemes() {
        let levels = if s.arity() == 3 { 2 } else { 3 };
        for b in BOUNDARIES {
            let dim = rng.gen_range(1..=3);
            let n = min_curve(&s, levels, b) + rng.gen_range(0..9);
            let c = rand_curve(&mut rng, n, dim);
            let want = reference::refine_curve(&c, &s, levels, b).unwrap();
            let what = format!("{name}, {b}, n={n}, D={dim}");
            let needed = match refine_curve_tiled::<f64>(
                &c,
                &s,
                levels,
                b,
                0,
                &CpuOptions::default(),
                &mut |_, _| Ok(()),
            ) {
                Err(Error::MemoryBudget { needed, .. }) => needed,
                other => panic!("{what}: a zero budget must be refused, got {other:?}"),
            };
            // The least budget, and one a quarter of the output.
            let quarter = (want.data.len() * 8 / 4) as u64;
            for budget in [needed, needed.max(quarter)] {
                let mut got = Vec::new();
                let mut tiles = 0;
                let points = refine_curve_tiled::<f64>(
                    &c,
                    &s,
                    levels,
                    b,
                    budget,
                    &CpuOptions::default(),
                    &mut |first, v| {
                        assert_eq!(first * dim, got.len(), "{what}: tiles out of order");
                        got.extend_from_slice(v);
                        tiles += 1;
                        Ok(())
                    },
                )
                .unwrap_or_else(|e| panic!("{what}, budget {budget}: {e}"));
                assert_eq!(points, want.len(), "{what}");
                multi += usize::from(tiles > 1);
                let e = rel_err(&got, &want.data);
                assert!(e < 1e-13, "{what}, budget {budget}: error {e}");
            }
            let p = dir
                .path()
                .join(format!("{name}-{b}.npy").replace([' ', '/'], "_"));
            // A file's floor is the plan's, one for every backend (the
            // reference's f64 tiles included).
            let floor = match to_npy(
                Data::Curve(c.clone()),
                &s,
                levels,
                b,
                1,
                &CpuOptions::default(),
                &p,
                Precision::F32,
            ) {
                Err(Error::MemoryBudget { needed: n, .. }) => n,
                other => panic!("{what}: a budget of 1 byte must be refused, got {other:?}"),
            };
            let budget = floor.max(quarter_of(&want));
            to_npy(
                Data::Curve(c.clone()),
                &s,
                levels,
                b,
                budget,
                &CpuOptions::default(),
                &p,
                Precision::F32,
            )
            .unwrap_or_else(|e| panic!("{what}: {e}"));
            let got = match subdiv::io::read(&p, false).unwrap() {
                Data::Curve(g) => g,
                d => panic!("{what}: read back {d:?}"),
            };
            assert_eq!((got.len(), got.dim), (want.len(), dim), "{what}");
            assert!(rel_err(&got.data, &want.data) < 2e-5, "{what}: f32 file");
        }
    }
    assert!(
        multi > 10,
        "too few jobs streamed in several tiles: {multi}"
    );
    let c = rand_curve(&mut rng, 12, 2);
    let s = Scheme::binary(1, 0, 0.0625).unwrap();
    let p = dir.path().join("none.npy");
    let before = std::fs::read_dir(dir.path()).unwrap().count();
    let e = to_npy(
        Data::Curve(c.clone()),
        &s,
        3,
        Boundary::Periodic,
        64,
        &CpuOptions::default(),
        &p,
        Precision::F64,
    )
    .unwrap_err();
    assert!(matches!(e, Error::MemoryBudget { budget: 64, .. }), "{e}");
    assert!(!p.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        before,
        "stray files"
    );
}

fn quarter_of(c: &subdiv::Curve) -> u64 {
    (c.data.len() * 8 / 4) as u64
}

/// A stream to the caller's bands ([`subdiv::Output::Bands`]): the bands
/// cover the level in order; unbudgeted (in capped bands, so a large job
/// still comes in several) they equal the in-memory result and a `.npy`
/// stream bit for bit, under a budget to rounding; a cancellable progress callback that
/// refuses a step stops the run there with `Error::Cancelled`.
#[test]
fn bands_to_the_caller_equal_the_file_stream_and_stop_when_cancelled() {
    use std::sync::{Arc, Mutex};
    use subdiv::progress::{Progress, ProgressFn};
    use subdiv::{Backend, BandFn, Boundary, Data, Grid, Job, Precision, Scheme};
    let (r, c) = (256usize, 300usize);
    let data: Vec<f64> = (0..r * c).map(|i| ((i * 37) % 101) as f64 / 7.0).collect();
    let grid = Grid::new(r, c, 1, data).unwrap();
    let scheme = Scheme::binary(1, 1, 0.1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.npy");
    let file_job = Job::new(
        Data::Grid(grid.clone()),
        scheme.clone(),
        3,
        Boundary::Reflect,
    )
    .stream_to(&path, Precision::F64);
    subdiv::refine(&file_job, Backend::Cpu).unwrap();
    let want: Vec<f64> = {
        let bytes = std::fs::read(&path).unwrap();
        let header = 10 + u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        bytes[header..]
            .chunks(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect()
    };
    let memory = subdiv::refine(
        &Job::new(
            Data::Grid(grid.clone()),
            scheme.clone(),
            3,
            Boundary::Reflect,
        ),
        Backend::Cpu,
    )
    .unwrap()
    .into_last()
    .unwrap()
    .values()
    .to_vec();
    assert_eq!(
        want, memory,
        "an unbudgeted file stream equals the in-memory result"
    );
    for budget in [None, Some(4 << 20)] {
        let got = Arc::new(Mutex::new(Vec::<f64>::new()));
        let g = got.clone();
        let to = BandFn::new(move |first, v| {
            let mut g = g.lock().unwrap();
            assert_eq!(first as usize, g.len(), "bands come in order");
            g.extend_from_slice(v);
            Ok(())
        });
        let mut job = Job::new(
            Data::Grid(grid.clone()),
            scheme.clone(),
            3,
            Boundary::Reflect,
        )
        .bands_to(to, Precision::F64);
        job.options.memory_budget = budget;
        let done = subdiv::refine(&job, Backend::Cpu).unwrap();
        assert!(done.report.tiles > 1, "{budget:?}: {:?}", done.report);
        assert!(done.levels().is_empty());
        let got = got.lock().unwrap();
        if budget.is_none() {
            // Unbudgeted: the in-memory plan's fused groups, bit for bit.
            assert_eq!(
                *got, memory,
                "unbudgeted bands against the in-memory result"
            );
        } else {
            let err = got
                .iter()
                .zip(&memory)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(err < 1e-12, "{err}");
        }
        assert_eq!(got.len(), want.len());
    }
    let steps = Arc::new(Mutex::new(0u64));
    let s = steps.clone();
    let mut job = Job::new(Data::Grid(grid), scheme, 3, Boundary::Reflect)
        .bands_to(BandFn::new(|_, _| Ok(())), Precision::F64);
    job.options.progress = ProgressFn::cancellable(move |p| {
        if let Progress::Step { done } = p {
            *s.lock().unwrap() = done;
            return done < 2;
        }
        true
    });
    let e = subdiv::refine(&job, Backend::Cpu).unwrap_err();
    assert!(matches!(e, subdiv::Error::Cancelled), "{e}");
    assert_eq!(*steps.lock().unwrap(), 2, "stopped at the refused step");
}
