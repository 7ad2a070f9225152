//! `subdiv refine`: one curve or grid from a file, refined and written.

use super::summary::{curve_text, grid_text, summary, summary_of};
use clap::{Args, ValueEnum};
use std::io::Write;
use std::path::{Path, PathBuf};
use subdiv::backend::{Backend, BackendUsed};
use subdiv::io::{self, Format, Staged};
use subdiv::{Boundary, Data, Error, Job, Options, Output, Precision, Result, Scheme};

/// Default P(m, n, μ) parameters: q_{1,0,1/10}, the scheme paper 000 uses on its examples.
const DEFAULT_M: u32 = 1;
const DEFAULT_N: u32 = 0;
const DEFAULT_MU: f64 = 0.1;
/// Default β0 of the ternary scheme, the value of paper 002's Table 1.
const DEFAULT_BETA0: f64 = 6.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SchemeKind {
    /// P(m, n, μ) (arity 2): q = α^m β^n γ_μ; bivariate form on grids.
    Binary,
    /// The ternary 4-point non-stationary interpolating scheme from β0 (arity 3).
    Ternary,
    /// Masks from a JSON file (--mask).
    Custom,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BoundaryArg {
    /// Closed curve / torus: N points become r·N.
    Periodic,
    /// Open: keep only the fully determined outputs ("open" in the golden files).
    #[value(alias = "open")]
    Trim,
    /// Open, extent kept: linear ghost points at the ends, then trim to the input's extent.
    Extrapolate,
    /// Open, mirrored at the end samples (whole-sample symmetric), kept to the input's extent.
    Reflect,
}

impl From<BoundaryArg> for Boundary {
    fn from(b: BoundaryArg) -> Self {
        match b {
            BoundaryArg::Periodic => Boundary::Periodic,
            BoundaryArg::Trim => Boundary::Trim,
            BoundaryArg::Extrapolate => Boundary::Extrapolate,
            BoundaryArg::Reflect => Boundary::Reflect,
        }
    }
}

/// A real number written as a decimal (`0.1`, `1e-3`, `nan`) or a rational `p/q`
/// ([`subdiv::scheme_args`]). Non-finite values are let through so that the
/// scheme's own check names them.
fn parse_real(s: &str) -> std::result::Result<f64, String> {
    subdiv::scheme_args::Real::parse_value(s).ok_or_else(|| {
        format!(
            "{} is neither a number nor a rational p/q",
            subdiv::error::quote(s)
        )
    })
}

const REFINE_HELP: &str = "\
Files: .csv (a curve: one point per line, D = 1..4 comma-separated components; \
with --grid: one grid row per line; an optional first line of column names is skipped) \
or .npy (a curve: (points, D) or (points,); a grid: (rows, cols) or (rows, cols, D)).

Examples:
  subdiv refine --input pts.csv --output fine.csv --boundary trim --levels 3
  subdiv refine --scheme ternary --beta0 2.26 --boundary extrapolate --input pts.npy --output fine.npy
  subdiv refine --grid --scheme binary --m 1 --n 1 --mu 0.15 --input z.csv --output z4.csv --levels 2 --all-levels levels/";

/// The flags that say what to refine and how: scheme, levels, boundary, input, backend
/// (shared by `refine` and `render`).
#[derive(Debug, Args)]
pub struct JobArgs {
    /// Scheme family
    #[arg(long, value_enum, default_value_t = SchemeKind::Binary)]
    pub scheme: SchemeKind,
    /// binary: power m of α(z) = (1+z)/2, 0..=32 [default: 1]
    #[arg(long = "m", value_name = "M", allow_hyphen_values = true)]
    pub m: Option<u32>,
    /// binary: power n of β(z), 0..=16 [default: 0]
    #[arg(long = "n", value_name = "N", allow_hyphen_values = true)]
    pub n: Option<u32>,
    /// binary: tension μ, a finite decimal or rational p/q [default: 1/10]
    #[arg(long, value_name = "MU", value_parser = parse_real, allow_hyphen_values = true)]
    pub mu: Option<f64>,
    /// ternary: initial tension β0 ∈ [−2, ∞) \ {−1} [default: 6]
    #[arg(long, value_name = "B", value_parser = parse_real, allow_hyphen_values = true)]
    beta0: Option<f64>,
    /// custom: the mask file (JSON: {"arity": 2, "masks": [{"lo": 0, "coeffs": [...]}]}; see docs/cli.md)
    #[arg(long, value_name = "FILE.json")]
    pub mask: Option<PathBuf>,
    /// custom: accept masks that break the sum rules (the scheme cannot converge)
    #[arg(long)]
    pub allow_nonconvergent: bool,
    /// Number of refinement levels (0 copies the input)
    #[arg(
        long,
        value_name = "K",
        default_value_t = 1,
        allow_hyphen_values = true
    )]
    pub levels: usize,
    /// How the ends / edges are treated
    #[arg(long, value_enum, default_value_t = BoundaryArg::Periodic)]
    pub boundary: BoundaryArg,
    /// The input is a grid (rows × columns); without it, a curve
    #[arg(long)]
    pub grid: bool,
    /// Input file, .csv or .npy ("-" reads CSV from stdin)
    #[arg(long, value_name = "FILE")]
    pub input: PathBuf,
    /// Where to refine: gpu (f32, wgpu), cpu (fast multi-threaded f64), reference
    /// (the plain f64 oracle), or auto (the GPU when an adapter opens and can do
    /// the job, otherwise the CPU with a notice). The same in every command.
    #[arg(
        long,
        value_name = "BACKEND",
        default_value = "auto",
        env = "SUBDIV_BACKEND"
    )]
    pub backend: Backend,
    #[command(flatten)]
    pub passes: PassFlags,
    /// At most this many bytes of buffers at once: GPU jobs run tile by tile; a curve
    /// or grid written to .npy whose output exceeds it is streamed to the file in
    /// tiles or bands, on the backend --backend picks; inputs are checked against it
    /// before they are read (every backend refuses a budget below the job's floor)
    #[arg(long, value_name = "BYTES", value_parser = clap::value_parser!(u64).range(1..))]
    pub memory_budget: Option<u64>,
}

/// The pass flags, one group for every command that runs passes (`refine`,
/// `render`, `bench`).
#[derive(Debug, Clone, Copy, Args)]
pub struct PassFlags {
    /// Run every level as its own pass (no fused groups), on the GPU and the fast CPU backend
    #[arg(long)]
    pub no_fuse: bool,
    /// Use the general 2D kernel even for rank-1 (separable) and low-rank masks (GPU and fast CPU)
    #[arg(long)]
    pub no_separable: bool,
    /// GPU: run the interior of the general 2D kernel and of the column passes through
    /// workgroup tiles (each input loaded once per workgroup); built for real GPUs,
    /// slower on lavapipe
    #[arg(long)]
    pub gpu_tiles: bool,
}

impl JobArgs {
    /// The job options these flags ask for.
    pub fn options(&self) -> Options {
        Options {
            fuse: !self.passes.no_fuse,
            separable: !self.passes.no_separable,
            gpu_tiles: self.passes.gpu_tiles,
            memory_budget: self.memory_budget,
            progress: super::progress::bars(),
            ..Options::default()
        }
    }
}

/// `subdiv refine`: the job flags plus where the results go.
#[derive(Debug, Args)]
#[command(after_help = REFINE_HELP)]
pub struct RefineArgs {
    #[command(flatten)]
    pub job: JobArgs,
    /// Output file for the last level, .csv or .npy ("-" or omitted: CSV on stdout,
    /// unless --all-levels is given)
    #[arg(long, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Also write every level 1..=K as DIR/level_<k>.<ext>, in the output's format
    /// (CSV when the output is stdout or omitted)
    #[arg(long, value_name = "DIR")]
    all_levels: Option<PathBuf>,
}

fn only_for(flag: &str, given: bool, scheme: &str) -> Result<()> {
    if given {
        return Err(Error::Usage(format!(
            "--{flag} applies only to --scheme {scheme}"
        )));
    }
    Ok(())
}

pub fn build_scheme(a: &JobArgs) -> Result<Scheme> {
    let binary_flags = a.m.is_some() || a.n.is_some() || a.mu.is_some();
    subdiv::scheme_args::check_custom_only(
        a.scheme == SchemeKind::Custom,
        a.mask.is_some(),
        a.allow_nonconvergent,
        subdiv::scheme_args::Spelling::CLI,
    )?;
    match a.scheme {
        SchemeKind::Binary => {
            only_for("beta0", a.beta0.is_some(), "ternary")?;
            Scheme::binary(
                a.m.unwrap_or(DEFAULT_M),
                a.n.unwrap_or(DEFAULT_N),
                a.mu.unwrap_or(DEFAULT_MU),
            )
        }
        SchemeKind::Ternary => {
            only_for("m, --n and --mu", binary_flags, "binary")?;
            Scheme::ternary(a.beta0.unwrap_or(DEFAULT_BETA0))
        }
        SchemeKind::Custom => {
            only_for("m, --n and --mu", binary_flags, "binary")?;
            only_for("beta0", a.beta0.is_some(), "ternary")?;
            let path = a
                .mask
                .as_deref()
                .ok_or_else(|| Error::Usage("--scheme custom needs --mask FILE.json".into()))?;
            subdiv::custom::load_custom(path, a.allow_nonconvergent)
        }
    }
}

/// The one place the command line refines (through [`subdiv::refine`]).
/// Returns levels `1..=levels` when `every_level`, else only the last level
/// (the input itself for 0 levels).
pub fn run_refine(
    data: &Data,
    scheme: &Scheme,
    levels: usize,
    boundary: Boundary,
    every_level: bool,
    with: Backend,
    options: &Options,
) -> Result<(Vec<Data>, BackendUsed)> {
    let mut job =
        Job::new(data.clone(), scheme.clone(), levels, boundary).with_options(options.clone());
    if every_level {
        job = job.every_level();
    }
    let r = subdiv::refine(&job, with)?;
    let used = r.used.clone();
    Ok((r.into_levels(), used))
}

/// The plan's budget floor of the job on an `.npy` input, from the shape in
/// its header, before its data are read (other inputs: nothing to check).
fn check_floor_from_header(
    a: &RefineArgs,
    scheme: &Scheme,
    boundary: Boundary,
    budget: u64,
) -> Result<()> {
    let path = &a.job.input;
    if is_dash(path) || Format::from_path(path)? != Format::Npy {
        return Ok(());
    }
    let shape: Vec<usize> = io::npy::read_shape(path)?
        .iter()
        .map(|&d| d as usize)
        .collect();
    let (axes, dim) = match (a.job.grid, shape.as_slice()) {
        (false, &[n]) => (vec![n], 1),
        (false, &[n, d]) => (vec![n], d),
        (true, &[r, c]) => (vec![r, c], 1),
        (true, &[r, c, d]) => (vec![r, c], d),
        // Reading the file names what is wrong with its shape.
        _ => return Ok(()),
    };
    if axes.contains(&0) || !(1..=subdiv::data::MAX_DIM).contains(&dim) {
        return Ok(());
    }
    let options = Options {
        memory_budget: Some(budget),
        ..a.job.options()
    };
    let every = a.all_levels.is_some();
    let is_npy = a
        .output
        .as_deref()
        .filter(|p| !is_dash(p))
        .map(Format::from_path)
        .transpose()?
        == Some(Format::Npy);
    // The output the run would have: a stream when the f64 output exceeds the budget.
    let output = if every { Output::Every } else { Output::Last };
    let mut measure = options.clone();
    measure.memory_budget = None;
    let stream = Output::Stream {
        path: PathBuf::new(),
        precision: Precision::F64,
    };
    // Measured as a stream, whose size limit is the larger one.
    let plain = subdiv::plan::What {
        scheme,
        levels: a.job.levels,
        boundary,
        options: &measure,
        output: &stream,
    };
    let plan = subdiv::Plan::for_shape(&axes, dim, &plain, subdiv::Target::Cpu)?;
    let output = if !every && is_npy && plan.output_values().saturating_mul(8) > budget {
        &stream
    } else {
        &output
    };
    let what = subdiv::plan::What {
        options: &options,
        output,
        ..plain
    };
    subdiv::Plan::for_shape(&axes, dim, &what, subdiv::Target::Cpu).map(|_| ())
}

/// Whether `job` (whose output is the last level) writes to a `.npy` file
/// under `budget` bytes and its f64 output exceeds the budget, so that it
/// streams to the file: measured by the one plan, without the budget.
fn streams(job: &Job, budget: u64) -> Result<bool> {
    let mut options = job.options.clone();
    options.memory_budget = None;
    let shape = match &job.data {
        Data::Curve(c) => vec![c.len()],
        Data::Grid(g) => vec![g.rows, g.cols],
    };
    // Measured as a stream, whose size limit is the larger one.
    let stream = Output::Stream {
        path: PathBuf::new(),
        precision: Precision::F64,
    };
    let what = subdiv::plan::What {
        scheme: &job.scheme,
        levels: job.levels,
        boundary: job.boundary,
        options: &options,
        output: &stream,
    };
    let plan = subdiv::Plan::for_shape(&shape, job.data.dim(), &what, subdiv::Target::Cpu)?;
    Ok(plan.output_values().saturating_mul(8) > budget)
}

/// Streams `job` to the `.npy` file `path` under `budget` bytes on
/// `backend`; returns the output's shape and the backend in words.
fn stream(job: Job, path: &Path, budget: u64, backend: Backend) -> Result<(String, String)> {
    let j = job.stream_to(path, Precision::F64);
    let r = subdiv::refine(&j, backend)?;
    let dim = j.data.dim();
    let shape = match &r.output {
        subdiv::Produced::File { shape, .. } if matches!(j.data, Data::Grid(_)) => {
            grid_text(shape[0], shape[1], dim)
        }
        subdiv::Produced::File { shape, .. } => curve_text(shape[0], dim),
        _ => unreachable!("a stream job writes a file"),
    };
    let pieces = if matches!(j.data, Data::Grid(_)) {
        "bands"
    } else {
        "tiles"
    };
    let words = match &r.used {
        BackendUsed::Gpu { adapter } => format!(
            "on gpu ({adapter}, f32, streamed in {pieces} of GPU buffers under {budget} bytes)"
        ),
        BackendUsed::Cpu => format!("on cpu (fast f64, streamed in {pieces} under {budget} bytes)"),
        BackendUsed::Reference => {
            format!("on cpu (f64 reference, streamed in {pieces} under {budget} bytes)")
        }
    };
    Ok((shape, words))
}

fn is_dash(p: &Path) -> bool {
    p.as_os_str() == "-"
}

/// Reads the input (`-`: CSV from stdin); with a `budget`, an input whose
/// values as f64 exceed it is refused, an `.npy` file before its data are read.
pub fn read_input(path: &Path, grid: bool, budget: Option<u64>) -> Result<Data> {
    if !is_dash(path) {
        return io::read_within(path, grid, budget);
    }
    io::csv::read_within(std::io::stdin().lock(), Path::new("<stdin>"), grid, budget)
}

/// Creates `dir` (and its parents) if needed; returns the directories created,
/// deepest first, so that a failed run can remove them again.
fn create_dirs(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut missing = Vec::new();
    let mut d = Some(dir);
    while let Some(p) = d.filter(|p| !p.as_os_str().is_empty() && !p.exists()) {
        missing.push(p.to_path_buf());
        d = p.parent();
    }
    std::fs::create_dir_all(dir).map_err(|e| Error::io("create directory", dir, e))?;
    Ok(missing)
}

pub fn run(a: RefineArgs) -> Result<()> {
    let scheme = build_scheme(&a.job)?;
    let boundary = Boundary::from(a.job.boundary);
    let out_file = a.output.as_deref().filter(|p| !is_dash(p));
    let to_stdout =
        a.output.as_deref().is_some_and(is_dash) || (a.output.is_none() && a.all_levels.is_none());
    // Decide every format before any work, so a bad name fails fast.
    let out_format = out_file.map(Format::from_path).transpose()?;
    let level_format = out_format.unwrap_or(Format::Csv);

    if let Some(budget) = a.job.memory_budget {
        check_floor_from_header(&a, &scheme, boundary, budget)?;
    }
    let data = read_input(&a.job.input, a.job.grid, a.job.memory_budget)?;
    for f in out_format
        .iter()
        .chain(a.all_levels.as_ref().map(|_| &level_format))
    {
        f.check_writable(&data)?;
    }
    if to_stdout {
        Format::Csv.check_writable(&data)?;
    }
    // A directory (or device) where an output file goes fails before any work.
    if let Some(p) = out_file {
        io::check_target(p, true)?;
    }
    if let Some(dir) = a.all_levels.as_deref().filter(|d| d.is_dir()) {
        // No job of more than 64 levels fits any limit; the plan says so later.
        for k in 1..=a.job.levels.min(64) {
            let name = format!("level_{k}.{}", level_format.extension());
            io::check_target(&dir.join(name), true)?;
        }
    }

    let every = a.all_levels.is_some();
    // The input moves into the job (no copy of it is made here).
    let mut job =
        Job::new(data, scheme.clone(), a.job.levels, boundary).with_options(a.job.options());
    if let (Some(budget), Some(Format::Npy), Some(path), false) =
        (a.job.memory_budget, out_format, out_file, every)
    {
        if streams(&job, budget)? {
            let (shape, words) = stream(job, path, budget, a.job.backend)?;
            let _ = writeln!(
                std::io::stderr(),
                "wrote {}: {}, {words}",
                subdiv::error::echo_path(path),
                summary_of(&shape, &scheme, boundary, a.job.levels)
            );
            return Ok(());
        }
    }
    if every {
        job = job.every_level();
    }
    let r = subdiv::refine(&job, a.job.backend)?;
    let used = r.used.clone();
    let mut levels = r.into_levels();
    let last_level = if every { None } else { levels.pop() };
    let last: &Data = last_level.as_ref().or(levels.last()).unwrap_or(&job.data);

    let mut staged = Staged::new();
    let mut created = Vec::new();
    // (file, data, level it holds)
    let mut names: Vec<(PathBuf, &Data, usize)> = Vec::new();
    if let Some(dir) = &a.all_levels {
        created = create_dirs(dir)?;
        for (k, d) in levels.iter().enumerate() {
            let name = format!("level_{}.{}", k + 1, level_format.extension());
            names.push((dir.join(name), d, k + 1));
        }
    }
    if let Some(p) = out_file {
        names.push((p.to_path_buf(), last, a.job.levels));
    }
    let staged_ok = names
        .iter()
        .try_for_each(|(p, d, _)| io::stage(&mut staged, p, d));
    let written = match staged_ok.and_then(|()| staged.commit()) {
        Ok(w) => w,
        Err(e) => {
            for d in &created {
                let _ = std::fs::remove_dir(d);
            }
            return Err(e);
        }
    };

    if to_stdout {
        let mut w = std::io::BufWriter::new(std::io::stdout().lock());
        io::csv::write(&mut w, last)
            .and_then(|()| w.flush())
            .map_err(|e| Error::io("write", "<stdout>", e))?;
    }
    let mut err = std::io::stderr().lock();
    // A path named twice (e.g. --output DIR/level_K.csv) was written once.
    for p in &written {
        if let Some((_, d, k)) = names.iter().rev().find(|(n, _, _)| n == p) {
            let _ = writeln!(
                err,
                "wrote {}: {}, on {used}",
                subdiv::error::echo_path(p),
                summary(d, &scheme, boundary, *k)
            );
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The job options of `subdiv refine --input x.csv FLAGS`, as the
    /// binary parses them, with the library's (inert) progress.
    fn options(flags: &[&str]) -> Options {
        let args = ["subdiv", "refine", "--input", "x.csv"].iter().chain(flags);
        let Some(a) = super::super::refine_args_of(args) else {
            panic!("not a refine command: {flags:?}")
        };
        Options {
            progress: Options::default().progress,
            ..a.job.options()
        }
    }

    /// No flag gives the library's defaults, and each pass flag sets its
    /// own field and no other, so a plumbing line that drops one fails here.
    #[test]
    fn each_pass_flag_sets_its_field() {
        let base = options(&[]);
        assert_eq!(base, Options::default());
        let cases: [(&[&str], Options); 4] = [
            (
                &["--no-fuse"],
                Options {
                    fuse: false,
                    ..base.clone()
                },
            ),
            (
                &["--no-separable"],
                Options {
                    separable: false,
                    ..base.clone()
                },
            ),
            (
                &["--gpu-tiles"],
                Options {
                    gpu_tiles: true,
                    ..base.clone()
                },
            ),
            (
                &["--memory-budget", "4096"],
                Options {
                    memory_budget: Some(4096),
                    ..base.clone()
                },
            ),
        ];
        for (flags, want) in cases {
            assert_eq!(options(flags), want, "{flags:?}");
        }
    }
}
