//! Steering from Foxglove itself: the WebSocket's services, parameters and client
//! publishing. Each is a thin adapter over the HTTP API's path: the same body checks
//! ([`http::parse_commands`], ...), the same bounded queue to the simulation thread and
//! the same replies, so a command from Foxglove is applied, checked and recorded exactly
//! as one from `POST /commands`.
//!
//! With an access token set, a WebSocket client controls the run only once it has called
//! [`AUTHENTICATE`] with the token; until then every service (but that one), every
//! parameter change and every published command is refused. Reading parameters stays
//! open, as `GET /status` does.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use foxglove::Schema;
use foxglove::websocket::service::{Request as ServiceRequest, Service, ServiceSchema};
use foxglove::websocket::{
    AnyClient, ChannelView, Client, ClientChannel, ClientId, GetParametersResponder, Parameter,
    ParameterHandler, ServerListener, SetParametersResponder, Status,
};
use serde::Deserialize;
use serde_json::{Value, json};

use super::engine::{Reply, Request};
use super::http::{self, Api};

/// The topic a client advertises (JSON) to publish commands on.
pub const COMMANDS_TOPIC: &str = "/antcov/commands";

/// The service a client calls with the access token before it may control the run.
pub const AUTHENTICATE: &str = "/antcov/authenticate";

/// Clients remembered as authenticated, the newest; an older one must authenticate
/// again. Client ids are never reused, so the list only has to be bounded.
const MAX_AUTHENTICATED: usize = 256;

/// What the WebSocket's control paths share.
#[derive(Debug)]
pub struct Control {
    api: Api,
    authenticated: Mutex<VecDeque<ClientId>>,
    /// Set when a client subscribes to a channel: the live topics are sent again.
    resend: Arc<AtomicBool>,
}

impl Control {
    /// The control paths over `api` (its queue, its token); `resend` is raised on every
    /// subscription.
    pub fn new(api: Api, resend: Arc<AtomicBool>) -> Arc<Self> {
        Arc::new(Self {
            api,
            authenticated: Mutex::new(VecDeque::new()),
            resend,
        })
    }

    /// Whether `client` may control the run.
    fn check(&self, client: ClientId) -> Result<(), String> {
        if self.api.token.is_none() {
            return Ok(());
        }
        let known = self
            .authenticated
            .lock()
            .map(|a| a.contains(&client))
            .unwrap_or(false);
        if known {
            Ok(())
        } else {
            Err(format!(
                "this server needs its access token: call {AUTHENTICATE} with {{\"token\": \
                 \"...\"}} first"
            ))
        }
    }

    fn authenticate(&self, client: ClientId, payload: &[u8]) -> Result<Value, String> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct Body {
            token: String,
        }
        let b: Body = serde_json::from_slice(payload)
            .map_err(|e| format!("{e}: expected {{\"token\": \"...\"}}"))?;
        let Some(token) = &self.api.token else {
            return Ok(json!({"authenticated": true, "token_needed": false}));
        };
        if !http::same(b.token.as_bytes(), token.as_bytes()) {
            return Err("token: not the server's access token".into());
        }
        if let Ok(mut a) = self.authenticated.lock()
            && !a.contains(&client)
        {
            if a.len() >= MAX_AUTHENTICATED {
                a.pop_front();
            }
            a.push_back(client);
        }
        Ok(json!({"authenticated": true, "token_needed": true}))
    }

    async fn ask(&self, request: Request) -> Result<Value, String> {
        let reply = http::ask(&self.api, request)
            .await
            .map_err(|e| e.message().to_owned())?;
        reply_value(reply)
    }
}

/// A reply as a service's answer: the result, or the refusal's message.
pub fn reply_value(reply: Reply) -> Result<Value, String> {
    match reply {
        Reply::Status(s) => serde_json::to_value(*s).map_err(|e| e.to_string()),
        Reply::Applied(applied) => Ok(json!({"applied": applied})),
        Reply::Refused {
            index,
            error,
            applied,
        } => Err(format!(
            "commands[{index}]: {error} ({} applied before it)",
            applied.len()
        )),
        Reply::Json(v) => Ok(v),
        Reply::Parameters(p) => serde_json::to_value(p).map_err(|e| e.to_string()),
        Reply::Png(_) | Reply::View(_) => Err("a picture cannot be a service's answer".into()),
        Reply::Conflict(m) | Reply::Invalid(m) | Reply::Failed(m) => Err(m),
    }
}

fn json_schema(name: &str, schema: &Value) -> Schema {
    Schema::new(name, "jsonschema", schema.to_string().into_bytes())
}

const EMPTY: &str = r#"{"type":"object","properties":{},"additionalProperties":false}"#;

/// One service: its name, request schema and what a call does with the payload.
fn service(
    control: &Arc<Control>,
    name: &str,
    request: &str,
    call: fn(&[u8]) -> Result<Request, String>,
) -> Service {
    let schema = ServiceSchema::new(format!("antcov.{}", name.trim_start_matches("/antcov/")))
        .with_request(
            "json",
            json_schema(
                "request",
                &serde_json::from_str::<Value>(request).unwrap_or_default(),
            ),
        )
        .with_response("json", json_schema("response", &json!({"type": "object"})));
    let control = Arc::clone(control);
    Service::builder(name, schema).async_handler_fn(move |req: ServiceRequest| {
        let control = Arc::clone(&control);
        async move {
            control.check(req.client_id())?;
            let request = call(req.payload())?;
            // A snapshot holds a copy of the state while it is built: as many at once as
            // over HTTP, sharing its permits.
            let _permit = match request {
                Request::State => Some(
                    Arc::clone(&control.api.snapshots)
                        .try_acquire_owned()
                        .map_err(|_| {
                            control.api.shared.busy.fetch_add(1, Ordering::Relaxed);
                            format!(
                                "{} snapshots are being built: try again when one is done",
                                http::MAX_SNAPSHOTS
                            )
                        })?,
                ),
                _ => None,
            };
            let v = control.ask(request).await?;
            serde_json::to_vec(&v).map_err(|e| e.to_string())
        }
    })
}

/// An empty request (`{}` or nothing) or what is wrong with it.
fn empty(payload: &[u8]) -> Result<(), String> {
    if payload.iter().all(u8::is_ascii_whitespace) {
        return Ok(());
    }
    match serde_json::from_slice::<Value>(payload) {
        Ok(Value::Object(m)) if m.is_empty() => Ok(()),
        Ok(other) => Err(format!("{other}: expected {{}}")),
        Err(e) => Err(format!("the request is not JSON: {e}")),
    }
}

/// The run's services.
pub fn services(control: &Arc<Control>) -> Vec<Service> {
    let auth = {
        let c = Arc::clone(control);
        let schema = ServiceSchema::new("antcov.authenticate").with_request(
            "json",
            json_schema(
                "request",
                &json!({"type": "object", "properties": {"token": {"type": "string"}},
                        "required": ["token"]}),
            ),
        );
        Service::builder(AUTHENTICATE, schema).handler_fn(move |req: ServiceRequest| {
            c.authenticate(req.client_id(), req.payload())
                .and_then(|v| serde_json::to_vec(&v).map_err(|e| e.to_string()))
        })
    };
    vec![
        auth,
        service(control, "/antcov/pause", EMPTY, |p| {
            empty(p).map(|()| Request::Pause)
        }),
        service(control, "/antcov/resume", EMPTY, |p| {
            empty(p).map(|()| Request::Resume)
        }),
        service(
            control,
            "/antcov/step",
            r#"{"type":"object","properties":{"steps":{"type":"integer","minimum":1,"maximum":100000}},"required":["steps"]}"#,
            |p| http::parse_steps(p).map(Request::Step),
        ),
        service(
            control,
            "/antcov/set_rate",
            r#"{"type":"object","properties":{"rate":{"oneOf":[{"type":"number","minimum":0.001,"maximum":100000},{"const":"max"}]}},"required":["rate"]}"#,
            |p| http::parse_rate(p).map(Request::SetRate),
        ),
        service(
            control,
            "/antcov/commands",
            r#"{"oneOf":[{"type":"object","properties":{"command":{"type":"string"}},"required":["command"]},{"type":"array","minItems":1,"maxItems":100,"items":{"type":"object"}}]}"#,
            |p| http::parse_commands(p).map(Request::Commands),
        ),
        service(control, "/antcov/snapshot", EMPTY, |p| {
            empty(p).map(|()| Request::State)
        }),
        service(
            control,
            "/antcov/reset",
            r#"{"type":"object","properties":{"seed":{"type":"integer","minimum":0},"scenario":{"type":"object"}},"additionalProperties":false}"#,
            http::parse_reset,
        ),
    ]
}

/// The WebSocket's listener: published commands, and subscriptions (which make the live
/// topics go out again).
#[derive(Debug)]
pub struct Listener(pub Arc<Control>);

impl Listener {
    async fn publish(control: Arc<Control>, client: Client, payload: Vec<u8>) {
        let outcome = match http::parse_commands(&payload) {
            Ok(commands) => control.ask(Request::Commands(commands)).await,
            Err(e) => Err(e),
        };
        match outcome {
            Ok(v) => client.send_status(Status::info(format!(
                "{COMMANDS_TOPIC}: {} commands applied",
                v["applied"].as_array().map_or(0, Vec::len)
            ))),
            Err(e) => client.send_status(Status::error(format!("{COMMANDS_TOPIC}: {e}"))),
        }
    }
}

impl ServerListener for Listener {
    fn on_message_data(&self, client: Client, channel: &ClientChannel, payload: &[u8]) {
        if channel.topic != COMMANDS_TOPIC {
            client.send_status(Status::error(format!(
                "{}: the server takes published messages on {COMMANDS_TOPIC} only",
                channel.topic
            )));
            return;
        }
        if channel.encoding != "json" {
            client.send_status(Status::error(format!(
                "{COMMANDS_TOPIC}: encoding {} is not taken: expected json (the body of POST \
                 /commands)",
                channel.encoding
            )));
            return;
        }
        if let Err(e) = self.0.check(client.id()) {
            client.send_status(Status::error(format!("{COMMANDS_TOPIC}: {e}")));
            return;
        }
        tokio::spawn(Self::publish(Arc::clone(&self.0), client, payload.to_vec()));
    }

    fn on_subscribe(&self, _client: Client, _channel: ChannelView) {
        self.0.resend.store(true, Ordering::Relaxed);
    }
}

/// Parameters: read by anyone, set by an authenticated client, through the simulation
/// thread.
#[derive(Debug)]
pub struct Parameters(pub Arc<Control>);

impl ParameterHandler for Parameters {
    fn get(
        &self,
        client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let control = Arc::clone(&self.0);
        tokio::spawn(async move {
            match http::ask(&control.api, Request::GetParameters(names)).await {
                Ok(Reply::Parameters(p)) => responder.respond(p),
                Ok(other) => {
                    client.send_error(reply_value(other).err().unwrap_or_default());
                    responder.respond(Vec::new());
                }
                Err(e) => {
                    client.send_error(e.message().to_owned());
                    responder.respond(Vec::new());
                }
            }
        });
    }

    fn set(
        &self,
        client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        if let Err(e) = self.0.check(client.id()) {
            client.send_error(e);
            responder.respond(Vec::new());
            return;
        }
        let control = Arc::clone(&self.0);
        tokio::spawn(async move {
            match http::ask(&control.api, Request::SetParameters(parameters)).await {
                Ok(Reply::Parameters(p)) => responder.respond(p),
                Ok(other) => {
                    client.send_error(reply_value(other).err().unwrap_or_default());
                    responder.respond(Vec::new());
                }
                Err(e) => {
                    client.send_error(e.message().to_owned());
                    responder.respond(Vec::new());
                }
            }
        });
    }
}
