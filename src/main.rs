//! The `subdiv` command line: `subdiv refine …` and `subdiv demo`.
//! Run `subdiv --help` for the flags; README.md has examples.

mod cli;

fn main() -> std::process::ExitCode {
    // A SIGINT/SIGTERM/SIGHUP mid-write removes the temporary outputs, leaves
    // the old outputs as they were and exits 130/143/129. If the handler
    // cannot be installed, the run goes on without it.
    let _ = subdiv::io::remove_temporaries_on_signals();
    // (Mesa's "XDG_RUNTIME_DIR is invalid" is handled where the library makes
    // its wgpu instances: subdiv::gpu::ensure_runtime_dir.)
    cli::main()
}
