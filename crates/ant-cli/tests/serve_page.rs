//! The page of `antcov serve` (`GET /`) driven in a real headless Chromium over the
//! DevTools protocol: it loads, shows the picture and the status, and its controls reach
//! the API (pause, step, a refused fault shown with the API's message); with a token it
//! asks for it and sends it in a header, never in a URL. Both servers bind loopback; the
//! browser's profile and the screenshot go to temporary directories. Every wait is on a
//! condition with a deadline.
//!
//! Where no Chromium is found (`chromium`, `chromium-browser`, `google-chrome` on PATH, or
//! the program `ANTCOV_CHROMIUM` names) the tests pass without running and say so on
//! stderr, past the test harness's capture, in a line `scripts/test` counts (unless
//! `ANTCOV_CHROMIUM_REQUIRED=1`, as `.ci/run` sets: then they fail).

use std::io::{BufRead as _, BufReader, Write as _};
use std::net::TcpStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use base64::Engine as _;
use serde_json::{Value, json};

/// How long any one wait may take.
const DEADLINE: Duration = Duration::from_secs(60);

/// A process killed (and reaped) when the test ends.
struct Killed(Child);

impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// Says on the real stderr (not the captured one) what happened to the browser tests.
fn say(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "antcov-page-test: {line}");
}

/// The Chromium to drive, if any.
fn chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("ANTCOV_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
        .find(|p| p.is_file())
}

/// A running `antcov serve` on ephemeral loopback ports.
struct Server {
    _child: Killed,
    http: String,
}

fn serve(args: &[&str], envs: &[(&str, &str)]) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .arg("serve")
        .args(args)
        .args(["--port", "0", "--ws-port", "0"])
        .env_remove("ANTCOV_TOKEN")
        .envs(envs.iter().copied())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("antcov serve starts");
    let stdout = child.stdout.take().expect("stdout");
    let child = Killed(child);
    let mut lines = BufReader::new(stdout).lines();
    let http = loop {
        let line = lines
            .next()
            .expect("the server says where it listens")
            .expect("a line");
        if let Some(rest) = line.strip_prefix("listening ") {
            break rest
                .split_whitespace()
                .find_map(|w| w.strip_prefix("http="))
                .expect("an http= address")
                .to_owned();
        }
    };
    // The rest of its output is not needed; reading it keeps the pipe from filling.
    std::thread::spawn(move || lines.for_each(drop));
    Server {
        _child: child,
        http,
    }
}

/// The status code and JSON of a request to the server (`body` `None`: a GET).
fn call(server: &Server, path: &str, body: Option<&Value>, token: Option<&str>) -> (u16, Value) {
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(DEADLINE))
        .build()
        .into();
    let url = format!("{}{path}", server.http);
    let auth = token.map(|t| format!("Bearer {t}"));
    let mut response = match body {
        None => {
            let mut r = agent.get(&url);
            if let Some(a) = &auth {
                r = r.header("Authorization", a);
            }
            r.call()
        }
        Some(b) => {
            let mut r = agent.post(&url).header("Content-Type", "application/json");
            if let Some(a) = &auth {
                r = r.header("Authorization", a);
            }
            r.send(b.to_string())
        }
    }
    .expect("the server answers");
    let code = response.status().as_u16();
    let text = response.body_mut().read_to_string().expect("a body");
    (
        code,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

fn status(server: &Server) -> Value {
    let (code, s) = call(server, "/status", None, None);
    assert_eq!(code, 200, "{s}");
    s
}

/// A headless Chromium with one page, spoken to over the DevTools protocol.
struct Browser {
    _child: Killed,
    _profile: tempfile::TempDir,
    page: tungstenite::WebSocket<TcpStream>,
    next_id: u64,
}

impl Browser {
    fn launch(program: &Path) -> Self {
        let profile = tempfile::tempdir().expect("a profile directory");
        let mut child = Command::new(program)
            .args([
                "--headless",
                "--disable-gpu",
                "--no-first-run",
                "--no-default-browser-check",
                "--disable-extensions",
                "--disable-background-networking",
                "--disable-sync",
                "--hide-scrollbars",
                "--window-size=1300,900",
                "--remote-debugging-address=127.0.0.1",
                "--remote-debugging-port=0",
            ])
            .arg(format!("--user-data-dir={}", profile.path().display()))
            // Chromium keeps its crash database and caches under HOME and the XDG
            // directories, whatever the profile: keep them in the temporary one too.
            .env("HOME", profile.path())
            .env("XDG_CONFIG_HOME", profile.path())
            .env("XDG_CACHE_HOME", profile.path())
            // Chromium's sandbox refuses to start as root, as in CI containers.
            .args(is_root().then_some("--no-sandbox"))
            .arg("about:blank")
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("Chromium starts");
        let stderr = child.stderr.take().expect("stderr");
        let child = Killed(child);
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines().map_while(Result::ok) {
                if let Some(url) = line.strip_prefix("DevTools listening on ") {
                    let _ = tx.send(url.trim().to_owned());
                }
            }
        });
        let browser_url = rx
            .recv_timeout(DEADLINE)
            .expect("Chromium prints its DevTools address");
        // ws://127.0.0.1:PORT/devtools/browser/ID: the page's endpoint is on the same port.
        let port = browser_url
            .trim_start_matches("ws://")
            .split('/')
            .next()
            .expect("host:port")
            .to_owned();
        let mut browser = connect(&browser_url);
        let mut next_id = 1;
        let target = send(
            &mut browser,
            &mut next_id,
            "Target.createTarget",
            json!({"url": "about:blank"}),
        );
        let id = target["targetId"].as_str().expect("a target id");
        let page = connect(&format!("ws://{port}/devtools/page/{id}"));
        let mut b = Self {
            _child: child,
            _profile: profile,
            page,
            next_id,
        };
        b.call("Page.enable", json!({}));
        // The window's size less the browser's own frame varies by version: fix the
        // viewport.
        b.call(
            "Emulation.setDeviceMetricsOverride",
            json!({"width": 1300, "height": 900, "deviceScaleFactor": 1, "mobile": false}),
        );
        b.call("Runtime.enable", json!({}));
        b
    }

    fn call(&mut self, method: &str, params: Value) -> Value {
        send(&mut self.page, &mut self.next_id, method, params)
    }

    /// Navigates to `url` and waits for its document to load.
    fn open(&mut self, url: &str) {
        self.call("Page.navigate", json!({"url": url}));
        self.wait_for("document.readyState === 'complete' && location.href.startsWith('http')");
    }

    /// The value of a script expression in the page (promises awaited).
    fn eval(&mut self, expression: &str) -> Value {
        let r = self.call(
            "Runtime.evaluate",
            json!({"expression": expression, "returnByValue": true, "awaitPromise": true}),
        );
        assert!(
            r.get("exceptionDetails").is_none(),
            "{expression}: {}",
            r["exceptionDetails"]
        );
        r["result"]["value"].clone()
    }

    /// Waits until `condition` (a script expression) is true in the page.
    fn wait_for(&mut self, condition: &str) {
        let deadline = Instant::now() + DEADLINE;
        loop {
            if self.eval(&format!("Boolean({condition})")) == json!(true) {
                return;
            }
            assert!(
                Instant::now() < deadline,
                "the page never got to {condition}; it shows: {}",
                self.eval("document.body ? document.body.innerText : ''")
            );
            // The page changes at its own pace (polls of 0.5 s and 2 s); look again soon.
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn text(&mut self, id: &str) -> String {
        let v = self.eval(&format!("document.getElementById('{id}').textContent"));
        v.as_str().unwrap_or_default().to_owned()
    }

    fn set(&mut self, id: &str, value: &str) {
        let v = serde_json::to_string(value).expect("a JSON string");
        self.eval(&format!("document.getElementById('{id}').value = {v}"));
    }

    fn click(&mut self, id: &str) {
        self.eval(&format!("document.getElementById('{id}').click()"));
    }

    /// Clicks control `id` and waits for its answer in the message line.
    fn click_and_wait(&mut self, id: &str) -> String {
        self.eval("document.getElementById('message').textContent = ''");
        self.click(id);
        self.wait_for(&format!(
            "document.getElementById('message').textContent !== '' && \
             !document.getElementById('{id}').disabled"
        ));
        self.text("message")
    }

    fn screenshot(&mut self) -> Vec<u8> {
        let r = self.call("Page.captureScreenshot", json!({"format": "png"}));
        base64::engine::general_purpose::STANDARD
            .decode(r["data"].as_str().expect("the screenshot's data"))
            .expect("base64")
    }
}

fn is_root() -> bool {
    // The effective uid, from the kernel's own view of this process.
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find_map(|l| l.strip_prefix("Uid:"))
                .and_then(|l| l.split_whitespace().nth(1).map(|u| u == "0"))
        })
        .unwrap_or(false)
}

fn connect(url: &str) -> tungstenite::WebSocket<TcpStream> {
    let addr = url
        .trim_start_matches("ws://")
        .split('/')
        .next()
        .expect("host:port");
    let stream = TcpStream::connect(addr).expect("the DevTools port");
    stream
        .set_read_timeout(Some(DEADLINE))
        .expect("a read timeout");
    let (ws, _) = tungstenite::client(url, stream).expect("a DevTools handshake");
    ws
}

/// One DevTools call: its result, events before it skipped.
fn send(
    ws: &mut tungstenite::WebSocket<TcpStream>,
    next_id: &mut u64,
    method: &str,
    params: Value,
) -> Value {
    let id = *next_id;
    *next_id += 1;
    ws.send(tungstenite::Message::text(
        json!({"id": id, "method": method, "params": params}).to_string(),
    ))
    .expect("a DevTools request sent");
    let deadline = Instant::now() + DEADLINE;
    loop {
        assert!(Instant::now() < deadline, "{method}: no answer");
        let msg = ws.read().expect("a DevTools message");
        let tungstenite::Message::Text(text) = msg else {
            continue;
        };
        let v: Value = serde_json::from_str(&text).expect("DevTools JSON");
        if v["id"] == id {
            assert!(v.get("error").is_none(), "{method}: {}", v["error"]);
            return v["result"].clone();
        }
    }
}

/// The number of distinct colours of a PNG, and its size.
fn colours(png_bytes: &[u8]) -> (usize, u32, u32) {
    let decoder = png::Decoder::new(std::io::Cursor::new(png_bytes));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).expect("a frame");
    let px = info.color_type.samples();
    let set: std::collections::HashSet<&[u8]> =
        buf[..info.buffer_size()].chunks_exact(px).collect();
    (set.len(), info.width, info.height)
}

/// The Chromium to drive, or `None` (said on stderr) to skip; `ANTCOV_CHROMIUM_REQUIRED=1`
/// (as CI sets) makes a missing one a failure instead.
fn skip_without_chromium(test: &str) -> Option<PathBuf> {
    let found = chromium();
    match &found {
        Some(p) => say(&format!("{test}: ran in {}", p.display())),
        None => {
            assert!(
                std::env::var_os("ANTCOV_CHROMIUM_REQUIRED").is_none_or(|v| v != "1"),
                "{test}: ANTCOV_CHROMIUM_REQUIRED=1 but no Chromium on PATH (chromium, \
                 chromium-browser, google-chrome) and no ANTCOV_CHROMIUM"
            );
            say(&format!(
                "{test}: SKIPPED: no Chromium on PATH (install Debian's chromium, or set \
                 ANTCOV_CHROMIUM)"
            ));
        }
    }
    found
}

#[test]
fn the_page_shows_the_run_and_its_controls_reach_the_api() {
    let Some(program) = skip_without_chromium("the page in Chromium") else {
        return;
    };
    let server = serve(&["factory-25x25", "--robots", "6", "--speed", "20"], &[]);
    let mut b = Browser::launch(&program);
    b.open(&format!("{}/", server.http));

    // The first picture and the status.
    b.wait_for("Number(document.body.dataset.frames) >= 1");
    b.wait_for("document.getElementById('st-steps').textContent !== '–'");
    assert_eq!(b.text("st-robots"), "6 (0 failed, 0 stuck)");
    assert_eq!(b.text("st-recording"), "not recorded");

    // Pause: the page says so and so does the API.
    let said = b.click_and_wait("pause");
    assert!(said.starts_with("paused at "), "{said}");
    let before = status(&server);
    assert_eq!(before["paused"], true, "{before}");
    b.wait_for("document.getElementById('state').textContent === 'paused'");

    // Step 100: the run is 100 steps (and 100 steps' time) on.
    b.set("step-n", "100");
    let said = b.click_and_wait("step");
    assert!(said.starts_with("stepped to "), "{said}");
    let after = status(&server);
    let steps = |s: &Value| s["steps"].as_u64().expect("steps");
    let time = |s: &Value| s["time"].as_f64().expect("time");
    assert_eq!(steps(&after), steps(&before) + 100, "{before} {after}");
    let dt = time(&before) / steps(&before) as f64;
    assert!(
        (time(&after) - time(&before) - 100.0 * dt).abs() < 1e-6,
        "{before} {after}"
    );
    let shown = steps(&after).to_string();
    b.wait_for(&format!(
        "document.getElementById('st-steps').textContent === '{shown}'"
    ));

    // A fault on a robot that does not exist: the page shows the API's own refusal.
    b.set("fault-kind", "kidnap");
    b.set("fault-robot", "999");
    let said = b.click_and_wait("inject");
    let (code, refusal) = call(
        &server,
        "/commands",
        Some(&json!({"command": "inject_fault",
                     "fault": {"kind": "kidnap", "robot": 999, "distance": 2}})),
        None,
    );
    assert_eq!(code, 422, "{refusal}");
    let error = refusal["error"].as_str().expect("an error");
    assert!(error.contains("999"), "{error}");
    assert_eq!(said, format!("POST /commands: 422: {error}"));
    assert_eq!(
        b.eval("document.getElementById('message').classList.contains('error')"),
        json!(true)
    );
    // A bad step count too, refused before it reaches the run.
    b.set("step-n", "0");
    let said = b.click_and_wait("step");
    assert!(
        said.starts_with("POST /step: 400: steps 0 is out of range"),
        "{said}"
    );
    assert_eq!(steps(&status(&server)), steps(&after));

    // A good fault and a new robot go through, and resume runs again.
    b.set("fault-robot", "2");
    let said = b.click_and_wait("inject");
    assert!(said.contains("inject_fault applied"), "{said}");
    let said = b.click_and_wait("add-robot");
    assert!(said.contains("add_robot robot_added 6"), "{said}");
    b.wait_for("document.getElementById('st-robots').textContent.startsWith('7 ')");
    b.set("remove-id", "6");
    let said = b.click_and_wait("remove-robot");
    assert!(said.contains("remove_robot done"), "{said}");
    b.wait_for("document.getElementById('st-robots').textContent.startsWith('6 ')");
    let said = b.click_and_wait("resume");
    assert!(said.starts_with("resumed at "), "{said}");
    assert_eq!(status(&server)["paused"], false);

    // A screenshot that shows something: the picture, the text and the controls.
    let shot = b.screenshot();
    let dir = tempfile::tempdir().expect("a temporary directory");
    let file = dir.path().join("serve-page.png");
    std::fs::write(&file, &shot).expect("the screenshot written");
    let (n, w, h) = colours(&std::fs::read(&file).expect("the screenshot read"));
    assert_eq!((w, h), (1300, 900));
    assert!(n > 100, "the screenshot has {n} colours: blank?");
}

#[test]
fn with_a_token_the_page_asks_for_it_and_keeps_it_out_of_urls() {
    let Some(program) = skip_without_chromium("the page with a token in Chromium") else {
        return;
    };
    let token = "page-test-token-0123456789";
    let server = serve(
        &["factory-25x25", "--robots", "3", "--speed", "5"],
        &[("ANTCOV_TOKEN", token)],
    );
    let mut b = Browser::launch(&program);
    b.open(&format!("{}/", server.http));
    // The status is open, the picture is not: the page asks for the token.
    b.wait_for("document.getElementById('st-steps').textContent !== '–'");
    b.wait_for("!document.getElementById('token-form').hidden");
    assert_eq!(
        b.eval("document.body.dataset.frames === undefined"),
        json!(true)
    );
    let said = b.click_and_wait("pause");
    assert!(
        said.contains("401") && said.contains("access token"),
        "{said}"
    );
    assert_eq!(status(&server)["paused"], false);

    b.set("token", token);
    b.eval("document.getElementById('token-form').requestSubmit()");
    b.wait_for("Number(document.body.dataset.frames) >= 1");
    assert_eq!(
        b.eval("document.getElementById('token-form').hidden"),
        json!(true)
    );
    let said = b.click_and_wait("pause");
    assert!(said.starts_with("paused at "), "{said}");
    assert_eq!(status(&server)["paused"], true);

    // Every URL the page loaded or asked for, and its own address: no token in any.
    let urls =
        b.eval("[location.href, ...performance.getEntriesByType('resource').map((e) => e.name)]");
    let urls = urls.as_array().expect("a list");
    assert!(urls.len() >= 4, "{urls:?}");
    for u in urls {
        assert!(!u.as_str().unwrap_or_default().contains(token), "{u}");
    }
}
