//! `antcov serve` steered from a Foxglove WebSocket client on loopback: the capabilities
//! it advertises, each service and parameter round trip, published commands, the
//! simulation clock, the token on every control path, a reset's new recording, and the
//! live topics thinned while the recording keeps every message. Every wait is bounded by
//! a deadline.

use std::collections::BTreeMap;
use std::io::Read;
use std::net::TcpStream;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use crate::support::*;

/// Commands applied so far, as the events count them.
fn commands_applied(server: &Server, token: Option<&str>) -> usize {
    let (code, events) = call(server, "/events?since=0&limit=1000", None, token);
    assert_eq!(code, 200, "{events}");
    events["events"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|e| e["kind"] == "command")
        .count()
}

/// What the server sends, decoded.
#[derive(Debug)]
enum In {
    Text(Value),
    Data { sub: u32 },
    Time(u64),
    Response { call: u32, payload: Value },
}

/// A WebSocket client speaking the Foxglove protocol (`foxglove.sdk.v1`).
struct Fox {
    ws: tungstenite::WebSocket<TcpStream>,
    services: BTreeMap<String, u32>,
    /// Channels advertised so far: topic to id.
    channels: BTreeMap<String, u64>,
    capabilities: Vec<String>,
    next_call: u32,
}

impl Fox {
    fn connect(server: &Server) -> Self {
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
        let (ws, _) = tungstenite::client(request, stream).expect("a handshake");
        let mut fox = Self {
            ws,
            services: BTreeMap::new(),
            channels: BTreeMap::new(),
            capabilities: Vec::new(),
            next_call: 1,
        };
        // The server's info and its services come first.
        fox.until("serverInfo and advertiseServices", |f, m| {
            if let In::Text(v) = m {
                if v["op"] == "serverInfo" {
                    f.capabilities = v["capabilities"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|c| c.as_str().unwrap().to_owned())
                        .collect();
                }
                if v["op"] == "advertiseServices" {
                    for s in v["services"].as_array().unwrap() {
                        f.services.insert(
                            s["name"].as_str().unwrap().to_owned(),
                            s["id"].as_u64().unwrap() as u32,
                        );
                    }
                }
            }
            (!f.capabilities.is_empty() && f.services.len() >= 8).then_some(())
        });
        fox
    }

    fn read(&mut self) -> In {
        loop {
            let msg = self.ws.read().expect("a message");
            match msg {
                tungstenite::Message::Text(t) => {
                    let v: Value = serde_json::from_str(&t).expect("JSON");
                    if v["op"] == "advertise" {
                        for c in v["channels"].as_array().unwrap() {
                            self.channels.insert(
                                c["topic"].as_str().unwrap().to_owned(),
                                c["id"].as_u64().unwrap(),
                            );
                        }
                    }
                    return In::Text(v);
                }
                tungstenite::Message::Binary(b) => match b[0] {
                    1 => {
                        return In::Data {
                            sub: u32::from_le_bytes(b[1..5].try_into().unwrap()),
                        };
                    }
                    2 => return In::Time(u64::from_le_bytes(b[1..9].try_into().unwrap())),
                    3 => {
                        let call = u32::from_le_bytes(b[5..9].try_into().unwrap());
                        let n = u32::from_le_bytes(b[9..13].try_into().unwrap()) as usize;
                        return In::Response {
                            call,
                            payload: serde_json::from_slice(&b[13 + n..]).expect("JSON"),
                        };
                    }
                    _ => {}
                },
                _ => {}
            }
        }
    }

    /// Reads until `f` says it has what it waits for (`what`, for the failure).
    fn until<T>(&mut self, what: &str, mut f: impl FnMut(&mut Self, &In) -> Option<T>) -> T {
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            assert!(Instant::now() < deadline, "no {what} in time");
            let m = self.read();
            if let Some(t) = f(self, &m) {
                return t;
            }
        }
    }

    fn send_text(&mut self, v: Value) {
        self.ws
            .send(tungstenite::Message::text(v.to_string()))
            .unwrap();
    }

    /// Calls a service with a raw payload by id: its answer, or the failure's message.
    fn call_id(&mut self, service: u32, payload: &[u8]) -> Result<Value, String> {
        let id = self.next_call;
        self.next_call += 1;
        let mut b = vec![2u8];
        b.extend(service.to_le_bytes());
        b.extend(id.to_le_bytes());
        b.extend(4u32.to_le_bytes());
        b.extend(b"json");
        b.extend(payload);
        self.ws.send(tungstenite::Message::binary(b)).unwrap();
        self.until("a service answer", |_, m| match m {
            In::Response { call, payload } if *call == id => Some(Ok(payload.clone())),
            In::Text(v) if v["op"] == "serviceCallFailure" && v["callId"] == id => {
                Some(Err(v["message"].as_str().unwrap().to_owned()))
            }
            _ => None,
        })
    }

    fn call(&mut self, name: &str, payload: &str) -> Result<Value, String> {
        let id = *self
            .services
            .get(name)
            .unwrap_or_else(|| panic!("no service {name}"));
        self.call_id(id, payload.as_bytes())
    }

    /// The parameters named, by `getParameters`.
    fn parameters(&mut self, names: &[&str]) -> BTreeMap<String, Value> {
        self.send_text(json!({"op": "getParameters", "parameterNames": names, "id": "get"}));
        self.until("parameter values", |_, m| match m {
            In::Text(v) if v["op"] == "parameterValues" && v["id"] == "get" => Some(values(v)),
            _ => None,
        })
    }

    /// The next status message.
    fn status(&mut self) -> (u64, String) {
        self.until("a status message", |_, m| match m {
            In::Text(v) if v["op"] == "status" => Some((
                v["level"].as_u64().unwrap(),
                v["message"].as_str().unwrap().to_owned(),
            )),
            _ => None,
        })
    }

    /// Advertises `/antcov/commands` (JSON) as client channel 1.
    fn advertise_commands(&mut self) {
        self.send_text(json!({"op": "advertise", "channels": [
            {"id": 1, "topic": "/antcov/commands", "encoding": "json", "schemaName": "antcov.Command"}]}));
    }

    fn publish(&mut self, payload: &str) {
        let mut b = vec![1u8];
        b.extend(1u32.to_le_bytes());
        b.extend(payload.as_bytes());
        self.ws.send(tungstenite::Message::binary(b)).unwrap();
    }
}

fn values(v: &Value) -> BTreeMap<String, Value> {
    v["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p["name"].as_str().unwrap().to_owned(), p["value"].clone()))
        .collect()
}

/// Stops `server` with SIGINT; what it printed after the start comes back.
fn interrupt(mut server: Server) -> String {
    let status = Command::new("kill")
        .args(["-INT", &server.child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let code = server.child.wait().expect("the server exits");
    assert_eq!(code.code(), Some(0));
    let mut rest = String::new();
    server.stdout.read_to_string(&mut rest).unwrap();
    rest
}

#[test]
fn services_steer_the_run_and_refuse_without_effect() {
    let d = dir("services");
    let rec = d.join("rec");
    let server = serve(
        &[
            "arena-2x2.5",
            "--robots",
            "2",
            "--paused",
            "--seed",
            "3",
            "--record",
            s(&rec),
        ],
        &[],
    );
    let mut fox = Fox::connect(&server);
    for c in [
        "time",
        "services",
        "parameters",
        "parametersSubscribe",
        "clientPublish",
    ] {
        assert!(
            fox.capabilities.iter().any(|x| x == c),
            "{c} not in {:?}",
            fox.capabilities
        );
    }

    // Each service round trip.
    let stepped = fox.call("/antcov/step", r#"{"steps": 10}"#).unwrap();
    assert_eq!(stepped["steps"], 10, "{stepped}");
    let applied = fox.call("/antcov/commands", &kidnap(0, 0.3)).unwrap();
    assert_eq!(applied["applied"][0]["result"], "applied", "{applied}");
    let rate = fox.call("/antcov/set_rate", r#"{"rate": 20}"#).unwrap();
    assert_eq!(rate["rate"], 20.0);
    let resumed = fox.call("/antcov/resume", "{}").unwrap();
    assert_eq!(resumed["paused"], false);
    // The simulation clock: the protocol's time messages follow the simulated time.
    let t = fox.until("a time past 1 s", |_, m| match m {
        In::Time(t) if *t > 1_000_000_000 => Some(*t),
        _ => None,
    });
    let e = fox.call("/antcov/step", r#"{"steps": 1}"#).unwrap_err();
    assert!(e.contains("not paused"), "{e}");
    let paused = fox.call("/antcov/pause", "").unwrap();
    assert_eq!(paused["paused"], true);
    let now = paused["time"].as_f64().unwrap();
    assert!(t as f64 / 1e9 <= now + 1e-9, "clock {t} ns, run at {now} s");
    let snapshot = fox.call("/antcov/snapshot", "{}").unwrap();
    assert_eq!(snapshot["scenario"]["schema"], 1);
    assert_eq!(snapshot["commands"].as_array().unwrap().len(), 1);

    // Refusals name the field and the range, and change nothing.
    let before = get(&server, "/status");
    let e = fox.call("/antcov/step", r#"{"steps": 0}"#).unwrap_err();
    assert!(e.contains("1 to 100000"), "{e}");
    let e = fox.call("/antcov/step", r#"{"stepz": 3}"#).unwrap_err();
    assert!(e.contains("stepz"), "{e}");
    let e = fox.call("/antcov/commands", "{not json").unwrap_err();
    assert!(e.contains("not JSON"), "{e}");
    let e = fox.call("/antcov/commands", &kidnap(0, 1e9)).unwrap_err();
    assert!(e.contains("distance"), "{e}");
    let e = fox
        .call(
            "/antcov/commands",
            r#"{"command": "remove_robot", "robot": 99}"#,
        )
        .unwrap_err();
    assert!(e.contains("robot = 99"), "{e}");
    let e = fox.call("/antcov/set_rate", r#"{"rate": 0}"#).unwrap_err();
    assert!(e.contains("0.001 to 100000"), "{e}");
    let e = fox.call("/antcov/pause", r#"{"now": true}"#).unwrap_err();
    assert!(e.contains("expected {}"), "{e}");
    let e = fox.call_id(9999, b"{}").unwrap_err();
    assert!(!e.is_empty());
    let after = get(&server, "/status");
    assert_eq!(before["steps"], after["steps"]);
    assert_eq!(before["robots"], after["robots"]);
    assert_eq!(commands_applied(&server, None), 1);

    // A parameter set is a recorded command: the file replays with it.
    fox.send_text(json!({"op": "setParameters", "id": "set", "parameters": [
        {"name": "antcov/controller/trail_weight", "value": 0.3, "type": "float64"}]}));
    fox.until("the set's echo", |_, m| match m {
        In::Text(v) if v["op"] == "parameterValues" && v["id"] == "set" => Some(()),
        _ => None,
    });
    fox.call("/antcov/step", r#"{"steps": 60}"#).unwrap();
    assert_eq!(commands_applied(&server, None), 2);

    // A reset to another seed: a new run, and a new recording file.
    let reset = fox.call("/antcov/reset", r#"{"seed": 7}"#).unwrap();
    assert_eq!(reset["steps"], 0, "{reset}");
    let e = fox.call("/antcov/reset", r#"{"seed": -1}"#).unwrap_err();
    assert!(e.contains("seed"), "{e}");
    fox.call("/antcov/step", r#"{"steps": 200}"#).unwrap();
    fox.call("/antcov/commands", &kidnap(1, 0.2)).unwrap();
    fox.call("/antcov/step", r#"{"steps": 100}"#).unwrap();
    let state = fox.call("/antcov/snapshot", "{}").unwrap();
    assert_eq!(state["scenario"]["seed"], 7, "{}", state["scenario"]);
    // The same through HTTP, with the scenario as the snapshot gives it.
    let (code, e) = call(&server, "/reset", Some(r#"{"seeds": 1}"#), None);
    assert_eq!(code, 400);
    assert!(e["error"].as_str().unwrap().contains("seeds"), "{e}");
    let (code, e) = call(
        &server,
        "/reset",
        Some(r#"{"scenario": {"schema": 99}}"#),
        None,
    );
    assert_eq!(code, 400);
    assert!(e["error"].as_str().unwrap().contains("scenario"), "{e}");
    let body = json!({"scenario": state["scenario"]}).to_string();
    let reset = post(&server, "/reset", &body);
    assert_eq!(reset["steps"], 0, "{reset}");
    fox.call("/antcov/step", r#"{"steps": 50}"#).unwrap();
    drop(fox);
    let out = interrupt(server);
    assert!(out.contains("stopped (interrupted)"), "{out}");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&rec)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "arena-2x2.5-seed3-000.mcap",
            "arena-2x2.5-seed7-001.mcap",
            "arena-2x2.5-seed7-002.mcap"
        ],
        "{names:?}"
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
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn parameters_and_published_commands_are_applied_and_checked() {
    let server = serve(&["arena-2x2.5", "--robots", "2", "--paused"], &[]);
    let mut fox = Fox::connect(&server);
    let all = fox.parameters(&[]);
    assert_eq!(all["antcov/speed_factor"], 1.0);
    assert_eq!(all["antcov/controller"], "pebbles");
    assert!(all["antcov/controller/trail_weight"].is_number(), "{all:?}");
    assert_eq!(all["antcov/world/name"], "arena-2x2.5");
    assert!(all["antcov/world/dt"].as_f64().unwrap() > 0.0);

    // Set, echoed back and applied as a recorded command.
    fox.send_text(json!({"op": "subscribeParameterUpdates",
                         "parameterNames": ["antcov/speed_factor"]}));
    fox.send_text(json!({"op": "setParameters", "id": "set", "parameters": [
        {"name": "antcov/speed_factor", "value": 0.5},
        {"name": "antcov/controller/trail_weight", "value": 0.25, "type": "float64"}]}));
    let set = fox.until("the set's echo", |_, m| match m {
        In::Text(v) if v["op"] == "parameterValues" && v["id"] == "set" => Some(values(v)),
        _ => None,
    });
    assert_eq!(set["antcov/speed_factor"], 0.5, "{set:?}");
    assert_eq!(set["antcov/controller/trail_weight"], 0.25, "{set:?}");
    assert_eq!(get(&server, "/status")["speed_factor"], 0.5);
    assert_eq!(commands_applied(&server, None), 2);
    let rate = fox.parameters(&["antcov/rate"]);
    assert_eq!(rate["antcov/rate"], 1.0);

    // A change made through HTTP reaches the subscriber.
    post(
        &server,
        "/commands",
        r#"{"command": "set_speed_factor", "factor": 0.75}"#,
    );
    fox.until("the update", |_, m| match m {
        In::Text(v)
            if v["op"] == "parameterValues"
                && v.get("id").is_none()
                && values(v).get("antcov/speed_factor") == Some(&json!(0.75)) =>
        {
            Some(())
        }
        _ => None,
    });

    // A wrong type, a read-only field, an unknown name and a value out of range are
    // refused with a status message, and nothing changes.
    for (p, says) in [
        (
            json!({"name": "antcov/speed_factor", "value": "fast"}),
            "expected a number",
        ),
        (
            json!({"name": "antcov/world/dt", "value": 0.5}),
            "read-only",
        ),
        (
            json!({"name": "antcov/nothing", "value": 1.0}),
            "no parameter antcov/nothing",
        ),
        (
            json!({"name": "antcov/speed_factor", "value": 99.0}),
            "factor",
        ),
        (
            json!({"name": "antcov/controller/max_speed", "value": -1.0}),
            "max_speed",
        ),
    ] {
        fox.send_text(json!({"op": "setParameters", "id": "bad", "parameters": [p]}));
        let (level, message) = fox.status();
        assert_eq!(level, 2, "{message}");
        assert!(message.contains(says), "{p}: {message}");
    }
    assert_eq!(get(&server, "/status")["speed_factor"], 0.75);
    assert_eq!(commands_applied(&server, None), 3);

    // Published commands: applied and recorded like HTTP's; a bad one refused.
    let before = get(&server, "/status");
    fox.advertise_commands();
    fox.publish(&kidnap(0, 0.4));
    let (level, message) = fox.status();
    assert_eq!(level, 0, "{message}");
    assert!(message.contains("1 commands applied"), "{message}");
    assert_eq!(commands_applied(&server, None), 4);
    let after = get(&server, "/status");
    assert_ne!(before["robots"][0], after["robots"][0]);
    for (bad, says) in [
        ("{not json".to_owned(), "not JSON"),
        (r#"{"command": "teleport"}"#.to_owned(), "teleport"),
        (kidnap(0, 1e9), "distance"),
    ] {
        fox.publish(&bad);
        let (level, message) = fox.status();
        assert_eq!(level, 2, "{message}");
        assert!(message.contains(says), "{bad}: {message}");
    }
    assert_eq!(commands_applied(&server, None), 4);
    assert_eq!(get(&server, "/status")["robots"], after["robots"]);
}

#[test]
fn without_the_token_no_websocket_control_path_works() {
    let token = "a-token-of-twenty-chars";
    let server = serve(&["arena-2x2.5", "--paused"], &[("ANTCOV_TOKEN", token)]);
    let mut fox = Fox::connect(&server);
    for (service, payload) in [
        ("/antcov/resume", "{}"),
        ("/antcov/step", r#"{"steps": 5}"#),
        ("/antcov/commands", &kidnap(0, 0.2) as &str),
        ("/antcov/set_rate", r#"{"rate": "max"}"#),
        ("/antcov/reset", r#"{"seed": 5}"#),
        ("/antcov/snapshot", "{}"),
        ("/antcov/pause", "{}"),
    ] {
        let e = fox.call(service, payload).unwrap_err();
        assert!(e.contains("/antcov/authenticate"), "{service}: {e}");
    }
    fox.send_text(json!({"op": "setParameters", "id": "s", "parameters": [
        {"name": "antcov/speed_factor", "value": 0.5}]}));
    let (level, message) = fox.status();
    assert_eq!(level, 2);
    assert!(message.contains("access token"), "{message}");
    fox.advertise_commands();
    fox.publish(&kidnap(0, 0.2));
    let (level, message) = fox.status();
    assert_eq!(level, 2);
    assert!(message.contains("access token"), "{message}");
    let status = get(&server, "/status");
    assert_eq!(status["steps"], 0);
    assert_eq!(status["paused"], true);
    assert_eq!(status["speed_factor"], 1.0);
    assert_eq!(commands_applied(&server, Some(token)), 0);
    // Reading parameters stays open, as the status does.
    assert_eq!(
        fox.parameters(&["antcov/speed_factor"])["antcov/speed_factor"],
        1.0
    );

    let e = fox
        .call(
            "/antcov/authenticate",
            r#"{"token": "a-wrong-token-of-twenty"}"#,
        )
        .unwrap_err();
    assert!(e.contains("token"), "{e}");
    assert!(fox.call("/antcov/step", r#"{"steps": 5}"#).is_err());
    fox.call("/antcov/authenticate", &json!({"token": token}).to_string())
        .unwrap();
    assert_eq!(
        fox.call("/antcov/step", r#"{"steps": 5}"#).unwrap()["steps"],
        5
    );
    fox.publish(&kidnap(0, 0.2));
    assert_eq!(fox.status().0, 0);
    assert_eq!(commands_applied(&server, Some(token)), 1);
    // Another client is not let in by the first one's token.
    let mut other = Fox::connect(&server);
    assert!(other.call("/antcov/resume", "{}").is_err());
    assert_eq!(get(&server, "/status")["paused"], true);
}

/// Decodes the subscription messages `fox` reads for `wall` seconds or until the
/// server's run ends; counts per subscription id.
fn count_messages(fox: &mut Fox, until: Instant) -> BTreeMap<u32, u64> {
    let mut counts = BTreeMap::new();
    while Instant::now() < until {
        let Ok(msg) = fox.ws.read() else { break };
        if let tungstenite::Message::Binary(b) = msg
            && b.first() == Some(&1)
        {
            let sub = u32::from_le_bytes(b[1..5].try_into().unwrap());
            *counts.entry(sub).or_default() += 1;
        }
    }
    counts
}

#[test]
fn a_grid_that_does_not_change_is_not_sent_again() {
    // Robots under an external controller stand still until driven: after the first
    // grids the coverage grid does not change, however often it is due.
    let server = serve(
        &[
            "arena-2x2.5",
            "--robots",
            "2",
            "--speed",
            "max",
            "--paused",
            "--log-rate",
            "grids=0.1",
            "--live-rate",
            "grids=20",
        ],
        &[],
    );
    post(
        &server,
        "/commands",
        r#"{"command": "set_controller", "controller": "external"}"#,
    );
    let mut fox = Fox::connect(&server);
    let deadline = Instant::now() + Duration::from_secs(30);
    let id = loop {
        if let Some(id) = fox.channels.get("/coverage").copied() {
            break id;
        }
        assert!(Instant::now() < deadline, "/coverage not advertised");
        fox.read();
    };
    fox.send_text(json!({"op": "subscribe", "subscriptions": [{"id": 0, "channelId": id}]}));
    fox.until("the first coverage grid", |_, m| match m {
        In::Data { sub: 0 } => Some(()),
        _ => None,
    });
    post(&server, "/resume", "");
    let deadline = Instant::now() + Duration::from_secs(30);
    let status = loop {
        let s = get(&server, "/status");
        if s["live_sent"]["grids_unchanged"].as_u64().unwrap() >= 20 {
            break s;
        }
        assert!(Instant::now() < deadline, "{}", s["live_sent"]);
        std::thread::sleep(Duration::from_millis(20));
    };
    post(&server, "/pause", "");
    // Sent: the picture at the start and the one the subscription asked for.
    assert!(
        status["live_sent"]["coverage"].as_u64().unwrap() <= 2,
        "{}",
        status["live_sent"]
    );
    // Driven, the robots cover new patches, and the grid goes out again.
    let sent = status["live_sent"]["coverage"].as_u64().unwrap();
    post(
        &server,
        "/commands",
        r#"[{"command": "drive", "robot": 0, "heading": 0, "speed": 0.2},
            {"command": "drive", "robot": 1, "heading": 0, "speed": 0.2}]"#,
    );
    post(&server, "/resume", "");
    let deadline = Instant::now() + Duration::from_secs(30);
    while get(&server, "/status")["live_sent"]["coverage"]
        .as_u64()
        .unwrap()
        <= sent
    {
        assert!(Instant::now() < deadline, "the changed grid was never sent");
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn live_topics_are_thinned_at_max_speed_and_the_recording_keeps_every_message() {
    let d = dir("thin");
    let rec = d.join("rec");
    let server = serve(
        &[
            "arena-2x2.5",
            "--robots",
            "2",
            "--speed",
            "max",
            "--paused",
            "--record",
            s(&rec),
            "--live-rate",
            "tf=10",
            "--live-rate",
            "fraction=2",
            "--log-rate",
            "poses=15",
        ],
        &[],
    );
    let mut fox = Fox::connect(&server);
    let topics = ["/tf", "/coverage/fraction", "/trail"];
    let deadline = Instant::now() + Duration::from_secs(30);
    let ids = loop {
        let known: Option<Vec<u64>> = topics
            .iter()
            .map(|t| fox.channels.get(*t).copied())
            .collect();
        if let Some(ids) = known {
            break ids;
        }
        assert!(Instant::now() < deadline, "{topics:?} not advertised");
        fox.read();
    };
    let subs: Vec<Value> = ids
        .iter()
        .enumerate()
        .map(|(i, id)| json!({"id": i, "channelId": id}))
        .collect();
    fox.send_text(json!({"op": "subscribe", "subscriptions": subs}));
    // The subscription's full picture first, then a run as fast as it goes.
    fox.until("the first poses", |_, m| match m {
        In::Data { sub: 0, .. } => Some(()),
        _ => None,
    });
    let start = get(&server, "/status");
    post(&server, "/resume", "");
    let begun = Instant::now();
    let counts = count_messages(&mut fox, begun + Duration::from_secs(3));
    let wall = begun.elapsed().as_secs_f64();
    post(&server, "/pause", "");
    let end = get(&server, "/status");
    let simulated = end["time"].as_f64().unwrap() - start["time"].as_f64().unwrap();
    // At max speed the run goes many times faster than real time; the poses it records
    // at 15 Hz simulated would be hundreds a second, the client gets at most 10.
    assert!(simulated > 20.0 * wall, "{simulated} s in {wall} s");
    let tf = counts.get(&0).copied().unwrap_or(0);
    let fraction = counts.get(&1).copied().unwrap_or(0);
    assert!(tf >= 5, "{counts:?}");
    // Beyond the rate: the full picture sent when the client subscribed (once per
    // channel it subscribed to, at most), and a gate opening half a period early.
    assert!((tf as f64) <= 10.0 * wall + 4.0, "{tf} poses in {wall} s");
    assert!(
        (fraction as f64) <= 2.0 * wall + 4.0,
        "{fraction} in {wall} s"
    );
    let sent = &end["live_sent"];
    assert!(sent["tf"].as_u64().unwrap() >= tf, "{sent}");
    drop(fox);
    let out = interrupt(server);
    assert!(out.contains("stopped (interrupted)"), "{out}");

    // The recording has every pose at its own 15 Hz (every second step of 1/30 s, and
    // the first).
    let file = rec.join("arena-2x2.5-seed1-000.mcap");
    let info = antcov(&["info", s(&file), "--json"]);
    assert!(
        info.status.success(),
        "{}",
        String::from_utf8_lossy(&info.stderr)
    );
    let info: Value = serde_json::from_slice(&info.stdout).unwrap();
    let recorded = info["messages"]["/tf"]
        .as_u64()
        .unwrap_or_else(|| panic!("no /tf count in {info}"));
    let steps = end["steps"].as_u64().unwrap();
    let expected = steps / 2 + 1;
    assert!(
        recorded.abs_diff(expected) <= 2,
        "recorded {recorded} poses over {steps} steps"
    );
    let out = antcov(&["replay", s(&file), "--verify"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn live_rates_out_of_range_are_refused_before_anything_listens() {
    for (flag, says) in [
        (
            "tf=0",
            "--live-rate tf=0: 0 is out of range: expected 0.01 to 1000 Hz",
        ),
        ("poses=3", "unknown topic poses"),
        ("grids", "expected KEY=HZ"),
    ] {
        // Were it taken, the run would end at once.
        let out = antcov(&[
            "serve",
            "arena-2x2.5",
            "--port",
            "0",
            "--ws-port",
            "0",
            "--until",
            "0.1",
            "--live-rate",
            flag,
        ]);
        assert_eq!(out.status.code(), Some(2), "{flag}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(says), "{flag}: {err}");
    }
}
