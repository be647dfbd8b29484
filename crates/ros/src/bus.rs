//! One ROS 2 node on `ros2-client`: its DDS participant, and publishers and subscriptions of
//! the `rung-msgs` types (serde types whose CDR matches ROS 2's, which `ros2-client` encodes
//! with the same `cdr-encoding` crate).

use std::time::Duration;

use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher, QosProfile, Spinner,
    Subscription,
};
use rung_msgs::RosMessage;

use crate::config::{QosSettings, RosArgs};
use crate::NodeError;

/// Which QoS a topic gets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TopicKind {
    /// Images and camera_info: best effort (as ROS "sensor data") unless configured reliable.
    Sensor,
    /// Everything else: reliable, keep-last.
    Command,
}

/// A node and its DDS participant, with its background tasks (parameter services, `/clock`),
/// which [`Bus::start_spinner`] runs on a thread of their own once the node's readers and
/// writers are made.
pub struct Bus {
    node: Node,
    qos: QosSettings,
    /// The node's background tasks and the thread's name, until they are started.
    spinner: Option<(Spinner, String)>,
    // The context owns the participant; it must outlive the node's readers and writers.
    _context: Context,
}

/// The parameters a node declares and serves, and what a change does.
pub struct NodeParameters {
    /// Every parameter with its value at start.
    pub declared: Vec<(String, ParameterValue)>,
    /// Checks a change before it is made (`ros2 param set` shows the error).
    pub validate: Box<dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync>,
    /// Makes a checked change.
    pub on_set: Box<dyn Fn(&str, &ParameterValue) -> Result<(), String> + Send + Sync>,
}

fn dds(what: impl Into<String>) -> impl FnOnce(ros2_client::CreateError) -> NodeError {
    let what = what.into();
    move |e| NodeError::Dds { what, message: format!("{e:?}") }
}

/// `pkg/msg/T` as ros2-client's type name.
fn type_name<M: RosMessage>() -> MessageTypeName {
    let mut parts = M::ROS_TYPE.split('/');
    let package = parts.next().unwrap_or_default();
    let name = parts.next_back().unwrap_or_default();
    MessageTypeName::new(package, name)
}

impl Bus {
    /// A node `name` (in the namespace `args` give, else `/`) on DDS domain 0 (or
    /// `ROS_DOMAIN_ID`), serving no parameters but `use_sim_time`.
    pub fn new(name: &str, qos: &QosSettings, args: &RosArgs) -> Result<Self, NodeError> {
        Self::with_parameters(name, qos, args, None)
    }

    /// A node as [`Bus::new`] makes it, serving `parameters` over the ROS 2 parameter
    /// services (`ros2 param list|get|set`).
    pub fn with_parameters(
        name: &str,
        qos: &QosSettings,
        args: &RosArgs,
        parameters: Option<NodeParameters>,
    ) -> Result<Self, NodeError> {
        let domain = std::env::var("ROS_DOMAIN_ID").ok().and_then(|d| d.parse::<u16>().ok()).unwrap_or(0);
        #[allow(unused_mut)]
        let mut options = ros2_client::ContextOptions::new().domain_id(domain);
        if let Some(dir) = args.enclave_dir()? {
            #[cfg(feature = "security")]
            {
                options = options.enable_security(&dir, String::new());
            }
            #[cfg(not(feature = "security"))]
            return Err(NodeError::Config {
                what: format!("the enclave {}", dir.display()),
                message: "this build has no DDS Security; build with the `security` feature (the default)".into(),
            });
        }
        let context = Context::with_options(options).map_err(dds("creating the DDS participant"))?;
        let name = args.node_name.as_deref().unwrap_or(name);
        let namespace = args.namespace.as_deref().unwrap_or("/");
        let node_name = NodeName::new(namespace, name).map_err(|e| NodeError::Config {
            what: format!("node name {name:?} in namespace {namespace:?}"),
            message: format!("{e:?}"),
        })?;
        let mut options = NodeOptions::new().enable_rosout(true).start_parameter_services(true);
        if let Some(p) = parameters {
            for (n, v) in p.declared {
                options = options.declare_parameter(&n, v);
            }
            options = options.parameter_validator(p.validate).parameter_set_action(p.on_set);
        }
        let mut node = context
            .new_node(node_name, options)
            .map_err(|e| NodeError::Dds { what: format!("creating node {name}"), message: format!("{e:?}") })?;
        if args.use_sim_time {
            node.set_parameter("use_sim_time", ParameterValue::Boolean(true))
                .map_err(|message| NodeError::Config { what: "use_sim_time".into(), message })?;
        }
        crate::rosout::register(node.logging_handle());
        // The parameter services and the simulated clock run in the node's spinner.
        let spinner = node.spinner().map_err(dds(format!("starting the spinner of {name}")))?;
        Ok(Bus { node, qos: qos.clone(), spinner: Some((spinner, name.to_string())), _context: context })
    }

    /// Starts the node's background tasks (the parameter services, the simulated clock) on a
    /// thread of their own; a second call does nothing. Call it once the node's readers and
    /// writers are made: RustDDS 0.15 can deadlock when one thread creates endpoints while
    /// another queries discovery, as the spinner does (Atostek/RustDDS#440), and a node then
    /// hangs at its start.
    pub fn start_spinner(&mut self) -> Result<(), NodeError> {
        let Some((spinner, name)) = self.spinner.take() else { return Ok(()) };
        std::thread::Builder::new()
            .name(format!("{name} spinner"))
            .spawn(move || {
                if let Err(e) = futures::executor::block_on(spinner.spin()) {
                    tracing::warn!("the node's background tasks stopped: {e:?}");
                }
            })
            .map(|_| ())
            .map_err(|e| NodeError::Dds { what: format!("starting the spinner of {name}"), message: e.to_string() })
    }

    /// The node's clock (ns since the epoch): `/clock` with `use_sim_time`, else the wall
    /// clock. Every timeout and rate of the nodes runs on it.
    pub fn now_ns(&self) -> i64 {
        self.node.time_now().to_nanos()
    }

    /// The node's clock as a ROS stamp.
    pub fn now(&self) -> rung_msgs::builtin_interfaces::Time {
        let ns = self.now_ns();
        rung_msgs::builtin_interfaces::Time {
            sec: ns.div_euclid(1_000_000_000) as i32,
            nanosec: ns.rem_euclid(1_000_000_000) as u32,
        }
    }

    /// The node's fully qualified name.
    pub fn name(&self) -> String {
        self.node.fully_qualified_name()
    }

    /// The underlying ros2-client node, for services and actions.
    pub fn node_mut(&mut self) -> &mut Node {
        &mut self.node
    }

    /// The QoS of a topic of `kind`, for a publisher (`publishing`) or a subscription.
    fn profile(&self, kind: TopicKind, publishing: bool) -> QosProfile {
        let depth = |d: i32| ros2_client::qos::History::KeepLast { depth: d.max(1) as usize };
        let reliable = QosProfile::publisher_default()
            .reliability_reliable(ros2_client::qos::WhenFull::Wait(Duration::from_millis(50)));
        match kind {
            TopicKind::Sensor if publishing && self.qos.sensor_reliable => {
                reliable.history(depth(self.qos.sensor_depth))
            }
            TopicKind::Sensor => QosProfile::subscription_default().history(depth(self.qos.sensor_depth)),
            TopicKind::Command => reliable.history(depth(self.qos.command_depth)),
        }
    }

    fn topic<M: RosMessage>(
        &self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::dds::rustdds::Topic, NodeError> {
        let parsed = parse_name(name)?;
        self.node.create_topic(&parsed, type_name::<M>(), qos).map_err(dds(format!("topic {name}")))
    }

    /// A publisher of `M` on `topic` with exactly `qos`.
    pub fn publisher_with<M: RosMessage>(&mut self, topic: &str, qos: QosProfile) -> Result<Publisher<M>, NodeError> {
        let t = self.topic::<M>(topic, &qos)?;
        self.node.create_publisher(&t, Some(qos)).map_err(dds(format!("publisher on {topic}")))
    }

    /// A subscription to `M` on `topic` with exactly `qos`.
    pub fn subscription_with<M: RosMessage + 'static>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>, NodeError> {
        let t = self.topic::<M>(topic, &qos)?;
        self.node.create_subscription(&t, Some(qos)).map_err(dds(format!("subscription to {topic}")))
    }

    /// A publisher of `M` on `topic`.
    pub fn publisher<M: RosMessage>(&mut self, topic: &str, kind: TopicKind) -> Result<Publisher<M>, NodeError> {
        let qos = self.profile(kind, true);
        let t = self.topic::<M>(topic, &qos)?;
        self.node.create_publisher(&t, Some(qos)).map_err(dds(format!("publisher on {topic}")))
    }

    /// A subscription to `M` on `topic`.
    pub fn subscription<M: RosMessage + 'static>(
        &mut self,
        topic: &str,
        kind: TopicKind,
    ) -> Result<Subscription<M>, NodeError> {
        let qos = self.profile(kind, false);
        let t = self.topic::<M>(topic, &qos)?;
        self.node.create_subscription(&t, Some(qos)).map_err(dds(format!("subscription to {topic}")))
    }
}

/// A ROS name (absolute, or relative to the node's namespace).
pub(crate) fn parse_name(name: &str) -> Result<Name, NodeError> {
    Name::parse(name).map_err(|e| NodeError::Config { what: format!("ROS name {name:?}"), message: format!("{e:?}") })
}

/// Takes every message waiting on `sub` (never blocks); an undecodable one is dropped, its
/// reason logged with its topic at a bounded rate ([`crate::drops`]).
pub fn drain<M: RosMessage + 'static>(sub: &Subscription<M>, topic: &str) -> Vec<M> {
    let mut out = Vec::new();
    loop {
        match sub.take() {
            Ok(Some((m, _))) => out.push(m),
            Ok(None) => return out,
            Err(e) => {
                crate::drops::dropped(topic, &format!("does not decode as {}", M::ROS_TYPE), &format!("{e:?}"));
            }
        }
    }
}

/// Takes the newest message waiting on `sub`, dropping older ones.
pub fn latest<M: RosMessage + 'static>(sub: &Subscription<M>, topic: &str) -> Option<M> {
    drain(sub, topic).pop()
}

/// Publishes, logging (not failing) when the writer refuses.
pub fn send<M: RosMessage>(publisher: &Publisher<M>, topic: &str, message: M) {
    if let Err(e) = publisher.publish(message) {
        tracing::warn!("{topic}: could not publish a {}: {e}", M::ROS_TYPE);
    }
}
