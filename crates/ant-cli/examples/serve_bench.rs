//! How much a watching client slows `antcov serve --speed max`: runs the same served run
//! with no client, with one Foxglove client on loopback subscribed to every topic and
//! reading everything, and with one that subscribes to every topic and then reads
//! nothing, interleaved, and prints each run's simulated seconds per wall second and the
//! reading client's received messages per wall second, per topic.
//!
//! ```text
//! cargo build --release -p ant-cli --bin antcov
//! cargo run --release -p ant-cli --example serve_bench -- [ANTCOV] [WORLD] [ROBOTS] [UNTIL] [ROUNDS]
//! ```
//! (defaults: `target/release/antcov factory-25x25 10 1800 2`).

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::TcpStream;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{Value, json};

/// One served run: simulated seconds, wall seconds, and per topic what the client got
/// (messages, bytes).
struct Run {
    simulated: f64,
    wall: f64,
    topics: BTreeMap<String, (u64, u64)>,
}

fn field<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    line.split_whitespace().find_map(|w| w.strip_prefix(key))
}

/// The number before `unit` in `line` ("... at 1800.0 simulated s ... after 12.3 wall s").
fn number_before(line: &str, unit: &str) -> Option<f64> {
    let at = line.find(unit)?;
    line[..at].split_whitespace().last()?.parse().ok()
}

/// Who watches a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Client {
    None,
    Reading,
    Idle,
}

impl Client {
    fn label(self) -> &'static str {
        match self {
            Self::None => "no client   ",
            Self::Reading => "reading     ",
            Self::Idle => "not reading ",
        }
    }
}

fn run(
    antcov: &str,
    world: &str,
    robots: &str,
    until: &str,
    client: Client,
) -> Result<Run, String> {
    let mut child = Command::new(antcov)
        .args(["serve", world, "--robots", robots, "--speed", "max"])
        .args([
            "--until",
            until,
            "--port",
            "0",
            "--ws-port",
            "0",
            "--paused",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .map_err(|e| format!("{antcov}: {e}"))?;
    let mut out = BufReader::new(child.stdout.take().ok_or("no stdout")?);
    let mut line = String::new();
    let mut ws_url = None;
    let mut http = None;
    for _ in 0..10 {
        line.clear();
        if out.read_line(&mut line).map_err(|e| e.to_string())? == 0 {
            return Err("the server exited before it listened".into());
        }
        if line.starts_with("listening") {
            ws_url = field(&line, "ws=").map(str::to_owned);
            http = field(&line, "http=").map(str::to_owned);
            break;
        }
    }
    let ws_url = ws_url.ok_or("no ws= line")?;
    let http = http.ok_or("no http= line")?;
    let mut topics = BTreeMap::new();
    // Both runs start paused and are resumed once the client (if any) has subscribed,
    // so the wall time counts the run only.
    let (done_tx, done) = std::sync::mpsc::channel::<()>();
    let reader = if client != Client::None {
        let (ready, subscribed) = std::sync::mpsc::channel();
        let idle = (client == Client::Idle).then_some(done);
        let r = std::thread::spawn(move || read_everything(&ws_url, ready, idle));
        subscribed
            .recv_timeout(Duration::from_secs(30))
            .map_err(|_| "the client did not subscribe")?;
        Some(r)
    } else {
        None
    };
    let agent: ureq::Agent = ureq::Agent::config_builder()
        .timeout_global(Some(Duration::from_secs(30)))
        .build()
        .into();
    agent
        .post(&format!("{http}/resume"))
        .send("")
        .map_err(|e| format!("POST /resume: {e}"))?;
    let resumed = Instant::now();
    let mut end = String::new();
    loop {
        line.clear();
        if out.read_line(&mut line).map_err(|e| e.to_string())? == 0 {
            break;
        }
        if line.contains("stopped (") {
            end = line.clone();
            break;
        }
    }
    let wall = resumed.elapsed().as_secs_f64();
    let _ = done_tx.send(());
    let _ = child.wait();
    if let Some(r) = reader {
        topics = r.join().map_err(|_| "the client panicked")??;
    }
    Ok(Run {
        simulated: number_before(&end, "simulated s").ok_or_else(|| format!("no end: {end}"))?,
        wall,
        topics,
    })
}

/// Subscribes to every channel advertised and reads until the server goes away; with
/// `idle`, reads nothing more once subscribed, until told the run is over.
fn read_everything(
    url: &str,
    ready: std::sync::mpsc::Sender<()>,
    idle: Option<std::sync::mpsc::Receiver<()>>,
) -> Result<BTreeMap<String, (u64, u64)>, String> {
    use tungstenite::client::IntoClientRequest as _;
    let addr = url.trim_start_matches("ws://");
    let stream = TcpStream::connect(addr).map_err(|e| e.to_string())?;
    stream
        .set_read_timeout(Some(Duration::from_secs(30)))
        .map_err(|e| e.to_string())?;
    let mut request = url.into_client_request().map_err(|e| e.to_string())?;
    request.headers_mut().insert(
        "Sec-WebSocket-Protocol",
        "foxglove.sdk.v1".parse().map_err(|_| "header")?,
    );
    let (mut ws, _) = tungstenite::client(request, stream).map_err(|e| e.to_string())?;
    let mut by_sub: BTreeMap<u32, String> = BTreeMap::new();
    let mut counts: BTreeMap<String, (u64, u64)> = BTreeMap::new();
    let mut next_sub = 0u32;
    while let Ok(msg) = ws.read() {
        match msg {
            tungstenite::Message::Text(t) => {
                let v: Value = serde_json::from_str(&t).unwrap_or_default();
                if v["op"] == "advertise" {
                    let mut subs = Vec::new();
                    for c in v["channels"].as_array().into_iter().flatten() {
                        by_sub.insert(next_sub, c["topic"].as_str().unwrap_or("?").to_owned());
                        subs.push(json!({"id": next_sub, "channelId": c["id"]}));
                        next_sub += 1;
                    }
                    let m = json!({"op": "subscribe", "subscriptions": subs});
                    if ws.send(tungstenite::Message::text(m.to_string())).is_err() {
                        break;
                    }
                    // The first batch holds every topic of the run.
                    let _ = ready.send(());
                    if let Some(done) = &idle {
                        let _ = done.recv_timeout(Duration::from_secs(600));
                        return Ok(counts);
                    }
                }
            }
            tungstenite::Message::Binary(b) if b.first() == Some(&1) && b.len() >= 13 => {
                let sub = u32::from_le_bytes([b[1], b[2], b[3], b[4]]);
                let topic = by_sub.get(&sub).cloned().unwrap_or_else(|| "?".into());
                let e = counts.entry(topic).or_default();
                e.0 += 1;
                e.1 += b.len() as u64;
            }
            tungstenite::Message::Binary(b) if b.first() == Some(&2) => {
                let e = counts.entry("(time)".into()).or_default();
                e.0 += 1;
                e.1 += b.len() as u64;
            }
            _ => {}
        }
    }
    Ok(counts)
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_owned());
    let antcov = arg(0, "target/release/antcov");
    let world = arg(1, "factory-25x25");
    let robots = arg(2, "10");
    let until = arg(3, "1800");
    let rounds: usize = arg(4, "2").parse().map_err(|_| "ROUNDS: a number")?;
    println!("{world}, {robots} robots, --speed max --until {until}, {rounds} rounds");
    let started = Instant::now();
    let kinds = [Client::None, Client::Reading, Client::Idle];
    let mut speeds: [Vec<f64>; 3] = Default::default();
    for round in 0..rounds {
        // Interleaved, the order turned every round, so that a change in the machine's
        // load falls on all three.
        for k in 0..kinds.len() {
            let which = (k + round) % kinds.len();
            let client = kinds[which];
            let r = run(&antcov, &world, &robots, &until, client)?;
            let speed = r.simulated / r.wall;
            println!(
                "round {round} {}: {:.1} simulated s in {:.2} wall s = {speed:.1} x real time",
                client.label(),
                r.simulated,
                r.wall
            );
            speeds[which].push(speed);
            if client == Client::Reading {
                let (mut n, mut bytes) = (0, 0);
                for (topic, (m, b)) in &r.topics {
                    println!(
                        "    {topic:<22} {m:>7} messages {:>8.1}/s {:>9.1} KB",
                        *m as f64 / r.wall,
                        *b as f64 / 1e3
                    );
                    n += m;
                    bytes += b;
                }
                println!(
                    "    {:<22} {n:>7} messages {:>8.1}/s {:>9.1} KB",
                    "all",
                    n as f64 / r.wall,
                    bytes as f64 / 1e3
                );
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let none = mean(&speeds[0]);
    println!(
        "mean: no client {none:.1} x; reading {:.1} x ({:.0} %); not reading {:.1} x ({:.0} %); \
         {:.0} s in all",
        mean(&speeds[1]),
        100.0 * mean(&speeds[1]) / none,
        mean(&speeds[2]),
        100.0 * mean(&speeds[2]) / none,
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
