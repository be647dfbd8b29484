//! ROS 2 actions on `ros2-client`, polled from the nodes' loops: the client of the arm
//! controller's `control_msgs/action/FollowJointTrajectory` (goal tolerances, result codes,
//! cancel), and a server of one goal at a time (the simulated arm controller, the stack's own
//! `rung_msgs/action/Hook`).

use ros2_client::action::{ActionClientQosPolicies, ActionServerQosPolicies, GetResultResponse, SendGoalResponse};
use ros2_client::action_msgs::{
    CancelGoalResponse, CancelGoalResponseEnum, GoalId, GoalInfo, GoalStatus, GoalStatusArray, GoalStatusEnum,
};
use ros2_client::service::request_id::RmwRequestId;
use ros2_client::{ActionTypeName, QosProfile, ServiceMapping};
use rung_msgs::builtin_interfaces::Duration as RosDuration;
use rung_msgs::control_msgs::{
    FollowJointTrajectoryFeedback, FollowJointTrajectoryGoal, FollowJointTrajectoryResult, JointTolerance,
};
use rung_msgs::trajectory_msgs::JointTrajectory;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::bus::parse_name;
use crate::{Bus, NodeError};

/// One of the stack's message types as `ros2-client`'s actions take them (its serde layout,
/// unchanged).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Wire<T>(pub T);

impl<T: Serialize + DeserializeOwned> ros2_client::Message for Wire<T> {}

/// The QoS of ROS 2 actions: reliable and volatile everywhere but the status topic, which is
/// transient-local so that a late client sees the goals' states.
fn qos(status: bool) -> QosProfile {
    let base = QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Wait(std::time::Duration::from_millis(100)))
        .history(ros2_client::qos::History::KeepLast { depth: 10 });
    if status {
        base.durability(ros2_client::qos::Durability::TransientLocal)
    } else {
        base.durability(ros2_client::qos::Durability::Volatile)
    }
}

fn client_qos() -> ActionClientQosPolicies {
    ActionClientQosPolicies {
        goal_service: qos(false),
        result_service: qos(false),
        cancel_service: qos(false),
        feedback_subscription: qos(false),
        status_subscription: qos(true),
    }
}

fn server_qos() -> ActionServerQosPolicies {
    ActionServerQosPolicies {
        goal_service: qos(false),
        result_service: qos(false),
        cancel_service: qos(false),
        feedback_publisher: qos(false),
        status_publisher: qos(true),
    }
}

fn action_type(ros_type: &str) -> ActionTypeName {
    // `pkg/action/Name_Goal` names the action `pkg/action/Name`.
    let mut parts = ros_type.split('/');
    let package = parts.next().unwrap_or_default();
    let name = parts.next_back().unwrap_or_default();
    ActionTypeName::new(package, name.rsplit_once('_').map_or(name, |(n, _)| n))
}

/// What became of a goal.
#[derive(Debug, Clone, PartialEq)]
pub enum GoalProgress<R> {
    /// Nothing sent, or nothing new.
    Pending,
    /// The server accepted the goal.
    Accepted,
    /// It ended: its final status and result.
    Finished(GoalStatusEnum, R),
    /// The server refused it or never answered.
    Failed(String),
}

/// The state of one goal of an [`ArmController`].
#[derive(Debug)]
enum Goal {
    Sent { request: RmwRequestId, id: GoalId, sent_ns: i64 },
    Running { result_request: RmwRequestId, id: GoalId },
}

/// The arm controller's `FollowJointTrajectory` action, one goal at a time.
pub struct ArmController {
    client: ros2_client::action::ActionClient<
        Wire<FollowJointTrajectoryGoal>,
        Wire<FollowJointTrajectoryResult>,
        Wire<FollowJointTrajectoryFeedback>,
    >,
    name: String,
    goal: Option<Goal>,
}

impl ArmController {
    /// A client of the action `name` (for example `/arm_controller/follow_joint_trajectory`).
    pub fn new(bus: &mut Bus, name: &str) -> Result<Self, NodeError> {
        let client = bus
            .node_mut()
            .create_action_client(
                ServiceMapping::Enhanced,
                &parse_name(name)?,
                &action_type(<FollowJointTrajectoryGoal as rung_msgs::RosMessage>::ROS_TYPE),
                client_qos(),
            )
            .map_err(|e| NodeError::Dds { what: format!("action client {name}"), message: format!("{e:?}") })?;
        Ok(ArmController { client, name: name.to_string(), goal: None })
    }

    /// Sends `trajectory` with every joint to end within `tolerance_rad`, at most `late_s`
    /// after its last point; any goal under way is cancelled first. `now_ns`: the node's clock.
    pub fn send(
        &mut self,
        trajectory: JointTrajectory,
        tolerance_rad: f64,
        late_s: f64,
        now_ns: i64,
    ) -> Result<(), NodeError> {
        self.cancel();
        let goal_tolerance = trajectory
            .joint_names
            .iter()
            .map(|name| JointTolerance {
                name: name.clone(),
                position: tolerance_rad,
                velocity: -1.0,
                acceleration: -1.0,
            })
            .collect();
        let goal = FollowJointTrajectoryGoal {
            trajectory,
            goal_tolerance,
            goal_time_tolerance: RosDuration::from_secs_f64(late_s),
            ..Default::default()
        };
        let (request, id) = self.client.send_goal(Wire(goal)).map_err(|e| NodeError::Dds {
            what: format!("sending a goal to {}", self.name),
            message: format!("{e:?}"),
        })?;
        self.goal = Some(Goal::Sent { request, id, sent_ns: now_ns });
        Ok(())
    }

    /// Whether a goal is under way.
    pub fn is_busy(&self) -> bool {
        self.goal.is_some()
    }

    /// Cancels the goal under way, if any.
    pub fn cancel(&mut self) {
        let id = match self.goal.take() {
            Some(Goal::Sent { id, .. } | Goal::Running { id, .. }) => id,
            None => return,
        };
        match self.client.cancel_goal(id) {
            Ok(_) => tracing::info!("cancelled the arm's goal on {}", self.name),
            Err(e) => tracing::warn!("could not cancel the arm's goal on {}: {e:?}", self.name),
        }
    }

    /// How the goal goes; a goal unanswered `answer_s` after it was sent has failed.
    pub fn poll(&mut self, now_ns: i64, answer_s: f64) -> GoalProgress<FollowJointTrajectoryResult> {
        match &self.goal {
            None => GoalProgress::Pending,
            Some(Goal::Sent { request, id, sent_ns }) => match self.client.receive_goal_response(*request) {
                Ok(Some(SendGoalResponse { accepted: true, .. })) => {
                    let id = *id;
                    match self.client.request_result(id) {
                        Ok(result_request) => {
                            self.goal = Some(Goal::Running { result_request, id });
                            GoalProgress::Accepted
                        }
                        Err(e) => self.fail(format!("asking {} for the result: {e:?}", self.name)),
                    }
                }
                Ok(Some(SendGoalResponse { accepted: false, .. })) => {
                    self.fail(format!("the arm controller on {} rejected the trajectory", self.name))
                }
                Ok(None) if (now_ns - sent_ns) as f64 * 1e-9 > answer_s => self.fail(format!(
                    "no arm controller answered on {} within {answer_s:.1} s; is the FollowJointTrajectory server running?",
                    self.name
                )),
                Ok(None) => GoalProgress::Pending,
                Err(e) => self.fail(format!("reading the answer of {}: {e:?}", self.name)),
            },
            Some(Goal::Running { result_request, .. }) => match self.client.receive_result(*result_request) {
                Ok(Some((status, Wire(result)))) => {
                    self.goal = None;
                    GoalProgress::Finished(status, result)
                }
                Ok(None) => GoalProgress::Pending,
                Err(e) => self.fail(format!("reading the result of {}: {e:?}", self.name)),
            },
        }
    }

    fn fail<R>(&mut self, why: String) -> GoalProgress<R> {
        self.goal = None;
        GoalProgress::Failed(why)
    }
}

/// A goal a [`GoalServer`] holds.
#[derive(Debug, Clone)]
pub struct ServedGoal<G> {
    /// Its id.
    pub id: GoalId,
    /// What it asks.
    pub goal: G,
    /// When it was accepted.
    pub accepted: rung_msgs::builtin_interfaces::Time,
}

/// What a [`GoalServer`] got since the last call.
#[derive(Debug, Clone)]
pub enum ServerEvent<G> {
    /// A new goal, accepted; any goal before it was aborted.
    Goal(ServedGoal<G>),
    /// A client asked to cancel the goal under way (it is reported cancelled).
    Cancel,
}

/// An action server of one goal at a time: a new goal replaces (aborts) the old one.
pub struct GoalServer<
    G: Serialize + DeserializeOwned + Clone + 'static,
    R: Serialize + DeserializeOwned + Clone + Default + 'static,
    F: Serialize + DeserializeOwned + 'static,
> {
    server: ros2_client::action::ActionServer<Wire<G>, Wire<R>, Wire<F>>,
    name: String,
    current: Option<(GoalId, rung_msgs::builtin_interfaces::Time, GoalStatusEnum)>,
    finished: Vec<(GoalId, GoalStatusEnum, R)>,
    result_requests: Vec<(RmwRequestId, GoalId)>,
}

fn ros_time(t: rung_msgs::builtin_interfaces::Time) -> ros2_client::builtin_interfaces::Time {
    ros2_client::builtin_interfaces::Time::from_nanos(t.sec as i64 * 1_000_000_000 + t.nanosec as i64)
}

impl<G, R, F> GoalServer<G, R, F>
where
    G: Serialize + DeserializeOwned + Clone + rung_msgs::RosMessage + 'static,
    R: Serialize + DeserializeOwned + Clone + Default + 'static,
    F: Serialize + DeserializeOwned + 'static,
{
    /// A server of the action `name` whose goal type is `G`.
    pub fn new(bus: &mut Bus, name: &str) -> Result<Self, NodeError> {
        let server = bus
            .node_mut()
            .create_action_server(ServiceMapping::Enhanced, &parse_name(name)?, &action_type(G::ROS_TYPE), server_qos())
            .map_err(|e| NodeError::Dds { what: format!("action server {name}"), message: format!("{e:?}") })?;
        Ok(GoalServer {
            server,
            name: name.to_string(),
            current: None,
            finished: Vec::new(),
            result_requests: Vec::new(),
        })
    }

    /// New goals and cancel requests since the last call; answers result requests of finished
    /// goals. `now`: the node's clock.
    pub fn poll(&mut self, now: rung_msgs::builtin_interfaces::Time) -> Vec<ServerEvent<G>> {
        let mut events = Vec::new();
        loop {
            match self.server.receive_goal() {
                Ok(Some((request, goal))) => {
                    if let Some((id, _, _)) = self.current.take() {
                        tracing::info!("{}: a new goal aborts the one under way", self.name);
                        self.finished.push((id, GoalStatusEnum::Aborted, R::default()));
                    }
                    let response = SendGoalResponse { accepted: true, stamp: ros_time(now) };
                    if let Err(e) = self.server.send_goal_response(request, response) {
                        tracing::warn!("{}: could not answer a goal: {e:?}", self.name);
                        continue;
                    }
                    self.current = Some((goal.goal_id, now, GoalStatusEnum::Executing));
                    events.push(ServerEvent::Goal(ServedGoal { id: goal.goal_id, goal: goal.goal.0, accepted: now }));
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("{}: rejected a goal that does not decode: {e:?}", self.name);
                }
            }
        }
        loop {
            match self.server.receive_cancel_request() {
                Ok(Some((request, _))) => {
                    let goals_canceling: Vec<GoalInfo> = self
                        .current
                        .as_mut()
                        .map(|(id, stamp, status)| {
                            *status = GoalStatusEnum::Canceling;
                            GoalInfo { goal_id: *id, stamp: ros_time(*stamp) }
                        })
                        .into_iter()
                        .collect();
                    let return_code = if goals_canceling.is_empty() {
                        CancelGoalResponseEnum::UnknownGoal
                    } else {
                        events.push(ServerEvent::Cancel);
                        CancelGoalResponseEnum::None
                    };
                    if let Err(e) =
                        self.server.send_cancel_response(request, CancelGoalResponse { return_code, goals_canceling })
                    {
                        tracing::warn!("{}: could not answer a cancel: {e:?}", self.name);
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::warn!("{}: rejected a cancel request that does not decode: {e:?}", self.name);
                    break;
                }
            }
        }
        while let Ok(Some((request, get))) = self.server.receive_result_request() {
            self.result_requests.push((request, get.goal_id));
        }
        self.answer_results();
        events
    }

    fn answer_results(&mut self) {
        let finished = &self.finished;
        let server = &self.server;
        self.result_requests.retain(|(request, id)| {
            let Some((_, status, result)) = finished.iter().find(|(f, _, _)| f == id) else { return true };
            if let Err(e) =
                server.send_result(*request, GetResultResponse { status: *status, result: Wire(result.clone()) })
            {
                tracing::warn!("could not send a result: {e:?}");
            }
            false
        });
        // Keep the last few results for late requests.
        if self.finished.len() > 16 {
            self.finished.drain(..self.finished.len() - 16);
        }
    }

    /// The goal under way.
    pub fn current(&self) -> Option<GoalId> {
        self.current.map(|(id, _, _)| id)
    }

    /// Feedback on the goal under way.
    pub fn feedback(&self, feedback: F) {
        if let Some((id, _, _)) = self.current {
            if let Err(e) = self.server.send_feedback(id, Wire(feedback)) {
                tracing::warn!("{}: could not send feedback: {e}", self.name);
            }
        }
    }

    /// Ends the goal under way with `status` and `result`.
    pub fn finish(&mut self, status: GoalStatusEnum, result: R) {
        if let Some((id, _, _)) = self.current.take() {
            self.finished.push((id, status, result));
            self.answer_results();
        }
        self.publish_status();
    }

    /// Publishes the goals' states on the status topic.
    pub fn publish_status(&self) {
        let mut status_list: Vec<GoalStatus> = self
            .finished
            .iter()
            .map(|(id, status, _)| GoalStatus {
                goal_info: GoalInfo { goal_id: *id, stamp: ros_time(Default::default()) },
                status: *status,
            })
            .collect();
        if let Some((id, stamp, status)) = self.current {
            status_list.push(GoalStatus { goal_info: GoalInfo { goal_id: id, stamp: ros_time(stamp) }, status });
        }
        if let Err(e) = self.server.send_goal_statuses(GoalStatusArray { status_list }) {
            tracing::warn!("{}: could not publish the goals' status: {e:?}", self.name);
        }
    }
}
