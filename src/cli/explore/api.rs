//! The JSON endpoints of `subdiv explore`, as plain functions from a request
//! body to a response: each reads the page's view ([`View`]) into the same
//! command line `subdiv refine` or `subdiv analyze` would take (one argument
//! vector, parsed by the commands' own clap definitions, so the values, the
//! defaults and the error messages are the CLI's), then calls the library:
//! [`subdiv::refine`] on the fast CPU backend, [`subdiv::analyze::render`]
//! and [`subdiv::render::job::render_data`]. Nothing here parses HTTP.
//!
//! Every request is bounded before any work: the body by the server
//! ([`MAX_BODY_BYTES`]), the levels ([`MAX_VIEW_LEVELS`]), the output
//! ([`MAX_VIEW_VALUES`] values, checked on the plan), the analysis' work
//! (the CLI's default budget, which a request cannot raise).

use super::super::analyze::AnalyzeArgs;
use super::super::refine::{build_scheme, JobArgs};
use clap::Parser;
use serde::Deserialize;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use subdiv::backend::Backend;
use subdiv::plan::{Plan, Target};
use subdiv::{Boundary, Curve, Data, Error, Job, Scheme};

/// The largest request body read, in bytes (a pasted CSV or mask).
pub const MAX_BODY_BYTES: u64 = 1 << 20;
/// The most levels a view may ask for.
pub const MAX_VIEW_LEVELS: usize = 16;
/// The most values (points × components) a view's refinement may produce:
/// far below the library's own limit, since the page receives them as JSON.
pub const MAX_VIEW_VALUES: u64 = 1 << 20;
/// The surface picture's size in pixels.
pub const SURFACE_SIZE: (u32, u32) = (720, 540);

/// The bundled data of paper 000, embedded in the binary.
const TABLE3: &str = include_str!("../../../assets/table3.csv");
const TABLE5: &str = include_str!("../../../assets/table5.csv");

/// A refused request: the HTTP status and the message shown on the page.
#[derive(Debug, Clone, PartialEq)]
pub struct ApiError {
    /// HTTP status (4xx for a bad request, 503 when the server cannot do it now).
    pub status: u16,
    /// One line, as the CLI would print it after `error: `.
    pub message: String,
    /// The request field the error is about, when one is (the page marks that control).
    pub field: Option<String>,
}

impl ApiError {
    /// A 400 about `field`.
    pub fn bad(field: Option<&str>, message: impl Into<String>) -> Self {
        ApiError {
            status: 400,
            message: message.into(),
            field: field.map(str::to_string),
        }
    }

    /// An error with any status.
    pub fn status(status: u16, message: impl Into<String>) -> Self {
        ApiError {
            status,
            message: message.into(),
            field: None,
        }
    }

    /// The JSON body: `{"error": …, "field": …}`.
    pub fn body(&self) -> Value {
        json!({"error": self.message, "field": self.field})
    }
}

/// Which request field a library error is about, where it says.
fn field_of(e: &Error) -> Option<String> {
    match e {
        Error::InvalidParameter { name, .. } => Some(
            match name.as_str() {
                "mu" | "beta0" | "m" | "n" | "levels" => name.as_str(),
                _ => "scheme",
            }
            .to_string(),
        ),
        Error::SumRules { .. } | Error::InvalidMask(_) => Some("mask".into()),
        Error::Parse { path, .. } | Error::Ragged { path, .. } if path.ends_with("mask.json") => {
            Some("mask".into())
        }
        Error::NonFinite { .. }
        | Error::Empty(_)
        | Error::Parse { .. }
        | Error::Ragged { .. }
        | Error::TooFewPoints { .. } => Some("csv".into()),
        Error::TooLarge { .. } => Some("levels".into()),
        _ => None,
    }
}

/// What the page shows, as it sends it: the flags of `subdiv refine` (numbers
/// as JSON numbers or as text, `mu` and `beta0` also as `p/q`), the mask as
/// JSON text, and the data by name. Unknown fields are refused.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct View {
    /// `binary`, `ternary` or `custom` (default binary).
    pub scheme: Option<String>,
    /// m of P(m, n, μ).
    pub m: Option<Value>,
    /// n of P(m, n, μ).
    pub n: Option<Value>,
    /// μ of P(m, n, μ): a decimal or `p/q`.
    pub mu: Option<Value>,
    /// β0 of the ternary scheme: a decimal or `p/q`.
    pub beta0: Option<Value>,
    /// The custom mask file's JSON text.
    pub mask: Option<String>,
    /// Accept custom masks that break the sum rules.
    pub allow_nonconvergent: bool,
    /// Refinement levels.
    pub levels: Option<Value>,
    /// `periodic`, `trim`, `extrapolate` or `reflect`.
    pub boundary: Option<String>,
    /// `table3` (default), `table5` or `csv`.
    pub data: Option<String>,
    /// The CSV text when `data` is `csv`.
    pub csv: Option<String>,
    /// The posted CSV is a grid (Table 5 always is, Table 3 never).
    pub grid: bool,
}

/// A JSON number or text as the text a flag takes.
fn text(field: &str, v: &Value) -> Result<String, ApiError> {
    match v {
        Value::String(s) => Ok(s.clone()),
        Value::Number(x) => Ok(x.to_string()),
        _ => Err(ApiError::bad(
            Some(field),
            format!("{field}: expected a number or text, found {v}"),
        )),
    }
}

/// The view read as command-line flags, and the data it names.
struct Args {
    /// Flags shared by `refine` and `analyze` for the scheme (shown as given).
    scheme: Vec<String>,
    /// `--levels K --boundary B`.
    levels: Vec<String>,
    /// The input's name in the command shown (`assets/table3.csv`, …).
    input: String,
    /// The data are a grid.
    grid: bool,
    /// The custom mask's text.
    mask: Option<String>,
    data: Data,
}

fn data_of(v: &View) -> Result<(String, bool, Data), ApiError> {
    let (name, text, grid) = match v.data.as_deref().unwrap_or("table3") {
        "table3" => ("assets/table3.csv", TABLE3, false),
        "table5" => ("assets/table5.csv", TABLE5, true),
        "csv" => {
            let t = v
                .csv
                .as_deref()
                .ok_or_else(|| ApiError::bad(Some("csv"), "data \"csv\" needs the CSV text"))?;
            ("DATA.csv", t, v.grid)
        }
        other => {
            return Err(ApiError::bad(
                Some("data"),
                format!(
                    "data: {} is not one of table3, table5, csv",
                    subdiv::error::quote(other)
                ),
            ))
        }
    };
    let data = subdiv::io::csv::parse(text, Path::new(name), grid)
        .map_err(|e| ApiError::bad(Some("csv"), e.to_string()))?;
    Ok((name.to_string(), grid, data))
}

fn args_of(v: &View) -> Result<Args, ApiError> {
    let mut scheme = Vec::new();
    if let Some(s) = &v.scheme {
        scheme.extend(["--scheme".to_string(), s.clone()]);
    }
    for (flag, val) in [("m", &v.m), ("n", &v.n), ("mu", &v.mu), ("beta0", &v.beta0)] {
        if let Some(x) = val {
            scheme.extend([format!("--{flag}"), text(flag, x)?]);
        }
    }
    if v.mask.is_some() {
        scheme.extend(["--mask".to_string(), "mask.json".to_string()]);
    }
    if v.allow_nonconvergent {
        scheme.push("--allow-nonconvergent".to_string());
    }
    let mut levels = Vec::new();
    if let Some(l) = &v.levels {
        let t = text("levels", l)?;
        if t.trim().parse::<usize>().is_ok_and(|k| k > MAX_VIEW_LEVELS) {
            return Err(ApiError {
                status: 413,
                message: format!("--levels {t}: the page refines at most {MAX_VIEW_LEVELS} levels"),
                field: Some("levels".into()),
            });
        }
        levels.extend(["--levels".to_string(), t]);
    }
    if let Some(b) = &v.boundary {
        levels.extend(["--boundary".to_string(), b.clone()]);
    }
    let (input, grid, data) = data_of(v)?;
    Ok(Args {
        scheme,
        levels,
        input,
        grid,
        mask: v.mask.clone(),
        data,
    })
}

/// `subdiv refine`'s flags, parsed by its own definition.
#[derive(Debug, Parser)]
#[command(no_binary_name = true)]
struct RefineLine {
    #[command(flatten)]
    job: JobArgs,
}

/// `subdiv analyze`'s flags, parsed by its own definition.
#[derive(Debug, Parser)]
#[command(no_binary_name = true)]
struct AnalyzeLine {
    #[command(flatten)]
    a: AnalyzeArgs,
}

/// A library error as the page shows it: the CLI's message, with the
/// request's private directory left out of any path it names.
fn lib_error(e: Error, dir: &Path) -> ApiError {
    let field = field_of(&e);
    let mut msg = e.to_string();
    let prefix = format!("{}/", dir.display());
    msg = msg.replace(&prefix, "");
    let status = match e {
        Error::TooLarge { .. } => 413,
        _ => 400,
    };
    ApiError {
        status,
        message: msg,
        field,
    }
}

fn clap_error(e: clap::Error) -> ApiError {
    let msg = super::super::message::clap_message(&e);
    let field = [
        "mask", "mu", "beta0", "levels", "boundary", "scheme", "--m", "--n",
    ]
    .into_iter()
    .find(|f| msg.contains(&format!("--{}", f.trim_start_matches('-'))))
    .map(|f| f.trim_start_matches('-').to_string());
    ApiError {
        status: 400,
        message: msg,
        field,
    }
}

/// Quotes one word for a POSIX shell when it needs it.
pub fn shell_word(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

fn command(words: &[String]) -> String {
    words
        .iter()
        .map(|w| shell_word(w))
        .collect::<Vec<_>>()
        .join(" ")
}

/// A view, checked and planned: the job to run and the commands that reproduce it.
pub struct Prepared {
    /// The job (the CLI's scheme, levels and boundary on the view's data).
    pub job: Job,
    /// `subdiv refine …` for this view (CSV on stdout).
    pub refine_command: String,
    /// `subdiv analyze … --json` for this view's scheme.
    pub analyze_command: String,
    /// The analysis request for this view (the mask at `mask.json` in `dir`).
    pub analyze: subdiv::analyze::AnalyzeRequest,
}

/// Reads the view in `body` and plans its job, writing a custom mask to
/// `dir/mask.json` (the request's private temporary directory).
pub fn prepare(body: &[u8], dir: &Path) -> Result<Prepared, ApiError> {
    let v: View = serde_json::from_slice(body).map_err(|e| {
        let msg = e.to_string();
        let field = msg
            .strip_prefix("unknown field `")
            .and_then(|r| r.split('`').next())
            .map(str::to_string);
        ApiError {
            status: 400,
            message: format!("the request is not a view: {msg}"),
            field,
        }
    })?;
    let a = args_of(&v)?;
    let mask_path: PathBuf = dir.join("mask.json");
    if let Some(m) = &a.mask {
        std::fs::write(&mask_path, m)
            .map_err(|e| ApiError::status(503, format!("cannot write the mask: {e}")))?;
    }
    let with_mask = |words: &[String]| -> Vec<String> {
        words
            .iter()
            .map(|w| {
                if w == "mask.json" {
                    mask_path.display().to_string()
                } else {
                    w.clone()
                }
            })
            .collect()
    };
    // subdiv refine
    let mut words: Vec<String> = a.scheme.clone();
    words.extend(a.levels.iter().cloned());
    if a.grid {
        words.push("--grid".into());
    }
    words.extend([
        "--input".into(),
        a.input.clone(),
        "--backend".into(),
        "cpu".into(),
    ]);
    let line = RefineLine::try_parse_from(with_mask(&words)).map_err(clap_error)?;
    let scheme: Scheme = build_scheme(&line.job).map_err(|e| lib_error(e, dir))?;
    let boundary = Boundary::from(line.job.boundary);
    let levels = line.job.levels;
    if levels > MAX_VIEW_LEVELS {
        return Err(ApiError {
            status: 413,
            message: format!(
                "--levels {levels}: the page refines at most {MAX_VIEW_LEVELS} levels"
            ),
            field: Some("levels".into()),
        });
    }
    let job = Job::new(a.data.clone(), scheme, levels, boundary);
    let plan = Plan::new(&job, Target::Cpu).map_err(|e| lib_error(e, dir))?;
    if plan.output_values() > MAX_VIEW_VALUES {
        return Err(ApiError {
            status: 413,
            message: format!(
                "the refinement would have {} values (points × components), over the page's limit of {MAX_VIEW_VALUES}; use fewer levels, or `subdiv refine`",
                plan.output_values()
            ),
            field: Some("levels".into()),
        });
    }
    let refine_command = format!("subdiv refine {}", command(&words));
    // subdiv analyze: the same scheme flags; the grid's bivariate mask for
    // grid data; the ternary levels listed.
    let mut aw: Vec<String> = a.scheme.clone();
    if a.grid && v.mask.is_none() {
        aw.push("--grid".into());
    }
    let is_ternary = v.scheme.as_deref() == Some("ternary");
    if is_ternary {
        aw.extend(["--levels".into(), levels.to_string()]);
    }
    let al = AnalyzeLine::try_parse_from(with_mask(&aw)).map_err(clap_error)?;
    let mut analyze = al.a.request();
    analyze.progress = subdiv::progress::ProgressFn::none();
    analyze.work_budget = None;
    analyze.max_l = None;
    aw.push("--json".into());
    Ok(Prepared {
        job,
        refine_command,
        analyze_command: format!("subdiv analyze {}", command(&aw)),
        analyze,
    })
}

fn shape_of(d: &Data) -> Vec<usize> {
    match d {
        Data::Curve(c) => vec![c.len()],
        Data::Grid(g) => vec![g.rows, g.cols],
    }
}

fn values_of(d: &Data) -> &[f64] {
    d.values()
}

/// `POST /api/refine`: the refined points (last level) over the control
/// polygon, and the commands that reproduce them.
pub fn refine(p: &Prepared) -> Result<Value, ApiError> {
    let r = subdiv::refine(&p.job, Backend::Cpu).map_err(|e| lib_error(e, Path::new("")))?;
    let used = r.used.to_string();
    let axes: Vec<Value> = r
        .axes
        .iter()
        .map(|a| json!({"origin": a.origin, "step": a.step}))
        .collect();
    let out = r.into_last().map_err(|e| lib_error(e, Path::new("")))?;
    Ok(json!({
        "scheme": p.job.scheme.describe(),
        "boundary": p.job.boundary.to_string(),
        "levels": p.job.levels,
        "grid": matches!(out, Data::Grid(_)),
        "dim": out.dim(),
        "shape": shape_of(&out),
        "values": values_of(&out),
        "axes": axes,
        "control": {"shape": shape_of(&p.job.data), "values": values_of(&p.job.data)},
        "used": used,
        "commands": {"refine": p.refine_command, "analyze": p.analyze_command},
    }))
}

/// `POST /api/refine.csv` and `/api/refine.npy`: the refined data as
/// `subdiv refine` writes them to a file of that format.
pub fn refine_file(p: &Prepared, format: subdiv::io::Format) -> Result<Vec<u8>, ApiError> {
    let r = subdiv::refine(&p.job, Backend::Cpu).map_err(|e| lib_error(e, Path::new("")))?;
    let out = r.into_last().map_err(|e| lib_error(e, Path::new("")))?;
    let mut bytes = Vec::new();
    let name = format!("refined.{}", format.extension());
    subdiv::io::encode(&mut bytes, &out, format, Path::new(&name))
        .map_err(|e| lib_error(e, Path::new("")))?;
    Ok(bytes)
}

/// The unit impulse the basis function is refined from: `n` zeros but a 1
/// in the middle, long enough that the periodic refinement shows the whole
/// (compactly supported) basis function once.
pub fn impulse(scheme: &Scheme, levels: usize) -> Result<(Curve, usize), Error> {
    // The longest mask of the levels refined (custom masks may differ per level).
    let masks = scheme.curve_masks(levels.max(1))?;
    let r = masks[0].arity.max(2);
    let taps = masks.iter().map(|m| m.coeffs.len()).max().unwrap_or(1);
    let support = taps.saturating_sub(1).div_ceil(r - 1);
    let n = 2 * support + 5;
    let mut v = vec![0.0; n];
    v[n / 2] = 1.0;
    Ok((Curve::scalar(v)?, n / 2))
}

/// `POST /api/basis`: the view's curve scheme refined from a unit impulse
/// (periodic, the view's levels): the basis function sampled at the last
/// level, `x` in coarse spacings from the impulse.
pub fn basis(p: &Prepared) -> Result<Value, ApiError> {
    let scheme = &p.job.scheme;
    if !scheme.supports_curves() {
        return Err(ApiError::bad(
            Some("mask"),
            "the basis panel shows curve schemes; this mask is 2D",
        ));
    }
    let (curve, centre) = impulse(scheme, p.job.levels).map_err(|e| lib_error(e, Path::new("")))?;
    let job = Job::new(
        Data::Curve(curve),
        scheme.clone(),
        p.job.levels,
        Boundary::Periodic,
    );
    let plan = Plan::new(&job, Target::Cpu).map_err(|e| lib_error(e, Path::new("")))?;
    if plan.output_values() > MAX_VIEW_VALUES {
        return Err(ApiError::status(
            413,
            "the basis function at these levels is over the page's limit; use fewer levels",
        ));
    }
    let r = subdiv::refine(&job, Backend::Cpu).map_err(|e| lib_error(e, Path::new("")))?;
    let axis = r.axes[0];
    let out = r.into_last().map_err(|e| lib_error(e, Path::new("")))?;
    let y = values_of(&out);
    let x: Vec<f64> = (0..y.len()).map(|i| axis.at(i) - centre as f64).collect();
    Ok(json!({"scheme": scheme.describe(), "levels": p.job.levels, "x": x, "y": y}))
}

/// `POST /api/analyze`: the JSON of `subdiv analyze --json` for the view's
/// scheme (under the CLI's default work budget), and its command.
pub fn analyze(p: &Prepared, dir: &Path) -> Result<Value, ApiError> {
    let r = subdiv::analyze::render(&p.analyze).map_err(|e| lib_error(e, dir))?;
    // A custom mask's report names its file: `mask.json`, as in the command.
    let text = serde_json::to_string(&r.json)
        .map_err(|e| ApiError::status(500, e.to_string()))?
        .replace(&format!("{}/", dir.display()), "");
    let report: Value =
        serde_json::from_str(&text).map_err(|e| ApiError::status(500, e.to_string()))?;
    Ok(json!({"report": report, "command": p.analyze_command}))
}

/// `POST /api/surface.png`: a grid view drawn by the renderer (refined on
/// the CPU, drawn on the GPU adapter that opens, lavapipe included), written
/// into `dir` and read back. No adapter: a 503 that says so.
pub fn surface(p: &Prepared, dir: &Path) -> Result<Vec<u8>, ApiError> {
    use subdiv::render::job::{render_data, Refinement};
    use subdiv::render::options::RenderOptions;
    if !matches!(p.job.data, Data::Grid(_)) {
        return Err(ApiError::bad(
            Some("data"),
            "surface pictures are for grid data (Table 5 or a grid CSV)",
        ));
    }
    let out = dir.join("surface.png");
    let opts = RenderOptions {
        size: SURFACE_SIZE,
        colormap: subdiv::render::Colormap::Viridis,
        control_net: true,
        output: out.clone(),
        ..RenderOptions::default()
    };
    let how = Refinement {
        scheme: &p.job.scheme,
        levels: p.job.levels,
        boundary: p.job.boundary,
    };
    match render_data(&opts, &p.job.data, how, Backend::Cpu) {
        Ok(_) => std::fs::read(&out).map_err(|e| ApiError::status(503, e.to_string())),
        Err(e @ (Error::NoRenderAdapter(_) | Error::NoAdapter(_))) => Err(ApiError::status(
            503,
            format!("no surface picture: {e} (the data above are refined all the same)"),
        )),
        Err(e) => Err(lib_error(e, dir)),
    }
}

/// The μ range of the page's slider and of its sweep strip (`LO:HI:STEP`).
pub const SWEEP_RANGE: &str = "-1/4:1/2:1/40";
/// The work budget of each sweep point, in the analysis' work units (a
/// tenth of the CLI's default per mask, so a strip costs about three
/// single analyses).
pub const SWEEP_WORK: &str = "2e7";

/// `POST /api/sweep`: for the view's binary m and n, the C^k classes of
/// `subdiv analyze --sweep-mu` over the slider's range (per k: the μ
/// intervals where C^k is proved, and where the Hölder upper bound is
/// below k, i.e. C^k is disproved), and its command.
pub fn sweep(p: &Prepared) -> Result<Value, ApiError> {
    let Scheme::Binary { m, n, .. } = p.job.scheme else {
        return Err(ApiError::bad(
            Some("scheme"),
            "the μ sweep strip is for binary schemes",
        ));
    };
    let words: Vec<String> = [
        "--m",
        &m.to_string(),
        "--n",
        &n.to_string(),
        "--sweep-mu",
        SWEEP_RANGE,
        "--work-budget",
        SWEEP_WORK,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let line = AnalyzeLine::try_parse_from(&words).map_err(clap_error)?;
    let mut req = line.a.request();
    req.progress = subdiv::progress::ProgressFn::none();
    let r = subdiv::analyze::render(&req).map_err(|e| lib_error(e, Path::new("")))?;
    let s = &r.json["sweep"];
    Ok(json!({
        "m": m,
        "n": n,
        "range": s["range"],
        "intervals": s["intervals"],
        "command": format!("subdiv analyze {} --json", command(&words)),
    }))
}

/// The bundled claims files, read here for the parameters each claim names
/// (`check.m`, `check.n`, `check.mu`, `check.beta0`).
const PAPER_000: &str = include_str!("../../../assets/claims/paper000.json");
const PAPER_002: &str = include_str!("../../../assets/claims/paper002.json");

/// The reports of `subdiv analyze --paper 000 --json` and `--paper 002
/// --json` (or the error it ended in), each computed once, on a thread of
/// its own when first asked for (it takes seconds), and kept.
static CHECKED: [std::sync::OnceLock<Result<Value, String>>; 2] =
    [std::sync::OnceLock::new(), std::sync::OnceLock::new()];
static STARTED: [std::sync::atomic::AtomicBool; 2] = [
    std::sync::atomic::AtomicBool::new(false),
    std::sync::atomic::AtomicBool::new(false),
];

/// The report of paper `paper` (0: 000, 1: 002), or a 503 while it is
/// being computed (the first request starts it; no request waits for it).
fn checked(paper: usize) -> Result<&'static Value, ApiError> {
    if let Some(c) = CHECKED[paper].get() {
        return c.as_ref().map_err(|e| ApiError::status(500, e.clone()));
    }
    if !STARTED[paper].swap(true, std::sync::atomic::Ordering::SeqCst) {
        let spawned = std::thread::Builder::new()
            .name("explore-claims".into())
            .spawn(move || {
                let req = subdiv::analyze::AnalyzeRequest {
                    paper: Some(["000", "002"][paper].into()),
                    ..subdiv::analyze::AnalyzeRequest::default()
                };
                let r = subdiv::analyze::render(&req)
                    .map(|r| r.json)
                    .map_err(|e| e.to_string());
                let _ = CHECKED[paper].set(r);
            });
        if spawned.is_err() {
            STARTED[paper].store(false, std::sync::atomic::Ordering::SeqCst);
        }
    }
    Err(ApiError::status(
        503,
        "checking the paper's claims (once, a few seconds); try again",
    ))
}

/// Whether the number `x` is one of `spec` (a number or a list of numbers).
fn in_list(spec: &Value, x: f64) -> bool {
    match spec {
        Value::Array(v) => v.iter().any(|y| in_list(y, x)),
        Value::Number(y) => y.as_f64() == Some(x),
        Value::String(s) => subdiv::scheme_args::Real::parse_value(s) == Some(x),
        _ => false,
    }
}

fn real(v: &Value) -> Option<f64> {
    match v {
        Value::Number(y) => y.as_f64(),
        Value::String(s) => subdiv::scheme_args::Real::parse_value(s),
        _ => None,
    }
}

/// Whether μ lies in a claim's μ specification (`any`, `open`, `closed`,
/// `values`, `formula`: const + m·coefficient).
fn mu_in(spec: &Value, mu: f64, m: u32) -> bool {
    let pair = |k: &str| -> Option<(f64, f64)> {
        let a = spec.get(k)?.as_array()?;
        Some((real(a.first()?)?, real(a.get(1)?)?))
    };
    if spec.get("any").and_then(Value::as_bool) == Some(true) {
        return true;
    }
    if let Some((a, b)) = pair("open") {
        return a < mu && mu < b;
    }
    if let Some((a, b)) = pair("closed") {
        return a <= mu && mu <= b;
    }
    if let Some(v) = spec.get("values") {
        return v.as_array().is_some_and(|v| {
            v.iter()
                .any(|y| real(y).is_some_and(|y| (y - mu).abs() <= 1e-12))
        });
    }
    if let Some(f) = spec.get("formula") {
        let c = f.get("const").and_then(real).unwrap_or(0.0);
        let k = f.get("m").and_then(real).unwrap_or(0.0);
        return (c + k * m as f64 - mu).abs() <= 1e-12;
    }
    false
}

/// The ids of the bundled claims that name the view's parameters: for
/// P(m, n, μ), paper 000's claims whose m, n and μ ranges hold them; for
/// the ternary scheme, paper 002's claims at its β0.
pub fn claims_about(scheme: &Scheme) -> (usize, Vec<String>) {
    let (paper, file) = match scheme {
        Scheme::Binary { .. } => (0, PAPER_000),
        Scheme::Ternary { .. } => (1, PAPER_002),
        Scheme::Custom(_) => return (0, Vec::new()),
    };
    let Ok(doc) = serde_json::from_str::<Value>(file) else {
        return (paper, Vec::new());
    };
    let claims = doc["claims"].as_array().cloned().unwrap_or_default();
    let ids = claims
        .iter()
        .filter(|c| {
            let ch = &c["check"];
            match *scheme {
                Scheme::Binary { m, n, mu } => {
                    ch.get("m").is_some_and(|s| in_list(s, m as f64))
                        && ch.get("n").is_some_and(|s| in_list(s, n as f64))
                        && ch.get("mu").is_some_and(|s| mu_in(s, mu, m))
                }
                Scheme::Ternary { beta0 } => ch.get("beta0").is_some_and(|s| in_list(s, beta0)),
                Scheme::Custom(_) => false,
            }
        })
        .filter_map(|c| c["id"].as_str().map(str::to_string))
        .collect();
    (paper, ids)
}

/// `POST /api/claims`: the claims of `subdiv analyze --paper 000|002` that
/// name the view's parameters, with their verdicts as that command gives
/// them (its whole report is computed once, started by the first request,
/// which gets a 503 until it is ready).
pub fn claims(p: &Prepared) -> Result<Value, ApiError> {
    let (paper, ids) = claims_about(&p.job.scheme);
    if ids.is_empty() {
        return Ok(json!({"paper": null, "claims": [], "command": null}));
    }
    let report = checked(paper)?;
    let claims: Vec<Value> = report["claims"]
        .as_array()
        .map(|v| {
            v.iter()
                .filter(|c| {
                    c["id"]
                        .as_str()
                        .is_some_and(|id| ids.iter().any(|x| x == id))
                })
                .cloned()
                .collect()
        })
        .unwrap_or_default();
    let name = ["000", "002"][paper];
    Ok(json!({
        "paper": report["paper"],
        "claims": claims,
        "command": format!("subdiv analyze --paper {name} --json"),
    }))
}
