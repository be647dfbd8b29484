//! The stack's log on `/rosout`: a `tracing` layer that sends every event of the stack's own
//! crates (targets `rung*`, info and above) to the `/rosout` writer of each node this process
//! runs, as `rclcpp` nodes log, so `ros2 topic echo /rosout` and rqt_console show what the
//! nodes do.

use std::sync::Mutex;

use ros2_client::log::LogLevel;
use ros2_client::rosout::{NodeLoggingHandle, RosoutRaw};
use tracing::field::{Field, Visit};
use tracing::{Event, Level, Subscriber};
use tracing_subscriber::layer::Context;
use tracing_subscriber::Layer;

/// The `/rosout` writers of the nodes started so far.
static WRITERS: Mutex<Vec<NodeLoggingHandle>> = Mutex::new(Vec::new());

/// Adds a node's `/rosout` writer.
pub(crate) fn register(handle: NodeLoggingHandle) {
    WRITERS.lock().unwrap_or_else(|e| e.into_inner()).push(handle);
}

/// Forwards the stack's log events to `/rosout`.
///
/// ```
/// use tracing_subscriber::prelude::*;
/// let _subscriber = tracing_subscriber::registry().with(rung_ros::RosoutLayer);
/// ```
pub struct RosoutLayer;

struct Message(String);

impl Visit for Message {
    fn record_debug(&mut self, field: &Field, value: &dyn std::fmt::Debug) {
        if field.name() == "message" {
            self.0 = format!("{value:?}");
        } else {
            self.0.push_str(&format!(" {}={value:?}", field.name()));
        }
    }

    fn record_str(&mut self, field: &Field, value: &str) {
        if field.name() == "message" {
            self.0 = value.to_string();
        } else {
            self.0.push_str(&format!(" {}={value}", field.name()));
        }
    }
}

impl<S: Subscriber> Layer<S> for RosoutLayer {
    fn on_event(&self, event: &Event<'_>, _ctx: Context<'_, S>) {
        let meta = event.metadata();
        if !meta.target().starts_with("rung") || *meta.level() > Level::INFO {
            return;
        }
        let level = match *meta.level() {
            Level::ERROR => LogLevel::Error,
            Level::WARN => LogLevel::Warn,
            _ => LogLevel::Info,
        };
        let mut message = Message(String::new());
        event.record(&mut message);
        let writers = WRITERS.lock().unwrap_or_else(|e| e.into_inner());
        for w in writers.iter() {
            w.rosout_raw(
                ros2_client::builtin_interfaces::Time::now(),
                level,
                w.base_name(),
                &message.0,
                meta.file().unwrap_or_default(),
                meta.target(),
                meta.line().unwrap_or_default(),
            );
        }
    }
}
