//! A bounded fault-injection soak: a few hundred random
//! small jobs across the backends (reference, cpu, and gpu when an adapter
//! opens), each writing a set of files — every level plus the last, in CSV or
//! `.npy`, or one streamed `.npy` — into a directory that already holds some
//! of those files. Each job fails at a random write step (a full disk on a
//! create, write or sync; a failing backup or rename), or meets a directory
//! in the way, or runs clean. Afterwards the directory must hold exactly the
//! right files (success) or exactly what it held before, modes included
//! (failure), with no temporary left.

use crate::support::harness;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::fs;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use subdiv::backend::Backend;
use subdiv::io::{self, fault, Format, Staged};
use subdiv::stream::Precision;
use subdiv::{Boundary, Curve, Data, Grid, Scheme};

const JOBS: usize = 300;

/// Every file below `dir`: relative path → (bytes, mode); directories as `None`.
type State = BTreeMap<PathBuf, Option<(Vec<u8>, u32)>>;

fn state(dir: &Path) -> State {
    fn walk(root: &Path, d: &Path, out: &mut State) {
        for e in fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let rel = p.strip_prefix(root).unwrap().to_path_buf();
            if p.is_dir() {
                out.insert(rel, None);
                walk(root, &p, out);
            } else {
                let mode = fs::metadata(&p).unwrap().permissions().mode() & 0o777;
                out.insert(rel, Some((fs::read(&p).unwrap(), mode)));
            }
        }
    }
    let mut s = State::new();
    walk(dir, dir, &mut s);
    s
}

fn scheme(rng: &mut StdRng) -> Scheme {
    if rng.gen_bool(0.5) {
        Scheme::binary(rng.gen_range(1..=2), rng.gen_range(0..=1), 0.1).unwrap()
    } else {
        Scheme::ternary(6.0).unwrap()
    }
}

fn data(rng: &mut StdRng) -> Data {
    if rng.gen_bool(0.5) {
        let (n, d) = (rng.gen_range(6..=12), rng.gen_range(1..=3));
        Data::Curve(Curve::new(d, (0..n * d).map(|_| rng.gen_range(-1.0..1.0)).collect()).unwrap())
    } else {
        let (r, c, d) = (
            rng.gen_range(6..=8),
            rng.gen_range(6..=8),
            rng.gen_range(1..=2),
        );
        let v = (0..r * c * d).map(|_| rng.gen_range(-1.0..1.0)).collect();
        Data::Grid(Grid::new(r, c, d, v).unwrap())
    }
}

/// The levels `1..=levels` of `input` on `with`.
fn refine(
    input: &Data,
    s: &Scheme,
    levels: usize,
    b: Boundary,
    with: Backend,
) -> subdiv::Result<Vec<Data>> {
    let job = subdiv::Job::new(input.clone(), s.clone(), levels, b).every_level();
    Ok(subdiv::refine(&job, with)?.into_levels())
}

/// What a job writes: files of refined data, or one streamed `.npy`.
enum Job {
    Files(Vec<(PathBuf, Data)>),
    Stream(Data, Scheme, usize, Boundary, u64),
}

/// Runs `job` into `dir` (an absolute directory).
fn run(job: &Job, dir: &Path) -> subdiv::Result<()> {
    match job {
        Job::Files(files) => {
            let mut s = Staged::new();
            for (p, d) in files {
                io::stage(&mut s, &dir.join(p), d)?;
            }
            s.commit().map(drop)
        }
        Job::Stream(d, s, levels, b, budget) => {
            let o = subdiv::cpu::CpuOptions::default();
            let path = dir.join("stream.npy");
            crate::support::cpu_door::to_npy(
                d.clone(),
                s,
                *levels,
                *b,
                *budget,
                &o,
                &path,
                Precision::F64,
            )
            .map(drop)
        }
    }
}

/// The soak on the CPU backends, and again with the GPU among them (a
/// GPU test: ignored without an adapter, a failure under `CI=true`).
pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::cpu(
            "random_jobs_with_injected_faults_leave_right_files_or_old_files",
            || soak(false),
        ),
        harness::gpu(
            "random_jobs_with_injected_faults_on_every_backend_including_the_gpu",
            |_| soak(true),
        ),
    ];
    harness::module(module_path!(), tests)
}

fn soak(gpu: bool) {
    // One soak at a time: the registry of temporaries it checks is process-wide.
    static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());
    let _one = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let seed = std::env::var("SUBDIV_SOAK_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(12_15);
    let mut rng = StdRng::seed_from_u64(seed);
    let root = tempfile::tempdir().unwrap();
    let start = Instant::now();
    let (mut failed, mut succeeded, mut in_the_way, mut skipped) = (0, 0, 0, 0);
    let mut by_backend = BTreeMap::new();
    for job_no in 0..JOBS {
        let ctx = format!("seed {seed}, job {job_no}");
        let input = data(&mut rng);
        let s = scheme(&mut rng);
        let b = [Boundary::Periodic, Boundary::Trim, Boundary::Extrapolate][rng.gen_range(0..3)];
        let levels = rng.gen_range(1..=2);
        let with = match rng.gen_range(0..10) {
            0 if gpu => Backend::Gpu,
            0..=4 => Backend::Reference,
            _ => Backend::Cpu,
        };
        *by_backend.entry(with.name()).or_insert(0) += 1;
        // CSV holds curves and scalar grids only.
        let csv_ok = !matches!(&input, Data::Grid(g) if g.dim > 1);
        let fmt = if csv_ok && rng.gen_bool(0.5) {
            Format::Csv
        } else {
            Format::Npy
        };
        let job = if rng.gen_bool(0.2) {
            Job::Stream(
                input.clone(),
                s.clone(),
                levels,
                b,
                rng.gen_range(1 << 15..1 << 20),
            )
        } else {
            let Ok(lv) = refine(&input, &s, levels, b, with) else {
                skipped += 1; // e.g. too few points for the boundary
                continue;
            };
            let mut files: Vec<(PathBuf, Data)> = lv
                .iter()
                .enumerate()
                .map(|(k, d)| {
                    (
                        format!("lv/level_{}.{}", k + 1, fmt.extension()).into(),
                        d.clone(),
                    )
                })
                .collect();
            files.push((
                format!("out.{}", fmt.extension()).into(),
                lv.last().unwrap().clone(),
            ));
            Job::Files(files)
        };
        let names: Vec<PathBuf> = match &job {
            Job::Files(f) => f.iter().map(|(p, _)| p.clone()).collect(),
            Job::Stream(..) => vec!["stream.npy".into()],
        };

        // Two directories set up alike: some targets already there, some
        // 0600, sometimes a directory in the way of one.
        let clean = root.path().join(format!("clean{job_no}"));
        let dir = root.path().join(format!("job{job_no}"));
        let mut old: Vec<(PathBuf, bool)> = Vec::new();
        for n in &names {
            if rng.gen_bool(0.5) {
                old.push((n.clone(), rng.gen_bool(0.3)));
            }
        }
        let blocked = rng
            .gen_bool(0.05)
            .then(|| names[rng.gen_range(0..names.len())].clone());
        for d in [&clean, &dir] {
            fs::create_dir_all(d.join("lv")).unwrap();
            fs::write(d.join("unrelated.txt"), "keep me").unwrap();
            for (n, private) in &old {
                fs::write(d.join(n), format!("old {}", n.display())).unwrap();
                if *private {
                    fs::set_permissions(d.join(n), fs::Permissions::from_mode(0o600)).unwrap();
                }
            }
            if let Some(n) = &blocked {
                let _ = fs::remove_file(d.join(n));
                fs::create_dir_all(d.join(n)).unwrap();
            }
        }
        let before = state(&dir);

        // The right files: the same job unfaulted, counting its steps.
        fault::arm(None);
        let clean_res = run(&job, &clean);
        let steps = fault::steps();
        let right = state(&clean);
        match (&clean_res, &blocked) {
            (Ok(()), None) => {}
            (Err(_), Some(_)) => {
                assert_eq!(right, before, "{ctx}: blocked job changed files");
                in_the_way += 1;
            }
            (Err(subdiv::Error::MemoryBudget { .. }), None) => {
                skipped += 1;
                continue;
            }
            (r, _) => panic!("{ctx}: clean run with {blocked:?} in the way: {r:?}"),
        }
        if let (Job::Files(files), Ok(())) = (&job, &clean_res) {
            // Independently of the writer: the bytes the encoders make, and
            // the mode of a replaced file kept.
            for (n, d) in files {
                let f = Format::from_path(n).unwrap();
                let mut bytes = Vec::new();
                io::encode(&mut bytes, d, f, n).unwrap();
                let (got, mode) = right[n].clone().unwrap();
                assert!(got == bytes, "{ctx}: {} has the wrong bytes", n.display());
                if let Some((_, true)) = old.iter().find(|(o, _)| o == n) {
                    assert_eq!(mode, 0o600, "{ctx}: {} lost its mode", n.display());
                }
            }
        }

        // Fail at one of the job's steps, or (one time in eight) at none.
        let fail_at = (!rng.gen_bool(0.125)).then(|| rng.gen_range(1..=steps.max(1)));
        fault::arm(fail_at);
        let res = run(&job, &dir);
        fault::arm(None);
        let after = state(&dir);
        assert_eq!(
            io::cleanup::live_temporaries(),
            0,
            "{ctx}: temporaries registered"
        );
        match res {
            Ok(()) => {
                assert!(
                    fail_at.is_none() && blocked.is_none(),
                    "{ctx}: succeeded despite {fail_at:?}"
                );
                assert_eq!(after, right, "{ctx}: not exactly the right files");
                succeeded += 1;
            }
            Err(e) => {
                assert!(
                    fail_at.is_some() || blocked.is_some(),
                    "{ctx}: unfaulted job failed: {e}"
                );
                assert_eq!(
                    after, before,
                    "{ctx}: failed at step {fail_at:?} ({e}) and changed files"
                );
                failed += 1;
            }
        }
        fs::remove_dir_all(&dir).unwrap();
        fs::remove_dir_all(&clean).unwrap();
    }
    eprintln!(
        "soak: {JOBS} jobs ({by_backend:?}) in {:.1?}: {succeeded} right files, {failed} left as they were ({in_the_way} with a directory in the way), {skipped} skipped (too few points or too small a budget)",
        start.elapsed()
    );
    assert!(skipped < JOBS / 4, "{skipped} jobs skipped");
    assert!(
        succeeded > JOBS / 20 && failed > JOBS / 2,
        "{succeeded} / {failed}"
    );
    assert!(
        start.elapsed() < Duration::from_secs(120),
        "the soak is meant to take seconds"
    );
}
