//! `antcov serve` as a real process on ephemeral loopback ports: the HTTP API, the
//! access token, the Foxglove WebSocket stream, signals and the recording it leaves.
//! Every wait is bounded by a deadline.

use std::io::Read;
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use foxglove::Decode as _;
use foxglove::messages::FrameTransforms;
use serde_json::{Value, json};

use crate::support::*;

fn pose(status: &Value, robot: u64) -> (f64, f64) {
    let r = status["robots"]
        .as_array()
        .expect("robots")
        .iter()
        .find(|r| r["id"] == robot)
        .expect("the robot");
    (r["x"].as_f64().unwrap(), r["y"].as_f64().unwrap())
}

#[test]
fn the_api_reports_applies_commands_and_refuses_bad_requests() {
    let server = serve(&["arena-2x2.5", "--robots", "2", "--paused"], &[]);
    let health = get(&server, "/health");
    assert_eq!(health["ok"], true);
    let before = get(&server, "/status");
    assert_eq!(before["paused"], true);
    assert_eq!(before["robots"].as_array().unwrap().len(), 2);

    // A kidnap moves the robot by its distance, and the status shows it at once.
    let applied = post(&server, "/commands", &kidnap(0, 0.5));
    assert_eq!(applied["applied"][0]["result"], "applied", "{applied}");
    let after = get(&server, "/status");
    let ((x0, y0), (x1, y1)) = (pose(&before, 0), pose(&after, 0));
    let moved = ((x1 - x0).powi(2) + (y1 - y0).powi(2)).sqrt();
    assert!((moved - 0.5).abs() < 1e-6, "moved {moved} m");

    // Single steps while paused.
    let stepped = post(&server, "/step", r#"{"steps": 30}"#);
    assert_eq!(stepped["steps"], 30);

    // Bad requests are refused with the field and range, and the server goes on.
    let (code, e) = refused(&server, "/commands", Some("{not json"));
    assert_eq!(code, 400);
    assert!(e.contains("not JSON"), "{e}");
    let (code, e) = refused(&server, "/commands", Some(r#"{"command": "teleport"}"#));
    assert_eq!(code, 400);
    assert!(e.contains("unknown variant `teleport`"), "{e}");
    let (code, e) = refused(&server, "/commands", Some(&kidnap(0, 1e9)));
    assert_eq!(code, 422);
    assert!(e.contains("distance"), "{e}");
    let (code, e) = refused(
        &server,
        "/commands",
        Some(r#"{"command": "remove_robot", "robot": 99}"#),
    );
    assert_eq!(code, 422);
    assert!(e.contains("robot = 99") && e.contains("0, 1"), "{e}");
    let (code, e) = refused(
        &server,
        "/commands",
        Some(r#"{"command": "set_speed_factor", "factor": -1}"#),
    );
    assert_eq!(code, 422);
    assert!(e.contains("factor"), "{e}");
    let big = format!("[{}]", vec![kidnap(0, 0.1); 2000].join(","));
    assert_eq!(refused(&server, "/commands", Some(&big)).0, 413);
    let many = format!("[{}]", vec![kidnap(0, 0.1); 101].join(","));
    let (code, e) = refused(&server, "/commands", Some(&many));
    assert_eq!(code, 400);
    assert!(e.contains("1 to 100"), "{e}");
    let (_, e) = refused(&server, "/step", Some(r#"{"steps": 0}"#));
    assert!(e.contains("1 to 100000"), "{e}");
    let (_, e) = refused(&server, "/step", Some(r#"{"stepz": 3}"#));
    assert!(e.contains("stepz"), "{e}");
    let (_, e) = refused(&server, "/speed", Some(r#"{"rate": 0}"#));
    assert!(e.contains("0.001 to 100000"), "{e}");
    let (_, e) = refused(&server, "/events?limit=0", None);
    assert!(e.contains("1 to 1000"), "{e}");
    let (_, e) = refused(&server, "/events?since=soon", None);
    assert!(e.contains("since"), "{e}");
    assert_eq!(refused(&server, "/nowhere", None).0, 404);
    assert_eq!(call(&server, "/commands", None, None).0, 405);
    // Only the kidnap was applied: the refused ones left nothing behind.
    let events = get(&server, "/events?since=0&limit=1000");
    let commands = events["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "command")
        .count();
    assert_eq!(commands, 1, "{events}");
    let later = get(&server, &format!("/events?since={}", events["next"]));
    assert_eq!(later["events"].as_array().unwrap().len(), 0);

    // Running again: stepping is refused, the rate can change.
    post(&server, "/resume", "");
    let (code, _) = refused(&server, "/step", Some(r#"{"steps": 1}"#));
    assert_eq!(code, 409);
    let fast = post(&server, "/speed", r#"{"rate": "max"}"#);
    assert_eq!(fast["rate"], "max");

    // Snapshots.
    let url = format!("{}/snapshot/trail.png", server.http);
    let mut png = Vec::new();
    agent()
        .get(&url)
        .call()
        .expect("a picture")
        .body_mut()
        .as_reader()
        .read_to_end(&mut png)
        .unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let state = get(&server, "/snapshot/state.json");
    assert_eq!(state["scenario"]["schema"], 1);
    assert_eq!(state["commands"].as_array().unwrap().len(), 1);
    assert_eq!(get(&server, "/health")["ok"], true);
}

#[test]
fn a_token_guards_control_and_an_open_bind_needs_one() {
    let token = "a-token-of-twenty-chars";
    let server = serve(&["arena-2x2.5", "--paused"], &[("ANTCOV_TOKEN", token)]);
    // The status stays open; control and the other reads need the token.
    assert_eq!(call(&server, "/status", None, None).0, 200);
    assert_eq!(call(&server, "/health", None, None).0, 200);
    for (path, body) in [
        ("/commands", Some(kidnap(0, 0.2))),
        ("/pause", Some(String::new())),
        ("/snapshot/state.json", None),
        ("/events", None),
    ] {
        let (code, v) = call(&server, path, body.as_deref(), None);
        assert_eq!(code, 401, "{path}: {v}");
        let (code, _) = call(
            &server,
            path,
            body.as_deref(),
            Some("a-wrong-token-of-twenty"),
        );
        assert_eq!(code, 401, "{path} with a wrong token");
        let (code, v) = call(&server, path, body.as_deref(), Some(token));
        assert_eq!(code, 200, "{path} with the token: {v}");
    }
    drop(server);

    // Any address but loopback is refused without a token, before anything listens.
    let out = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(["serve", "arena-2x2.5", "--bind", "0.0.0.0", "--port", "0"])
        .env_remove("ANTCOV_TOKEN")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--bind 0.0.0.0") && err.contains("token"),
        "{err}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_antcov"))
        .args(["serve", "arena-2x2.5", "--port", "0"])
        .env("ANTCOV_TOKEN", "short")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

/// A WebSocket client speaking the Foxglove protocol.
type Ws = tungstenite::WebSocket<TcpStream>;

fn connect(server: &Server) -> Ws {
    use tungstenite::client::IntoClientRequest as _;
    let addr = server.ws.trim_start_matches("ws://");
    let stream = TcpStream::connect(addr).expect("the WebSocket port");
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .unwrap();
    let mut request = server.ws.as_str().into_client_request().unwrap();
    request
        .headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (ws, response) = tungstenite::client(request, stream).expect("a handshake");
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        "foxglove.sdk.v1"
    );
    ws
}

/// Subscribes to every one of `topics` the server advertises.
fn subscribe_all(ws: &mut Ws, topics: &[&str]) {
    let subs: Vec<Value> = advertised(ws, topics)
        .iter()
        .enumerate()
        .map(|(i, id)| json!({"id": i, "channelId": id}))
        .collect();
    ws.send(tungstenite::Message::text(
        json!({"op": "subscribe", "subscriptions": subs}).to_string(),
    ))
    .unwrap();
}

/// Reads text messages until the channels `topics` are advertised; their ids come back.
fn advertised(ws: &mut Ws, topics: &[&str]) -> Vec<u64> {
    let mut ids = vec![None; topics.len()];
    let deadline = Instant::now() + Duration::from_secs(20);
    while ids.iter().any(Option::is_none) {
        assert!(
            Instant::now() < deadline,
            "not all of {topics:?} advertised"
        );
        let msg = ws.read().expect("a message");
        let Ok(text) = msg.to_text() else { continue };
        let v: Value = serde_json::from_str(text).unwrap_or_default();
        if v["op"] == "advertise" {
            for c in v["channels"].as_array().unwrap() {
                if let Some(i) = topics.iter().position(|t| c["topic"] == *t) {
                    ids[i] = c["id"].as_u64();
                }
            }
        }
    }
    ids.into_iter().map(Option::unwrap).collect()
}

#[test]
fn the_websocket_streams_the_topics_and_clients_come_and_go() {
    let server = serve(&["arena-2x2.5", "--robots", "2", "--speed", "5"], &[]);
    let mut ws = connect(&server);
    let ids = advertised(&mut ws, &["/tf", "/antcov/events"]);
    let subscribe = json!({"op": "subscribe", "subscriptions": [
        {"id": 1, "channelId": ids[0]}, {"id": 2, "channelId": ids[1]}]});
    ws.send(tungstenite::Message::text(subscribe.to_string()))
        .unwrap();
    post(&server, "/pause", "");
    post(&server, "/commands", &kidnap(1, 0.4));
    let status = get(&server, "/status");
    let (kx, ky) = pose(&status, 1);
    post(&server, "/resume", "");

    // Binary frames: opcode 1, subscription id (u32), log time (u64), payload.
    let (mut saw_kidnap, mut saw_pose) = (false, false);
    let deadline = Instant::now() + Duration::from_secs(30);
    while !(saw_kidnap && saw_pose) {
        assert!(
            Instant::now() < deadline,
            "kidnap {saw_kidnap}, pose {saw_pose}"
        );
        let msg = ws.read().expect("a message");
        let tungstenite::Message::Binary(b) = msg else {
            continue;
        };
        if b.len() < 13 || b[0] != 1 {
            continue;
        }
        let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
        let payload = &b[13..];
        if sub == 2 {
            let e: Value = serde_json::from_slice(payload).unwrap();
            if e["kind"] == "fault" && e["effect"]["effect"] == "kidnapped" {
                assert_eq!(e["effect"]["robot"], 1);
                let to = &e["effect"]["to"];
                assert!((to["x"].as_f64().unwrap() - kx).abs() < 1e-9);
                assert!((to["y"].as_f64().unwrap() - ky).abs() < 1e-9);
                saw_kidnap = true;
            }
        } else if sub == 1 && saw_kidnap && !saw_pose {
            // The first poses after the kidnap are near where it put the robot.
            let tf = FrameTransforms::decode(payload).expect("FrameTransforms");
            let t = tf
                .transforms
                .iter()
                .find(|t| t.child_frame_id == "robot_1")
                .expect("robot_1's transform");
            let p = t.translation.as_ref().unwrap();
            let off = ((p.x - kx).powi(2) + (p.y - ky).powi(2)).sqrt();
            assert!(
                off < 0.2,
                "robot_1 at ({}, {}), kidnapped to ({kx}, {ky})",
                p.x,
                p.y
            );
            saw_pose = true;
        }
    }
    drop(ws);

    // Clients connect and drop, over and over; the server stays up and counts them.
    for _ in 0..20 {
        let mut c = connect(&server);
        let _ = c.read();
        drop(c);
    }
    let deadline = Instant::now() + Duration::from_secs(20);
    while get(&server, "/status")["clients"] != 0 {
        assert!(Instant::now() < deadline, "clients never left");
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_eq!(get(&server, "/health")["ok"], true);
}

#[test]
fn sigint_closes_the_recording_and_every_file_replays() {
    let d = dir("record");
    let rec = d.join("rec");
    let mut server = serve(
        &[
            "arena-2x2.5",
            "--robots",
            "2",
            "--speed",
            "max",
            "--record",
            s(&rec),
            "--rotate-every",
            "60",
        ],
        &[],
    );
    let wait_until = |server: &Server, t: f64| {
        let deadline = Instant::now() + Duration::from_secs(60);
        while get(server, "/status")["time"].as_f64().unwrap() < t {
            assert!(Instant::now() < deadline, "the run never reached {t} s");
            std::thread::sleep(Duration::from_millis(20));
        }
    };
    wait_until(&server, 30.0);
    post(&server, "/commands", r#"{"command": "add_robot"}"#);
    post(&server, "/commands", &kidnap(0, 0.3));
    wait_until(&server, 100.0);
    post(
        &server,
        "/commands",
        r#"[{"command": "set_speed_factor", "factor": 0.6}, {"command": "remove_robot", "robot": 1}]"#,
    );
    post(
        &server,
        "/commands",
        r#"{"command": "schedule_fault", "fault": {"kind": "erase", "at": {"time": 200}, "count": 2, "width": 0.5, "height": 0.5}}"#,
    );
    wait_until(&server, 260.0);
    let status = Command::new("kill")
        .args(["-INT", &server.child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = server.child.wait().expect("the server exits");
    assert_eq!(code.code(), Some(0));
    let mut rest = String::new();
    server.stdout.read_to_string(&mut rest).unwrap();
    assert!(rest.contains("stopped (interrupted)"), "{rest}");

    let mut files: Vec<PathBuf> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 4, "{files:?}");
    assert!(
        files
            .iter()
            .all(|f| f.extension().is_some_and(|x| x == "mcap")),
        "a temporary file is left: {files:?}"
    );
    for f in &files {
        let out = antcov(&["replay", s(f), "--verify"]);
        assert!(
            out.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    // A second server refuses to overwrite the recording.
    let out = antcov(&["serve", "arena-2x2.5", "--record", s(&rec), "--port", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
}

fn rss_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// Memory stays flat over simulated hours with a client attached (scaled down: the full
/// soak is the README's).
#[test]
fn memory_stays_flat_with_a_client_attached() {
    let server = serve(&["arena-2x2.5", "--robots", "3", "--speed", "max"], &[]);
    let mut ws = connect(&server);
    subscribe_all(&mut ws, &["/tf", "/trail", "/robots/readings"]);
    // The client reads slowly on its own thread: the server drops what it cannot take.
    let done = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let reader = {
        let done = std::sync::Arc::clone(&done);
        std::thread::spawn(move || {
            let mut n = 0u64;
            while !done.load(std::sync::atomic::Ordering::Relaxed) && ws.read().is_ok() {
                n += 1;
                std::thread::sleep(Duration::from_millis(2));
            }
            n
        })
    };
    let pid = server.child.id();
    let sim_hours = |server: &Server| get(server, "/status")["time"].as_f64().unwrap() / 3600.0;
    let deadline = Instant::now() + Duration::from_secs(120);
    while sim_hours(&server) < 0.5 {
        assert!(Instant::now() < deadline);
        std::thread::sleep(Duration::from_millis(100));
    }
    let early = rss_kib(pid);
    while sim_hours(&server) < 3.0 {
        assert!(Instant::now() < deadline, "3 simulated hours took too long");
        std::thread::sleep(Duration::from_millis(100));
    }
    let late = rss_kib(pid);
    eprintln!("RSS {early} KiB at 0.5 simulated h, {late} KiB at 3 h");
    assert!(
        late <= early + early / 5 + 8 * 1024,
        "memory grew from {early} KiB at 0.5 h to {late} KiB at 3 h"
    );
    done.store(true, std::sync::atomic::Ordering::Relaxed);
    drop(server);
    assert!(reader.join().unwrap() > 0, "the client received nothing");
}

/// A client that subscribes and then reads nothing neither holds the simulation back nor
/// keeps the server from stopping: `--until` ends the run and the process exits.
#[test]
fn a_stalled_client_does_not_hold_the_run_or_its_end() {
    let mut server = serve(
        &[
            "arena-2x2.5",
            "--robots",
            "3",
            "--speed",
            "max",
            "--paused",
            "--until",
            "1800",
        ],
        &[],
    );
    let mut ws = connect(&server);
    subscribe_all(&mut ws, &["/tf", "/trail", "/robots/readings"]);
    post(&server, "/resume", "");
    // From here the client reads nothing; it stays connected until the server is gone.
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(status) = server.child.try_wait().expect("the server's status") {
            break status;
        }
        assert!(
            Instant::now() < deadline,
            "the server did not stop with a stalled client attached"
        );
        std::thread::sleep(Duration::from_millis(100));
    };
    assert!(status.success(), "{status:?}");
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut server.stdout, &mut rest).unwrap();
    assert!(
        rest.contains("stopped (time) at 1800.0 simulated s"),
        "{rest}"
    );
    drop(ws);
}

/// The server's connection cap and header timeout (`MAX_CONNECTIONS`, `HEADER_TIMEOUT`
/// in `serve/http.rs`).
const MAX_CONNECTIONS: usize = 256;
const HEADER_TIMEOUT: Duration = Duration::from_secs(10);

/// The host and port of the HTTP API.
fn http_addr(server: &Server) -> String {
    server.http.trim_start_matches("http://").to_owned()
}

/// Whether the server closed `stream` (a read gives end of file or an error) within
/// `wait`.
fn closed_within(stream: &mut TcpStream, wait: Duration) -> bool {
    stream.set_read_timeout(Some(wait)).unwrap();
    let mut buf = [0u8; 256];
    match stream.read(&mut buf) {
        Ok(0) => true,
        Ok(_) => closed_within(stream, wait),
        Err(e) => !matches!(
            e.kind(),
            std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
        ),
    }
}

#[test]
fn slow_and_idle_connections_are_closed_and_the_api_stays_up() {
    use std::io::Write as _;
    let server = serve(&["arena-2x2.5", "--paused"], &[]);
    let addr = http_addr(&server);
    // Five clients trickling a header line each second (slowloris) and one that says
    // nothing after a request on a kept-alive connection.
    let mut slow: Vec<TcpStream> = (0..5)
        .map(|_| {
            let mut c = TcpStream::connect(&addr).unwrap();
            c.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n").unwrap();
            c
        })
        .collect();
    let mut idle = TcpStream::connect(&addr).unwrap();
    idle.write_all(b"GET /health HTTP/1.1\r\nHost: x\r\n\r\n")
        .unwrap();
    let start = Instant::now();
    let mut open = vec![true; slow.len()];
    // Bounded: at most the timeout and a few seconds more.
    while open.iter().any(|&o| o) && start.elapsed() < HEADER_TIMEOUT + Duration::from_secs(5) {
        for (c, o) in slow.iter_mut().zip(open.iter_mut()) {
            if *o && c.write_all(b"X-Slow: 1\r\n").is_err() {
                *o = false;
            }
        }
        // The API answers meanwhile.
        assert_eq!(get(&server, "/health")["ok"], true);
        std::thread::sleep(Duration::from_millis(500));
    }
    let took = start.elapsed();
    assert!(
        open.iter().all(|&o| !o),
        "slow clients still connected after {took:?}"
    );
    assert!(took >= HEADER_TIMEOUT - Duration::from_secs(1), "{took:?}");
    assert!(closed_within(&mut idle, Duration::from_secs(5)));
}

#[test]
fn connections_beyond_the_cap_get_a_json_503_and_the_api_recovers() {
    let server = serve(&["arena-2x2.5", "--paused"], &[]);
    let addr = http_addr(&server);
    let held: Vec<TcpStream> = (0..MAX_CONNECTIONS)
        .map(|_| TcpStream::connect(&addr).unwrap())
        .collect();
    // The server takes the held ones first (the listen queue is first in, first out);
    // a refusal of the next one shows it holds them all, however long it took to get
    // there, and a connection it took before that is one more held.
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut extra = Vec::new();
    loop {
        let mut c = TcpStream::connect(&addr).unwrap();
        c.set_read_timeout(Some(Duration::from_millis(500)))
            .unwrap();
        let mut answer = String::new();
        let _ = c.read_to_string(&mut answer);
        if answer.starts_with("HTTP/1.1 503") {
            break;
        }
        assert!(Instant::now() < deadline, "never refused: {answer:?}");
        extra.push(c);
    }
    for _ in 0..8 {
        let mut c = TcpStream::connect(&addr).unwrap();
        c.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
        let mut answer = String::new();
        let _ = c.read_to_string(&mut answer);
        assert!(answer.starts_with("HTTP/1.1 503"), "{answer:?}");
        let body = answer.split("\r\n\r\n").nth(1).unwrap_or_default();
        let v: Value = serde_json::from_str(body).expect("a JSON body");
        assert!(v["error"].as_str().unwrap().contains("connections"), "{v}");
    }
    drop(held);
    drop(extra);
    // The slots come back as soon as the clients go.
    let deadline = Instant::now() + Duration::from_secs(5);
    loop {
        let (code, v) = call(&server, "/health", None, None);
        if code == 200 {
            assert_eq!(v["ok"], true);
            break;
        }
        assert!(Instant::now() < deadline, "{code} {v}");
        std::thread::sleep(Duration::from_millis(100));
    }
}

#[test]
fn oversized_requests_get_json_errors_and_snapshots_are_bounded() {
    let server = serve(&["arena-2x2.5", "--paused"], &[]);
    let big = format!("[{}]", vec!["1"; 40_000].join(","));
    let (code, v) = call(&server, "/commands", Some(&big), None);
    assert_eq!(code, 413, "{v}");
    assert!(v["error"].as_str().unwrap().contains("65536"), "{v}");
    let response = agent()
        .get(format!("{}/health", server.http))
        .header("X-Big", "b".repeat(20_000))
        .call()
        .unwrap();
    assert_eq!(response.status().as_u16(), 431);
    let v: Value = response.into_body().read_json().unwrap();
    assert!(v["error"].as_str().unwrap().contains("16384"), "{v}");
    // Snapshots at once: each is the state or a JSON 503, never anything else.
    let answers: Vec<(u16, Value)> = std::thread::scope(|s| {
        let calls: Vec<_> = (0..6)
            .map(|_| s.spawn(|| call(&server, "/snapshot/state.json", None, None)))
            .collect();
        calls.into_iter().map(|c| c.join().unwrap()).collect()
    });
    for (code, v) in &answers {
        match code {
            200 => assert!(v["scenario"].is_object(), "{v}"),
            503 => assert!(v["error"].as_str().unwrap().contains("snapshots"), "{v}"),
            _ => panic!("{code} {v}"),
        }
    }
    assert!(answers.iter().any(|(c, _)| *c == 200));
}

#[test]
fn a_token_file_must_be_a_small_regular_file() {
    let d = dir("token");
    let fifo = d.join("token.fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let long = d.join("token.long");
    std::fs::write(&long, "t".repeat(10_000)).unwrap();
    for (file, says) in [(&fifo, "not a regular file"), (&long, "10000 bytes")] {
        let start = Instant::now();
        let out = antcov(&[
            "serve",
            "arena-2x2.5",
            "--port",
            "0",
            "--token-file",
            s(file),
        ]);
        assert_eq!(out.status.code(), Some(1));
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--token-file") && err.contains(says), "{err}");
        assert!(start.elapsed() < Duration::from_secs(10));
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// Most a served run's resident memory may grow from its 20 000th command to its
/// 100 000th, KiB. Both histories are full by the first (10 000 commands and 10 000
/// events kept), so nothing that is kept grows after it; a server that kept every command
/// grew by about 18 MB over 100 000.
const COMMAND_RSS_GROWTH_KIB: u64 = 4 * 1024;

/// Most twenty snapshots asked for at once may raise the server's peak resident memory,
/// KiB: each holds the scenario and the 10 000 commands kept, two are built at a time.
const SNAPSHOT_PEAK_KIB: u64 = 32 * 1024;

fn hwm_kib(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .unwrap_or(0)
}

/// 100 000 commands (a thousand requests of the most one may carry) leave memory flat:
/// the server keeps the newest 10 000, says how many it dropped, and the recording, which
/// keeps them all on disk, still starts a rotated file with every one and replays.
#[test]
fn a_hundred_thousand_commands_keep_memory_flat() {
    let d = dir("commands");
    let rec = d.join("rec");
    let mut server = serve(
        &[
            "arena-2x2.5",
            "--paused",
            "--record",
            s(&rec),
            "--rotate-every",
            "0.5",
        ],
        &[],
    );
    let pid = server.child.id();
    let batch = format!(
        "[{}]",
        vec![r#"{"command": "set_speed_factor", "factor": 0.9}"#; 100].join(",")
    );
    let a = agent();
    let url = format!("{}/commands", server.http);
    let mut early = 0;
    let started = Instant::now();
    for i in 1..=1000 {
        let mut response = a
            .post(&url)
            .header("Content-Type", "application/json")
            .send(&batch)
            .expect("the server answers");
        assert_eq!(response.status().as_u16(), 200);
        let v: Value = response.body_mut().read_json().unwrap();
        assert_eq!(v["applied"].as_array().map(Vec::len), Some(100));
        if i == 200 {
            early = rss_kib(pid);
        }
    }
    let late = rss_kib(pid);
    eprintln!(
        "RSS {early} KiB after 20 000 commands, {late} KiB after 100 000 ({:.1} s)",
        started.elapsed().as_secs_f64()
    );
    assert!(early > 0 && late > 0);
    assert!(
        late <= early + COMMAND_RSS_GROWTH_KIB,
        "memory grew from {early} KiB to {late} KiB, more than {COMMAND_RSS_GROWTH_KIB} KiB"
    );
    let state = get(&server, "/snapshot/state.json");
    assert_eq!(state["commands_total"], 100_000);
    assert_eq!(state["commands_dropped"], 90_000);
    assert_eq!(state["commands_kept_max"], 10_000);
    assert_eq!(state["commands"].as_array().map(Vec::len), Some(10_000));
    assert_eq!(get(&server, "/status")["events"], 100_000);
    // Twenty snapshots at once: two are built at a time, each of the kept commands only.
    let before = hwm_kib(pid);
    let codes: Vec<u16> = std::thread::scope(|scope| {
        let calls: Vec<_> = (0..20)
            .map(|_| scope.spawn(|| call(&server, "/snapshot/state.json", None, None).0))
            .collect();
        calls.into_iter().map(|c| c.join().unwrap()).collect()
    });
    assert!(codes.iter().all(|c| matches!(c, 200 | 503)), "{codes:?}");
    let after = hwm_kib(pid);
    eprintln!("peak RSS {before} KiB before 20 snapshots at once, {after} KiB after");
    assert!(
        after <= before + SNAPSHOT_PEAK_KIB,
        "20 snapshots raised the peak from {before} KiB to {after} KiB"
    );
    // Past the rotation: the second file starts with all 100 000 commands.
    post(&server, "/step", r#"{"steps": 80}"#);
    assert!(
        Command::new("kill")
            .args(["-INT", &pid.to_string()])
            .status()
            .unwrap()
            .success()
    );
    assert_eq!(server.child.wait().unwrap().code(), Some(0));
    let mut files: Vec<PathBuf> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 2, "{files:?}");
    for f in &files {
        assert!(f.extension().is_some_and(|x| x == "mcap"), "{files:?}");
        let out = antcov(&["replay", s(f), "--verify"]);
        assert!(
            out.status.success(),
            "{}: {}",
            f.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// A command's numbers are range-checked, a `drive`'s too, and scheduled faults cannot
/// pile up: each refusal is a JSON 422 naming the field and its range.
#[test]
fn command_numbers_and_scheduled_faults_are_bounded() {
    let server = serve(&["arena-2x2.5", "--paused"], &[]);
    for (body, says) in [
        (
            r#"{"command": "drive", "robot": 0, "heading": 1e308, "speed": 0.1}"#,
            "heading = 1e308 is out of range",
        ),
        (
            r#"{"command": "drive", "robot": 0, "heading": 0.5, "speed": 1e308}"#,
            "speed = 1e308 is out of range",
        ),
        (
            r#"{"command": "drive", "robot": 0, "heading": 0.5, "speed": -1}"#,
            "speed = -1 is out of range",
        ),
        (
            r#"{"command": "add_robot", "at": {"x": 1e308, "y": 1.0, "heading": 0}}"#,
            "at.x = 1e308 is out of range: expected 0 to 2 m",
        ),
        (
            r#"{"command": "inject_fault", "fault": {"kind": "sensor_noise", "robot": 0, "sigma": 1e308, "dropout": 0}}"#,
            "fault.sigma = 1e308 is out of range",
        ),
        (
            r#"{"command": "set_controller", "controller": "pebbles", "params": {"max_speed": 1e308}}"#,
            "params.max_speed = 1e308 is out of range",
        ),
    ] {
        let (code, error) = refused(&server, "/commands", Some(body));
        assert_eq!(code, 422, "{body}: {error}");
        assert!(error.contains(says), "{body}: {error}");
    }
    post(
        &server,
        "/commands",
        r#"{"command": "drive", "robot": 0, "heading": -3.14, "speed": 0.2}"#,
    );
    let later = json!({"command": "schedule_fault",
                       "fault": {"kind": "fail", "robot": 0, "at": {"time": 1e6}}});
    let batch = serde_json::to_string(&vec![later.clone(); 100]).unwrap();
    for _ in 0..10 {
        post(&server, "/commands", &batch);
    }
    let (code, error) = refused(&server, "/commands", Some(&later.to_string()));
    assert_eq!(code, 422, "{error}");
    assert!(error.contains("MAX_SCHEDULED = 1000"), "{error}");
}

/// A wrong method or path is a JSON error too, naming what is expected.
#[test]
fn wrong_methods_and_paths_get_json_errors() {
    let server = serve(&["arena-2x2.5", "--paused"], &[]);
    let a = agent();
    for (method, path, code, says) in [
        ("GET", "/commands", 405, "expected POST /commands"),
        ("POST", "/health", 405, "expected GET /health"),
        ("PUT", "/status", 405, "expected GET /status"),
        ("DELETE", "/pause", 405, "expected POST /pause"),
        ("GET", "/nowhere", 404, "no such endpoint"),
    ] {
        let request = bare_request(method, &format!("{}{path}", server.http));
        let mut response = a.run(request).expect("the server answers");
        assert_eq!(response.status().as_u16(), code, "{method} {path}");
        let v: Value = response.body_mut().read_json().expect("a JSON body");
        let error = v["error"].as_str().unwrap_or_default();
        assert!(error.contains(says), "{method} {path}: {v}");
    }
}

/// A bodiless request with any method.
fn bare_request(method: &str, url: &str) -> ureq::http::Request<()> {
    ureq::http::Request::builder()
        .method(method)
        .uri(url)
        .body(())
        .expect("a request")
}
