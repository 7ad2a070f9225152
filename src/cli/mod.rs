//! Argument parsing, dispatch and error reporting for the `subdiv` binary.
//!
//! Every failure ends the same way: exactly one line `error: …` on stderr and
//! exit status 2; no output file is left behind (see [`subdiv::io::Staged`]).

mod analyze;
mod bench;
mod demo;
pub mod oom;
mod progress;
mod refine;
mod render;
mod summary;

use clap::{Parser, Subcommand};
use std::io::Write;
use std::process::ExitCode;

/// Exit status for every error: bad flags, bad input, failed writes.
const EXIT_ERROR: u8 = 2;

#[derive(Debug, Parser)]
#[command(
    name = "subdiv",
    version,
    about = "Refine curves and grids by subdivision: binary P(m,n,μ), ternary 4-point, custom masks",
    long_about = "Refine curves and grids by subdivision: the binary family P(m,n,μ) and its \
bivariate form, the ternary 4-point non-stationary interpolating scheme, or custom masks. \
Reads and writes .csv and .npy. On any error prints one line `error: …` on stderr, exits \
with status 2 and leaves no output file behind."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Refine one curve or grid from a file.
    Refine(refine::RefineArgs),
    /// Refine the bundled data of paper 000 (Tables 3 and 5); write the results and the papers' figures.
    Demo(demo::DemoArgs),
    /// Refine, then draw the result to PNG (surfaces offscreen on the GPU, curves as plots).
    Render(render::RenderCmd),
    /// Benchmark the workloads of docs/benchmarks.md against same-run memset/memcpy bandwidth.
    Bench(bench::BenchArgs),
    /// Print the GPU adapter, the limits that bound a job and the largest untiled sizes.
    Info,
    /// Analyse a scheme: sum rules, generation/reproduction, C^k, Hölder bounds, shape conditions.
    Analyze(analyze::AnalyzeArgs),
}

/// The longest `error:` line printed, in characters: a backstop, since
/// every message quotes input through [`subdiv::error::excerpt`].
const MAX_REPORT_CHARS: usize = 2000;

/// Prints `error: <message>` as one line, with control and bidirectional
/// formatting characters escaped ([`subdiv::error::hidden_char`]).
fn report(msg: &str) {
    let one_line = msg.split_whitespace().collect::<Vec<_>>().join(" ");
    let mut line = String::new();
    for (k, c) in one_line.chars().enumerate() {
        if k == MAX_REPORT_CHARS {
            line.push('…');
            break;
        }
        if subdiv::error::hidden_char(c) {
            line.extend(c.escape_default());
        } else {
            line.push(c);
        }
    }
    let _ = writeln!(std::io::stderr(), "error: {line}");
}

/// Clap's errors span several lines (what is wrong, its details, a usage
/// line, a tip); keep the first paragraph, which says what is wrong.
fn clap_message(e: &clap::Error) -> String {
    let mut text = e.render().to_string();
    // Clap quotes a bad value whole ("invalid value '…' for '--mu <MU>'"),
    // and its rendering drops some control characters: replace everything
    // between the quotes with an excerpt of the value itself.
    use clap::error::{ContextKind, ContextValue};
    if let (Some(ContextValue::String(v)), Some(ContextValue::String(arg))) = (
        e.get(ContextKind::InvalidValue),
        e.get(ContextKind::InvalidArg),
    ) {
        let head = "invalid value '";
        let tail = format!("' for '{arg}'");
        if let (Some(a), Some(b)) = (text.find(head), text.rfind(&tail)) {
            if a + head.len() <= b {
                text.replace_range(a + head.len()..b, &subdiv::error::excerpt(v));
            }
        }
    }
    let para: Vec<&str> = text
        .trim_start()
        .lines()
        .map(str::trim)
        .take_while(|l| !l.is_empty())
        .collect();
    let msg = para.join(" ");
    let msg = msg.strip_prefix("error:").unwrap_or(&msg).trim();
    if msg.is_empty() {
        "invalid command line".to_string()
    } else {
        msg.to_string()
    }
}

pub fn main() -> ExitCode {
    // A panic is a bug, but it must still read as one line; temporary files
    // are removed as the stack unwinds.
    std::panic::set_hook(Box::new(|info| {
        report(&format!("internal error (please report this bug): {info}"));
    }));
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) if !e.use_stderr() => {
            // --help and --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            report(&clap_message(&e));
            return ExitCode::from(EXIT_ERROR);
        }
    };
    let result = match cli.command {
        Command::Refine(a) => refine::run(a),
        Command::Demo(a) => demo::run(a),
        Command::Render(a) => render::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Info => subdiv::backend::gpu_info().map(|s| println!("{s}")),
        Command::Analyze(a) => analyze::run(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            report(&e.to_string());
            ExitCode::from(EXIT_ERROR)
        }
    }
}
