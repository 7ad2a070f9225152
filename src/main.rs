//! The `subdiv` command line: `subdiv refine …` and `subdiv demo`.
//! Run `subdiv --help` for the flags; README.md has examples.

mod cli;

fn main() -> std::process::ExitCode {
    // Mesa's Vulkan/GL loaders print "error: XDG_RUNTIME_DIR is invalid" on
    // stderr when it is unset (headless machines, CI), which would break the
    // one-line error contract. Set before any thread exists.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let dir = std::env::temp_dir().join(format!("subdiv-runtime-{}", std::process::id()));
        if std::fs::create_dir_all(&dir).is_ok() {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
        let code = cli::main();
        let _ = std::fs::remove_dir_all(&dir);
        return code;
    }
    cli::main()
}
