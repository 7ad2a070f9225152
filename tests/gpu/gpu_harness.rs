//! The GPU test harness itself ([`harness`]): a GPU test whose adapter is
//! missing is reported as **ignored** with the reason and the run exits 0;
//! with `CI=true` the same run fails; a failing test shows its seed. The binary re-runs itself with
//! `WGPU_ADAPTER_NAME` naming no adapter (honoured by
//! `GpuContext::new`, which then finds none) and reads the report.

use crate::support::gpu_common;

use gpu_common::*;
use std::process::{Command, Output};
use subdiv::gpu::GpuContext;
use subdiv::plan::plan_curve;
use subdiv::{reference, Boundary, Curve, Scheme};

const PROBE: &str = "probe_runs_on_the_adapter";

/// The GPU test the child runs: a small refinement against the reference.
fn probe_runs_on_the_adapter(ctx: &GpuContext) {
    let mut rng = rng(PROBE);
    let s = Scheme::binary(1, 0, 0.1).unwrap();
    let c = Curve::new(2, random_values(&mut rng, 2 * 11)).unwrap();
    let plan = plan_curve(11, 2, &s, 2, Boundary::Periodic).unwrap();
    let got = ctx
        .refine_curve_last(&c, &s, 2, Boundary::Periodic, &poisoned_all())
        .expect("run");
    let want = reference::refine_curve(&c, &s, 2, Boundary::Periodic).unwrap();
    assert_close(PROBE, &got.data, &want.data, curve_tolerance(&plan));
}

const FAILING: &str = "probe_fails_when_asked";
const FAIL_ENV: &str = "SUBDIV_HARNESS_PROBE_FAIL";

/// Passes, unless the child run of [`a_failure_shows_its_seed`] asks it to
/// fail after drawing its random input.
fn probe_fails_when_asked(_ctx: &GpuContext) {
    let mut rng = rng(FAILING);
    let v = random_values(&mut rng, 3);
    assert!(
        std::env::var_os(FAIL_ENV).is_none(),
        "failing on request with input {v:?}"
    );
}

/// The harness captures no output, so seeds are printed only for a failing
/// test: a failure shows the seed that replays it, a pass prints none.
fn a_failure_shows_its_seed() {
    let exe = std::env::current_exe().expect("the test binary's path");
    let run = |fail: bool| {
        let mut cmd = Command::new(&exe);
        let exact = harness::name_in(module_path!(), FAILING);
        cmd.args(["--exact", exact.as_str()])
            .env_remove("SUBDIV_SEED");
        if fail {
            cmd.env(FAIL_ENV, "1");
        } else {
            cmd.env_remove(FAIL_ENV);
        }
        cmd.output().expect("re-running the test binary")
    };
    let ok = run(false);
    if String::from_utf8_lossy(&ok.stdout).contains("1 ignored") {
        return; // no adapter here: the probe did not run (the tests above cover that)
    }
    assert!(ok.status.success(), "{}", text(&ok));
    assert!(
        !text(&ok).contains("SUBDIV_SEED="),
        "a passing test printed its seed:\n{}",
        text(&ok)
    );
    let bad = run(true);
    assert!(!bad.status.success(), "{}", text(&bad));
    assert!(
        text(&bad).contains(&format!("{FAILING}: SUBDIV_SEED=")),
        "the failure does not show its seed:\n{}",
        text(&bad)
    );
}

/// This binary, running only the probe, with no adapter to be found.
fn run_without_adapter(ci: Option<&str>) -> Output {
    let exe = std::env::current_exe().expect("the test binary's path");
    let mut cmd = Command::new(exe);
    let exact = harness::name_in(module_path!(), PROBE);
    cmd.args(["--exact", exact.as_str(), "--test-threads", "1"])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-for-the-harness-test")
        .env_remove("CI");
    if let Some(v) = ci {
        cmd.env("CI", v);
    }
    cmd.output().expect("re-running the test binary")
}

fn text(o: &Output) -> String {
    format!(
        "stdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn a_missing_adapter_is_reported_as_ignored() {
    let o = run_without_adapter(None);
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let line = out
        .lines()
        .find(|l| l.contains(PROBE))
        .unwrap_or_else(|| panic!("no line for the probe:\n{}", text(&o)));
    assert!(
        line.contains("ignored") && line.contains("no GPU adapter"),
        "the probe must show as ignored with the reason, got {line:?}"
    );
    assert!(
        out.contains("0 passed") && out.contains("1 ignored"),
        "{}",
        text(&o)
    );
}

fn a_missing_adapter_fails_under_ci() {
    let o = run_without_adapter(Some("true"));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        !o.status.success(),
        "CI=true without an adapter must fail:\n{}",
        text(&o)
    );
    assert!(
        out.contains("1 failed") && out.contains("0 passed"),
        "{}",
        text(&o)
    );
    assert!(
        text(&o).contains("CI=true but no GPU adapter"),
        "{}",
        text(&o)
    );
}

/// `--list` names the tests without opening a device.
fn list_names_every_test() {
    let exe = std::env::current_exe().expect("the test binary's path");
    let o = Command::new(exe)
        .arg("--list")
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-for-the-harness-test")
        .output()
        .expect("listing");
    assert!(o.status.success(), "{}", text(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains(PROBE), "{out}");
    assert!(
        out.contains("a_missing_adapter_is_reported_as_ignored"),
        "{out}"
    );
}

pub fn tests() -> Vec<harness::Test> {
    let tests = vec![
        harness::gpu(PROBE, probe_runs_on_the_adapter),
        harness::cpu(
            "a_missing_adapter_is_reported_as_ignored",
            a_missing_adapter_is_reported_as_ignored,
        ),
        harness::cpu(
            "a_missing_adapter_fails_under_ci",
            a_missing_adapter_fails_under_ci,
        ),
        harness::cpu("list_names_every_test", list_names_every_test),
        harness::gpu(FAILING, probe_fails_when_asked),
        harness::cpu("a_failure_shows_its_seed", a_failure_shows_its_seed),
    ];
    harness::module(module_path!(), tests)
}
