//! `subdiv analyze`: the flags ([`AnalyzeArgs`], an [`AnalyzeRequest`] plus
//! `--json`) and the printing of the library's report.

use clap::{Args, ValueEnum};
use std::io::Write;
use std::path::PathBuf;
use subdiv::analyze::{self, AnalyzeRequest};
use subdiv::{Error, Result};

/// The library's defaults, which the flags' defaults are.
fn defaults() -> AnalyzeRequest {
    AnalyzeRequest::default()
}

/// Which scheme to analyse.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeKind {
    /// The binary family P(m, n, μ).
    Binary,
    /// The ternary 4-point non-stationary scheme.
    Ternary,
    /// Masks from a JSON file (`--mask`).
    Custom,
}

/// Arguments of `subdiv analyze`.
#[derive(Debug, Clone, Args)]
pub struct AnalyzeArgs {
    /// Scheme to analyse (default: custom when --mask is given, else binary).
    #[arg(long, value_enum)]
    pub scheme: Option<SchemeKind>,
    /// m of P(m, n, μ).
    #[arg(long, default_value_t = defaults().m)]
    pub m: u32,
    /// n of P(m, n, μ).
    #[arg(long, default_value_t = defaults().n)]
    pub n: u32,
    /// μ of P(m, n, μ): a decimal or p/q, read exactly [default: 1/10].
    #[arg(long, allow_hyphen_values = true)]
    pub mu: Option<String>,
    /// β0 of the ternary scheme, in [−2, ∞) \ {−1}: a decimal or p/q.
    #[arg(long, default_value_t = defaults().beta0, value_parser = parse_real, allow_hyphen_values = true)]
    pub beta0: f64,
    /// Custom mask JSON file.
    #[arg(long, value_name = "FILE")]
    pub mask: Option<PathBuf>,
    /// Analyse masks that violate the sum rules instead of rejecting them.
    #[arg(long)]
    pub allow_nonconvergent: bool,
    /// Sweep μ over LO:HI:STEP (binary only).
    #[arg(long, value_name = "LO:HI:STEP", allow_hyphen_values = true)]
    pub sweep_mu: Option<String>,
    /// Data for the shape check: one value per line, or x,y per line.
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
    /// Levels: refinements for the shape check, and ternary levels listed.
    #[arg(long, value_name = "K", default_value_t = defaults().levels)]
    pub levels: usize,
    /// Largest product length L for the smoothness and Hölder searches.
    #[arg(long = "max-l", value_name = "L")]
    pub max_l: Option<usize>,
    /// Work budget per mask (per point in a sweep), in multiply-adds
    /// (default 2e8 when --max-l is not given); counted, never timed, so
    /// results do not depend on the machine's load.
    #[arg(long, value_name = "UNITS")]
    pub work_budget: Option<f64>,
    /// Check the bundled claims of paper 000 or 002 (`subdiv analyze --paper 000`).
    #[arg(long, value_name = "ID")]
    pub paper: Option<String>,
    /// Check the claims in a JSON file (the format of assets/claims/*.json).
    #[arg(long, value_name = "FILE")]
    pub claims: Option<PathBuf>,
    /// Analyse the scheme's bivariate (grid) mask.
    #[arg(long)]
    pub grid: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}

fn parse_real(s: &str) -> std::result::Result<f64, String> {
    analyze::request::parse_beta0(s).map_err(|e| e.to_string())
}

impl From<SchemeKind> for analyze::SchemeKind {
    fn from(k: SchemeKind) -> Self {
        match k {
            SchemeKind::Binary => analyze::SchemeKind::Binary,
            SchemeKind::Ternary => analyze::SchemeKind::Ternary,
            SchemeKind::Custom => analyze::SchemeKind::Custom,
        }
    }
}

impl AnalyzeArgs {
    /// What to analyse (all but `--json`).
    pub fn request(&self) -> AnalyzeRequest {
        AnalyzeRequest {
            scheme: self.scheme.map(Into::into),
            m: self.m,
            n: self.n,
            mu: self.mu.clone(),
            beta0: self.beta0,
            mask: self.mask.clone(),
            allow_nonconvergent: self.allow_nonconvergent,
            sweep_mu: self.sweep_mu.clone(),
            input: self.input.clone(),
            levels: self.levels,
            max_l: self.max_l,
            work_budget: self.work_budget,
            paper: self.paper.clone(),
            claims: self.claims.clone(),
            grid: self.grid,
            progress: super::progress::bars(),
        }
    }
}

/// Runs `subdiv analyze` and prints the report (JSON with `--json`) on stdout.
pub fn run(args: &AnalyzeArgs) -> Result<()> {
    let r = analyze::render(&args.request())?;
    let text = if args.json {
        let mut t = serde_json::to_string_pretty(&r.json)
            .map_err(|e| Error::Shape(format!("cannot render JSON: {e}")))?;
        t.push('\n');
        t
    } else {
        r.table
    };
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        // A closed pipe (`| head`) is the reader's choice, not a failure.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Error::io("write", "stdout", e)),
        Ok(()) => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        a: AnalyzeArgs,
    }

    fn parse(args: &[&str]) -> AnalyzeArgs {
        Cmd::try_parse_from(std::iter::once("analyze").chain(args.iter().copied()))
            .unwrap()
            .a
    }

    /// The flags' defaults are the library's (one place, no drift).
    #[test]
    fn defaults_are_the_librarys() {
        let a = parse(&[]);
        assert!(!a.json);
        let got = a.request();
        let want = AnalyzeRequest {
            progress: got.progress.clone(),
            ..AnalyzeRequest::default()
        };
        assert_eq!(got, want);
    }

    /// Every flag lands in its field, as the library reads the same text.
    #[test]
    fn flags_are_the_requests_fields() {
        let got = parse(&[
            "--scheme",
            "ternary",
            "--m",
            "2",
            "--n",
            "1",
            "--mu",
            "1/3",
            "--beta0",
            "-1/2",
            "--sweep-mu",
            "0:1:1/2",
            "--levels",
            "3",
            "--max-l",
            "5",
            "--work-budget",
            "2e8",
            "--paper",
            "002",
            "--grid",
            "--allow-nonconvergent",
            "--mask",
            "m.json",
            "--input",
            "in.csv",
            "--claims",
            "c.json",
            "--json",
        ])
        .request();
        let json = r#"{"scheme": "ternary", "m": 2, "n": "1", "mu": "1/3", "beta0": "-1/2",
            "sweep_mu": "0:1:1/2", "levels": 3, "max_l": 5, "work_budget": 2e8,
            "paper": "002", "grid": true, "allow_nonconvergent": true, "mask": "m.json",
            "input": "in.csv", "claims": "c.json"}"#;
        let want = AnalyzeRequest {
            progress: got.progress.clone(),
            ..serde_json::from_str(json).unwrap()
        };
        assert_eq!(got, want);
    }
}
