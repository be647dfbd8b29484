//! The browser's page on the assist node (`rung node --mode assist --web ADDR`): the node's
//! frames and mission shown through `rung-web`, the operator's clicks, confirmations and stops
//! taken as the mission's events. A motion confirmed from the page goes on only while the
//! page's permit holds (its deadman held, its heartbeat fresh); the node stops the base and
//! cancels the arm's goal in the pass that finds it gone.

use std::sync::Arc;
use std::time::Duration;

use rung_hook::{Mission, RgbdFrame, RobotStack};
use rung_plan::Phase;
use rung_robot::Pose2;
use rung_web::{AssistPanel, MissionStatus, OperatorRequest, Permit, WebFront};

/// How often the page gets the mission's status (ns).
const STATUS_PERIOD_NS: i64 = 100_000_000;

/// The page's side of the node.
pub(crate) struct WebPage<'a> {
    front: &'a WebFront,
    panel: AssistPanel<'a>,
    /// Whether the motion under way was confirmed from the page.
    pub confirmed_here: bool,
    /// What the node last told the operator.
    pub message: String,
    /// The status of the mission that ended last, shown until a new one starts.
    ended: Option<MissionStatus>,
    status_sent_ns: i64,
}

impl<'a> WebPage<'a> {
    /// The page of `stack`'s robot on `front`.
    pub fn new(front: &'a WebFront, stack: &'a RobotStack) -> Self {
        WebPage {
            front,
            panel: AssistPanel::new(stack, Duration::from_millis(500)),
            confirmed_here: false,
            message: "click a rung on the image to measure it".into(),
            ended: None,
            status_sent_ns: i64::MIN,
        }
    }

    /// The operator's requests since the last pass.
    pub fn requests(&self) -> Vec<OperatorRequest> {
        self.front.take_requests()
    }

    /// Whether a motion confirmed from the page may go on.
    pub fn permit(&self) -> Permit {
        self.front.motion_permit()
    }

    /// A new mission starts: its status replaces the last one's.
    pub fn begun(&mut self) {
        self.confirmed_here = false;
        self.ended = None;
    }

    /// The newest frame, after the mission saw it.
    pub fn frame(&mut self, frame: &Arc<RgbdFrame>, mission: Option<&Mission>) {
        self.panel.on_frame(frame, mission);
        self.front.publish_frame(frame, self.panel.overlay(frame, mission));
    }

    /// The mission ended: its last status stays on the page.
    pub fn ended(&mut self, mission: &Mission, base: &Pose2) {
        let status = self.panel.status(Some(mission), None, base, (0.0, 0.0), &self.message, None);
        self.front.publish_status(&status);
        self.ended = Some(status);
    }

    /// The status at most every [`STATUS_PERIOD_NS`].
    pub fn publish(
        &mut self,
        mission: Option<&Mission>,
        motion: Option<(Phase, f64)>,
        base: &Pose2,
        twist: (f64, f64),
        now_ns: i64,
    ) {
        if now_ns.saturating_sub(self.status_sent_ns) < STATUS_PERIOD_NS {
            return;
        }
        self.status_sent_ns = now_ns;
        let status = match (&self.ended, mission) {
            (Some(ended), None) => MissionStatus { message: self.message.clone(), ..ended.clone() },
            _ => self.panel.status(mission, motion, base, twist, &self.message, None),
        };
        self.front.publish_status(&status);
    }
}
