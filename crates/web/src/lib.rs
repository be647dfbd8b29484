//! Teleop assist in a browser: a web page served by the robot's stack (axum, WebSocket) on
//! which an operator sees the live colour image with the detected rungs drawn, clicks a rung
//! to measure it (the estimate, each method's mean and std and eq. 3's weights as the frames
//! come in), previews the planned hook (the claw's poses on the image, the base path and the
//! rung from above), confirms each motion while holding a deadman, and stops at any time;
//! depth as a colour-mapped view on demand. The page (HTML, plain JavaScript, CSS) is compiled
//! into the binary.
//!
//! The robot's side is whatever runs the mission ([`rung_hook::Mission`]): the in-process
//! simulator of `rung assist --sim` or the ROS assist node. Each control period it hands the
//! front its frames ([`WebFront::publish_frame`]) and status ([`WebFront::publish_status`],
//! built by [`AssistPanel`]), takes the operator's requests ([`WebFront::take_requests`]) and
//! asks whether motion may go on ([`WebFront::motion_permit`]).
//!
//! Safety and access:
//! - the server binds where it is told (`127.0.0.1` unless an address is given);
//! - a random token per start ([`AccessToken`]) is part of the URL printed, and every request
//!   (the page, its WebSocket, the state) without it is refused with 403;
//! - one operator at a time holds control ([`Control`]); later pages are view-only (they may
//!   still press Stop) and may take control once it is free;
//! - motion is permitted only while the operator's page sends heartbeats with its deadman held
//!   (a press-and-hold button, or the space bar): a closed page, a lost connection or heartbeats
//!   older than [`WebSettings::heartbeat_timeout_s`] withdraw the permit, and the robot's loop
//!   stops the base and cancels the arm's goal in its next control period.

mod control;
mod detections;
mod error;
mod front;
mod metrics;
mod overlay;
mod panel;
mod picture;
mod server;
mod status;
mod token;

pub use control::{Control, Permit, Role};
pub use detections::DetectionWorker;
pub use error::WebError;
pub use front::{OperatorRequest, WebFront, WebSettings};
pub use metrics::{LatencyStats, Metrics, MetricsReport};
pub use overlay::{project_segment, FrameOverlay, ImageSegment};
pub use panel::AssistPanel;
pub use picture::{depth_colour_map, encode_jpeg};
pub use status::{EstimateView, MethodView, MissionStatus, PlanPreview, RobotView, TopView, Verdict};
pub use token::AccessToken;
