//! Opening the GPU from the library prints no `error:` line: Mesa
//! complains about a missing XDG_RUNTIME_DIR unless the process
//! has one before it makes its wgpu instances. The library sets no
//! environment variable itself; an application calls
//! `subdiv::gpu::ensure_runtime_dir` first (as the `subdiv` binary does).
//!
//! The test runs itself again as a child with XDG_RUNTIME_DIR removed, so the
//! child is a plain library program that takes that step, opens the GPU both
//! ways (the compute context and the headless render device) and refines a
//! curve; and once more as a child that skips the step, to see that the
//! library leaves the environment as it found it.

use crate::support::harness;
use crate::support::via_door;
use std::process::Command;
use via_door::ViaDoor;

const CHILD: &str = "SUBDIV_QUIET_GPU_CHILD";

/// In the child: open the GPU and use it; say whether an adapter opened.
/// `SUBDIV_QUIET_GPU_CHILD=implicit` skips the application's step and says
/// whether the library set XDG_RUNTIME_DIR.
fn child() {
    if std::env::var(CHILD).is_ok_and(|v| v == "implicit") {
        let _ = subdiv::gpu::GpuContext::new();
        let _ = subdiv::render::open_headless();
        let set = std::env::var_os("XDG_RUNTIME_DIR").is_some();
        println!("CHILD: XDG_RUNTIME_DIR set by the library: {set}");
        return;
    }
    subdiv::gpu::ensure_runtime_dir();
    match subdiv::gpu::GpuContext::new() {
        Ok(ctx) => {
            let c = subdiv::Curve::scalar(vec![0.0, 1.0, 3.0, 2.0, 5.0]).unwrap();
            let s = subdiv::Scheme::binary(1, 0, 0.1).unwrap();
            ctx.refine_curve(&c, &s, 2, subdiv::Boundary::Periodic, &Default::default())
                .unwrap();
            subdiv::render::open_headless().unwrap();
            println!("CHILD: adapter opened");
        }
        Err(e) => println!("CHILD: no adapter: {e}"),
    }
}

/// Called first by the binary's `main`: in the child run, opens the GPU
/// (and runs no tests) and gives the exit code; else `None`.
pub fn run_as_child() -> Option<std::process::ExitCode> {
    if std::env::var_os(CHILD).is_some() {
        child();
        return Some(std::process::ExitCode::SUCCESS);
    }
    None
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(
            "opening_the_gpu_prints_no_error_lines",
            opening_the_gpu_prints_no_error_lines,
        ),
        harness::gpu(
            "the_library_sets_no_environment_variable",
            the_library_sets_no_environment_variable,
        ),
    ];
    harness::module(module_path!(), tests)
}

/// Opening the GPU without the application's step leaves XDG_RUNTIME_DIR unset.
fn the_library_sets_no_environment_variable(_ctx: &subdiv::gpu::GpuContext) {
    let out = Command::new(std::env::current_exe().unwrap())
        .env(CHILD, "implicit")
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "child failed:\n{stdout}");
    assert!(
        stdout.contains("CHILD: XDG_RUNTIME_DIR set by the library: false"),
        "{stdout}"
    );
}

/// A GPU test: the harness has opened an adapter, so the child must too.
fn opening_the_gpu_prints_no_error_lines(_ctx: &subdiv::gpu::GpuContext) {
    let out = Command::new(std::env::current_exe().unwrap())
        .env(CHILD, "1")
        .env_remove("XDG_RUNTIME_DIR")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed:\n{stdout}\n{stderr}");
    assert!(
        stdout.contains("CHILD: adapter opened"),
        "the harness opened an adapter but the child did not:\n{stdout}\n{stderr}"
    );
    let bad: Vec<&str> = stderr
        .lines()
        .chain(stdout.lines())
        .filter(|l| l.to_lowercase().contains("error:"))
        .collect();
    assert!(
        bad.is_empty(),
        "error lines from a successful GPU run: {bad:?}"
    );
}
