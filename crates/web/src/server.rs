//! The HTTP side: the page, its WebSocket and a read-only state, each refused (403) without
//! the token. Over the WebSocket the server sends the frames (binary: a little-endian u32
//! header length, the header JSON, the JPEG) and the status (JSON text); the page sends its
//! requests, heartbeats, view choice and what it measured (JSON text).

use std::collections::HashMap;
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::time::Instant;

use axum::extract::ws::rejection::WebSocketUpgradeRejection;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{Query, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::Router;
use futures::{SinkExt, StreamExt};
use serde::Deserialize;
use tokio::sync::mpsc;

use crate::control::Role;
use crate::front::{EncodedFrame, OperatorRequest, Shared};

/// What a page sends.
#[derive(Debug, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum PageMessage {
    /// The deadman's state, every 100 ms.
    Heartbeat { held: bool },
    /// A click on the image at pixel (u, v).
    Click { u: f64, v: f64 },
    /// Execute the plan shown.
    Confirm,
    /// Stop now.
    Stop,
    /// Ask for control.
    Take,
    /// Show depth instead of colour, or not.
    View { depth: bool },
    /// Frame `seq` is on screen.
    Shown { seq: u64 },
    /// The click-to-first-estimate time the page measured (ms).
    ClickToEstimate { ms: f64 },
    /// The page's frames drawn per second.
    Fps { fps: f64 },
}

/// The routes, all behind the token.
pub(crate) fn router(shared: Arc<Shared>) -> Router {
    Router::new().route("/", get(index)).route("/ws", get(websocket)).route("/api/state", get(state)).with_state(shared)
}

/// Refused: no token, or the wrong one.
fn forbidden() -> Response {
    (
        StatusCode::FORBIDDEN,
        "403: this needs the token of the URL that rung printed when it started (http://HOST:PORT/?token=...)\n",
    )
        .into_response()
}

fn authorised(shared: &Shared, query: &HashMap<String, String>) -> bool {
    query.get("token").is_some_and(|t| shared.token.matches(t))
}

async fn index(State(shared): State<Arc<Shared>>, Query(query): Query<HashMap<String, String>>) -> Response {
    if !authorised(&shared, &query) {
        return forbidden();
    }
    ([(header::CACHE_CONTROL, "no-store")], Html(shared.page.clone())).into_response()
}

/// The status a page gets: the mission's, with this page's role and the control's state.
fn status_text(shared: &Shared, connection: u64) -> String {
    let control = shared.control();
    let role = control.role(connection);
    let permit = control.permit(Instant::now());
    let mission = shared.status.borrow().clone();
    format!(
        r#"{{"type":"status","role":"{}","control_free":{},"deadman":{},"permit":{},"mission":{}}}"#,
        match role {
            Role::Operator => "operator",
            Role::Viewer => "viewer",
        },
        control.is_free(),
        control.deadman_reported(),
        serde_json::Value::String(permit.to_string()),
        mission
    )
}

async fn state(State(shared): State<Arc<Shared>>, Query(query): Query<HashMap<String, String>>) -> Response {
    if !authorised(&shared, &query) {
        return forbidden();
    }
    let metrics = serde_json::to_string(&shared.metrics().report()).unwrap_or_else(|_| "null".into());
    let body = {
        let control = shared.control();
        format!(
            r#"{{"control_free":{},"deadman":{},"permit":{},"mission":{},"metrics":{}}}"#,
            control.is_free(),
            control.deadman_reported(),
            serde_json::Value::String(control.permit(Instant::now()).to_string()),
            shared.status.borrow().clone(),
            metrics
        )
    };
    ([(header::CONTENT_TYPE, "application/json"), (header::CACHE_CONTROL, "no-store")], body).into_response()
}

async fn websocket(
    State(shared): State<Arc<Shared>>,
    Query(query): Query<HashMap<String, String>>,
    upgrade: Result<WebSocketUpgrade, WebSocketUpgradeRejection>,
) -> Response {
    if !authorised(&shared, &query) {
        return forbidden();
    }
    match upgrade {
        Ok(upgrade) => upgrade.on_upgrade(move |socket| session(socket, shared)),
        Err(rejection) => rejection.into_response(),
    }
}

/// A frame as the binary message a page gets.
fn frame_message(frame: &EncodedFrame, depth: bool) -> Vec<u8> {
    let (jpeg, header) = match (&frame.depth, depth) {
        (Some((jpeg, header)), true) => (jpeg, header),
        _ => (&frame.colour, &frame.colour_header),
    };
    let mut out = Vec::with_capacity(4 + header.len() + jpeg.len());
    out.extend_from_slice(&(header.len() as u32).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    out.extend_from_slice(jpeg);
    out
}

fn notice(text: &str) -> String {
    serde_json::json!({ "type": "notice", "text": text }).to_string()
}

/// One page's connection: frames and status out, its messages in; on close, it gives up
/// control (which withdraws the permit to move).
async fn session(socket: WebSocket, shared: Arc<Shared>) {
    let id = shared.next_connection.fetch_add(1, Ordering::Relaxed);
    let role = shared.control().join(id);
    shared.control_changed();
    tracing::info!("web: page {id} connected as {role:?}");
    let (mut sink, mut stream) = socket.split();
    let (reply, mut replies) = mpsc::unbounded_channel::<String>();
    let depth = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let sender = {
        let (shared, depth) = (shared.clone(), depth.clone());
        let mut frames = shared.frames.subscribe();
        let mut status = shared.status.subscribe();
        let mut control = shared.control_version.subscribe();
        tokio::spawn(async move {
            if sink.send(Message::Text(status_text(&shared, id).into())).await.is_err() {
                return;
            }
            loop {
                let message = tokio::select! {
                    frame = frames.recv() => match frame {
                        Ok(f) => Message::Binary(frame_message(&f, depth.load(Ordering::Relaxed)).into()),
                        Err(tokio::sync::broadcast::error::RecvError::Lagged(_)) => continue,
                        Err(_) => return,
                    },
                    changed = status.changed() => {
                        if changed.is_err() { return; }
                        Message::Text(status_text(&shared, id).into())
                    }
                    changed = control.changed() => {
                        if changed.is_err() { return; }
                        Message::Text(status_text(&shared, id).into())
                    }
                    text = replies.recv() => match text {
                        Some(t) => Message::Text(t.into()),
                        None => return,
                    },
                };
                if sink.send(message).await.is_err() {
                    return;
                }
            }
        })
    };
    while let Some(Ok(message)) = stream.next().await {
        let Message::Text(text) = message else { continue };
        let parsed: PageMessage = match serde_json::from_str(&text) {
            Ok(m) => m,
            Err(e) => {
                let _ = reply.send(notice(&format!("ignored a message the server does not know: {e}")));
                continue;
            }
        };
        let operator = shared.control().role(id) == Role::Operator;
        let view_only = "view only: another page holds control (press Take control once it is free)";
        match parsed {
            PageMessage::Heartbeat { held } => {
                let changed = {
                    let mut control = shared.control();
                    let before = control.deadman_reported();
                    control.heartbeat(id, held, Instant::now()) && before != held
                };
                if changed {
                    shared.control_changed();
                }
            }
            PageMessage::Click { u, v } if operator => push(&shared, OperatorRequest::Click { u, v }),
            PageMessage::Confirm if operator => {
                let permit = shared.control().permit(Instant::now());
                if permit.is_granted() {
                    push(&shared, OperatorRequest::Confirm);
                } else {
                    let _ = reply.send(notice(&format!(
                        "not confirmed: {permit}; hold the deadman (the Hold button or the space bar) while confirming"
                    )));
                }
            }
            PageMessage::Click { .. } | PageMessage::Confirm => {
                let _ = reply.send(notice(view_only));
            }
            PageMessage::Stop => push(&shared, OperatorRequest::Stop),
            PageMessage::Take => {
                let role = shared.control().take(id);
                shared.control_changed();
                if role == Role::Viewer {
                    let _ = reply.send(notice("control is held by another page"));
                }
            }
            PageMessage::View { depth: wanted } => {
                if depth.swap(wanted, Ordering::Relaxed) != wanted {
                    if wanted {
                        shared.depth_wanted.fetch_add(1, Ordering::Relaxed);
                    } else {
                        shared.depth_wanted.fetch_sub(1, Ordering::Relaxed);
                    }
                }
            }
            PageMessage::Shown { seq } => shared.metrics().shown(seq, Instant::now()),
            PageMessage::ClickToEstimate { ms } => shared.metrics().click_to_estimate(ms),
            PageMessage::Fps { fps } => shared.metrics().page_fps(fps),
        }
    }
    shared.control().leave(id);
    shared.control_changed();
    if depth.load(Ordering::Relaxed) {
        shared.depth_wanted.fetch_sub(1, Ordering::Relaxed);
    }
    sender.abort();
    tracing::info!("web: page {id} disconnected");
}

fn push(shared: &Shared, request: OperatorRequest) {
    shared.requests.lock().unwrap_or_else(|e| e.into_inner()).push(request);
}
