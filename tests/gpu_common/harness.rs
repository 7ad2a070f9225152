//! The test harness of the GPU test binaries (`harness = false` in
//! Cargo.toml), in the spirit of wgpu's `#[gpu_test]`: the adapter is opened
//! once at startup, and every GPU test is then run on it — or, when none
//! opens, reported as **ignored** with the reason, so a machine without a GPU
//! never counts a GPU test as passed. With `CI=true` a missing adapter fails
//! every GPU test instead.
//!
//! Tests that need no device (shader validation, planning errors) are plain
//! tests and run either way. Filters, `--list`, `--exact`, `--ignored` and
//! `--test-threads` work as with the standard harness (libtest-mimic).
#![allow(dead_code)]

use libtest_mimic::{Arguments, Completion, Failed, Trial};
use std::process::ExitCode;
use subdiv::gpu::GpuContext;

/// One test of a GPU test binary.
pub struct Test {
    name: &'static str,
    body: Body,
}

enum Body {
    Gpu(fn(&GpuContext)),
    GpuMaySkip(fn(&GpuContext) -> Result<(), Skip>),
    Cpu(fn()),
}

/// Why a GPU test cannot run on this adapter (for example: the path it
/// compares does not exist here). Reported as ignored with this reason,
/// never as passed.
#[derive(Debug)]
pub struct Skip(pub String);

/// A test that runs on the GPU context.
pub fn gpu(name: &'static str, f: fn(&GpuContext)) -> Test {
    Test {
        name,
        body: Body::Gpu(f),
    }
}

/// A GPU test that may find this adapter lacks what it tests, and then
/// returns [`Skip`] to be reported as ignored.
pub fn gpu_may_skip(name: &'static str, f: fn(&GpuContext) -> Result<(), Skip>) -> Test {
    Test {
        name,
        body: Body::GpuMaySkip(f),
    }
}

/// A test that needs no GPU.
pub fn cpu(name: &'static str, f: fn()) -> Test {
    Test {
        name,
        body: Body::Cpu(f),
    }
}

/// Whether a missing adapter must fail the run (CI sets `CI=true`).
pub fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// The `main` of a GPU test binary: opens the adapter, then runs `tests`.
pub fn main(tests: Vec<Test>) -> ExitCode {
    let args = Arguments::from_args();
    // libtest-mimic captures no output: the seed helpers (tests/common/seeds.rs)
    // then print a test's seeds only if it fails. Set before any test thread
    // starts.
    std::env::set_var("SUBDIV_TEST_QUIET_SEEDS", "1");
    // `--list` must not pay for (or print about) opening a device.
    let ctx = if args.list {
        Err("not opened for --list".to_string())
    } else {
        GpuContext::shared().map_err(|e| e.to_string())
    };
    if !args.list && tests.iter().any(|t| !matches!(t.body, Body::Cpu(_))) {
        match &ctx {
            Ok(c) => {
                let i = c.adapter_info();
                eprintln!("GPU tests on {} ({:?})", i.name, i.backend);
            }
            Err(e) if ci() => eprintln!("CI=true and no GPU adapter: every GPU test fails ({e})"),
            Err(e) => eprintln!(
                "no GPU adapter ({e}): GPU tests are reported as ignored. Install lavapipe \
                 (mesa-vulkan-drivers), or set CI=true to make this a failure."
            ),
        }
    }
    let trials = tests
        .into_iter()
        .map(|t| match t.body {
            Body::Cpu(f) => Trial::test(t.name, move || {
                fresh_thread(f);
                Ok(())
            }),
            Body::Gpu(_) | Body::GpuMaySkip(_) => {
                let ctx = ctx.clone();
                let body = t.body;
                Trial::ignorable_test(t.name, move || match ctx {
                    Ok(c) => match body {
                        Body::Gpu(f) => {
                            fresh_thread(|| f(&c));
                            Ok(Completion::Completed)
                        }
                        Body::GpuMaySkip(f) => Ok(match fresh_thread(|| f(&c)) {
                            Ok(()) => Completion::Completed,
                            Err(Skip(why)) => Completion::ignored_with(why),
                        }),
                        Body::Cpu(_) => unreachable!("a CPU test in the GPU arm"),
                    },
                    Err(e) if ci() => Err(Failed::from(format!(
                        "CI=true but no GPU adapter opened: {e}"
                    ))),
                    // The full reason is printed once at startup.
                    Err(_) => Ok(Completion::ignored_with("no GPU adapter")),
                })
                .with_kind("gpu")
            }
        })
        .collect();
    libtest_mimic::run(&args, trials).exit_code()
}

/// Runs `f` on a thread of its own, so thread-local state (the seeds noted
/// for a failure report) starts empty for every test; a panic is passed on.
fn fresh_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    std::thread::scope(|s| match s.spawn(f).join() {
        Ok(r) => r,
        Err(p) => std::panic::resume_unwind(p),
    })
}
