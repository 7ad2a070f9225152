//! Streams a large grid refinement to a `.npy` file under a memory budget.
//!
//! `cargo run --release --example stream_npy -- SIDE LEVELS BUDGET_MIB OUT.npy [f32|f64]`
//! refines a random SIDE×SIDE scalar grid with the bivariate P(1, 0, 1/16)
//! scheme, periodic, and prints the plan (bands, prefix levels) and time.
//! With `SUBDIV_CHECK=1` (f32) it then compares the file with the untiled
//! fast CPU result.

use std::path::PathBuf;
use std::time::Instant;
use subdiv::cpu::CpuOptions;
use subdiv::stream::{to_npy, Precision, TiledJob};
use subdiv::{Boundary, Data, Grid, Scheme};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a: Vec<String> = std::env::args().skip(1).collect();
    if a.len() < 4 {
        return Err("usage: stream_npy SIDE LEVELS BUDGET_MIB OUT.npy [f32|f64]".into());
    }
    let side: usize = a[0].parse()?;
    let levels: usize = a[1].parse()?;
    let budget: u64 = a[2].parse::<u64>()? << 20;
    let out = PathBuf::from(&a[3]);
    let (precision, sz) = match a.get(4).map(String::as_str) {
        Some("f64") => (Precision::F64, 8),
        _ => (Precision::F32, 4),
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
    let opts = CpuOptions::default();
    let job = TiledJob::new(
        &grid,
        &scheme,
        levels,
        Boundary::Periodic,
        budget,
        sz,
        &opts,
    )?;
    eprintln!(
        "plan: output {:?}, {} bands of {} rows, {} level(s) in memory first, modelled peak {} MiB",
        job.output_shape(),
        job.bands(),
        job.band_rows(),
        job.prefix_levels(),
        job.peak_bytes() >> 20
    );
    let t = Instant::now();
    let shape = to_npy(
        Data::Grid(grid.clone()),
        &scheme,
        levels,
        Boundary::Periodic,
        budget,
        &opts,
        &out,
        precision,
    )?;
    eprintln!(
        "wrote {shape:?} to {} in {:.2?}",
        out.display(),
        t.elapsed()
    );
    if std::env::var_os("SUBDIV_CHECK").is_some() && sz == 4 {
        // Against the untiled fast CPU result, in memory (no budget).
        let want = subdiv::cpu::refine_grid_f32(&grid, &scheme, levels, Boundary::Periodic, &opts)?;
        let bytes = std::fs::read(&out)?;
        let body = &bytes[bytes.len() - want.data.len() * 4..];
        let got = body
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]));
        let max = want.data.iter().fold(0f32, |m, x| m.max(x.abs()));
        let err = got
            .zip(&want.data)
            .fold(0f32, |e, (a, b)| e.max((a - b).abs()));
        eprintln!("check: max |tiled − untiled| = {err:e} (max |value| {max})");
    }
    Ok(())
}
