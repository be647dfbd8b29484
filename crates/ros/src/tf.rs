//! A TF buffer as tf2 keeps one: the transforms of `/tf` (stamped, kept for a while) and
//! `/tf_static` (for all time) as a tree of frames, looked up between any two frames at a
//! stamp, interpolated between the transforms around it. A lookup ahead of the newest transform
//! is not guessed: it is [`Lookup::NotYet`], to be waited for.
//!
//! ```
//! use rung_msgs::{builtin_interfaces::Time, geometry_msgs::*, std_msgs::Header, tf2_msgs::TFMessage};
//! use rung_ros::tf::{Lookup, TfBuffer};
//! let at = |sec, x| TransformStamped {
//!     header: Header { stamp: Time { sec, nanosec: 0 }, frame_id: "odom".into() },
//!     child_frame_id: "base_link".into(),
//!     transform: Transform { translation: Vector3 { x, y: 0.0, z: 0.0 }, rotation: Quaternion::default() },
//! };
//! let mut tf = TfBuffer::new(10.0);
//! tf.insert(&TFMessage { transforms: vec![at(1, 0.0), at(2, 1.0)] }, false);
//! let Lookup::Found(p) = tf.lookup("odom", "base_link", 1_500_000_000) else { panic!() };
//! assert!((p.translation.vector.x - 0.5).abs() < 1e-12); // halfway
//! assert!(matches!(tf.lookup("odom", "base_link", 2_500_000_000), Lookup::NotYet(_)));
//! ```

use std::collections::{HashMap, VecDeque};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rung_msgs::tf2_msgs::TFMessage;

use crate::convert;

/// One frame's transform from its parent.
#[derive(Debug, Clone)]
struct Link {
    parent: String,
    /// Static: one transform for all time.
    fixed: Option<Isometry3<f64>>,
    /// Dynamic: (stamp ns, child in parent), oldest first.
    samples: VecDeque<(i64, Isometry3<f64>)>,
}

/// The answer to a lookup.
#[derive(Debug, Clone, PartialEq)]
pub enum Lookup {
    /// The source frame's pose in the target frame at the stamp.
    Found(Isometry3<f64>),
    /// The transforms do not reach the stamp yet (the named link's newest is older): wait.
    NotYet(String),
    /// It cannot be found: no path between the frames, or the stamp is older than the buffer.
    Unavailable(String),
}

/// The buffer.
#[derive(Debug, Clone)]
pub struct TfBuffer {
    links: HashMap<String, Link>,
    cache_ns: i64,
    warned_parents: Vec<String>,
}

fn stamp_ns(t: &rung_msgs::builtin_interfaces::Time) -> i64 {
    t.sec as i64 * 1_000_000_000 + t.nanosec as i64
}

fn clean(frame: &str) -> &str {
    frame.trim_start_matches('/')
}

fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    let r: UnitQuaternion<f64> = a.rotation.try_slerp(&b.rotation, s, 1e-12).unwrap_or(b.rotation);
    Isometry3::from_parts(Translation3::from(t), r)
}

impl TfBuffer {
    /// An empty buffer keeping `cache_s` seconds of dynamic transforms.
    pub fn new(cache_s: f64) -> Self {
        TfBuffer { links: HashMap::new(), cache_ns: (cache_s * 1e9) as i64, warned_parents: Vec::new() }
    }

    /// Adds the transforms of a `/tf` (`fixed` false) or `/tf_static` (`fixed` true) message.
    /// A frame given a second parent keeps the new one, with a warning: two publishers fight
    /// over it.
    pub fn insert(&mut self, msg: &TFMessage, fixed: bool) {
        for t in &msg.transforms {
            let child = clean(&t.child_frame_id).to_string();
            let parent = clean(&t.header.frame_id).to_string();
            if child.is_empty() || parent.is_empty() || child == parent {
                continue;
            }
            let pose = convert::transform_iso(&t.transform);
            let link = self.links.entry(child.clone()).or_insert_with(|| Link {
                parent: parent.clone(),
                fixed: None,
                samples: VecDeque::new(),
            });
            if link.parent != parent {
                if !self.warned_parents.contains(&child) {
                    tracing::warn!(
                        "TF: {child} is published as a child of both {} and {parent}; two nodes publish its pose (a camera driver's TF beside robot_state_publisher's URDF?): start the driver with publish_tf:=false",
                        link.parent
                    );
                    self.warned_parents.push(child.clone());
                }
                link.parent = parent;
                link.samples.clear();
            }
            if fixed {
                link.fixed = Some(pose);
                continue;
            }
            let at = stamp_ns(&t.header.stamp);
            if link.samples.back().is_some_and(|(last, _)| *last > at) {
                // Out of order: keep the samples sorted.
                let i = link.samples.partition_point(|(s, _)| *s <= at);
                link.samples.insert(i, (at, pose));
            } else {
                link.samples.push_back((at, pose));
            }
            let newest = link.samples.back().map_or(at, |(s, _)| *s);
            while link.samples.front().is_some_and(|(s, _)| newest - s > self.cache_ns) {
                link.samples.pop_front();
            }
        }
    }

    /// Whether any transform names `frame`.
    pub fn knows(&self, frame: &str) -> bool {
        let frame = clean(frame);
        self.links.contains_key(frame) || self.links.values().any(|l| l.parent == frame)
    }

    /// `frame`'s pose in its parent at `stamp`.
    fn link_at(&self, frame: &str, link: &Link, stamp: i64) -> Result<Isometry3<f64>, Lookup> {
        if let Some(p) = link.fixed {
            return Ok(p);
        }
        let (Some(first), Some(last)) = (link.samples.front(), link.samples.back()) else {
            return Err(Lookup::NotYet(format!("{} -> {frame} has no transform yet", link.parent)));
        };
        if stamp > last.0 {
            return Err(Lookup::NotYet(format!(
                "{} -> {frame} is known up to {:.3} s, the stamp is {:.3} s",
                link.parent,
                last.0 as f64 * 1e-9,
                stamp as f64 * 1e-9
            )));
        }
        if stamp < first.0 {
            return Err(Lookup::Unavailable(format!(
                "{} -> {frame} is kept from {:.3} s on, the stamp {:.3} s is older",
                link.parent,
                first.0 as f64 * 1e-9,
                stamp as f64 * 1e-9
            )));
        }
        let i = link.samples.partition_point(|(s, _)| *s < stamp);
        let (tb, b) = link.samples[i];
        if i == 0 || tb == stamp {
            return Ok(b);
        }
        let (ta, a) = link.samples[i - 1];
        Ok(interpolate(&a, &b, (stamp - ta) as f64 / (tb - ta) as f64))
    }

    /// `frame`'s pose in each of its ancestors, nearest first, at `stamp`.
    fn chain(&self, frame: &str, stamp: i64) -> Result<Vec<(String, Isometry3<f64>)>, Lookup> {
        let mut out = vec![(frame.to_string(), Isometry3::identity())];
        let mut current = frame.to_string();
        while let Some(link) = self.links.get(&current) {
            let step = self.link_at(&current, link, stamp)?;
            let pose = step * out.last().expect("not empty").1;
            current = link.parent.clone();
            if out.iter().any(|(f, _)| *f == current) {
                return Err(Lookup::Unavailable(format!("the TF tree has a loop through {current}")));
            }
            out.push((current.clone(), pose));
        }
        Ok(out)
    }

    /// `source`'s pose in `target` at `stamp` (ns).
    pub fn lookup(&self, target: &str, source: &str, stamp: i64) -> Lookup {
        let (target, source) = (clean(target), clean(source));
        let up_source = match self.chain(source, stamp) {
            Ok(c) => c,
            Err(e) => return e,
        };
        let up_target = match self.chain(target, stamp) {
            Ok(c) => c,
            Err(e) => return e,
        };
        for (frame, source_in_frame) in &up_source {
            if let Some((_, target_in_frame)) = up_target.iter().find(|(f, _)| f == frame) {
                return Lookup::Found(target_in_frame.inverse() * source_in_frame);
            }
        }
        Lookup::Unavailable(format!(
            "no TF path between {target} and {source} (their roots: {} and {})",
            up_target.last().map_or(target, |(f, _)| f),
            up_source.last().map_or(source, |(f, _)| f)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;
    use rung_msgs::builtin_interfaces::Time;
    use rung_msgs::geometry_msgs::TransformStamped;
    use rung_msgs::std_msgs::Header;

    fn t(parent: &str, child: &str, ns: i64, pose: Isometry3<f64>) -> TransformStamped {
        TransformStamped {
            header: Header {
                stamp: Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 },
                frame_id: parent.into(),
            },
            child_frame_id: child.into(),
            transform: convert::transform_msg(&pose),
        }
    }

    #[test]
    fn a_chain_through_static_and_moving_links_composes_and_interpolates() {
        let mut tf = TfBuffer::new(10.0);
        let mount = Isometry3::new(Vector3::new(0.1, 0.0, 1.0), Vector3::new(0.0, 0.3, 0.0));
        tf.insert(&TFMessage { transforms: vec![t("base_footprint", "camera", 0, mount)] }, true);
        let base = |x: f64, yaw: f64| Isometry3::new(Vector3::new(x, 0.0, 0.0), Vector3::new(0.0, 0.0, yaw));
        tf.insert(
            &TFMessage {
                transforms: vec![
                    t("odom", "base_footprint", 1_000_000_000, base(0.0, 0.0)),
                    t("odom", "base_footprint", 2_000_000_000, base(1.0, 0.4)),
                ],
            },
            false,
        );
        let Lookup::Found(p) = tf.lookup("odom", "camera", 1_500_000_000) else { panic!() };
        let expected = base(0.5, 0.2) * mount;
        assert!((p.translation.vector - expected.translation.vector).norm() < 1e-12);
        assert!(p.rotation.angle_to(&expected.rotation) < 1e-12);
        // The inverse the other way round.
        let Lookup::Found(q) = tf.lookup("camera", "odom", 1_500_000_000) else { panic!() };
        assert!(((q * p).translation.vector).norm() < 1e-12);
        // Ahead of the newest odometry: wait; before the oldest: unavailable; no path: unavailable.
        assert!(matches!(tf.lookup("odom", "camera", 2_100_000_000), Lookup::NotYet(_)));
        assert!(matches!(tf.lookup("odom", "camera", 500_000_000), Lookup::Unavailable(_)));
        assert!(matches!(tf.lookup("map", "camera", 1_500_000_000), Lookup::Unavailable(_)));
        assert!(tf.knows("odom") && tf.knows("camera") && !tf.knows("map"));
    }

    #[test]
    fn old_samples_leave_the_cache() {
        let mut tf = TfBuffer::new(1.0);
        for k in 0..30 {
            tf.insert(
                &TFMessage { transforms: vec![t("odom", "base", k * 100_000_000, Isometry3::identity())] },
                false,
            );
        }
        assert!(matches!(tf.lookup("odom", "base", 1_000_000_000), Lookup::Unavailable(_)));
        assert!(matches!(tf.lookup("odom", "base", 2_500_000_000), Lookup::Found(_)));
    }
}

/// The QoS of `/tf_static`: reliable and transient-local, as ROS 2 publishes it, so that a late
/// subscriber gets the fixed frames published long before.
pub fn static_qos() -> ros2_client::QosProfile {
    ros2_client::QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Wait(std::time::Duration::from_millis(100)))
        .durability(ros2_client::qos::Durability::TransientLocal)
        .history(ros2_client::qos::History::KeepLast { depth: 100 })
}

/// The QoS of `/tf` as ROS 2 publishes it: reliable, volatile.
pub fn tf_qos() -> ros2_client::QosProfile {
    ros2_client::QosProfile::publisher_default()
        .reliability_reliable(ros2_client::qos::WhenFull::Wait(std::time::Duration::from_millis(10)))
        .history(ros2_client::qos::History::KeepLast { depth: 100 })
}
