//! The `subdiv` command line: `subdiv refine …` and `subdiv demo`.
//! Run `subdiv --help` for the flags; README.md has examples.

mod cli;

/// A failed allocation ends the run with one `error:` line and status 2,
/// like every other failure (see `cli::oom`).
#[global_allocator]
static ALLOC: cli::oom::Alloc = cli::oom::Alloc;

fn main() -> std::process::ExitCode {
    // First, before any thread or wgpu instance: the library sets no
    // environment variable itself, so the binary gives Mesa's drivers a
    // valid XDG_RUNTIME_DIR (without one, lavapipe prints "error:
    // XDG_RUNTIME_DIR is invalid or not set" from every wgpu instance;
    // see subdiv::gpu::ensure_runtime_dir and docs/gpu.md).
    subdiv::gpu::ensure_runtime_dir();
    // The signal handler that removes temporary outputs is installed by
    // cli::main once the command is known (every command but `explore`,
    // which stops cleanly on the same signals).
    cli::main()
}
