//! # subdiv
//!
//! Refinement of curves and regular grids by subdivision, level by level: the
//! binary family P(m, n, μ), its bivariate form, the ternary 4-point
//! non-stationary interpolating scheme and custom masks, with an f64 CPU
//! reference that defines the right answer.
//!
//! ## Quick start
//! Describe a [`Job`] — data, scheme, levels, boundary, and what to
//! produce — and run it on a [`Backend`] through the one door, [`refine`]:
//!
//! ```
//! use subdiv::{refine, Backend, Boundary, Curve, Job, Scheme};
//!
//! fn main() -> subdiv::Result<()> {
//!     let square = Curve::new(2, vec![0.0, 0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0])?;
//!     let scheme = Scheme::binary(1, 0, 0.1)?; // P(1, 0, 1/10)
//!     let job = Job::new(square, scheme, 3, Boundary::Periodic);
//!     let out = refine(&job, Backend::Cpu)?; // or Gpu, Reference, Auto
//!     assert_eq!(out.levels()[0].values().len(), 4 * 8 * 2); // 4 points × 2³, D = 2
//!     // Every level, or a stream to .npy under a memory budget:
//!     let every = refine(&job.clone().every_level(), Backend::Reference)?;
//!     assert_eq!(every.levels().len(), 3);
//!     Ok(())
//! }
//! ```
//!
//! ## How a job flows
//! [`Job`] → [`Plan::new`] (masks per level, index steps, separable
//! factors, fused passes, output shape, and the checks every backend must
//! pass: size limits, finite taps, the memory-budget floor) → one
//! [`Refiner`] — [`backend::Reference`], [`cpu::Cpu`] or [`gpu::GpuContext`]
//! — runs the plan into one [`sink::Sink`] (non-finite values refused per
//! level, band or tile; streams written atomically) → [`Refined`] (the
//! levels or the file, the backend that ran, a [`Report`] of passes and
//! tiles). `Backend::Auto` falls back from the GPU to the CPU the same way
//! for every output kind. The CLI, the renderer, the demo and the Python
//! package all come through [`refine`].
//!
//! The modules are layered along that flow, from the ground up (next
//! section).
//!
//! ## Layers
//! Every module sits in one layer (a name covers its submodules unless they
//! are listed themselves) and uses only its own layer and the layers before
//! it, and no modules use each other, directly or around a circle. This list
//! is the one place the order is written: `src/layers.rs` reads it and every
//! file under `src/`, and fails on a use of a later layer and on any circle.
//!
//! 1. ground: `limits`, `float`, `rational`, `progress`, `stats`, `error`
//! 2. mask algebra: `mask`, `lowrank`
//! 3. index bookkeeping per axis: `boundary`
//! 4. masks per level: `scheme`
//! 5. data and their files: `data`, `io`
//! 6. schemes from text: `scheme_args`, `custom`
//! 7. the job: `job`
//! 8. levels planned one by one: `levels`
//! 9. levels fused into passes: `fuse`
//! 10. the plan and its tiles: `plan`, `tiling`
//! 11. the refinement contract, below every backend: `sink`, `refiner`
//! 12. the f64 oracle: `reference`
//! 13. the fast CPU backend: `cpu`
//! 14. the CPU beyond memory, and the CPU's refiner: `stream`, `block`
//! 15. GPU data: `gpu::caps`, `gpu::options`, `gpu::params`, `gpu::prelude`,
//!     `gpu::pass`
//! 16. GPU builders: `gpu::passes`, `gpu::schedule`, `gpu::emulate`
//! 17. the GPU executor (context, pipelines, buffers, runs, tiles, the GPU's
//!     refiner): `gpu`
//! 18. the door: `backend`
//! 19. options read as text: `serde_text`
//! 20. front ends: `analyze`, `bench`, `render`
//! 21. the crate root and its re-exports: `crate`
//! 22. the binary (main.rs and the cli modules): `main`
//!
//! ## Index convention
//! A mask `a(z) = Σ_l a_l z^l` of arity `r` maps `f_j` to `g_i = Σ_j a_{i−r·j} f_j`
//! with exactly the exponents the scheme's product defines (no re-centring).
//! Fine index `i` sits at coarse parameter `(i − τ)/r`, `τ = a'(1)/r`. On grids
//! the first index is the row (array axis 0) and goes with `z1`.
//!
//! ## Boundaries
//! `periodic` wraps (N → rN); `trim` keeps only fully determined outputs
//! (`i ∈ [hi − r + 1, rN + lo − 1]`, so `2N − L + 2` points for an L-tap binary
//! mask with `lo = 0` and `3N − 8` for the ternary mask); `extrapolate` adds as
//! few linear ghost points per end as the stencil needs
//! (`f_{−k} = f_0 − k(f_1 − f_0)`, likewise at the other end) and keeps the
//! outputs whose parameter `(i − τ)/r` lies in `[0, N − 1]`: for integer τ that
//! is `r(N − 1) + 1` points from `f_0`'s position to `f_{N−1}`'s, so the extent
//! is kept and linear data are reproduced exactly; for half-integer τ (e.g.
//! `m = 0`) the ends move in by `1/(2r)` of a coarse spacing per level.
//! `extrapolate` needs N ≥ 2. `reflect` mirrors each level's end samples
//! (`f_{−j} = f_j`, `f_{N−1+j} = f_{N−1−j}`, period `2(N − 1)`, so a stencil
//! wider than the input just folds again) and keeps the same
//! `i = ⌈τ⌉ ..= ⌊τ + r(N − 1)⌋` as extrapolate; it needs N ≥ 2 (the full
//! contract is in `docs/contract.md`). On grids every rule applies per axis.
//! Where an extended index lands is one table, [`boundary::land`], with its
//! WGSL twin in `shaders/shared/boundary.wgsl`.

#![warn(missing_docs)]

pub mod analyze;
pub mod backend;
pub mod bench;
pub mod block;
pub mod boundary;
pub mod cpu;
pub mod custom;
pub mod data;
pub mod error;
pub mod float;
pub mod fuse;
pub mod gpu;
pub mod io;
pub mod job;
pub mod levels;
pub mod limits;
pub mod lowrank;
pub mod mask;
pub mod plan;
pub mod progress;
pub mod rational;
pub mod reference;
pub mod refiner;
pub mod render;
pub mod scheme;
pub mod scheme_args;
mod serde_text;
pub mod sink;
mod stats;
pub mod stream;
mod tiling;

#[cfg(test)]
mod layers;

pub use backend::{refine, Backend, BackendUsed, Refined, Refiner, Report};
pub use boundary::Boundary;
pub use data::{Curve, Data, Grid};
pub use error::{Error, Result};
pub use job::{BandFn, Job, Options, Output, Precision};
pub use limits::MAX_OUTPUT_VALUES;
pub use mask::{Mask1, Mask2};
pub use plan::{Axis, Plan, Target};
pub use scheme::Scheme;
pub use sink::Produced;

#[cfg(test)]
mod readme {
    /// The README's library quick start is this crate's own doc-test: the
    /// ```rust block under "Quick start: Rust library" equals the crate
    /// docs' example line for line.
    #[test]
    fn readme_quick_start_is_the_crate_doc_test() {
        let block = |text: &str, start: &str| -> String {
            let from = text.find(start).expect("quick start heading") + start.len();
            let body = &text[from..];
            let body = &body[body.find("```").expect("opening fence")..];
            let body = &body[body.find('\n').expect("fence line") + 1..];
            body[..body.find("```").expect("closing fence")].to_string()
        };
        let readme = block(include_str!("../README.md"), "## Quick start: Rust library");
        let lib: String = include_str!("lib.rs")
            .lines()
            .filter_map(|l| l.strip_prefix("//!"))
            .map(|l| format!("{}\n", l.strip_prefix(' ').unwrap_or(l)))
            .collect();
        assert_eq!(readme, block(&lib, "## Quick start"));
    }
}
