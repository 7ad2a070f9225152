//! The `subdiv` command line: `subdiv refine …` and `subdiv demo`.
//! Run `subdiv --help` for the flags; README.md has examples.

mod cli;

/// A failed allocation ends the run with one `error:` line and status 2,
/// like every other failure (see `cli::oom`).
#[global_allocator]
static ALLOC: cli::oom::Alloc = cli::oom::Alloc;

fn main() -> std::process::ExitCode {
    // A SIGINT/SIGTERM/SIGHUP mid-write removes the temporary outputs, leaves
    // the old outputs as they were and exits 130/143/129. If the handler
    // cannot be installed, the run goes on without it.
    let _ = subdiv::io::remove_temporaries_on_signals();
    // (Mesa's "XDG_RUNTIME_DIR is invalid" is handled where the library makes
    // its wgpu instances: subdiv::gpu::ensure_runtime_dir.)
    cli::main()
}
