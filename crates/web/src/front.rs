//! The web front as the robot's loop sees it: started on an address, it serves the page and
//! hands the loop the operator's requests; the loop hands it frames and the mission's status
//! and asks each control period whether motion is permitted.

use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rung_hook::RgbdFrame;
use tokio::sync::{broadcast, watch};

use crate::control::{Control, Permit};
use crate::metrics::{Metrics, MetricsReport};
use crate::overlay::FrameOverlay;
use crate::picture::{colour_jpeg, depth_jpeg};
use crate::status::MissionStatus;
use crate::{server, AccessToken, WebError};

/// What the operator asks of the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OperatorRequest {
    /// Measure the rung at this pixel (column, row) of the colour image.
    Click {
        /// Column (px).
        u: f64,
        /// Row (px).
        v: f64,
    },
    /// Execute the plan shown (sent only while the operator's deadman is held).
    Confirm,
    /// Stop now (from any page).
    Stop,
}

/// How the front behaves.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WebSettings {
    /// The permit is withdrawn when the operator's last heartbeat is older than this (s); the
    /// page sends one every 100 ms.
    pub heartbeat_timeout_s: f64,
    /// JPEG quality of the frames (1-100).
    pub jpeg_quality: u8,
}

impl Default for WebSettings {
    /// Heartbeats late by 0.5 s (five missed) stop the robot; JPEG quality 80.
    fn default() -> Self {
        WebSettings { heartbeat_timeout_s: 0.5, jpeg_quality: 80 }
    }
}

/// A frame encoded for the pages: its header (JSON) and JPEGs.
#[derive(Debug)]
pub(crate) struct EncodedFrame {
    pub colour: Vec<u8>,
    pub colour_header: String,
    pub depth: Option<(Vec<u8>, String)>,
}

/// What the server's tasks and the loop share.
pub(crate) struct Shared {
    pub token: AccessToken,
    pub page: String,
    pub control: Mutex<Control>,
    pub requests: Mutex<Vec<OperatorRequest>>,
    /// The mission's status as JSON.
    pub status: watch::Sender<Arc<String>>,
    /// Bumped whenever control or the deadman changes hands or state.
    pub control_version: watch::Sender<u64>,
    pub frames: broadcast::Sender<Arc<EncodedFrame>>,
    /// Pages that show depth.
    pub depth_wanted: AtomicUsize,
    pub metrics: Mutex<Metrics>,
    pub next_connection: AtomicU64,
}

impl Shared {
    /// The control, locked.
    pub fn control(&self) -> std::sync::MutexGuard<'_, Control> {
        self.control.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The metrics, locked.
    pub fn metrics(&self) -> std::sync::MutexGuard<'_, Metrics> {
        self.metrics.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Tells every page that control or the deadman changed.
    pub fn control_changed(&self) {
        self.control_version.send_modify(|v| *v += 1);
    }
}

/// A frame waiting for the encoder.
struct PendingFrame {
    seq: u64,
    frame: Arc<RgbdFrame>,
    overlay: FrameOverlay,
}

#[derive(Default)]
struct EncoderSlot {
    pending: Option<PendingFrame>,
    stop: bool,
}

/// The running web front.
pub struct WebFront {
    shared: Arc<Shared>,
    addr: SocketAddr,
    seq: AtomicU64,
    slot: Arc<(Mutex<EncoderSlot>, Condvar)>,
    shutdown: Option<tokio::sync::oneshot::Sender<()>>,
    threads: Vec<JoinHandle<()>>,
}

/// The page: HTML with its style and script put in.
fn page() -> String {
    include_str!("../page/index.html")
        .replace("/*STYLE*/", include_str!("../page/style.css"))
        .replace("/*SCRIPT*/", include_str!("../page/app.js"))
}

/// Encodes the newest frame offered, skipping older ones, and sends it to the pages.
fn encode_loop(shared: Arc<Shared>, slot: Arc<(Mutex<EncoderSlot>, Condvar)>, quality: u8) {
    let (lock, wake) = &*slot;
    loop {
        let pending = {
            let mut s = lock.lock().unwrap_or_else(|e| e.into_inner());
            loop {
                if s.stop {
                    return;
                }
                if let Some(p) = s.pending.take() {
                    break p;
                }
                s = wake.wait(s).unwrap_or_else(|e| e.into_inner());
            }
        };
        let PendingFrame { seq, frame, overlay } = pending;
        let (width, height) = (frame.depth.width, frame.depth.height);
        let header = |view: &str| {
            serde_json::json!({ "seq": seq, "view": view, "width": width, "height": height, "overlay": overlay })
                .to_string()
        };
        let colour = match &frame.color {
            Some(c) => colour_jpeg(c, quality),
            None => depth_jpeg(&frame.depth, quality),
        };
        let colour = match colour {
            Ok(c) => c,
            Err(e) => {
                tracing::warn!("web: {e}");
                continue;
            }
        };
        let depth = if shared.depth_wanted.load(Ordering::Relaxed) > 0 {
            match depth_jpeg(&frame.depth, quality) {
                Ok(d) => Some((d, header("depth"))),
                Err(e) => {
                    tracing::warn!("web: {e}");
                    None
                }
            }
        } else {
            None
        };
        let encoded = EncodedFrame {
            colour,
            colour_header: header(if frame.color.is_some() { "colour" } else { "depth" }),
            depth,
        };
        // No page connected is no error.
        let _ = shared.frames.send(Arc::new(encoded));
    }
}

impl WebFront {
    /// Serves the page on `addr` (port 0: a free one) with a fresh token.
    pub fn start(addr: SocketAddr, settings: WebSettings) -> Result<Self, WebError> {
        let bind_error = |e: std::io::Error| WebError::Bind { addr: addr.to_string(), message: e.to_string() };
        let listener = std::net::TcpListener::bind(addr).map_err(bind_error)?;
        listener.set_nonblocking(true).map_err(bind_error)?;
        let local = listener.local_addr().map_err(bind_error)?;
        let shared = Arc::new(Shared {
            token: AccessToken::generate()?,
            page: page(),
            control: Mutex::new(Control::new(Duration::from_secs_f64(settings.heartbeat_timeout_s))),
            requests: Mutex::new(Vec::new()),
            status: watch::channel(Arc::new("null".to_string())).0,
            control_version: watch::channel(0).0,
            frames: broadcast::channel(2).0,
            depth_wanted: AtomicUsize::new(0),
            metrics: Mutex::new(Metrics::default()),
            next_connection: AtomicU64::new(1),
        });
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("rung-web")
            .enable_all()
            .build()
            .map_err(|e| WebError::Runtime(e.to_string()))?;
        let (shutdown, stopped) = tokio::sync::oneshot::channel::<()>();
        let app = server::router(shared.clone());
        let serve = {
            let _guard = runtime.enter();
            tokio::net::TcpListener::from_std(listener).map_err(bind_error)?
        };
        let server_thread = std::thread::spawn(move || {
            // On shutdown the server stops listening and its connections' tasks are dropped
            // with the runtime (a page's open WebSocket would keep a graceful shutdown waiting).
            runtime.block_on(async move {
                tokio::select! {
                    served = axum::serve(serve, app) => {
                        if let Err(e) = served {
                            tracing::warn!("web: the server stopped: {e}");
                        }
                    }
                    _ = stopped => {}
                }
            });
            runtime.shutdown_timeout(Duration::from_millis(200));
        });
        let slot = Arc::new((Mutex::new(EncoderSlot::default()), Condvar::new()));
        let encoder = {
            let (shared, slot) = (shared.clone(), slot.clone());
            std::thread::spawn(move || encode_loop(shared, slot, settings.jpeg_quality))
        };
        Ok(WebFront {
            shared,
            addr: local,
            seq: AtomicU64::new(0),
            slot,
            shutdown: Some(shutdown),
            threads: vec![server_thread, encoder],
        })
    }

    /// The address served.
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// The URL to open: the address with the token.
    pub fn url(&self) -> String {
        format!("http://{}/?token={}", self.addr, self.shared.token.as_str())
    }

    /// Hands the pages a frame with what to draw on it; the encoder skips to the newest.
    pub fn publish_frame(&self, frame: &Arc<RgbdFrame>, overlay: FrameOverlay) {
        let seq = self.seq.fetch_add(1, Ordering::Relaxed) + 1;
        self.shared.metrics().published(seq, Instant::now());
        let (lock, wake) = &*self.slot;
        lock.lock().unwrap_or_else(|e| e.into_inner()).pending =
            Some(PendingFrame { seq, frame: frame.clone(), overlay });
        wake.notify_one();
    }

    /// Hands the pages the mission's status (sent on when it changed).
    pub fn publish_status(&self, status: &MissionStatus) {
        let json = serde_json::to_string(status).unwrap_or_else(|e| format!("{{\"error\":\"{e}\"}}"));
        self.shared.status.send_if_modified(|current| {
            if **current == json {
                return false;
            }
            *current = Arc::new(json);
            true
        });
    }

    /// The operator's requests since the last call, oldest first.
    pub fn take_requests(&self) -> Vec<OperatorRequest> {
        std::mem::take(&mut *self.shared.requests.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Whether motion may go on now: the operator's deadman held, its heartbeat fresh.
    pub fn motion_permit(&self) -> Permit {
        self.shared.control().permit(Instant::now())
    }

    /// The latency and frame-rate figures measured through the pages so far.
    pub fn metrics(&self) -> MetricsReport {
        self.shared.metrics().report()
    }
}

impl Drop for WebFront {
    fn drop(&mut self) {
        if let Some(s) = self.shutdown.take() {
            let _ = s.send(());
        }
        {
            let (lock, wake) = &*self.slot;
            lock.lock().unwrap_or_else(|e| e.into_inner()).stop = true;
            wake.notify_all();
        }
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}
