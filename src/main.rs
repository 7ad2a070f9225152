//! The `subdiv` command line: `subdiv refine …` and `subdiv demo`.
//! Run `subdiv --help` for the flags; README.md has examples.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
