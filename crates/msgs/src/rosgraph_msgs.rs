//! `rosgraph_msgs`: the simulated clock.

use serde::{Deserialize, Serialize};

use crate::builtin_interfaces::Time;
use crate::cdr::ros_message;

/// `rosgraph_msgs/msg/Clock`: the simulation's time on `/clock`, which nodes with
/// `use_sim_time` follow instead of the wall clock.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    /// The current simulated time.
    pub clock: Time,
}
ros_message!(Clock, "rosgraph_msgs", "Clock");
