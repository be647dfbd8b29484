//! The nodes' settings (`config/node.toml`) and the ROS command-line arguments that override
//! them: `--remap from:=to` (or `--ros-args -r from:=to`) renames a topic, `-p name:=value`
//! sets a parameter (`use_sim_time` is accepted).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::NodeError;

/// Every setting of `rung node`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NodeConfig {
    /// `[topics]`: the names of every topic the nodes use.
    pub topics: Topics,
    /// `[frames]`: the frame ids the nodes stamp and accept.
    pub frames: Frames,
    /// `[qos]`: reliability and history depths.
    pub qos: QosSettings,
    /// `[window]`: the frames an estimate fuses.
    pub window: WindowSettings,
    /// `[control]`: the base and arm controllers.
    pub control: ControlSettings,
    /// `[sim]`: the simulated robot node.
    pub sim: SimSettings,
    /// Who may command motion: set by `rung node`'s flags, never by a file.
    #[serde(skip)]
    pub auth: CommandAuth,
}

/// Whether the node takes motion commands (a confirmation, a hook goal, the auto mode's own
/// start): only from authenticated participants (DDS Security), or from any with
/// `--allow-unauthenticated`. Stopping (false on confirm, a cancel) is always taken.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CommandAuth {
    /// The node's participant runs DDS Security: only authenticated, permitted participants
    /// reach its topics.
    pub dds_security: bool,
    /// Take motion commands without DDS Security (`rung node --allow-unauthenticated`).
    pub allow_unauthenticated: bool,
}

impl CommandAuth {
    /// Whether motion commands are taken.
    pub fn motion_allowed(&self) -> bool {
        self.dds_security || self.allow_unauthenticated
    }
}

/// Topic names (absolute ROS names).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Topics {
    /// `sensor_msgs/Image`, rgb8 or bgr8.
    pub color_image: String,
    /// `sensor_msgs/Image`, 16UC1 (mm) or 32FC1 (m), aligned to the colour image.
    pub depth_image: String,
    /// `sensor_msgs/CameraInfo` of the colour (and aligned depth) image.
    pub camera_info: String,
    /// `geometry_msgs/PointStamped` from RViz "Publish Point".
    pub clicked_point: String,
    /// `geometry_msgs/PointStamped` with `x` = u (column), `y` = v (row).
    pub pixel: String,
    /// `std_msgs/Bool`: true executes the plan shown (assist mode).
    pub confirm: String,
    /// `sensor_msgs/JointState` of the arm.
    pub joint_states: String,
    /// `nav_msgs/Odometry` of the base.
    pub odom: String,
    /// `rung_msgs/RungEstimate`.
    pub estimate: String,
    /// `visualization_msgs/MarkerArray`.
    pub markers: String,
    /// `geometry_msgs/Twist` for the base.
    pub cmd_vel: String,
    /// The arm controller's `control_msgs/action/FollowJointTrajectory` action.
    pub follow_joint_trajectory: String,
    /// The stack's own `rung_msgs/action/Hook` action.
    pub hook_action: String,
    /// `tf2_msgs/TFMessage`, moving frames.
    pub tf: String,
    /// `tf2_msgs/TFMessage`, fixed frames (transient-local).
    pub tf_static: String,
    /// `rosgraph_msgs/Clock`: the simulated time (the sim publishes it).
    pub clock: String,
    /// `diagnostic_msgs/DiagnosticArray`: input rates, latency, the last refusal.
    pub diagnostics: String,
    /// `std_msgs/String` (JSON): the simulated robot's judge.
    pub verdict: String,
}

impl Topics {
    /// Every topic with its config key.
    pub fn all(&self) -> [(&'static str, &str); 18] {
        [
            ("color_image", &self.color_image),
            ("depth_image", &self.depth_image),
            ("camera_info", &self.camera_info),
            ("clicked_point", &self.clicked_point),
            ("pixel", &self.pixel),
            ("confirm", &self.confirm),
            ("joint_states", &self.joint_states),
            ("odom", &self.odom),
            ("estimate", &self.estimate),
            ("markers", &self.markers),
            ("cmd_vel", &self.cmd_vel),
            ("follow_joint_trajectory", &self.follow_joint_trajectory),
            ("hook_action", &self.hook_action),
            ("tf", &self.tf),
            ("tf_static", &self.tf_static),
            ("clock", &self.clock),
            ("diagnostics", &self.diagnostics),
            ("verdict", &self.verdict),
        ]
    }

    fn all_mut(&mut self) -> [&mut String; 18] {
        [
            &mut self.color_image,
            &mut self.depth_image,
            &mut self.camera_info,
            &mut self.clicked_point,
            &mut self.pixel,
            &mut self.confirm,
            &mut self.joint_states,
            &mut self.odom,
            &mut self.estimate,
            &mut self.markers,
            &mut self.cmd_vel,
            &mut self.follow_joint_trajectory,
            &mut self.hook_action,
            &mut self.tf,
            &mut self.tf_static,
            &mut self.clock,
            &mut self.diagnostics,
            &mut self.verdict,
        ]
    }
}

/// Frame ids (REP-105).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Frames {
    /// The odometry frame (REP-105 `odom`): the parent frame of the odometry's pose; markers
    /// are published in it, and a clicked point may be given in it.
    pub odom: String,
    /// The robot's base frame (REP-105 `base_link`): the odometry's child frame; a clicked
    /// point may be given in it.
    pub base: String,
    /// The camera's optical frame (z forward, x right, y down), when an image names none.
    pub camera_optical: String,
    /// Where each image's camera pose comes from: `tf` (odom to the image's frame, looked up
    /// at its stamp), `odometry` (/odom at the stamp and the URDF's camera mount), or `auto`
    /// (TF once `/tf` carries the odom frame, odometry before).
    pub camera_pose: CameraPoseSource,
}

/// Where each image's camera pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum CameraPoseSource {
    /// TF when it carries the odom frame, else odometry.
    Auto,
    /// TF only: odom to the image's frame at its stamp.
    Tf,
    /// `/odom` at the stamp and the URDF's camera mount.
    Odometry,
}

/// Quality of service.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QosSettings {
    /// Publish images and camera_info reliably (subscriptions are always best effort).
    pub sensor_reliable: bool,
    /// Keep-last depth of image and camera_info topics.
    pub sensor_depth: i32,
    /// Keep-last depth of every other topic (reliable).
    pub command_depth: i32,
}

/// The window of frames an estimate fuses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowSettings {
    /// Frames per estimate.
    pub frames: usize,
    /// Largest stamp difference of a colour and depth pair (s).
    pub pair_tolerance_s: f64,
    /// Frames older than this are dropped (s, wall clock).
    pub max_age_s: f64,
    /// A frame waits at most this long for the camera's pose at its stamp (s): longer, it is
    /// dropped rather than given a guessed pose.
    pub pose_timeout_s: f64,
}

/// The base and arm controllers of assist and auto mode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlSettings {
    /// In auto mode, start the hook without waiting for a goal on the hook action.
    pub auto_start: bool,
    /// Base controller rate (Hz).
    pub rate_hz: f64,
    /// Along-track gain (1/s).
    pub k_along_per_s: f64,
    /// Cross-track gain (1/m^2).
    pub k_cross_per_m2: f64,
    /// Heading gain (1/m).
    pub k_heading_per_m: f64,
    /// Arm arrival tolerance (rad).
    pub arm_tolerance_rad: f64,
    /// Extra time for the arm beyond a trajectory's duration (s).
    pub arm_timeout_s: f64,
    /// Longest wait for camera frames (s); on the approach, a camera silent this long stops
    /// the base.
    pub frame_timeout_s: f64,
    /// TF kept for lookups at older stamps (s).
    pub tf_cache_s: f64,
}

/// The simulated robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSettings {
    /// Target camera rate (Hz).
    pub frame_rate_hz: f64,
    /// Rate of /odom and /joint_states (Hz).
    pub state_rate_hz: f64,
    /// The base's watchdog: it stops after this long without /cmd_vel (s).
    pub cmd_vel_timeout_s: f64,
    /// Publish /clock (the simulated time) and stamp everything with it.
    pub publish_clock: bool,
}

impl Default for NodeConfig {
    /// The repository's `config/node.toml`.
    fn default() -> Self {
        NodeConfig::from_toml(include_str!("../../../config/node.toml")).expect("config/node.toml is valid")
    }
}

impl NodeConfig {
    /// Parses and checks TOML text.
    ///
    /// ```
    /// let err = rung_ros::NodeConfig::from_toml("[topics]\ncolor = 1").unwrap_err();
    /// assert!(err.to_string().contains("color"), "{err}");
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, NodeError> {
        let config: NodeConfig = toml::from_str(text).map_err(|e| NodeError::Config {
            what: "node config".into(),
            message: e.to_string().split_whitespace().collect::<Vec<_>>().join(" "),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Reads and checks a config file; the error names the file.
    pub fn from_file(path: &Path) -> Result<Self, NodeError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| NodeError::Config { what: path.display().to_string(), message: e.to_string() })?;
        Self::from_toml(&text)
            .map_err(|e| NodeError::Config { what: path.display().to_string(), message: e.to_string() })
    }

    /// Checks every value: topic names must be absolute ROS names, rates and times positive.
    pub fn validate(&self) -> Result<(), NodeError> {
        let bad = |message: String| Err(NodeError::Config { what: "node config".into(), message });
        for (key, name) in self.topics.all() {
            if ros2_client::Name::parse(name).is_err() {
                return bad(format!(
                    "`topics.{key}` = {name:?} is not a ROS topic name like /camera/color/image_raw (absolute) or camera/color/image_raw (in the node's namespace)"
                ));
            }
        }
        for (key, v) in [
            ("window.pair_tolerance_s", self.window.pair_tolerance_s),
            ("window.max_age_s", self.window.max_age_s),
            ("window.pose_timeout_s", self.window.pose_timeout_s),
            ("control.rate_hz", self.control.rate_hz),
            ("control.arm_tolerance_rad", self.control.arm_tolerance_rad),
            ("control.arm_timeout_s", self.control.arm_timeout_s),
            ("control.frame_timeout_s", self.control.frame_timeout_s),
            ("control.tf_cache_s", self.control.tf_cache_s),
            ("sim.frame_rate_hz", self.sim.frame_rate_hz),
            ("sim.state_rate_hz", self.sim.state_rate_hz),
            ("sim.cmd_vel_timeout_s", self.sim.cmd_vel_timeout_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("`{key}` = {v}: give a positive value"));
            }
        }
        for (key, v) in [
            ("control.k_along_per_s", self.control.k_along_per_s),
            ("control.k_cross_per_m2", self.control.k_cross_per_m2),
            ("control.k_heading_per_m", self.control.k_heading_per_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(format!("`{key}` = {v}: give a gain of 0 or more"));
            }
        }
        if !(1..=100).contains(&self.window.frames) {
            return bad(format!("`window.frames` = {}: give 1 to 100 frames", self.window.frames));
        }
        if self.qos.sensor_depth < 1 || self.qos.command_depth < 1 {
            return bad("`qos.sensor_depth` and `qos.command_depth` must be at least 1".into());
        }
        Ok(())
    }

    /// Renames every topic named `from` to `to` for each remap; a remap that names no topic of
    /// the node is an error (a typo would otherwise go unnoticed).
    ///
    /// ```
    /// let mut c = rung_ros::NodeConfig::default();
    /// c.remap(&[("/camera/color/image_raw".into(), "/camera/rgb/image_raw".into())]).unwrap();
    /// assert_eq!(c.topics.color_image, "/camera/rgb/image_raw");
    /// assert!(c.remap(&[("/nope".into(), "/x".into())]).is_err());
    /// ```
    pub fn remap(&mut self, remaps: &[(String, String)]) -> Result<(), NodeError> {
        for (from, to) in remaps {
            let mut hit = false;
            for topic in self.topics.all_mut() {
                if topic == from {
                    *topic = to.clone();
                    hit = true;
                }
            }
            if !hit {
                let known: Vec<&str> = self.topics.all().iter().map(|(_, t)| *t).collect();
                return Err(NodeError::Config {
                    what: format!("remap {from}:={to}"),
                    message: format!("{from} is none of the node's topics ({})", known.join(", ")),
                });
            }
        }
        self.validate()
    }
}

/// ROS command-line arguments: remaps, parameters, the node's name and namespace.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `from:=to` topic renames.
    pub remaps: Vec<(String, String)>,
    /// `-p name:=value` parameters, in order (later ones win).
    pub params: Vec<(String, String)>,
    /// `--params-file` YAML files, in order (parameters given with `-p` win over them).
    pub params_files: Vec<std::path::PathBuf>,
    /// `__ns:=/namespace`: where the node and its relative topic names live.
    pub namespace: Option<String>,
    /// `__node:=name`: the node's name instead of its default.
    pub node_name: Option<String>,
    /// The `use_sim_time` parameter: the node follows `/clock`.
    pub use_sim_time: bool,
    /// `--enclave /rung/assist`: the node's DDS Security enclave in [`RosArgs::keystore`], as
    /// SROS2 names them.
    pub enclave: Option<String>,
    /// The DDS Security keystore (`make keystore`; `rung node --keystore`): with an enclave, the
    /// node's participant runs DDS Security with that enclave's certificate and permissions.
    pub keystore: Option<std::path::PathBuf>,
}

impl RosArgs {
    /// The folder of the node's enclave, when DDS Security is asked for (a keystore and an
    /// enclave, or neither; one alone is an error naming the other).
    pub fn enclave_dir(&self) -> Result<Option<std::path::PathBuf>, NodeError> {
        match (&self.keystore, &self.enclave) {
            (None, None) => Ok(None),
            (Some(k), Some(e)) => {
                let dir = k.join("enclaves").join(e.trim_start_matches('/'));
                if !dir.join("cert.pem").is_file() {
                    return Err(NodeError::Config {
                        what: format!("enclave {e} in the keystore {}", k.display()),
                        message: format!(
                            "{} has no cert.pem; create it with `make keystore` (scripts/keystore.sh)",
                            dir.display()
                        ),
                    });
                }
                Ok(Some(dir))
            }
            (Some(k), None) => Err(NodeError::Config {
                what: format!("keystore {}", k.display()),
                message: "give the node's enclave too (--enclave /rung/assist, or --ros-args --enclave ...)".into(),
            }),
            (None, Some(e)) => Err(NodeError::Config {
                what: format!("enclave {e}"),
                message: "give the keystore too (--keystore DIR, made by `make keystore`)".into(),
            }),
        }
    }

    /// Parses what follows `--ros-args`: `-r`/`--remap from:=to` (and `__ns:=`, `__node:=`),
    /// `-p`/`--param name:=value`, `--params-file FILE`, and `--remap` values given as plain
    /// `from:=to`.
    ///
    /// ```
    /// let a = rung_ros::RosArgs::parse(&["-r", "/odom:=/robot/odom", "-p", "use_sim_time:=true", "-r", "__ns:=/r1"]).unwrap();
    /// assert_eq!(a.remaps, [("/odom".to_string(), "/robot/odom".to_string())]);
    /// assert!(a.use_sim_time);
    /// assert_eq!(a.namespace.as_deref(), Some("/r1"));
    /// ```
    pub fn parse<S: AsRef<str>>(args: &[S]) -> Result<Self, NodeError> {
        let bad = |what: &str, message: String| Err(NodeError::Config { what: what.into(), message });
        let mut out = RosArgs::default();
        let mut it = args.iter().map(|s| s.as_ref());
        while let Some(arg) = it.next() {
            match arg {
                "--ros-args" | "--" => {}
                "--params-file" => {
                    let Some(file) = it.next() else { return bad(arg, "needs a YAML file after it".into()) };
                    out.params_files.push(file.into());
                }
                "-e" | "--enclave" => {
                    let Some(enclave) = it.next() else {
                        return bad(arg, "needs an enclave such as /rung/assist".into());
                    };
                    out.enclave = Some(enclave.to_string());
                }
                "-r" | "--remap" | "-p" | "--param" => {
                    let Some(value) = it.next() else { return bad(arg, "needs a name:=value after it".into()) };
                    let Some((name, v)) = value.split_once(":=") else {
                        return bad(value, "write it as name:=value".into());
                    };
                    if arg.starts_with("-r") || arg == "--remap" {
                        out.add_remap(name, v)?;
                    } else if name == "use_sim_time" {
                        out.use_sim_time = match v {
                            "true" | "True" => true,
                            "false" | "False" => false,
                            _ => return bad(value, "use_sim_time takes true or false".into()),
                        };
                    } else {
                        out.params.push((name.to_string(), v.to_string()));
                    }
                }
                other => match other.split_once(":=") {
                    Some((from, to)) => out.add_remap(from, to)?,
                    None => {
                        return bad(
                            other,
                            "not a ROS argument (-r from:=to, -p name:=value, --params-file FILE, --enclave NAME)"
                                .into(),
                        )
                    }
                },
            }
        }
        Ok(out)
    }

    fn add_remap(&mut self, from: &str, to: &str) -> Result<(), NodeError> {
        match from {
            "__ns" if to == "/" || to.is_empty() => self.namespace = None,
            "__ns" => {
                if ros2_client::Name::parse(&format!("{to}/x")).map(|n| n.is_absolute()) != Ok(true) {
                    return Err(NodeError::Config {
                        what: format!("__ns:={to}"),
                        message: "give an absolute namespace like /robot1".into(),
                    });
                }
                self.namespace = Some(to.trim_end_matches('/').to_string());
            }
            "__node" | "__name" => self.node_name = Some(to.to_string()),
            _ if from.starts_with("__") => {
                return Err(NodeError::Config {
                    what: format!("{from}:={to}"),
                    message: "only __ns and __node are special remaps".into(),
                })
            }
            _ => self.remaps.push((from.to_string(), to.to_string())),
        }
        Ok(())
    }

    /// The parameters these arguments set for the node `node_name`: the params files' (in
    /// order), then the `-p` ones, values parsed as ROS does.
    pub fn parameters(&self, node_name: &str) -> Result<Vec<(String, ros2_client::ParameterValue)>, NodeError> {
        let mut out = Vec::new();
        for file in &self.params_files {
            out.extend(crate::params::read_file(file, node_name)?);
        }
        out.extend(self.params.iter().map(|(n, v)| (n.clone(), crate::params::parse_value(v))));
        Ok(out)
    }

    /// `config` with every parameter of these arguments applied (`use_sim_time` is taken
    /// apart: it is the node's clock, not a setting); an unknown or bad one is an error.
    pub fn configure(&mut self, config: &NodeConfig, node_name: &str) -> Result<NodeConfig, NodeError> {
        let mut config = config.clone();
        for (name, value) in self.parameters(node_name)? {
            if name == "use_sim_time" {
                self.use_sim_time = matches!(value, ros2_client::ParameterValue::Boolean(true));
                continue;
            }
            config = crate::params::apply(&config, &name, &value)
                .map_err(|message| NodeError::Config { what: format!("parameter {name}"), message })?;
        }
        Ok(config)
    }
}
