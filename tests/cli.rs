//! The `cli` test binary: the `subdiv` executable run in fresh temporary
//! directories (backends, demo, error contract, files in and out, scheme
//! arguments, signals, output transactions, the golden vectors), with no
//! GPU. Each module is one former test file.

mod support;

mod cli {
    mod cli_backends;
    mod cli_demo;
    mod cli_errors;
    mod cli_errors_bounds;
    mod cli_errors_files;
    mod cli_explore;
    mod cli_golden;
    mod cli_io;
    mod cli_memory;
    mod cli_oom;
    mod cli_scheme_args;
    mod cli_signals;
    mod cli_transactions;
}
