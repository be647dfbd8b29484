//! What assist and auto mode receive: camera frames paired by stamp into a window, with the
//! camera's pose in odom from `/odom` and the URDF's camera mount, and the robot's state.
//! A malformed frame (bad encoding, wrong size) is rejected with a logged reason.

use std::collections::VecDeque;
use std::time::Instant;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rung_msgs::builtin_interfaces::Time;
use rung_msgs::geometry_msgs::PointStamped;
use rung_msgs::sensor_msgs::{CameraInfo, Image};
use rung_plan::RungEstimate;
use rung_rgbd::{CameraModel, ColorImage, DepthImage};
use rung_robot::Pose2;
use rung_sim::TrialRunner;

use crate::config::{Frames, WindowSettings};

/// One colour and depth pair, and where the camera was.
#[derive(Debug, Clone)]
pub struct RgbdFrame {
    pub stamp: Time,
    pub depth: DepthImage,
    pub color: Option<ColorImage>,
    /// The optical frame in odom when the frame arrived (odometry's belief).
    pub camera_odom: Isometry3<f64>,
    pub received: Instant,
}

/// The camera input and the window of the newest frames.
pub struct CameraInput {
    /// The camera the stack's estimator is set up for (config/sensor.toml).
    camera: CameraModel,
    settings: WindowSettings,
    colors: VecDeque<(Time, ColorImage)>,
    window: VecDeque<RgbdFrame>,
    warned_intrinsics: bool,
}

fn describe(image: &Image) -> String {
    format!(
        "{}x{} {:?} stamped {}.{:09}",
        image.width, image.height, image.encoding, image.header.stamp.sec, image.header.stamp.nanosec
    )
}

impl CameraInput {
    /// Input for `camera` keeping the window `settings` say.
    pub fn new(camera: CameraModel, settings: WindowSettings) -> Self {
        CameraInput { camera, settings, colors: VecDeque::new(), window: VecDeque::new(), warned_intrinsics: false }
    }

    /// The camera the frames must fit.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// Checks camera_info against the configured camera; a mismatch is warned about once.
    pub fn on_camera_info(&mut self, info: &CameraInfo) {
        match CameraModel::from_camera_info(info) {
            Err(e) => tracing::warn!("rejected camera_info: {e}"),
            Ok(c) => {
                let c0 = &self.camera;
                let off =
                    (c.fx - c0.fx).abs().max((c.fy - c0.fy).abs()).max((c.cx - c0.cx).abs()).max((c.cy - c0.cy).abs());
                if ((c.width, c.height) != (c0.width, c0.height) || off > 0.5) && !self.warned_intrinsics {
                    tracing::warn!(
                            "camera_info ({}x{}, fx {:.1}) differs from config/sensor.toml ({}x{}, fx {:.1}); the estimator uses the config's camera: set config/sensor.toml to the driver's intrinsics",
                            c.width, c.height, c.fx, c0.width, c0.height, c0.fx
                        );
                    self.warned_intrinsics = true;
                }
            }
        }
    }

    fn fits(&self, width: u32, height: u32) -> bool {
        (width, height) == (self.camera.width, self.camera.height)
    }

    /// Keeps a colour image for pairing; a malformed one is rejected with the reason.
    pub fn on_color(&mut self, image: &Image) {
        match ColorImage::from_msg(image) {
            Err(e) => tracing::warn!("rejected a colour image ({}): {e}", describe(image)),
            Ok(_) if !self.fits(image.width, image.height) => tracing::warn!(
                "rejected a colour image ({}): the camera is {}x{}",
                describe(image),
                self.camera.width,
                self.camera.height
            ),
            Ok(c) => {
                self.colors.push_back((image.header.stamp, c));
                while self.colors.len() > 8 {
                    self.colors.pop_front();
                }
            }
        }
    }

    /// Adds a depth image (with the colour image of the same stamp, if one came) to the window;
    /// a malformed one is rejected with the reason. Returns whether it was taken.
    pub fn on_depth(&mut self, image: &Image, camera_odom: Isometry3<f64>) -> bool {
        let depth = match DepthImage::from_msg(image) {
            Err(e) => {
                tracing::warn!("rejected a depth image ({}): {e}", describe(image));
                return false;
            }
            Ok(d) => d,
        };
        if !self.fits(depth.width, depth.height) {
            tracing::warn!(
                "rejected a depth image ({}): the camera is {}x{}",
                describe(image),
                self.camera.width,
                self.camera.height
            );
            return false;
        }
        let stamp = image.header.stamp;
        let tolerance = (self.settings.pair_tolerance_s * 1e9) as i64;
        let color = self
            .colors
            .iter()
            .filter(|(s, _)| (s.as_nanos() - stamp.as_nanos()).abs() <= tolerance)
            .min_by_key(|(s, _)| (s.as_nanos() - stamp.as_nanos()).abs())
            .map(|(_, c)| c.clone());
        self.window.push_back(RgbdFrame { stamp, depth, color, camera_odom, received: Instant::now() });
        while self.window.len() > self.settings.frames {
            self.window.pop_front();
        }
        true
    }

    /// Pairs a depth frame that came before its colour image, once the colour arrives.
    pub fn pair_late_colors(&mut self) {
        let tolerance = (self.settings.pair_tolerance_s * 1e9) as i64;
        for f in self.window.iter_mut().filter(|f| f.color.is_none()) {
            if let Some((_, c)) =
                self.colors.iter().find(|(s, _)| (s.as_nanos() - f.stamp.as_nanos()).abs() <= tolerance)
            {
                f.color = Some(c.clone());
            }
        }
    }

    /// The window's frames no older than `window.max_age_s`, oldest first.
    pub fn fresh(&mut self) -> Vec<&RgbdFrame> {
        let max_age = self.settings.max_age_s;
        self.window.retain(|f| f.received.elapsed().as_secs_f64() <= max_age);
        self.window.iter().collect()
    }

    /// Forgets every frame (after the robot moved, say).
    pub fn clear(&mut self) {
        self.window.clear();
    }
}

/// Where the operator points: a pixel, or a 3-D point in a known frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Pointing {
    /// `(u, v)`: column, row.
    Pixel(f64, f64),
    /// A point in `frame` (odom, base or the optical frame).
    Point { frame: String, point: Point3<f64> },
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

    /// The representative pixel in `frame`: a clicked point transformed to the optical frame
    /// (through odom with the frame's camera pose, or through the camera mount) and projected.
    pub fn pixel_in(
        &self,
        frame: &RgbdFrame,
        camera: &CameraModel,
        frames: &Frames,
        camera_in_base: &Isometry3<f64>,
    ) -> Result<(f64, f64), String> {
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
                    return Err(format!(
                        "the point is in frame {id:?}; give it in {:?}, {:?} or {:?} (set RViz's fixed frame to one of them)",
                        frames.odom, frames.base, frames.camera_optical
                    ));
                };
                camera.project(&local).ok_or_else(|| {
                    format!("the point {:.3} {:.3} {:.3} m lies behind the camera", local.x, local.y, local.z)
                })?
            }
        };
        if !camera.contains(u, v) {
            return Err(format!("pixel ({u:.1}, {v:.1}) lies outside the {}x{} image", camera.width, camera.height));
        }
        Ok((u, v))
    }
}

/// The robot's state from `/odom` and `/joint_states`.
#[derive(Debug, Clone, Default)]
pub struct RobotInput {
    pub odom: Option<Pose2>,
    pub arm: Option<Vec<f64>>,
}

impl RobotInput {
    /// The optical frame in odom (odom's origin until `/odom` arrives).
    pub fn camera_odom(&self, stack: &TrialRunner) -> Isometry3<f64> {
        rung_sim::camera_in_odom(&self.odom.unwrap_or(Pose2::new(0.0, 0.0, 0.0)), &stack.camera_in_base)
    }
}

/// The rung's estimate as `rung_msgs/RungEstimate` in the optical frame of `camera_odom`.
pub fn estimate_msg(
    estimate: &RungEstimate,
    fusion: &rung_cylinder::Fusion,
    camera_odom: &Isometry3<f64>,
    header: rung_msgs::std_msgs::Header,
    frames_fused: usize,
) -> rung_msgs::RungEstimate {
    let centre = camera_odom.inverse_transform_point(&estimate.centre);
    let axis = camera_odom.inverse_transform_vector(&estimate.axis);
    let rotation = UnitQuaternion::rotation_between(&Vector3::x(), &axis).unwrap_or_else(UnitQuaternion::identity);
    let pose = Isometry3::from_parts(centre.coords.into(), rotation);
    let stats =
        |m: &Option<rung_cylinder::MethodStats>| m.as_ref().map_or((f64::NAN, f64::NAN), |m| (m.mean_m, m.std_m));
    let (point_mean_m, point_std_m) = stats(&fusion.point);
    let (edge_mean_m, edge_std_m) = stats(&fusion.edge);
    rung_msgs::RungEstimate {
        header,
        pose: crate::convert::pose_msg(&pose),
        diameter_m: estimate.diameter_m,
        point_mean_m,
        point_std_m,
        edge_mean_m,
        edge_std_m,
        weight_point: fusion.weight_point,
        weight_edge: fusion.weight_edge,
        frames_fused: frames_fused as u32,
        method: "fused".into(),
    }
}
