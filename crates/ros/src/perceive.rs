//! What the mission nodes receive: colour and depth images paired by stamp into the robot's
//! frames (with the camera's pose in odom from `/odom` and the URDF's camera mount), the
//! robot's state from `/odom` and `/joint_states`, and where the operator points. A malformed
//! image (bad encoding, wrong size, a stamp that is not a time) is dropped with its reason,
//! logged at a bounded rate ([`crate::drops`]).

use std::collections::VecDeque;
use std::sync::Arc;

use nalgebra::{Isometry3, Point3};
use rung_hook::{RgbdFrame, RobotSnapshot, RobotStack};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::geometry_msgs::PointStamped;
use rung_msgs::sensor_msgs::Image;
use rung_rgbd::{CameraModel, ColorImage, DepthImage};
use rung_robot::Pose2;

use crate::config::{Frames, WindowSettings};
use crate::drops::{absurd_stamp, dropped};
use crate::NodeError;

/// A depth image waiting for its colour image and its camera pose, and when it came (the
/// node's clock, ns).
struct Pending {
    depth: DepthImage,
    stamp_ns: i64,
    frame_id: String,
    received_ns: i64,
}

/// Pairs the camera's images into frames for the mission.
pub struct CameraInput {
    camera: CameraModel,
    settings: WindowSettings,
    colors: VecDeque<(Time, ColorImage)>,
    pending: VecDeque<Pending>,
    /// The newest complete frames (at most `window.frames`) and when each came (ns).
    recent: VecDeque<(Arc<RgbdFrame>, i64)>,
}

fn describe(image: &Image) -> String {
    format!(
        "{}x{} {:?} stamped {}.{:09}",
        image.width, image.height, image.encoding, image.header.stamp.sec, image.header.stamp.nanosec
    )
}

/// The reason (the key its drops are counted under) an image that did not convert was dropped.
fn image_reason(image: &Image, encodings: &[&str]) -> &'static str {
    if encodings.contains(&image.encoding.as_str()) {
        "a step, size or byte order that does not fit its data"
    } else {
        "a wrong encoding"
    }
}

fn nanos(t: &Time) -> i64 {
    t.sec as i64 * 1_000_000_000 + t.nanosec as i64
}

impl CameraInput {
    /// Input for images of `camera`, paired as `settings` say.
    pub fn new(camera: CameraModel, settings: WindowSettings) -> Self {
        CameraInput { camera, settings, colors: VecDeque::new(), pending: VecDeque::new(), recent: VecDeque::new() }
    }

    /// New window settings (a parameter changed).
    pub fn set_settings(&mut self, settings: WindowSettings) {
        self.settings = settings;
    }

    fn fits(&self, width: u32, height: u32) -> bool {
        (width, height) == (self.camera.width, self.camera.height)
    }

    /// Keeps a colour image for pairing; a malformed one is dropped with the reason.
    pub fn on_color(&mut self, image: &Image, now_ns: i64) {
        const WHAT: &str = "colour image";
        if let Some(why) = absurd_stamp(&image.header.stamp, now_ns) {
            return dropped(WHAT, "a stamp that is not a time", &format!("{}: {why}", describe(image)));
        }
        match ColorImage::from_msg(image) {
            Err(e) => dropped(WHAT, image_reason(image, &["rgb8", "bgr8"]), &format!("{}: {e}", describe(image))),
            Ok(_) if !self.fits(image.width, image.height) => dropped(
                WHAT,
                "not the camera's size",
                &format!("{}: the camera is {}x{}", describe(image), self.camera.width, self.camera.height),
            ),
            Ok(c) => {
                self.colors.push_back((image.header.stamp, c));
                while self.colors.len() > 8 {
                    self.colors.pop_front();
                }
            }
        }
    }

    /// Takes a depth image; it becomes a frame once its colour image comes (or
    /// `pair_tolerance_s` after it came, without colour) and the camera's pose at its stamp is
    /// known. A malformed one is rejected with the reason. Returns whether it was taken.
    /// `now_ns`: the node's clock.
    pub fn on_depth(&mut self, image: &Image, now_ns: i64) -> bool {
        const WHAT: &str = "depth image";
        if let Some(why) = absurd_stamp(&image.header.stamp, now_ns) {
            dropped(WHAT, "a stamp that is not a time", &format!("{}: {why}", describe(image)));
            return false;
        }
        let depth = match DepthImage::from_msg(image) {
            Err(e) => {
                dropped(WHAT, image_reason(image, &["16UC1", "32FC1"]), &format!("{}: {e}", describe(image)));
                return false;
            }
            Ok(d) => d,
        };
        if !self.fits(depth.width, depth.height) {
            dropped(
                WHAT,
                "not the camera's size",
                &format!("{}: the camera is {}x{}", describe(image), self.camera.width, self.camera.height),
            );
            return false;
        }
        self.pending.push_back(Pending {
            depth,
            stamp_ns: nanos(&image.header.stamp),
            frame_id: image.header.frame_id.clone(),
            received_ns: now_ns,
        });
        true
    }

    /// The frames complete since the last call, oldest first: depth paired with the colour
    /// image nearest its stamp (within `pair_tolerance_s`, or without colour once that long has
    /// passed with none), with the camera's pose at the stamp from `pose_at` (the image's frame
    /// id and its stamp in ns; `Err` with the reason while the pose is not known). A frame whose
    /// pose has not come within `pose_timeout_s` is dropped with a logged reason: its pose is
    /// never guessed. `now_ns`: the node's clock.
    pub fn ready(
        &mut self,
        now_ns: i64,
        pose_at: impl Fn(&str, i64) -> Result<Isometry3<f64>, String>,
    ) -> Vec<Arc<RgbdFrame>> {
        let tolerance = (self.settings.pair_tolerance_s * 1e9) as i64;
        let waited = |p: &Pending| (now_ns - p.received_ns) as f64 * 1e-9;
        let pair_wait = self.settings.pair_tolerance_s.max(0.05);
        let mut out = Vec::new();
        while let Some(p) = self.pending.front() {
            let color = self
                .colors
                .iter()
                .filter(|(s, _)| (nanos(s) - p.stamp_ns).abs() <= tolerance)
                .min_by_key(|(s, _)| (nanos(s) - p.stamp_ns).abs())
                .map(|(_, c)| c.clone());
            if color.is_none() && waited(p) < pair_wait {
                break;
            }
            let camera_odom = match pose_at(&p.frame_id, p.stamp_ns) {
                Ok(pose) => pose,
                Err(_) if waited(p) < self.settings.pose_timeout_s => break,
                Err(why) => {
                    tracing::warn!(
                        "dropped the frame stamped {:.3} s: no camera pose for its stamp within {:.2} s: {why}",
                        p.stamp_ns as f64 * 1e-9,
                        self.settings.pose_timeout_s
                    );
                    self.pending.pop_front();
                    continue;
                }
            };
            let p = self.pending.pop_front().expect("a front");
            let frame = Arc::new(RgbdFrame { depth: p.depth, color, camera_odom, stamp_ns: p.stamp_ns });
            self.recent.push_back((frame.clone(), p.received_ns));
            while self.recent.len() > self.settings.frames {
                self.recent.pop_front();
            }
            out.push(frame);
        }
        out
    }

    /// The newest complete frame no older than `max_age_s` at `now_ns`.
    pub fn newest(&self, now_ns: i64) -> Option<&RgbdFrame> {
        self.recent.back().filter(|(_, at)| (now_ns - at) as f64 * 1e-9 <= self.settings.max_age_s).map(|(f, _)| &**f)
    }

    /// The newest complete frames (at most `window.frames`, no older than `max_age_s`) that
    /// came after `since_ns`, oldest first: what the camera saw while the robot stood still.
    pub fn recent_since(&self, since_ns: i64, now_ns: i64) -> Vec<Arc<RgbdFrame>> {
        self.recent
            .iter()
            .filter(|(_, at)| *at >= since_ns && (now_ns - at) as f64 * 1e-9 <= self.settings.max_age_s)
            .map(|(f, _)| f.clone())
            .collect()
    }
}

/// Where the operator points: a pixel, or a 3-D point in a known frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Pointing {
    /// `(u, v)`: column, row.
    Pixel(f64, f64),
    /// A point in `frame` (odom, base or the optical frame).
    Point {
        /// The point's frame id.
        frame: String,
        /// The point (m).
        point: Point3<f64>,
    },
}

impl Pointing {
    /// From a `/clicked_point` message.
    pub fn clicked(msg: &PointStamped) -> Self {
        Pointing::Point { frame: msg.header.frame_id.clone(), point: crate::convert::point(&msg.point) }
    }

    /// From a pixel message (`x` = u, `y` = v).
    pub fn pixel(msg: &PointStamped) -> Self {
        Pointing::Pixel(msg.point.x, msg.point.y)
    }

    /// The pixel in `frame`: a clicked point transformed to the optical frame (through odom
    /// with the frame's camera pose, or through the camera mount) and projected.
    pub fn pixel_in(
        &self,
        frame: &RgbdFrame,
        camera: &CameraModel,
        frames: &Frames,
        camera_in_base: &Isometry3<f64>,
    ) -> Result<(f64, f64), NodeError> {
        let rejected = |reason: String| NodeError::Rejected { what: "the click".into(), reason };
        let (u, v) = match self {
            Pointing::Pixel(u, v) => (*u, *v),
            Pointing::Point { frame: id, point } => {
                let local = if id == &frames.camera_optical {
                    *point
                } else if id == &frames.odom {
                    frame.camera_odom.inverse_transform_point(point)
                } else if id == &frames.base {
                    camera_in_base.inverse_transform_point(point)
                } else {
                    return Err(rejected(format!(
                        "the point is in frame {id:?}; give it in {:?}, {:?} or {:?} (set RViz's fixed frame to one of them)",
                        frames.odom, frames.base, frames.camera_optical
                    )));
                };
                camera.project(&local).ok_or_else(|| {
                    rejected(format!("the point {:.3} {:.3} {:.3} m lies behind the camera", local.x, local.y, local.z))
                })?
            }
        };
        if !camera.contains(u, v) {
            return Err(rejected(format!(
                "pixel ({u:.1}, {v:.1}) lies outside the {}x{} image",
                camera.width, camera.height
            )));
        }
        Ok((u, v))
    }
}

/// The robot's state from `/odom` and `/joint_states`, with the wheel travel integrated from
/// successive odometry poses and the last second of poses by stamp.
#[derive(Debug, Clone, Default)]
pub struct RobotInput {
    /// The latest odometry pose.
    pub odom: Option<Pose2>,
    /// The latest arm joint positions (chain order).
    pub arm: Option<Vec<f64>>,
    /// The wheels' travel since the node started (m).
    pub travelled_m: f64,
    /// Recent odometry poses by stamp (ns), oldest first.
    history: VecDeque<(i64, Pose2)>,
}

/// How much odometry history is kept (ns).
const HISTORY_NS: i64 = 1_000_000_000;

impl RobotInput {
    /// A new odometry pose stamped `stamp`; the travel grows by the arc from the last one.
    /// A robot at rest keeps publishing the same pose: the newest stamp then covers every
    /// frame up to it.
    pub fn on_odom(&mut self, stamp: &Time, pose: Pose2, stack: &RobotStack) {
        if let Some(last) = self.odom {
            self.travelled_m += stack.wheel_travel(&last, &pose);
        }
        self.odom = Some(pose);
        let t = nanos(stamp);
        if self.history.back().is_some_and(|(last, _)| *last > t) {
            // A clock that went back (a restarted bag or sim): the old poses no longer apply.
            self.history.clear();
        }
        self.history.push_back((t, pose));
        while self.history.front().is_some_and(|(first, _)| t - first > HISTORY_NS) {
            self.history.pop_front();
        }
    }

    /// The base pose at `stamp` (ns): interpolated between the odometry poses around it;
    /// `None` while odometry has not reached the stamp yet, or when it lies before the history.
    pub fn base_at(&self, stamp_ns: i64) -> Option<Pose2> {
        let &(t1, p1) = self.history.iter().find(|(s, _)| *s >= stamp_ns)?;
        let &(t0, p0) = self.history.iter().rev().find(|(s, _)| *s <= stamp_ns)?;
        if t1 == t0 {
            return Some(p1);
        }
        let s = (stamp_ns - t0) as f64 / (t1 - t0) as f64;
        let d = p0.relative(&p1);
        Some(Pose2::new(p0.x + s * (p1.x - p0.x), p0.y + s * (p1.y - p0.y), p0.theta + s * d.theta))
    }

    /// The optical frame in odom at `stamp` (ns), once odometry covers it.
    pub fn camera_odom_at(&self, stamp_ns: i64, stack: &RobotStack) -> Option<Isometry3<f64>> {
        self.base_at(stamp_ns).map(|b| stack.camera_in_odom(&b))
    }

    /// The state as the mission takes it, once both odometry and the joints have come.
    pub fn snapshot(&self) -> Option<RobotSnapshot> {
        Some(RobotSnapshot { base_odom: self.odom?, arm: self.arm.clone()?, travelled_m: self.travelled_m })
    }
}
