//! `antcov serve WORLD`: a run that goes on until stopped, watched live in Foxglove over
//! its WebSocket, steered through an HTTP/JSON API and recorded as MCAP files.
//!
//! Threads: the simulation runs on the main thread ([`engine`]); a small tokio runtime
//! serves the Foxglove WebSocket (the SDK's server, on a context of its own that gets
//! the topics thinned to wall-clock rates, [`live`]; the recording's context gets them
//! all) and the HTTP API ([`http`], axum). The two sides meet in a bounded request queue
//! and a shared status; a slow client loses messages (the SDK drops its oldest) but
//! never holds the simulation up. Foxglove steers the run through the WebSocket's
//! services, parameters and published commands ([`control`]), which take the HTTP API's
//! path.
//!
//! - [`pace`]: the simulation rate and its clock.
//! - [`engine`]: the simulation thread and the requests it takes.
//! - [`live`]: what live clients see, and how often.
//! - [`http`]: the API's routes, access token and errors.
//! - [`page`]: the page a browser shows (`GET /`).
//! - [`control`]: the WebSocket's services, parameters and client publishing.
//! - [`params`]: the run as parameters.
//! - [`record`]: the rotating recording.
//! - [`snapshot`]: the trail picture.
//! - [`state`]: the status and the event history.

pub mod control;
pub mod engine;
pub mod http;
pub mod live;
pub mod pace;
pub mod page;
pub mod params;
pub mod record;
pub mod snapshot;
pub mod state;

use std::io::Write as _;
use std::net::IpAddr;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use ant_sim::scenario::Scenario;
use ant_sim::sim::Simulation;
use anyhow::Context as _;
use foxglove::websocket::Capability;
use foxglove::{Context, WebSocketServer};

use self::control::Control;
use self::engine::{Engine, Envelope, LogFlags, Setup};
use self::live::{Live, LiveRates};
use self::pace::Rate;
use self::record::Recording;
use crate::cli::ServeArgs;
use crate::error::Usage;
use ant_log::LogOptions;
use ant_log::publisher::Publisher;

/// Requests queued for the simulation thread at most; more get 503 until it catches up.
const QUEUE: usize = 64;

/// Shortest access token accepted, characters.
const MIN_TOKEN: usize = 16;

/// Messages the WebSocket server queues per client before it drops the oldest: a few
/// seconds of every topic at the default rates.
const CLIENT_BACKLOG: usize = 1024;

/// Set by Ctrl-C or SIGTERM: the server stops, finishing its recording.
static STOP: AtomicBool = AtomicBool::new(false);

/// Longest token file read, bytes: a token is a line, and `/dev/zero` must not be read
/// for good.
const MAX_TOKEN_FILE: u64 = 4096;

/// The text of a token file: a regular file (a FIFO would block the start, a device
/// could be endless) of at most [`MAX_TOKEN_FILE`] bytes.
fn read_token_file(path: &std::path::Path) -> anyhow::Result<String> {
    use std::io::Read as _;
    let regular = |m: &std::fs::Metadata| {
        if m.is_file() {
            Ok(())
        } else {
            Err(anyhow::anyhow!(
                "not a regular file (a directory, FIFO, socket or device)"
            ))
        }
    };
    // Checked before it is opened (opening a FIFO waits for a writer) and again on the
    // file opened.
    regular(&std::fs::metadata(path)?)?;
    let file = std::fs::File::open(path)?;
    let meta = file.metadata()?;
    regular(&meta)?;
    if meta.len() > MAX_TOKEN_FILE {
        anyhow::bail!(
            "{} bytes: a token file holds one token, at most {MAX_TOKEN_FILE} bytes",
            meta.len()
        );
    }
    let mut text = String::new();
    file.take(MAX_TOKEN_FILE).read_to_string(&mut text)?;
    Ok(text)
}

/// The access token: from `--token-file`, or from `ANTCOV_TOKEN`.
fn token(args: &ServeArgs) -> anyhow::Result<Option<String>> {
    let (token, from) = match &args.token_file {
        Some(path) => (
            read_token_file(path)
                .with_context(|| format!("--token-file {}: cannot read it", path.display()))?,
            format!("--token-file {}", path.display()),
        ),
        None => match std::env::var("ANTCOV_TOKEN") {
            Ok(t) => (t, "ANTCOV_TOKEN".to_owned()),
            Err(_) => return Ok(None),
        },
    };
    let token = token.trim().to_owned();
    if token.len() < MIN_TOKEN || !token.chars().all(|c| c.is_ascii_graphic()) {
        return Err(Usage(format!(
            "{from}: the token must be at least {MIN_TOKEN} printable characters without spaces"
        ))
        .into());
    }
    Ok(Some(token))
}

/// What `antcov serve` runs, checked before anything listens.
struct Plan {
    scenario: Scenario,
    sim: Simulation,
    rate: Rate,
    bind: IpAddr,
    token: Option<String>,
    options: LogOptions,
    live_rates: LiveRates,
    recording: Option<Recording>,
}

/// `--until`, checked: a positive, finite number of seconds.
fn check_until(until: Option<f64>) -> anyhow::Result<()> {
    match until {
        Some(u) if !(u.is_finite() && u > 0.0) => Err(Usage(format!(
            "--until {u} is out of range: expected a positive number of seconds"
        ))
        .into()),
        _ => Ok(()),
    }
}

/// The address to bind, and the token a non-loopback one needs.
fn bind_and_token(args: &ServeArgs) -> anyhow::Result<(IpAddr, Option<String>)> {
    let bind: IpAddr = args.bind.parse().map_err(|_| {
        Usage(format!(
            "--bind {}: not an IP address (127.0.0.1, ::1, 0.0.0.0, ...)",
            args.bind
        ))
    })?;
    let token = token(args)?;
    if !bind.is_loopback() && token.is_none() {
        return Err(Usage(format!(
            "--bind {bind}: not a loopback address: set an access token (--token-file FILE or \
             ANTCOV_TOKEN) so that only you can control the run"
        ))
        .into());
    }
    Ok((bind, token))
}

impl Plan {
    /// Every flag checked, the run built and its memory guarded, the recording's
    /// directory ready.
    fn new(args: &ServeArgs) -> anyhow::Result<Self> {
        crate::budget::guard()?;
        let world = crate::run_flags::configure_world(
            &args.world,
            &args.set,
            args.robots,
            args.controller,
            args.trails,
        )?;
        let rate = Rate::parse(&args.speed).map_err(|e| Usage(format!("--speed {e}")))?;
        check_until(args.until)?;
        let (bind, token) = bind_and_token(args)?;
        let seed = args.seed.unwrap_or(world.spec().run.seed);
        crate::budget::world_estimate(&world).check()?;
        let scenario = Scenario::new(world, seed, 0);
        let dt = scenario.world().spec().run.dt;
        let options = LogOptions::from_flags(&args.log_topics, &args.log_rate, dt)?;
        let live_rates = LiveRates::from_flags(&args.live_rate).map_err(Usage)?;
        let sim = Simulation::new(&scenario)
            .map_err(|e| Usage(format!("{}: {e}", scenario.world().origin())))?;
        let recording = match &args.record {
            Some(dir) => Some(Recording::new(
                dir,
                &record::stem(&scenario),
                args.rotate_size.saturating_mul(1024 * 1024),
                args.rotate_every,
                &scenario,
                &options,
                args.force,
            )?),
            None => None,
        };
        Ok(Self {
            scenario,
            sim,
            rate,
            bind,
            token,
            options,
            live_rates,
            recording,
        })
    }
}

/// The listening side: the runtime, the Foxglove WebSocket server (on the live context)
/// and the HTTP listener.
struct Listening {
    runtime: tokio::runtime::Runtime,
    live_ctx: Arc<Context>,
    ws: Arc<foxglove::WebSocketServerHandle>,
    listener: tokio::net::TcpListener,
}

fn listen(args: &ServeArgs, plan: &Plan, control: &Arc<Control>) -> anyhow::Result<Listening> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .thread_name("antcov-serve")
        .build()
        .context("cannot start the server's runtime")?;
    let live_ctx = Context::new();
    let bind = plan.bind;
    let ws = runtime
        .block_on(
            WebSocketServer::new()
                .name(format!("antcov {}", plan.scenario.world().spec().name))
                .bind(bind.to_string(), args.ws_port)
                .message_backlog_size(CLIENT_BACKLOG)
                .capabilities([Capability::Time, Capability::ClientPublish])
                .supported_encodings(["json"])
                .services(control::services(control))
                .listener(Arc::new(control::Listener(Arc::clone(control))))
                .parameter_handler(Arc::new(control::Parameters(Arc::clone(control))))
                .context(&live_ctx)
                .start(),
        )
        .with_context(|| format!("--ws-port {}: cannot listen on {bind}", args.ws_port))?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind((bind, args.port)))
        .with_context(|| format!("--port {}: cannot listen on {bind}", args.port))?;
    Ok(Listening {
        runtime,
        live_ctx,
        ws: Arc::new(ws),
        listener,
    })
}

/// Runs `antcov serve`.
pub fn run(args: ServeArgs) -> anyhow::Result<()> {
    let plan = Plan::new(&args)?;
    let (tx, rx) = std::sync::mpsc::sync_channel::<Envelope>(QUEUE);
    let shared = Engine::shared(&plan.sim);
    let api = http::Api::new(Arc::clone(&shared), tx, plan.token.clone());
    let resend = Arc::new(AtomicBool::new(false));
    let control = Control::new(api.clone(), Arc::clone(&resend));
    let Listening {
        runtime,
        live_ctx,
        ws,
        listener,
    } = listen(&args, &plan, &control)?;
    drop(control);
    let http_addr = listener.local_addr()?;
    let Plan {
        scenario,
        sim,
        rate,
        bind,
        token: _,
        options,
        live_rates,
        recording,
    } = plan;
    let dt = scenario.world().spec().run.dt;
    // The recording's own context: every message at its rate, whatever the live side
    // sends.
    let ctx = Context::new();
    let publisher = match &recording {
        Some(_) => Some(Publisher::new(&ctx, dt, &options)?),
        None => None,
    };
    let live = Live::new(
        &live_ctx,
        dt,
        &options,
        live_rates,
        Some(Arc::clone(&ws)),
        resend,
    )?;
    let clients = {
        let ws = Arc::clone(&ws);
        Box::new(move || ws.client_count())
    };
    let mut engine = Engine::new(
        Setup {
            sim,
            ctx: Arc::clone(&ctx),
            publisher,
            live,
            log_flags: LogFlags {
                topics: args.log_topics.clone(),
                rates: args.log_rate.clone(),
            },
            recording,
            rate,
            paused: args.paused,
            until: args.until,
            clients,
        },
        rx,
        Arc::clone(&shared),
    );
    // The first status a client can read is the run's, before the engine's first refresh.
    if let Ok(mut status) = shared.status.lock() {
        status.paused = args.paused;
        status.rate = rate;
    }
    let (quit, quit_rx) = tokio::sync::oneshot::channel::<()>();
    let server = runtime.spawn(http::serve(listener, http::router(api), async {
        let _ = quit_rx.await;
    }));

    crate::signals::install(&STOP, "the recording will be closed");
    print_start(&scenario, &engine, rate, http_addr, bind, ws.port());
    let outcome = engine.run(&STOP);
    let ran = engine.wall_seconds();
    let _ = quit.send(());
    let _ = runtime
        .block_on(async { tokio::time::timeout(std::time::Duration::from_secs(5), server).await });
    drop(engine_clients(&mut engine));
    if let Ok(ws) = Arc::try_unwrap(ws) {
        // A stalled client would hold the server's stop until it went away.
        runtime.block_on(async {
            let _ = tokio::time::timeout(std::time::Duration::from_secs(2), ws.stop().wait()).await;
        });
    }
    runtime.shutdown_timeout(std::time::Duration::from_secs(2));
    let reason = outcome?;
    print_end(&engine, reason, ran);
    Ok(())
}

/// The lines that say what runs and where it listens. A closed stdout must not stop the
/// server: what is printed here is for a person.
fn print_start(
    scenario: &Scenario,
    engine: &Engine,
    rate: Rate,
    http_addr: std::net::SocketAddr,
    bind: IpAddr,
    ws_port: u16,
) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "antcov serve: {}, {} robots, seed {}, rate {}",
        scenario.world().spec().name,
        engine.sim().robot_ids().count(),
        scenario.seed(),
        serde_json::to_string(&rate).unwrap_or_default()
    );
    let _ = writeln!(
        out,
        "listening http=http://{http_addr} ws=ws://{bind}:{ws_port}"
    );
    let _ = out.flush();
}

/// The line that says how the run ended, and the files recorded.
fn print_end(engine: &Engine, reason: &str, ran: f64) {
    let sim = engine.sim();
    let times: Vec<String> = sim
        .coverage()
        .cover_times()
        .iter()
        .map(|t| format!("{t:.1}"))
        .collect();
    let mut out = std::io::stdout().lock();
    let _ = writeln!(
        out,
        "antcov serve: stopped ({reason}) at {:.1} simulated s ({} steps) after {:.1} wall s; \
         {} coverages [{}] s; covered {:.1} % of coverage {}",
        sim.time(),
        sim.steps(),
        ran,
        sim.coverage().completed(),
        times.join(", "),
        100.0 * sim.coverage().covered_fraction(),
        sim.coverage().completed() + 1,
    );
    for f in engine.recorded() {
        let _ = writeln!(out, "recorded {}", f.display());
    }
}

/// Drops the engine's hold on the WebSocket handle, so the server can be stopped.
fn engine_clients(engine: &mut Engine) -> Box<dyn Fn() -> usize + Send> {
    engine.take_clients()
}
