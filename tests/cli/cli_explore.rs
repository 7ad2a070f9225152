//! `subdiv explore`: the real binary serving on 127.0.0.1 (a free port),
//! driven over HTTP. Its endpoints must equal the library called directly
//! (`subdiv::refine` on the CPU backend, `subdiv::analyze::render`), the
//! commands it shows must reproduce them, hostile requests must get a 4xx
//! JSON error while the server keeps serving, and SIGINT must stop it with
//! status 0.

use serde_json::{json, Value};
use std::io::{BufRead, BufReader, Read};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use subdiv::analyze::AnalyzeRequest;
use subdiv::{Backend, Boundary, Data, Job, Scheme};

/// A running `subdiv explore`, stopped (SIGINT) when dropped.
struct Server {
    child: Child,
    url: String,
    agent: ureq::Agent,
}

impl Server {
    fn start() -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_subdiv"))
            .args(["explore", "--port", "0"])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("subdiv explore starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let url = line.trim().trim_end_matches('/').to_string();
        assert!(url.starts_with("http://127.0.0.1:"), "first line: {line:?}");
        let agent: ureq::Agent = ureq::Agent::config_builder()
            .http_status_as_error(false)
            .timeout_global(Some(Duration::from_secs(60)))
            .build()
            .into();
        Server { child, url, agent }
    }

    /// POSTs `body` (JSON text) to `path`: the status, the content type and the body.
    fn post_raw(&self, path: &str, body: &str, origin: Option<&str>) -> (u16, String, Vec<u8>) {
        let headers: Vec<(&str, &str)> = origin.map(|o| ("Origin", o)).into_iter().collect();
        self.post_with(path, body, &headers)
    }

    /// POSTs `body` to `path` with extra `headers`.
    fn post_with(
        &self,
        path: &str,
        body: &str,
        headers: &[(&str, &str)],
    ) -> (u16, String, Vec<u8>) {
        let mut req = self
            .agent
            .post(format!("{}{path}", self.url))
            .header("Content-Type", "application/json");
        for (k, v) in headers {
            req = req.header(*k, *v);
        }
        let mut resp = req.send(body).expect("the server answers");
        let status = resp.status().as_u16();
        let ctype = resp
            .headers()
            .get("content-type")
            .map(|v| v.to_str().unwrap().to_string())
            .unwrap_or_default();
        let mut bytes = Vec::new();
        resp.body_mut()
            .with_config()
            .limit(64 << 20)
            .reader()
            .read_to_end(&mut bytes)
            .unwrap();
        (status, ctype, bytes)
    }

    fn post(&self, path: &str, body: &Value) -> (u16, Value) {
        let (status, ctype, bytes) = self.post_raw(path, &body.to_string(), None);
        assert!(ctype.starts_with("application/json"), "{path}: {ctype}");
        (status, serde_json::from_slice(&bytes).unwrap())
    }

    fn get(&self, path: &str) -> (u16, String) {
        let mut resp = self
            .agent
            .get(format!("{}{path}", self.url))
            .call()
            .expect("the server answers");
        (
            resp.status().as_u16(),
            resp.body_mut().read_to_string().unwrap(),
        )
    }

    /// SIGINT, then the exit status and stderr.
    fn stop(mut self) -> (Option<i32>, String) {
        // SAFETY: kill has no memory-safety preconditions; the pid is our child's.
        assert_eq!(
            unsafe { libc::kill(self.child.id() as i32, libc::SIGINT) },
            0
        );
        let deadline = Instant::now() + Duration::from_secs(20);
        let status = loop {
            if let Some(s) = self.child.try_wait().unwrap() {
                break s;
            }
            assert!(Instant::now() < deadline, "explore did not stop on SIGINT");
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut err = String::new();
        self.child
            .stderr
            .take()
            .unwrap()
            .read_to_string(&mut err)
            .unwrap();
        (status.code(), err)
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn asset(name: &str) -> String {
    format!("{}/assets/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn values(d: &Data) -> Vec<f64> {
    d.values().to_vec()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// `subdiv <command>` from the command line the page shows, run in the
/// repository root: its stdout.
fn run_shown(command: &str) -> String {
    let words: Vec<&str> = command.split(' ').collect();
    assert_eq!(words[0], "subdiv", "{command}");
    assert!(
        !command.contains('\''),
        "these commands need no quoting: {command}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_subdiv"))
        .args(&words[1..])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{command}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// /api/refine equals `subdiv::refine` on the CPU backend, value for value,
/// for each scheme family and for both bundled tables; /api/refine.csv is
/// what the command it shows writes.
#[test]
fn explore_refine_equals_the_library() {
    let s = Server::start();
    let cases: Vec<(Value, Scheme, usize, Boundary, &str, bool)> = vec![
        (
            json!({"scheme": "binary", "m": 1, "n": 0, "mu": "1/10", "levels": 3, "boundary": "trim", "data": "table3"}),
            Scheme::binary(1, 0, 0.1).unwrap(),
            3,
            Boundary::Trim,
            "table3.csv",
            false,
        ),
        (
            json!({"scheme": "binary", "m": "2", "n": "1", "mu": 0.0625, "levels": "4", "boundary": "extrapolate", "data": "table3"}),
            Scheme::binary(2, 1, 1.0 / 16.0).unwrap(),
            4,
            Boundary::Extrapolate,
            "table3.csv",
            false,
        ),
        (
            json!({"scheme": "ternary", "beta0": "113/50", "levels": 2, "boundary": "reflect", "data": "table3"}),
            Scheme::ternary(2.26).unwrap(),
            2,
            Boundary::Reflect,
            "table3.csv",
            false,
        ),
        (
            json!({"scheme": "binary", "m": 1, "n": 1, "mu": "0.15", "levels": 2, "boundary": "extrapolate", "data": "table5"}),
            Scheme::binary(1, 1, 0.15).unwrap(),
            2,
            Boundary::Extrapolate,
            "table5.csv",
            true,
        ),
    ];
    for (view, scheme, levels, boundary, file, grid) in cases {
        let data = subdiv::io::read(Path::new(&asset(file)), grid).unwrap();
        let want = subdiv::refine(
            &Job::new(data.clone(), scheme, levels, boundary),
            Backend::Cpu,
        )
        .unwrap()
        .into_last()
        .unwrap();
        let (status, got) = s.post("/api/refine", &view);
        assert_eq!(status, 200, "{view}: {got}");
        assert_eq!(floats(&got["values"]), values(&want), "{view}");
        assert_eq!(floats(&got["control"]["values"]), values(&data), "{view}");
        assert_eq!(got["grid"], json!(grid));
        // The command shown reproduces the download, byte for byte.
        let command = got["commands"]["refine"].as_str().unwrap();
        let (status, ctype, csv) = s.post_raw("/api/refine.csv", &view.to_string(), None);
        assert_eq!(status, 200);
        assert!(ctype.starts_with("text/csv"));
        assert_eq!(run_shown(command).as_bytes(), &csv[..], "{command}");
        // The .npy download is the library's encoding of the same data.
        let (status, _, npy) = s.post_raw("/api/refine.npy", &view.to_string(), None);
        assert_eq!(status, 200);
        let mut want_npy = Vec::new();
        let fmt = subdiv::io::Format::Npy;
        subdiv::io::encode(&mut want_npy, &want, fmt, Path::new("x.npy")).unwrap();
        assert_eq!(npy, want_npy, "{view}");
    }
    let (code, err) = s.stop();
    assert_eq!(code, Some(0), "{err}");
    assert!(err.contains("stopped"), "{err}");
}

/// /api/analyze is `subdiv::analyze::render`'s JSON for the same
/// parameters, and the command it shows prints that JSON.
#[test]
fn explore_analyze_equals_the_library() {
    let s = Server::start();
    let cases = [
        (
            json!({"scheme": "binary", "m": 1, "n": 0, "mu": "1/10", "levels": 4, "data": "table3"}),
            AnalyzeRequest {
                mu: Some("1/10".into()),
                ..AnalyzeRequest::default()
            },
        ),
        (
            json!({"scheme": "binary", "m": 0, "n": 1, "mu": "3/80", "levels": 3, "data": "table3"}),
            AnalyzeRequest {
                m: 0,
                n: 1,
                mu: Some("3/80".into()),
                ..AnalyzeRequest::default()
            },
        ),
        (
            json!({"scheme": "ternary", "beta0": "6", "levels": 3, "data": "table3"}),
            AnalyzeRequest {
                scheme: Some(subdiv::analyze::SchemeKind::Ternary),
                beta0: 6.0,
                levels: 3,
                ..AnalyzeRequest::default()
            },
        ),
        (
            json!({"scheme": "binary", "m": 1, "n": 1, "mu": "0.15", "levels": 2, "data": "table5"}),
            AnalyzeRequest {
                n: 1,
                mu: Some("0.15".into()),
                grid: true,
                ..AnalyzeRequest::default()
            },
        ),
    ];
    for (view, req) in cases {
        let want = subdiv::analyze::render(&req).unwrap().json;
        let (status, got) = s.post("/api/analyze", &view);
        assert_eq!(status, 200, "{view}: {got}");
        assert_eq!(got["report"], want, "{view}");
        let command = got["command"].as_str().unwrap();
        let printed: Value = serde_json::from_str(&run_shown(command)).unwrap();
        assert_eq!(printed, want, "{command}");
    }
    // A custom mask pasted as JSON: analysed as `--mask` of that file.
    let mask = std::fs::read_to_string(asset("examples/dd.json")).unwrap();
    let (status, got) = s.post(
        "/api/analyze",
        &json!({"scheme": "custom", "mask": mask, "data": "table3"}),
    );
    assert_eq!(status, 200, "{got}");
    let want = subdiv::analyze::render(&AnalyzeRequest {
        mask: Some(asset("examples/dd.json").into()),
        ..AnalyzeRequest::default()
    })
    .unwrap()
    .json;
    assert_eq!(got["report"]["holder"], want["holder"]);
    assert_eq!(got["report"]["continuity"], want["continuity"]);
    assert_eq!(got["report"]["mask"], want["mask"]);
}

/// /api/basis is the scheme refined from a unit impulse: its values sum to
/// r^levels (the sum rules), peak at the impulse for an interpolating
/// scheme, and vanish outside the support.
#[test]
fn explore_basis_is_the_refined_impulse() {
    let s = Server::start();
    let (status, got) = s.post(
        "/api/basis",
        &json!({"scheme": "ternary", "beta0": 6, "levels": 3}),
    );
    assert_eq!(status, 200, "{got}");
    let y = floats(&got["y"]);
    let x = floats(&got["x"]);
    let sum: f64 = y.iter().sum();
    assert!((sum - 27.0).abs() < 1e-9, "{sum}");
    let at0 = x.iter().position(|&v| v.abs() < 1e-12).unwrap();
    assert!((y[at0] - 1.0).abs() < 1e-12, "interpolating: {}", y[at0]);
    assert_eq!(y[0], 0.0);
    assert_eq!(*y.last().unwrap(), 0.0);
}

/// Every hostile request gets a 4xx JSON error naming what is wrong (and
/// the control, where one caused it), and the server keeps serving.
#[test]
fn explore_refuses_hostile_requests() {
    let s = Server::start();
    let ok = json!({"scheme": "binary", "mu": "1/10", "levels": 3, "data": "table3"});
    let bad: Vec<(Value, u16, Option<&str>)> = vec![
        (json!({"levels": 100}), 413, Some("levels")),
        (
            json!({"levels": 16, "boundary": "periodic"}),
            413,
            Some("levels"),
        ),
        (json!({"levels": -1}), 400, Some("levels")),
        (json!({"bogus": 1}), 400, Some("bogus")),
        (json!({"mu": "abc"}), 400, Some("mu")),
        (json!({"mu": "nan"}), 400, Some("mu")),
        (json!({"m": 99}), 400, Some("m")),
        (
            json!({"scheme": "ternary", "beta0": "-1"}),
            400,
            Some("beta0"),
        ),
        (json!({"scheme": "ternary", "mu": "1/10"}), 400, None),
        (
            json!({"scheme": "custom", "mask": "{not json"}),
            400,
            Some("mask"),
        ),
        (
            json!({"scheme": "custom", "mask": "{\"arity\": 2, \"masks\": [{\"lo\": 0, \"coeffs\": [1, 0.5]}]}"}),
            400,
            Some("mask"),
        ),
        (
            json!({"data": "csv", "csv": "0,1\n1,nan\n2,3\n"}),
            400,
            Some("csv"),
        ),
        (json!({"data": "/etc/passwd"}), 400, Some("data")),
        (json!({"boundary": "sideways"}), 400, Some("boundary")),
        (json!({"mu": {"x": 1}}), 400, Some("mu")),
    ];
    for endpoint in ["/api/refine", "/api/analyze", "/api/basis"] {
        for (view, status, field) in &bad {
            let (got, body) = s.post(endpoint, view);
            assert_eq!(got, *status, "{endpoint} {view}: {body}");
            let msg = body["error"].as_str().unwrap();
            assert!(!msg.is_empty() && !msg.contains('\n'), "{msg:?}");
            if let Some(f) = field {
                assert_eq!(body["field"], json!(f), "{endpoint} {view}: {body}");
            }
        }
    }
    // Not JSON; a body over the cap (refused before it is read through).
    let (st, _, _) = s.post_raw("/api/refine", "{", None);
    assert_eq!(st, 400);
    let big = format!(
        "{{\"data\": \"csv\", \"csv\": \"{}\"}}",
        "1,2\\n".repeat(300_000)
    );
    let (st, _, body) = s.post_raw("/api/refine", &big, None);
    assert_eq!(st, 413, "{}", String::from_utf8_lossy(&body));
    // Another origin, a wrong method, no such endpoint.
    let (st, _, _) = s.post_raw("/api/refine", &ok.to_string(), Some("http://example.com"));
    assert_eq!(st, 403);
    let (st, _) = s.get("/api/refine");
    assert_eq!(st, 405);
    let (st, _) = s.get("/etc/passwd");
    assert_eq!(st, 404);
    let (st, _) = s.post("/api/nothing", &ok);
    assert_eq!(st, 404);
    // Another host name (a rebinding DNS name for 127.0.0.1).
    let (st, _, _) = s.post_with("/api/refine", &ok.to_string(), &[("Host", "evil.example")]);
    assert_eq!(st, 403);
    // A client's older analysis, arriving after a newer one, is superseded
    // before any work; the newer one runs.
    let ticket = |seq: &'static str| [("X-Explore-Client", "t1"), ("X-Explore-Seq", seq)];
    let (st, _, body) = s.post_with("/api/analyze", &ok.to_string(), &ticket("2"));
    assert_eq!(st, 200, "{}", String::from_utf8_lossy(&body));
    let (st, _, body) = s.post_with("/api/analyze", &ok.to_string(), &ticket("1"));
    assert_eq!(st, 409, "{}", String::from_utf8_lossy(&body));
    // Still serving.
    let (st, body) = s.post("/api/refine", &ok);
    assert_eq!(st, 200, "{body}");
    let (st, page) = s.get("/");
    assert_eq!(st, 200);
    assert!(page.contains("subdiv explore"));
    let (code, err) = s.stop();
    assert_eq!(code, Some(0), "{err}");
}

/// The page and its assets come from the binary; a surface picture is a
/// PNG when an adapter opens and a 503 that says so when none does.
#[test]
fn explore_serves_the_embedded_page_and_surfaces() {
    let s = Server::start();
    for (path, needle) in [
        ("/", "<canvas id=\"curve\""),
        ("/app.js", "AbortController"),
        ("/style.css", ".panel"),
        ("/api/limits", "max_body_bytes"),
    ] {
        let (st, body) = s.get(path);
        assert_eq!(st, 200, "{path}");
        assert!(body.contains(needle), "{path}");
    }
    let view = json!({"scheme": "binary", "m": 1, "n": 1, "mu": "0.15", "levels": 2, "boundary": "extrapolate", "data": "table5"});
    let (st, ctype, body) = s.post_raw("/api/surface.png", &view.to_string(), None);
    match st {
        200 => {
            assert_eq!(ctype, "image/png");
            assert!(body.starts_with(b"\x89PNG"));
        }
        503 => {
            let v: Value = serde_json::from_slice(&body).unwrap();
            assert!(
                v["error"].as_str().unwrap().contains("no surface picture"),
                "{v}"
            );
        }
        _ => panic!("surface: {st} {}", String::from_utf8_lossy(&body)),
    }
    // A curve view has no surface.
    let (st, _) = s.post("/api/surface.png", &json!({"data": "table3"}));
    assert_eq!(st, 400);
}

/// /api/claims gives the bundled claims that name the view's parameters,
/// each exactly as `subdiv analyze --paper` reports it.
#[test]
fn explore_claims_are_the_papers_verdicts() {
    let s = Server::start();
    let view = json!({"scheme": "binary", "m": 1, "n": 0, "mu": "0.1"});
    let got = loop {
        let (status, got) = s.post("/api/claims", &view);
        if status != 503 {
            assert_eq!(status, 200, "{got}");
            break got;
        }
        std::thread::sleep(Duration::from_millis(200));
    };
    let want = subdiv::analyze::render(&AnalyzeRequest {
        paper: Some("000".into()),
        ..AnalyzeRequest::default()
    })
    .unwrap()
    .json;
    let ids: Vec<&str> = got["claims"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["id"].as_str().unwrap())
        .collect();
    // P(1,0,1/10): in Theorem 2.1's and Table 1's μ ranges for m = 1, n = 0,
    // and in Theorem 2.5's [0.1, 0.9]; not Table 2's μ = 0.0625.
    for id in ["thm-2.1", "table1-n0-C2", "thm-2.5", "thm-3.1-C2"] {
        assert!(ids.contains(&id), "{id} not in {ids:?}");
    }
    assert!(!ids.contains(&"table2-n0"), "{ids:?}");
    assert!(!ids.iter().any(|i| i.starts_with("table1-n1")), "{ids:?}");
    for c in got["claims"].as_array().unwrap() {
        let w = want["claims"]
            .as_array()
            .unwrap()
            .iter()
            .find(|x| x["id"] == c["id"])
            .unwrap();
        assert_eq!(c, w);
    }
    // A custom mask names no paper's parameters.
    let (status, got) = s.post(
        "/api/claims",
        &json!({"scheme": "custom", "mask": std::fs::read_to_string(asset("examples/dd.json")).unwrap()}),
    );
    assert_eq!(status, 200);
    assert_eq!(got["claims"], json!([]));
}
