//! What the server tests share: `antcov serve` as a child process on ephemeral loopback
//! ports, HTTP calls against it, and scratch directories. Each server module uses some of it.
#![allow(dead_code)]

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::{Value, json};

/// A running server, killed if the test ends without stopping it.
pub struct Server {
    pub child: Child,
    pub http: String,
    pub ws: String,
    pub stdout: BufReader<std::process::ChildStdout>,
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `antcov serve` with `args` (ports are chosen by the system) and waits for the
/// line that says where it listens.
pub fn serve(args: &[&str], envs: &[(&str, &str)]) -> Server {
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
    let mut stdout = BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    for _ in 0..10 {
        line.clear();
        assert!(
            stdout.read_line(&mut line).expect("a line") > 0,
            "the server exited"
        );
        if line.starts_with("listening") {
            break;
        }
    }
    let field = |key: &str| {
        line.split_whitespace()
            .find_map(|w| w.strip_prefix(key))
            .unwrap_or_else(|| panic!("no {key} in {line:?}"))
            .to_owned()
    };
    Server {
        http: field("http="),
        ws: field("ws="),
        child,
        stdout,
    }
}

pub fn agent() -> ureq::Agent {
    ureq::Agent::config_builder()
        .http_status_as_error(false)
        .timeout_global(Some(Duration::from_secs(60)))
        .build()
        .into()
}

/// The status code and JSON body of a request (`body` = `None`: a GET).
pub fn call(server: &Server, path: &str, body: Option<&str>, token: Option<&str>) -> (u16, Value) {
    let url = format!("{}{path}", server.http);
    let a = agent();
    let mut response = match body {
        None => {
            let mut r = a.get(&url);
            if let Some(t) = token {
                r = r.header("Authorization", &format!("Bearer {t}"));
            }
            r.call()
        }
        Some(b) => {
            let mut r = a.post(&url).header("Content-Type", "application/json");
            if let Some(t) = token {
                r = r.header("Authorization", &format!("Bearer {t}"));
            }
            r.send(b)
        }
    }
    .expect("the server answers");
    let status = response.status().as_u16();
    let text = response
        .body_mut()
        .read_to_string()
        .expect("a readable body");
    (
        status,
        serde_json::from_str(&text).unwrap_or(Value::String(text)),
    )
}

pub fn get(server: &Server, path: &str) -> Value {
    let (code, body) = call(server, path, None, None);
    assert_eq!(code, 200, "GET {path}: {body}");
    body
}

pub fn post(server: &Server, path: &str, body: &str) -> Value {
    let (code, v) = call(server, path, Some(body), None);
    assert_eq!(code, 200, "POST {path} {body}: {v}");
    v
}

/// The status code and error of a request that must be refused.
pub fn refused(server: &Server, path: &str, body: Option<&str>) -> (u16, String) {
    let (code, v) = call(server, path, body, None);
    assert!((400..500).contains(&code), "{path} {body:?}: {code} {v}");
    (code, v["error"].as_str().unwrap_or_default().to_owned())
}

/// The JSON of a command that kidnaps `robot` `distance` metres.
pub fn kidnap(robot: u32, distance: f64) -> String {
    json!({"command": "inject_fault",
           "fault": {"kind": "kidnap", "robot": robot, "distance": distance}})
    .to_string()
}

/// `antcov` run to its end with `args`.
pub fn antcov(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(args)
        .output()
        .expect("antcov runs")
}

/// A fresh scratch directory `name` under the system's temporary directory.
pub fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("antcov-serve-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a scratch directory");
    d
}

/// `p` as text.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 path")
}
