//! The HTTP/JSON API (described in `docs/serve-api.yaml`): axum handlers that read the
//! shared status and events, or pass a request to the simulation thread through a
//! bounded queue and wait for its reply. Every error is a JSON `{"error": ...}` with a
//! 4xx or 5xx status; no request can stop the server.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{SyncSender, TrySendError};
use std::time::Duration;

use ant_sim::command::Command;
use axum::Json;
use axum::Router;
use axum::body::Bytes;
use axum::extract::rejection::QueryRejection;
use axum::extract::{DefaultBodyLimit, Query, Request as HttpRequest, State};
use axum::http::{StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use serde::Deserialize;
use serde_json::json;
use tokio::sync::oneshot;

use super::engine::{Envelope, MAX_COMMANDS, MAX_STEP_REQUEST, Reply, Request, Shared};
use super::pace::Rate;
use super::state::EVENT_PAGE_MAX;

/// Largest request body, bytes: a hundred commands fit many times over.
pub const MAX_BODY: usize = 64 * 1024;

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
}

/// An error response.
#[derive(Debug)]
pub struct ApiError(StatusCode, String);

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
        .route("/snapshot/trail.png", get(trail_png))
        .route("/snapshot/state.json", get(state_json))
        .fallback(not_found)
        .layer(middleware::from_fn_with_state(api.clone(), authorize))
        .layer(DefaultBodyLimit::max(MAX_BODY))
        .with_state(api)
}

/// Paths anyone may read, token or not: liveness and the status.
fn is_open(path: &str) -> bool {
    matches!(path, "/health" | "/status")
}

/// Equal strings, compared in time that does not depend on where they differ.
fn same(a: &[u8], b: &[u8]) -> bool {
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
async fn ask(api: &Api, request: Request) -> Result<Reply, ApiError> {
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
        Reply::Json(v) => Json(v).into_response(),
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

/// A JSON body, or an error naming what is wrong with it.
fn json_body(body: &Bytes) -> Result<serde_json::Value, ApiError> {
    serde_json::from_slice(body).map_err(|e| bad(format!("the body is not JSON: {e}")))
}

async fn commands(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let value = json_body(&body)?;
    let items = match value {
        serde_json::Value::Array(items) => items,
        one @ serde_json::Value::Object(_) => vec![one],
        _ => {
            return Err(bad(
                "expected a command object ({\"command\": \"...\", ...}) or an array of them",
            ));
        }
    };
    if items.is_empty() || items.len() > MAX_COMMANDS {
        return Err(bad(format!(
            "{} commands: expected 1 to {MAX_COMMANDS} in one request",
            items.len()
        )));
    }
    let commands = items
        .into_iter()
        .enumerate()
        .map(|(i, v)| {
            serde_json::from_value::<Command>(v).map_err(|e| bad(format!("commands[{i}]: {e}")))
        })
        .collect::<Result<Vec<_>, _>>()?;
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

async fn step(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let steps = if body.is_empty() {
        1
    } else {
        serde_json::from_value::<StepBody>(json_body(&body)?)
            .map_err(|e| bad(format!("{e}: expected {{\"steps\": N}}")))?
            .steps
    };
    if !(1..=MAX_STEP_REQUEST).contains(&steps) {
        return Err(bad(format!(
            "steps {steps} is out of range: expected 1 to {MAX_STEP_REQUEST}"
        )));
    }
    Ok(respond(ask(&api, Request::Step(steps)).await?))
}

/// `POST /speed` body.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpeedBody {
    rate: serde_json::Value,
}

async fn speed(State(api): State<Api>, body: Bytes) -> Result<Response, ApiError> {
    let b = serde_json::from_value::<SpeedBody>(json_body(&body)?).map_err(|e| {
        bad(format!(
            "{e}: expected {{\"rate\": \"max\"}} or {{\"rate\": X}}"
        ))
    })?;
    let rate = match &b.rate {
        serde_json::Value::String(s) => Rate::parse(s),
        serde_json::Value::Number(n) => n
            .as_f64()
            .ok_or_else(|| format!("{n} is not a rate"))
            .and_then(|v| Rate::RealTime(v).checked()),
        other => Err(format!(
            "{other} is not a rate: expected \"max\" or a number"
        )),
    }
    .map_err(|e| bad(format!("rate {e}")))?;
    Ok(respond(ask(&api, Request::SetRate(rate)).await?))
}

async fn trail_png(State(api): State<Api>) -> Result<Response, ApiError> {
    Ok(respond(ask(&api, Request::TrailPng).await?))
}

async fn state_json(State(api): State<Api>) -> Result<Response, ApiError> {
    Ok(respond(ask(&api, Request::State).await?))
}

async fn not_found(request: HttpRequest) -> ApiError {
    ApiError(
        StatusCode::NOT_FOUND,
        format!(
            "no such endpoint: {} {}; see GET /health, /status, /events, /snapshot/trail.png, \
             /snapshot/state.json and POST /commands, /pause, /resume, /step, /speed",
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
        assert!(is_open("/status") && is_open("/health"));
        assert!(!is_open("/commands") && !is_open("/snapshot/state.json"));
    }
}
