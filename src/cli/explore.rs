//! `subdiv explore`: a local page where moving μ, m, n or β0 redraws the
//! refined curve, the basis function, the surface and the analysis.
//!
//! The HTTP server is `tiny_http` (no HTTP parsing of our own), bound to
//! 127.0.0.1 only, on a free port unless `--port` names one. The page
//! (assets/explore/) is embedded with `include_str!`; nothing is fetched
//! from the network. The endpoints are thin callers of the library
//! ([`api`]); this module only routes, bounds and answers:
//!
//! - a request whose `Host` is not this server's, or whose `Origin` is
//!   another site's, is refused (403): another page in the browser cannot
//!   drive it, nor can a rebinding DNS name;
//! - `POST /api/sweep` gives the C^k classes along the μ slider (a sweep
//!   under a tenth of the CLI's work budget per point);
//! - `POST /api/claims` gives the bundled papers' claims about the view's
//!   parameters, with the verdicts of `subdiv analyze --paper`;
//! - bodies over [`api::MAX_BODY_BYTES`] are refused (413) before they are read;
//! - at most [`MAX_HANDLERS`] requests are handled at once (else 503), and at
//!   most [`MAX_HEAVY`] analyses or pictures run at once; a client that
//!   numbers its requests (`X-Explore-Client`, `X-Explore-Seq`) runs one such
//!   job at a time, and a newer request supersedes a waiting older one (409);
//! - a heavy job that has not answered within [`HEAVY_TIME_CAP`] gets a 503
//!   (its work is bounded anyway: the analysis by the CLI's work budget);
//! - files are written only in the server's private temporary directory,
//!   removed on exit;
//! - SIGINT, SIGTERM or SIGHUP (Ctrl-C) stop it: it prints `stopped` and
//!   exits with status 0.

pub mod api;

use clap::Args;
use std::collections::HashMap;
use std::io::{Read, Write};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};
use subdiv::{Error, Result};
use tiny_http::{Header, Method, Request, Response, Server};

/// The page and its assets, embedded in the binary.
const INDEX_HTML: &str = include_str!("../../assets/explore/index.html");
const APP_JS: &str = include_str!("../../assets/explore/app.js");
const STYLE_CSS: &str = include_str!("../../assets/explore/style.css");

/// Requests handled at once; more get a 503 at once.
pub const MAX_HANDLERS: usize = 16;
/// Analyses and pictures computed at once.
pub const MAX_HEAVY: usize = 2;
/// How long a heavy job may take before its request gets a 503.
pub const HEAVY_TIME_CAP: Duration = Duration::from_secs(30);

/// Arguments of `subdiv explore`.
#[derive(Debug, Clone, Args)]
pub struct ExploreArgs {
    /// Port on 127.0.0.1 (0: a free one)
    #[arg(long, value_name = "P", default_value_t = 0)]
    pub port: u16,
    /// Open the page in the default browser (xdg-open / open)
    #[arg(long)]
    pub open: bool,
}

/// Shared state of the server's handlers.
struct State {
    /// `127.0.0.1:PORT`.
    host: String,
    port: u16,
    /// The server's private temporary directory.
    tmp: tempfile::TempDir,
    /// Requests being handled.
    handlers: AtomicUsize,
    /// Heavy jobs running, and the wait for a free slot.
    heavy: Mutex<usize>,
    freed: Condvar,
    /// The newest sequence number seen per client.
    latest: Mutex<HashMap<String, u64>>,
}

/// Runs the server until SIGINT, SIGTERM or SIGHUP.
pub fn run(a: &ExploreArgs) -> Result<()> {
    let server = Server::http(("127.0.0.1", a.port))
        .map_err(|e| Error::Usage(format!("cannot listen on 127.0.0.1:{}: {e}", a.port)))?;
    let port = server
        .server_addr()
        .to_ip()
        .map(|s| s.port())
        .ok_or_else(|| Error::Usage("the server has no IP address".into()))?;
    let tmp = tempfile::Builder::new()
        .prefix("subdiv-explore-")
        .tempdir()
        .map_err(|e| Error::io("create", std::env::temp_dir(), e))?;
    let stop = Arc::new(AtomicBool::new(false));
    #[cfg(unix)]
    for sig in [
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
    ] {
        signal_hook::flag::register(sig, Arc::clone(&stop))
            .map_err(|e| Error::Usage(format!("cannot handle signals: {e}")))?;
    }
    let url = format!("http://127.0.0.1:{port}/");
    {
        let mut out = std::io::stdout().lock();
        let _ = writeln!(out, "{url}");
        let _ = out.flush();
    }
    eprintln!("subdiv explore: serving on {url} (127.0.0.1 only; Ctrl-C stops)");
    if a.open {
        open_browser(&url);
    }
    let state = Arc::new(State {
        host: format!("127.0.0.1:{port}"),
        port,
        tmp,
        handlers: AtomicUsize::new(0),
        heavy: Mutex::new(0),
        freed: Condvar::new(),
        latest: Mutex::new(HashMap::new()),
    });
    while !stop.load(Ordering::SeqCst) {
        let req = match server.recv_timeout(Duration::from_millis(200)) {
            Ok(Some(r)) => r,
            Ok(None) => continue,
            // Interrupted by the signal: the loop's test decides.
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(Error::io("accept", "127.0.0.1", e)),
        };
        if state.handlers.fetch_add(1, Ordering::SeqCst) >= MAX_HANDLERS {
            state.handlers.fetch_sub(1, Ordering::SeqCst);
            let _ = req.respond(json_response(
                503,
                &serde_json::json!({"error": "the server is busy; try again"}),
            ));
            continue;
        }
        let st = Arc::clone(&state);
        let spawned = std::thread::Builder::new()
            .name("explore-request".into())
            .spawn(move || {
                handle(&st, req);
                st.handlers.fetch_sub(1, Ordering::SeqCst);
            });
        if spawned.is_err() {
            state.handlers.fetch_sub(1, Ordering::SeqCst);
        }
    }
    drop(server);
    // Handlers or jobs still running hold the state: remove its directory now.
    let _ = std::fs::remove_dir_all(state.tmp.path());
    eprintln!("subdiv explore: stopped");
    Ok(())
}

fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else {
        "xdg-open"
    };
    match std::process::Command::new(opener)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
    {
        Ok(_) => {}
        Err(e) => eprintln!("subdiv explore: cannot open a browser ({opener}: {e}); open {url}"),
    }
}

fn header(name: &str, value: &str) -> Header {
    Header::from_bytes(name.as_bytes(), value.as_bytes()).expect("a valid ASCII header")
}

fn response(status: u16, ctype: &str, body: Vec<u8>) -> Response<std::io::Cursor<Vec<u8>>> {
    Response::from_data(body)
        .with_status_code(status)
        .with_header(header("Content-Type", ctype))
        .with_header(header("Cache-Control", "no-store"))
        .with_header(header("X-Content-Type-Options", "nosniff"))
}

fn json_response(status: u16, v: &serde_json::Value) -> Response<std::io::Cursor<Vec<u8>>> {
    response(
        status,
        "application/json",
        serde_json::to_vec(v).unwrap_or_default(),
    )
}

fn error_response(e: &api::ApiError) -> Response<std::io::Cursor<Vec<u8>>> {
    json_response(e.status, &e.body())
}

fn header_value<'a>(req: &'a Request, name: &str) -> Option<&'a str> {
    req.headers()
        .iter()
        .find(|h| h.field.as_str().as_str().eq_ignore_ascii_case(name))
        .map(|h| h.value.as_str())
}

/// Whether the request comes from this server's own page: `Host` is this
/// server, and `Origin`, when sent, is too.
fn same_origin(st: &State, req: &Request) -> bool {
    let hosts = [st.host.clone(), format!("localhost:{}", st.port)];
    let host_ok = header_value(req, "Host").is_some_and(|h| hosts.iter().any(|x| x == h));
    let origin_ok = header_value(req, "Origin")
        .is_none_or(|o| hosts.iter().any(|x| o == format!("http://{x}")));
    host_ok && origin_ok
}

fn handle(st: &Arc<State>, mut req: Request) {
    if !same_origin(st, &req) {
        let e = api::ApiError::status(403, "requests from another origin are refused");
        let _ = req.respond(error_response(&e));
        return;
    }
    let url = req.url().split('?').next().unwrap_or("").to_string();
    let method = req.method().clone();
    let asset = |ctype: &str, text: &str| response(200, ctype, text.as_bytes().to_vec());
    let resp = match (&method, url.as_str()) {
        (Method::Get, "/") | (Method::Get, "/index.html") => {
            asset("text/html; charset=utf-8", INDEX_HTML)
        }
        (Method::Get, "/app.js") => asset("text/javascript; charset=utf-8", APP_JS),
        (Method::Get, "/style.css") => asset("text/css; charset=utf-8", STYLE_CSS),
        (Method::Get, "/api/limits") => json_response(
            200,
            &serde_json::json!({
                "max_body_bytes": api::MAX_BODY_BYTES,
                "max_levels": api::MAX_VIEW_LEVELS,
                "max_values": api::MAX_VIEW_VALUES,
                "max_heavy": MAX_HEAVY,
                "heavy_time_cap_s": HEAVY_TIME_CAP.as_secs(),
            }),
        ),
        (Method::Post, p) if p.starts_with("/api/") => match read_body(&mut req) {
            Err(e) => error_response(&e),
            Ok(body) => {
                let client = header_value(&req, "X-Explore-Client").map(|c| {
                    let mut c = c.to_string();
                    c.truncate(64);
                    c
                });
                let seq = header_value(&req, "X-Explore-Seq").and_then(|s| s.parse::<u64>().ok());
                api_call(st, p, &body, client.zip(seq))
            }
        },
        (_, "/") | (_, "/index.html") | (_, "/app.js") | (_, "/style.css") => {
            error_response(&api::ApiError::status(405, "method not allowed"))
        }
        (_, p) if p.starts_with("/api/") => error_response(&api::ApiError::status(
            if method == Method::Get { 405 } else { 404 },
            format!(
                "{method} {} is not an endpoint here",
                subdiv::error::quote(p)
            ),
        )),
        (_, p) => error_response(&api::ApiError::status(
            404,
            format!("no page {}", subdiv::error::quote(p)),
        )),
    };
    let _ = req.respond(resp);
}

fn read_body(req: &mut Request) -> std::result::Result<Vec<u8>, api::ApiError> {
    let too_big = || {
        api::ApiError::status(
            413,
            format!(
                "the request body is over the limit of {} bytes",
                api::MAX_BODY_BYTES
            ),
        )
    };
    if req
        .body_length()
        .is_some_and(|n| n as u64 > api::MAX_BODY_BYTES)
    {
        // Refused unread; a body of a few times the cap is drained so the
        // client reads the answer instead of a reset connection.
        let _ = std::io::copy(
            &mut req.as_reader().take(4 * api::MAX_BODY_BYTES),
            &mut std::io::sink(),
        );
        return Err(too_big());
    }
    let mut body = Vec::new();
    req.as_reader()
        .take(api::MAX_BODY_BYTES + 1)
        .read_to_end(&mut body)
        .map_err(|e| api::ApiError::status(400, format!("cannot read the request: {e}")))?;
    if body.len() as u64 > api::MAX_BODY_BYTES {
        return Err(too_big());
    }
    Ok(body)
}

type Reply = std::result::Result<(String, Vec<u8>), api::ApiError>;

fn json_reply(v: std::result::Result<serde_json::Value, api::ApiError>) -> Reply {
    v.map(|v| {
        (
            "application/json".to_string(),
            serde_json::to_vec(&v).unwrap_or_default(),
        )
    })
}

fn api_call(
    st: &Arc<State>,
    path: &str,
    body: &[u8],
    ticket: Option<(String, u64)>,
) -> Response<std::io::Cursor<Vec<u8>>> {
    let endpoint = match path {
        "/api/refine" | "/api/refine.csv" | "/api/refine.npy" | "/api/basis" | "/api/claims"
        | "/api/analyze" | "/api/sweep" | "/api/surface.png" => path.to_string(),
        _ => {
            return error_response(&api::ApiError::status(
                404,
                format!("no endpoint {}", subdiv::error::quote(path)),
            ))
        }
    };
    let dir = match tempfile::Builder::new()
        .prefix("req-")
        .tempdir_in(st.tmp.path())
    {
        Ok(d) => d,
        Err(e) => {
            return error_response(&api::ApiError::status(
                503,
                format!("cannot make a temporary directory: {e}"),
            ))
        }
    };
    // Superseding is per client and per endpoint.
    let ticket = ticket.map(|(client, seq)| (format!("{client} {endpoint}"), seq));
    let reply = dispatch(st, &endpoint, body, dir.path(), ticket);
    // A job past its time cap finds its directory gone and fails quietly.
    drop(dir);
    match reply {
        Ok((ctype, bytes)) => response(200, &ctype, bytes),
        Err(e) => error_response(&e),
    }
}

/// Prepares the view in `body` and runs `endpoint` on it.
fn dispatch(
    st: &Arc<State>,
    endpoint: &str,
    body: &[u8],
    dir: &std::path::Path,
    ticket: Option<(String, u64)>,
) -> Reply {
    let p = api::prepare(body, dir)?;
    let d = dir.to_path_buf();
    match endpoint {
        "/api/refine" => json_reply(api::refine(&p)),
        "/api/basis" => json_reply(api::basis(&p)),
        "/api/refine.csv" => Ok((
            "text/csv; charset=utf-8".into(),
            api::refine_file(&p, subdiv::io::Format::Csv)?,
        )),
        "/api/refine.npy" => Ok((
            "application/octet-stream".into(),
            api::refine_file(&p, subdiv::io::Format::Npy)?,
        )),
        "/api/analyze" => heavy(st, ticket, move || json_reply(api::analyze(&p, &d))),
        "/api/sweep" => heavy(st, ticket, move || json_reply(api::sweep(&p))),
        "/api/claims" => json_reply(api::claims(&p)),
        _ => heavy(st, ticket, move || {
            api::surface(&p, &d).map(|png| ("image/png".to_string(), png))
        }),
    }
}

/// Whether `ticket` has been superseded by a newer request of its client.
fn superseded(st: &State, ticket: &Option<(String, u64)>) -> bool {
    let Some((client, seq)) = ticket else {
        return false;
    };
    let latest = st.latest.lock().unwrap_or_else(|e| e.into_inner());
    latest.get(client).is_some_and(|&l| l > *seq)
}

/// Runs a heavy job (analysis, picture) on its own thread once a slot is
/// free, unless a newer request of the same client came first; answers 503
/// when it has not finished within [`HEAVY_TIME_CAP`].
fn heavy(
    st: &Arc<State>,
    ticket: Option<(String, u64)>,
    job: impl FnOnce() -> Reply + Send + 'static,
) -> Reply {
    let stale = || api::ApiError::status(409, "superseded by a newer request");
    if let Some((client, seq)) = &ticket {
        let mut latest = st.latest.lock().unwrap_or_else(|e| e.into_inner());
        if latest.len() > 1024 {
            latest.clear();
        }
        let l = latest.entry(client.clone()).or_insert(*seq);
        if *l > *seq {
            return Err(stale());
        }
        *l = *seq;
    }
    let start = Instant::now();
    let mut running = st.heavy.lock().unwrap_or_else(|e| e.into_inner());
    while *running >= MAX_HEAVY {
        if superseded(st, &ticket) {
            return Err(stale());
        }
        if start.elapsed() > HEAVY_TIME_CAP {
            return Err(api::ApiError::status(
                503,
                "the server is busy with other analyses; try again",
            ));
        }
        running = st
            .freed
            .wait_timeout(running, Duration::from_millis(100))
            .unwrap_or_else(|e| e.into_inner())
            .0;
    }
    if superseded(st, &ticket) {
        return Err(stale());
    }
    *running += 1;
    drop(running);
    let (tx, rx) = std::sync::mpsc::channel();
    // The slot is the job thread's: freed when the job ends, even past the cap.
    let slot = Slot(Arc::clone(st));
    let spawned = std::thread::Builder::new()
        .name("explore-job".into())
        .spawn(move || {
            let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(job));
            let _ = tx.send(out);
            drop(slot);
        });
    if spawned.is_err() {
        return Err(api::ApiError::status(503, "cannot start a job thread"));
    }
    match rx.recv_timeout(HEAVY_TIME_CAP) {
        Ok(Ok(reply)) => reply,
        Ok(Err(_)) => Err(api::ApiError::status(
            500,
            "internal error (please report this bug)",
        )),
        Err(_) => Err(api::ApiError::status(
            503,
            format!(
                "the job did not finish within {} s",
                HEAVY_TIME_CAP.as_secs()
            ),
        )),
    }
}

/// A heavy-job slot, released on drop.
struct Slot(Arc<State>);

impl Drop for Slot {
    fn drop(&mut self) {
        let st = &self.0;
        let mut running = st.heavy.lock().unwrap_or_else(|e| e.into_inner());
        *running = running.saturating_sub(1);
        st.freed.notify_all();
    }
}
