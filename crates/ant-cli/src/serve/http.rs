//! The HTTP/JSON API (described in `docs/serve-api.yaml`): axum handlers that read the
//! shared status and events, or pass a request to the simulation thread through a
//! bounded queue and wait for its reply. Every error is a JSON `{"error": ...}` with a
//! 4xx or 5xx status; no request can stop the server.
//!
//! No client can hold the server either: [`serve`] caps the connections at
//! [`MAX_CONNECTIONS`] (one more is told 503 and closed), closes one that sends no
//! complete request head within [`HEADER_TIMEOUT`] (also between requests on a kept-alive
//! connection) or no complete body within [`BODY_TIMEOUT`], and answers a head over
//! [`MAX_HEAD`] with 431 and a body over [`MAX_BODY`] with 413. Snapshots, which hold a
//! copy of the whole state while they are built, run [`MAX_SNAPSHOTS`] at a time.

use std::future::Future;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{SyncSender, TrySendError};
use std::time::Duration;

use ant_sim::command::Command;
use axum::Json;
use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::rejection::QueryRejection;
use axum::extract::{DefaultBodyLimit, Query, Request as HttpRequest, State};
use axum::http::{StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Deserialize;
use serde_json::json;
use tokio::io::{AsyncReadExt as _, AsyncWriteExt as _};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Semaphore, oneshot, watch};

use super::engine::{Envelope, MAX_COMMANDS, MAX_STEP_REQUEST, Reply, Request, Shared};
use super::pace::Rate;
use super::state::EVENT_PAGE_MAX;

/// Largest request body, bytes: a hundred commands fit many times over.
pub const MAX_BODY: usize = 64 * 1024;

/// Most bytes of a body over [`MAX_BODY`] read (and dropped) before the 413 is sent.
const DRAIN_MAX: usize = 1024 * 1024;

/// Largest request head (request line and headers), bytes; a larger one gets 431.
pub const MAX_HEAD: usize = 16 * 1024;

/// Most headers one request may carry; more get 431.
pub const MAX_HEADERS: usize = 64;

/// What the HTTP parser itself holds at most before it gives up with its own bare 431:
/// well above [`MAX_HEAD`] and [`MAX_HEADERS`], so that every head a client could mean
/// gets the JSON answer.
const PARSER_BUFFER: usize = 256 * 1024;
const PARSER_HEADERS: usize = 1024;

/// Connections served at once; one more is answered 503 and closed, so idle
/// connections cannot use up the process's file descriptors.
pub const MAX_CONNECTIONS: usize = 256;

/// Connections beyond [`MAX_CONNECTIONS`] being told 503 at once; more are closed
/// without an answer.
const MAX_REFUSING: usize = 64;

/// Time a client has to send a request's head, and on a kept-alive connection the time
/// it may stay idle before its next request.
pub const HEADER_TIMEOUT: Duration = Duration::from_secs(10);

/// Time a client has to send a request's body once its head is in.
pub const BODY_TIMEOUT: Duration = Duration::from_secs(10);

/// Snapshots (`/snapshot/...`) being built at once; more get 503.
pub const MAX_SNAPSHOTS: usize = 2;

/// Longest a request waits for the simulation thread (stepping 100 000 steps of a large
/// world takes a while).
const REPLY_TIMEOUT: Duration = Duration::from_secs(300);

/// What every handler shares.
#[derive(Debug, Clone)]
pub struct Api {
    /// The status and events.
    pub shared: Arc<Shared>,
    /// The queue to the simulation thread.
    pub requests: SyncSender<Envelope>,
    /// The token control requests must carry, if one is set.
    pub token: Option<Arc<str>>,
    /// Permits for snapshots in progress ([`MAX_SNAPSHOTS`]).
    pub snapshots: Arc<Semaphore>,
}

impl Api {
    /// The handlers' state; `token`: what control requests must carry, if anything.
    pub fn new(shared: Arc<Shared>, requests: SyncSender<Envelope>, token: Option<String>) -> Self {
        Self {
            shared,
            requests,
            token: token.map(Arc::from),
            snapshots: Arc::new(Semaphore::new(MAX_SNAPSHOTS)),
        }
    }
}

/// An error response.
#[derive(Debug)]
pub struct ApiError(StatusCode, String);

impl ApiError {
    /// What went wrong.
    pub fn message(&self) -> &str {
        &self.1
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        (self.0, Json(json!({"error": self.1}))).into_response()
    }
}

fn bad(message: impl Into<String>) -> ApiError {
    ApiError(StatusCode::BAD_REQUEST, message.into())
}

/// The API's routes over `api`.
pub fn router(api: Api) -> Router {
    Router::new()
        .route("/health", get(health))
        .route("/status", get(status))
        .route("/events", get(events))
        .route("/commands", post(commands))
        .route("/pause", post(pause))
        .route("/resume", post(resume))
        .route("/step", post(step))
        .route("/speed", post(speed))
        .route("/reset", post(reset))
        .route("/snapshot/trail.png", get(trail_png))
        .route("/snapshot/state.json", get(state_json))
        .route("/snapshot/view.png", get(view_png))
        .route("/", get(super::page::index))
        .route("/page.js", get(super::page::script))
        .route("/page.css", get(super::page::style))
        .method_not_allowed_fallback(method_not_allowed)
        .fallback(not_found)
        .layer(middleware::from_fn_with_state(api.clone(), authorize))
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .layer(middleware::from_fn(bounded))
        .with_state(api)
}

/// The 503 a connection beyond [`MAX_CONNECTIONS`] gets, whatever it asked.
fn too_many_connections() -> Vec<u8> {
    let body = json!({
        "error": format!(
            "the server has {MAX_CONNECTIONS} connections open, its most: try again later"
        )
    })
    .to_string();
    format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\n\
         content-length: {}\r\nretry-after: 1\r\nconnection: close\r\n\r\n{body}",
        body.len()
    )
    .into_bytes()
}

/// Serves `router` on `listener` until `quit` resolves (connections then finish the
/// request they are on), with the bounds in the module docs.
pub async fn serve(listener: TcpListener, router: Router, quit: impl Future<Output = ()>) {
    let open = Arc::new(Semaphore::new(MAX_CONNECTIONS));
    let refusing = Arc::new(Semaphore::new(MAX_REFUSING));
    let (stop_tx, stop_rx) = watch::channel(false);
    let mut builder = hyper::server::conn::http1::Builder::new();
    builder
        .timer(hyper_util::rt::TokioTimer::new())
        .header_read_timeout(HEADER_TIMEOUT)
        .max_buf_size(PARSER_BUFFER)
        .max_headers(PARSER_HEADERS);
    let builder = Arc::new(builder);
    tokio::pin!(quit);
    loop {
        let stream = tokio::select! {
            () = &mut quit => break,
            accepted = listener.accept() => match accepted {
                Ok((stream, _)) => stream,
                // Out of descriptors or a connection reset before it was taken: wait a
                // little rather than spin, and go on.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(20)).await;
                    continue;
                }
            },
        };
        let Ok(permit) = Arc::clone(&open).try_acquire_owned() else {
            if let Ok(permit) = Arc::clone(&refusing).try_acquire_owned() {
                tokio::spawn(async move {
                    refuse(stream).await;
                    drop(permit);
                });
            }
            continue;
        };
        let service = hyper_util::service::TowerToHyperService::new(router.clone());
        let builder = Arc::clone(&builder);
        let mut stop = stop_rx.clone();
        tokio::spawn(async move {
            let io = hyper_util::rt::TokioIo::new(stream);
            let conn = builder.serve_connection(io, service);
            tokio::pin!(conn);
            let stopped = tokio::select! {
                _ = conn.as_mut() => false,
                r = stop.wait_for(|s| *s) => r.is_ok(),
            };
            if stopped {
                conn.as_mut().graceful_shutdown();
                let _ = tokio::time::timeout(Duration::from_secs(5), conn).await;
            }
            drop(permit);
        });
    }
    let _ = stop_tx.send(true);
}

/// Tells a connection beyond the cap that the server is full, then closes it, reading
/// (briefly, a little) what it sent so that the close does not reset the answer away.
async fn refuse(mut stream: TcpStream) {
    let _ = tokio::time::timeout(Duration::from_secs(1), async {
        if stream.write_all(&too_many_connections()).await.is_ok() {
            let _ = stream.shutdown().await;
            let mut sink = [0u8; 4096];
            for _ in 0..16 {
                match stream.read(&mut sink).await {
                    Ok(n) if n > 0 => {}
                    _ => break,
                }
            }
        }
    })
    .await;
}

/// Refuses a head over [`MAX_HEAD`] or [`MAX_HEADERS`] (431) and a body over
/// [`MAX_BODY`] (413) or not sent within [`BODY_TIMEOUT`] (408), as JSON; the handlers
/// get the body whole.
async fn bounded(request: HttpRequest, next: Next) -> Result<Response, ApiError> {
    let head = request.method().as_str().len()
        + request.uri().to_string().len()
        + request
            .headers()
            .iter()
            .map(|(k, v)| k.as_str().len() + v.len() + 4)
            .sum::<usize>();
    if head > MAX_HEAD || request.headers().len() > MAX_HEADERS {
        return Err(ApiError(
            StatusCode::REQUEST_HEADER_FIELDS_TOO_LARGE,
            format!(
                "the request head is {head} bytes in {} headers: expected at most {MAX_HEAD} \
                 bytes and {MAX_HEADERS} headers",
                request.headers().len()
            ),
        ));
    }
    let too_large = || {
        ApiError(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("the body is larger than {MAX_BODY} bytes, the most a request may carry"),
        )
    };
    let declared = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.parse::<u64>().ok());
    let (parts, body) = request.into_parts();
    if declared.is_some_and(|n| n > MAX_BODY as u64) {
        // Read (and drop) what the client sends first, up to a bound, so that it is
        // not cut off mid-send and can read the answer.
        let mut body = body;
        let _ = tokio::time::timeout(BODY_TIMEOUT, async {
            let mut read = 0;
            while read <= DRAIN_MAX {
                match http_body_util::BodyExt::frame(&mut body).await {
                    Some(Ok(f)) => read += f.data_ref().map_or(0, |d| d.len()),
                    _ => break,
                }
            }
        })
        .await;
        return Err(too_large());
    }
    let limited = http_body_util::Limited::new(body, MAX_BODY);
    let collected = tokio::time::timeout(BODY_TIMEOUT, http_body_util::BodyExt::collect(limited))
        .await
        .map_err(|_| {
            ApiError(
                StatusCode::REQUEST_TIMEOUT,
                format!(
                    "the body did not arrive within {} s",
                    BODY_TIMEOUT.as_secs()
                ),
            )
        })?;
    let bytes = match collected {
        Ok(c) => c.to_bytes(),
        Err(e) if e.is::<http_body_util::LengthLimitError>() => return Err(too_large()),
        Err(e) => return Err(bad(format!("cannot read the body: {e}"))),
    };
    Ok(next
        .run(HttpRequest::from_parts(parts, Body::from(bytes)))
        .await)
}

/// Paths anyone may read, token or not: liveness, the status and the page (which holds
/// nothing of the run: it asks for the token and sends it itself).
fn is_open(path: &str) -> bool {
    matches!(path, "/health" | "/status" | "/" | "/page.js" | "/page.css")
}

/// Equal strings, compared in time that does not depend on where they differ.
pub fn same(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

async fn authorize(
    State(api): State<Api>,
    request: HttpRequest,
    next: Next,
) -> Result<Response, ApiError> {
    if let Some(token) = &api.token
        && !is_open(request.uri().path())
    {
        let given = request
            .headers()
            .get(header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        if !given.is_some_and(|g| same(g.as_bytes(), token.as_bytes())) {
            return Err(ApiError(
                StatusCode::UNAUTHORIZED,
                "this request needs the server's access token: Authorization: Bearer TOKEN".into(),
            ));
        }
    }
    Ok(next.run(request).await)
}

/// Passes `request` to the simulation thread and waits for the reply.
pub async fn ask(api: &Api, request: Request) -> Result<Reply, ApiError> {
    let (tx, rx) = oneshot::channel();
    match api.requests.try_send(Envelope { request, reply: tx }) {
        Ok(()) => {}
        Err(TrySendError::Full(_)) => {
            api.shared.busy.fetch_add(1, Ordering::Relaxed);
            return Err(ApiError(
                StatusCode::SERVICE_UNAVAILABLE,
                "the simulation is busy with earlier requests: try again".into(),
            ));
        }
        Err(TrySendError::Disconnected(_)) => return Err(stopping()),
    }
    match tokio::time::timeout(REPLY_TIMEOUT, rx).await {
        Ok(Ok(reply)) => Ok(reply),
        Ok(Err(_)) => Err(stopping()),
        Err(_) => Err(ApiError(
            StatusCode::GATEWAY_TIMEOUT,
            "the simulation did not answer in time".into(),
        )),
    }
}

fn stopping() -> ApiError {
    ApiError(
        StatusCode::SERVICE_UNAVAILABLE,
        "the server is stopping".into(),
    )
}

/// The reply as a response.
fn respond(reply: Reply) -> Response {
    match reply {
        Reply::Status(s) => Json(s).into_response(),
        Reply::Applied(applied) => Json(json!({"applied": applied})).into_response(),
        Reply::Refused {
            index,
            error,
            applied,
        } => (
            StatusCode::UNPROCESSABLE_ENTITY,
            Json(json!({
                "error": format!("commands[{index}]: {error}"),
                "index": index,
                "applied": applied,
            })),
        )
            .into_response(),
        Reply::Conflict(m) => ApiError(StatusCode::CONFLICT, m).into_response(),
        Reply::Png(png) => ([(header::CONTENT_TYPE, "image/png")], png).into_response(),
        Reply::View(_) => ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the page's picture came where it was not asked for".into(),
        )
        .into_response(),
        Reply::Json(v) => Json(v).into_response(),
        Reply::Parameters(p) => Json(p).into_response(),
        Reply::Invalid(m) => ApiError(StatusCode::UNPROCESSABLE_ENTITY, m).into_response(),
        Reply::Failed(m) => ApiError(StatusCode::INTERNAL_SERVER_ERROR, m).into_response(),
    }
}

async fn health(State(api): State<Api>) -> Json<serde_json::Value> {
    let (time, steps) = api
        .shared
        .status
        .lock()
        .map(|s| (s.time, s.steps))
        .unwrap_or((f64::NAN, 0));
    Json(json!({"ok": true, "time": time, "steps": steps}))
}

async fn status(State(api): State<Api>) -> Response {
    match api.shared.status.lock() {
        Ok(s) => Json(&*s).into_response(),
        Err(_) => ApiError(
            StatusCode::INTERNAL_SERVER_ERROR,
            "the status is unavailable".into(),
        )
        .into_response(),
    }
}

/// `GET /events` query.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct EventsQuery {
    since: Option<u64>,
    limit: Option<usize>,
}

async fn events(
    State(api): State<Api>,
    query: Result<Query<EventsQuery>, QueryRejection>,
) -> Result<Response, ApiError> {
    let Query(q) = query.map_err(|e| {
        bad(format!(
            "{}: expected since=N (an event number, 0 or more) and limit=M (1 to {EVENT_PAGE_MAX})",
            e.body_text()
        ))
    })?;
    let limit = q.limit.unwrap_or(100);
    if !(1..=EVENT_PAGE_MAX).contains(&limit) {
        return Err(bad(format!(
            "limit {limit} is out of range: expected 1 to {EVENT_PAGE_MAX}"
        )));
    }
    let page = api
        .shared
        .events
        .lock()
        .map_err(|_| {
            ApiError(
                StatusCode::INTERNAL_SERVER_ERROR,
                "the events are unavailable".into(),
            )
        })?
        .page(q.since.unwrap_or(0), limit);
    Ok(Json(page).into_response())
}

/// The commands of a `POST /commands` body (one command object or an array of 1 to
/// [`MAX_COMMANDS`]), or what is wrong with it; the WebSocket's commands service and
/// published commands take the same.
pub fn parse_commands(body: &[u8]) -> Result<Vec<Command>, String> {
    let value: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| format!("the body is not JSON: {e}"))?;
    let items = match value {
        serde_json::Value::Array(items) => items,
        one @ serde_json::Value::Object(_) => vec![one],
        _ => {
            return Err(
                "expected a command object ({\"command\": \"...\", ...}) or an array of them"
                    .into(),
            );
        }
    };
    if items.is_empty() || items.len() > MAX_COMMANDS {
        return Err(format!(
            "{} commands: expected 1 to {MAX_COMMANDS} in one request",
            items.len()
        ));
    }
    items
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            serde_json::from_value::<Command>(v).map_err(|e| format!("commands[{i}]: {e}"))
        })
        .collect()
}

async fn commands(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let commands = parse_commands(&body).map_err(bad)?;
    Ok(respond(ask(&api, Request::Commands(commands)).await?))
}

async fn pause(State(api): State<Api>) -> Result<Response, ApiError> {
    Ok(respond(ask(&api, Request::Pause).await?))
}

async fn resume(State(api): State<Api>) -> Result<Response, ApiError> {
    Ok(respond(ask(&api, Request::Resume).await?))
}

/// `POST /step` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct StepBody {
    steps: u64,
}

/// The steps of a `POST /step` body (1 when empty), checked.
pub fn parse_steps(body: &[u8]) -> Result<u64, String> {
    let steps = if body.is_empty() {
        1
    } else {
        let v: serde_json::Value =
            serde_json::from_slice(body).map_err(|e| format!("the body is not JSON: {e}"))?;
        serde_json::from_value::<StepBody>(v)
            .map_err(|e| format!("{e}: expected {{\"steps\": N}}"))?
            .steps
    };
    if !(1..=MAX_STEP_REQUEST).contains(&steps) {
        return Err(format!(
            "steps {steps} is out of range: expected 1 to {MAX_STEP_REQUEST}"
        ));
    }
    Ok(steps)
}

async fn step(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let steps = parse_steps(&body).map_err(bad)?;
    Ok(respond(ask(&api, Request::Step(steps)).await?))
}

/// `POST /speed` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedBody {
    rate: serde_json::Value,
}

/// The rate of a `POST /speed` body, checked.
pub fn parse_rate(body: &[u8]) -> Result<Rate, String> {
    let v: serde_json::Value =
        serde_json::from_slice(body).map_err(|e| format!("the body is not JSON: {e}"))?;
    let b = serde_json::from_value::<SpeedBody>(v)
        .map_err(|e| format!("{e}: expected {{\"rate\": \"max\"}} or {{\"rate\": X}}"))?;
    match &b.rate {
        serde_json::Value::String(s) => Rate::parse(s),
        serde_json::Value::Number(n) => n
            .as_f64()
            .ok_or_else(|| format!("{n} is not a rate"))
            .and_then(|v| Rate::RealTime(v).checked()),
        other => Err(format!(
            "{other} is not a rate: expected \"max\" or a number"
        )),
    }
    .map_err(|e| format!("rate {e}"))
}

async fn speed(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let rate = parse_rate(&body).map_err(bad)?;
    Ok(respond(ask(&api, Request::SetRate(rate)).await?))
}

/// `POST /reset` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ResetBody {
    seed: Option<u64>,
    scenario: Option<serde_json::Value>,
}

/// The reset a `POST /reset` body asks for (`{}`: the same scenario and seed again;
/// `seed`: another seed; `scenario`: a scenario as `GET /snapshot/state.json` shows it),
/// checked.
pub fn parse_reset(body: &[u8]) -> Result<Request, String> {
    let b: ResetBody = if body.is_empty() {
        ResetBody {
            seed: None,
            scenario: None,
        }
    } else {
        serde_json::from_slice(body).map_err(|e| {
            format!("{e}: expected {{\"seed\": N}} and/or {{\"scenario\": {{...}}}}")
        })?
    };
    let scenario = match b.scenario {
        Some(v) => Some(Box::new(
            ant_sim::scenario::Scenario::from_json(&v.to_string())
                .map_err(|e| format!("scenario: {e}"))?,
        )),
        None => None,
    };
    Ok(Request::Reset {
        scenario,
        seed: b.seed,
    })
}

async fn reset(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let request = parse_reset(&body).map_err(bad)?;
    Ok(respond(ask(&api, request).await?))
}

/// A snapshot `request`, if fewer than [`MAX_SNAPSHOTS`] are being built.
async fn snapshot(api: &Api, request: Request) -> Result<Response, ApiError> {
    let Ok(permit) = Arc::clone(&api.snapshots).try_acquire_owned() else {
        api.shared.busy.fetch_add(1, Ordering::Relaxed);
        return Err(ApiError(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("{MAX_SNAPSHOTS} snapshots are being built: try again when one is done"),
        ));
    };
    // The body holds the permit until it is sent (or the client goes away), so a slow
    // reader cannot pile copies of the state up either.
    let (parts, body) = respond(ask(api, request).await?).into_parts();
    let body = http_body_util::BodyExt::map_frame(body, move |frame| {
        let _held = &permit;
        frame
    });
    Ok(Response::from_parts(parts, Body::new(body)))
}

async fn trail_png(State(api): State<Api>) -> Result<Response, ApiError> {
    snapshot(&api, Request::TrailPng).await
}

async fn state_json(State(api): State<Api>) -> Result<Response, ApiError> {
    snapshot(&api, Request::State).await
}

/// `GET /snapshot/view.png`: the simulation thread copies what the picture shows; it is
/// drawn and encoded on a blocking thread, holding a snapshot permit throughout.
async fn view_png(State(api): State<Api>) -> Result<Response, ApiError> {
    let Ok(permit) = Arc::clone(&api.snapshots).try_acquire_owned() else {
        api.shared.busy.fetch_add(1, Ordering::Relaxed);
        return Err(ApiError(
            StatusCode::SERVICE_UNAVAILABLE,
            format!("{MAX_SNAPSHOTS} snapshots are being built: try again when one is done"),
        ));
    };
    let view = match ask(&api, Request::View).await? {
        Reply::View(v) => v,
        other => return Ok(respond(other)),
    };
    let extent = view.extent();
    let drawn = tokio::task::spawn_blocking(move || {
        let png = view.png();
        drop(permit);
        png
    })
    .await;
    let png = match drawn {
        Ok(Ok(png)) => png,
        Ok(Err(e)) => {
            return Err(ApiError(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!("cannot draw the picture: {e}"),
            ));
        }
        Err(_) => return Err(stopping()),
    };
    let extent = extent.map(|v| format!("{v}")).join(" ");
    Ok((
        [
            (header::CONTENT_TYPE, "image/png".to_owned()),
            (header::CACHE_CONTROL, "no-store".to_owned()),
            (header::HeaderName::from_static(EXTENT_HEADER), extent),
        ],
        png,
    )
        .into_response())
}

/// The header of `GET /snapshot/view.png` that gives the world rectangle the picture
/// shows: `x0 y0 x1 y1`, metres, lower left and upper right.
pub const EXTENT_HEADER: &str = "x-antcov-extent";

async fn method_not_allowed(request: HttpRequest) -> ApiError {
    let path = request.uri().path();
    let allowed = match path {
        "/commands" | "/pause" | "/resume" | "/step" | "/speed" | "/reset" => "POST",
        _ => "GET",
    };
    ApiError(
        StatusCode::METHOD_NOT_ALLOWED,
        format!("{} {path}: expected {allowed} {path}", request.method()),
    )
}

async fn not_found(request: HttpRequest) -> ApiError {
    ApiError(
        StatusCode::NOT_FOUND,
        format!(
            "no such endpoint: {} {}; see GET / (the page), /health, /status, /events, \
             /snapshot/trail.png, /snapshot/view.png, /snapshot/state.json and POST /commands, \
             /pause, /resume, /step, /speed, /reset",
            request.method(),
            request.uri().path()
        ),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_compare_whole() {
        assert!(same(b"secret-token", b"secret-token"));
        assert!(!same(b"secret-token", b"secret-tokem"));
        assert!(!same(b"secret", b"secret-token"));
        assert!(is_open("/status") && is_open("/health") && is_open("/"));
        assert!(!is_open("/commands") && !is_open("/snapshot/state.json"));
        assert!(!is_open("/snapshot/view.png") && !is_open("/index.html"));
    }
}
