//! The test harness of the GPU test binaries, `gpu` and `render`
//! (`harness = false` in Cargo.toml), in the spirit of wgpu's `#[gpu_test]`: the adapter is opened
//! once at startup, and every GPU test is then run on it — or, when none
//! opens, reported as **ignored** with the reason, so a machine without a GPU
//! never counts a GPU test as passed. With `CI=true` a missing adapter fails
//! every GPU test instead.
//!
//! Tests that need no device (shader validation, planning errors) are plain
//! tests and run either way. Filters, `--list`, `--exact`, `--ignored` and
//! `--test-threads` work as with the standard harness (libtest-mimic).
//!
//! Each module of such a binary lists its tests (`pub fn tests()`, through
//! [`module`], which names them after the module as the standard harness
//! does: `gpu_curves::name` in `gpu::gpu_curves` is `gpu::gpu_curves::name`);
//! the binary's `main` hands all the lists to [`main`].
#![allow(dead_code)]

use libtest_mimic::{Arguments, Completion, Failed, Trial};
use std::process::ExitCode;
use std::sync::Arc;
use subdiv::gpu::GpuContext;
use subdiv::render::{open_headless, Headless};

/// One test of a GPU test binary.
pub struct Test {
    name: String,
    body: Body,
}

enum Body {
    Gpu(fn(&GpuContext)),
    GpuMaySkip(fn(&GpuContext) -> Result<(), Skip>),
    Render(fn(&Headless)),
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
        name: name.to_string(),
        body: Body::Gpu(f),
    }
}

/// A GPU test that may find this adapter lacks what it tests, and then
/// returns [`Skip`] to be reported as ignored.
pub fn gpu_may_skip(name: &'static str, f: fn(&GpuContext) -> Result<(), Skip>) -> Test {
    Test {
        name: name.to_string(),
        body: Body::GpuMaySkip(f),
    }
}

/// A test that runs on the render device ([`open_headless`]): the render
/// test binaries, which draw with their own device rather than the
/// refinement context (or run the CLI, which opens its own).
pub fn render(name: &'static str, f: fn(&Headless)) -> Test {
    Test {
        name: name.to_string(),
        body: Body::Render(f),
    }
}

/// A test that needs no GPU.
pub fn cpu(name: &'static str, f: fn()) -> Test {
    Test {
        name: name.to_string(),
        body: Body::Cpu(f),
    }
}

/// The tests of the module at `path` (its `module_path!()`), each named
/// [`name_in`] it.
pub fn module(path: &str, tests: Vec<Test>) -> Vec<Test> {
    tests
        .into_iter()
        .map(|t| Test {
            name: name_in(path, &t.name),
            ..t
        })
        .collect()
}

/// The full name of test `name` of the module at `path` (a
/// `module_path!()`): the module's path in its binary, then the name, as the
/// standard harness names tests (`gpu::gpu_curves::name`). `--exact` needs it.
pub fn name_in(path: &str, name: &str) -> String {
    let module = path.split_once("::").map_or("", |(_krate, m)| m);
    format!("{module}::{name}")
}

/// Whether a missing adapter must fail the run (CI sets `CI=true`).
pub fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true")
}

/// The `main` of a GPU test binary: opens the adapter, then runs `tests`.
pub fn main(tests: Vec<Test>) -> ExitCode {
    // What an application does first (the library sets no environment
    // variable itself): a valid XDG_RUNTIME_DIR, so Mesa prints no error
    // line from the wgpu instances the tests make. Before any thread.
    subdiv::gpu::ensure_runtime_dir();
    let args = Arguments::from_args();
    // libtest-mimic captures no output: the seed helpers (tests/support/seeds.rs)
    // then print a test's seeds only if it fails. Set before any test thread
    // starts.
    std::env::set_var("SUBDIV_TEST_QUIET_SEEDS", "1");
    // `--list` must not pay for (or print about) opening a device; each
    // device is opened only when a test needs it.
    let wants = |f: fn(&Body) -> bool| !args.list && tests.iter().any(|t| f(&t.body));
    let ctx = if wants(|b| matches!(b, Body::Gpu(_) | Body::GpuMaySkip(_))) {
        let c = GpuContext::shared().map_err(|e| e.to_string());
        announce(c.as_ref().map(|c| {
            let i = c.adapter_info();
            format!("{} ({:?})", i.name, i.backend)
        }));
        c
    } else {
        Err("not opened".to_string())
    };
    let headless = if wants(|b| matches!(b, Body::Render(_))) {
        let h = open_headless().map(Arc::new).map_err(|e| e.to_string());
        announce(h.as_ref().map(|h| h.describe()));
        h
    } else {
        Err("not opened".to_string())
    };
    let trials = tests
        .into_iter()
        .map(|t| {
            let body = t.body;
            if let Body::Cpu(f) = body {
                return Trial::test(t.name, move || {
                    fresh_thread(f);
                    Ok(())
                });
            }
            let (ctx, headless) = (ctx.clone(), headless.clone());
            Trial::ignorable_test(t.name, move || {
                let done = match (body, &ctx, &headless) {
                    (Body::Gpu(f), Ok(c), _) => {
                        fresh_thread(|| f(c));
                        Completion::Completed
                    }
                    (Body::GpuMaySkip(f), Ok(c), _) => match fresh_thread(|| f(c)) {
                        Ok(()) => Completion::Completed,
                        Err(Skip(why)) => Completion::ignored_with(why),
                    },
                    (Body::Render(f), _, Ok(h)) => {
                        fresh_thread(|| f(h));
                        Completion::Completed
                    }
                    (Body::Render(_), _, Err(e)) | (_, Err(e), _) => return missing(e),
                    (Body::Cpu(_), ..) => unreachable!("CPU tests return above"),
                };
                Ok(done)
            })
            .with_kind("gpu")
        })
        .collect();
    libtest_mimic::run(&args, trials).exit_code()
}

/// Says once, at startup, which adapter the GPU tests run on, or why they
/// are ignored (or fail, under `CI=true`).
fn announce(opened: Result<String, &String>) {
    match opened {
        Ok(name) => eprintln!("GPU tests on {name}"),
        Err(e) if ci() => eprintln!("CI=true and no GPU adapter: every GPU test fails ({e})"),
        Err(e) => eprintln!(
            "no GPU adapter ({e}): GPU tests are reported as ignored. Install lavapipe \
             (mesa-vulkan-drivers), or set CI=true to make this a failure."
        ),
    }
}

/// The outcome of a GPU test whose device did not open: ignored, or a
/// failure under `CI=true`. The full reason is printed once at startup.
fn missing(e: &str) -> Result<Completion, Failed> {
    if ci() {
        Err(Failed::from(format!(
            "CI=true but no GPU adapter opened: {e}"
        )))
    } else {
        Ok(Completion::ignored_with("no GPU adapter"))
    }
}

/// Runs `f` on a thread of its own, so thread-local state (the seeds noted
/// for a failure report) starts empty for every test; a panic is passed on.
fn fresh_thread<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    std::thread::scope(|s| match s.spawn(f).join() {
        Ok(r) => r,
        Err(p) => std::panic::resume_unwind(p),
    })
}
