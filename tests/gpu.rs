//! The `gpu` test binary (`harness = false`: `support::harness`): every
//! test with a GPU part except the renderer's — the GPU backend against the
//! f64 reference (curves, grids, tiles, fusion, low rank, golden vectors,
//! errors, the API), one door for every backend, hand-worked values, the
//! reflect boundary, refusals alike everywhere, the bench's GPU backend,
//! `--backend gpu` through the binary, the fault-injection soak, a quiet
//! GPU start and the harness itself. Each module is one former test file
//! and lists its tests in `tests()`.

mod support;

mod gpu {
    pub mod bench_gpu;
    pub mod cli_gpu;
    pub mod door;
    pub mod gpu_api;
    pub mod gpu_curves;
    pub mod gpu_errors;
    pub mod gpu_fuse;
    pub mod gpu_golden;
    pub mod gpu_grids;
    pub mod gpu_harness;
    pub mod gpu_tile;
    pub mod hand_worked;
    pub mod lowrank;
    pub mod quiet_gpu;
    pub mod reflect;
    pub mod same_refusals;
    pub mod soak;
}

use gpu::*;

fn main() -> std::process::ExitCode {
    // `quiet_gpu` re-runs this binary as a plain library program.
    if let Some(code) = quiet_gpu::run_as_child() {
        return code;
    }
    support::harness::main(
        [
            bench_gpu::tests(),
            cli_gpu::tests(),
            door::tests(),
            gpu_api::tests(),
            gpu_curves::tests(),
            gpu_errors::tests(),
            gpu_fuse::tests(),
            gpu_golden::tests(),
            gpu_grids::tests(),
            gpu_harness::tests(),
            gpu_tile::tests(),
            hand_worked::tests(),
            lowrank::tests(),
            quiet_gpu::tests(),
            reflect::tests(),
            same_refusals::tests(),
            soak::tests(),
        ]
        .into_iter()
        .flatten()
        .collect(),
    )
}
