//! Streams a large grid refinement to a `.npy` file under a memory budget.
//!
//! `cargo run --release --example stream_npy -- SIDE LEVELS BUDGET_MIB OUT.npy [f32|f64]`
//! refines a random SIDE×SIDE scalar grid with the bivariate P(1, 0, 1/16)
//! scheme, periodic, and prints the plan (bands, prefix levels) and time.
//! With `SUBDIV_CHECK=1` (f32) it then compares the file with the untiled
//! fast CPU result.

use std::path::PathBuf;
use std::time::Instant;
use subdiv::{Backend, Boundary, Grid, Job, Precision, Produced, Scheme};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 4 {
        return Err("usage: stream_npy SIDE LEVELS BUDGET_MIB OUT.npy [f32|f64]".into());
    }
    let side: usize = a[0].parse()?;
    let levels: usize = a[1].parse()?;
    let budget: u64 = a[2].parse::<u64>()? << 20;
    let out = PathBuf::from(&a[3]);
    let precision = match a.get(4).map(String::as_str) {
        Some("f64") => Precision::F64,
        _ => Precision::F32,
    };
    // A smooth-ish deterministic field: no RNG needed for a timing run.
    let data = (0..side * side)
        .map(|k| {
            let (i, j) = ((k / side) as f64, (k % side) as f64);
            (i * 0.013).sin() * (j * 0.007).cos() + 0.001 * ((k * 7919) % 1000) as f64
        })
        .collect();
    let grid = Grid::new(side, side, 1, data)?;
    let scheme = Scheme::binary(1, 0, 1.0 / 16.0)?;
    let job = Job::new(grid.clone(), scheme.clone(), levels, Boundary::Periodic)
        .stream_to(&out, precision)
        .with_budget(budget);
    let t = Instant::now();
    let r = subdiv::refine(&job, Backend::Cpu)?;
    let Produced::File { shape, .. } = &r.output else {
        return Err("a stream job kept its levels in memory".into());
    };
    eprintln!(
        "wrote {shape:?} to {} in {:.2?}: {} bands, {} passes",
        out.display(),
        t.elapsed(),
        r.report.tiles,
        r.report.passes
    );
    if std::env::var_os("SUBDIV_CHECK").is_some() && precision == Precision::F32 {
        // Against the untiled fast CPU result in f32, in memory (no budget).
        let mut whole = Job::new(grid, scheme, levels, Boundary::Periodic);
        whole.options.precision = Precision::F32;
        let want = subdiv::refine(&whole, Backend::Cpu)?.into_last()?;
        let want = want.values();
        let bytes = std::fs::read(&out)?;
        let body = &bytes[bytes.len() - want.len() * 4..];
        let got = body
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64);
        let max = want.iter().fold(0f64, |m, x| m.max(x.abs()));
        let err = got.zip(want).fold(0f64, |e, (a, b)| e.max((a - b).abs()));
        eprintln!("check: max |tiled − untiled| = {err:e} (max |value| {max})");
    }
    Ok(())
}
