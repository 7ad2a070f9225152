//! `subdiv bench` before the binary wires it: `cargo run --release --example bench -- --quick`.

use clap::Parser;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    args: subdiv::bench::cli::BenchArgs,
}

fn main() {
    let cli = Cli::parse();
    if let Err(e) = subdiv::bench::cli::run(&cli.args) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}
