//! Errors of the world that the robot is not told, drawn per trial (`[faults]` in
//! config/trials.toml): the camera's mounting and intrinsics, the depth's scale, offset and
//! failed frames, the images' stamps, the arm's joint zeros, link lengths and backlash, the
//! wheels' slip and radius, the floor's slope. The robot is given the nominal values (the URDF,
//! the nominal `camera_info`, its odometry, a level floor); the simulator renders and moves with
//! the drawn ones.
//!
//! Each size is the half-width of a uniform draw (`stamp_delay_s` an interval); `realistic` is
//! the sizes as written, `harsh` twice them, and a sensitivity sweep scales one group alone.
//! Where each size comes from is written beside it in config/trials.toml.

use std::fmt;
use std::str::FromStr;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rung_rgbd::CameraModel;
use serde::{Deserialize, Serialize};

use crate::{SensorConfig, SimError};

/// Which faults the trials draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum FaultPreset {
    /// The world is as the robot believes it.
    #[default]
    None,
    /// The sizes of `[faults.realistic]`.
    Realistic,
    /// Twice the realistic sizes.
    Harsh,
}

impl FaultPreset {
    /// The factor on the realistic sizes.
    pub fn scale(self) -> f64 {
        match self {
            FaultPreset::None => 0.0,
            FaultPreset::Realistic => 1.0,
            FaultPreset::Harsh => 2.0,
        }
    }
}

impl FromStr for FaultPreset {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "none" => Ok(FaultPreset::None),
            "realistic" => Ok(FaultPreset::Realistic),
            "harsh" => Ok(FaultPreset::Harsh),
            other => Err(format!("`{other}` is not a fault preset: give none, realistic or harsh")),
        }
    }
}

impl fmt::Display for FaultPreset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            FaultPreset::None => "none",
            FaultPreset::Realistic => "realistic",
            FaultPreset::Harsh => "harsh",
        })
    }
}

/// A group of faults that a sensitivity sweep scales together.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FaultGroup {
    /// The camera's mounting angles.
    Mounting,
    /// The camera's mounting position.
    Position,
    /// Focal length, principal point, lens distortion.
    Intrinsics,
    /// Depth scale, offset and failed frames.
    Depth,
    /// The images' stamps after the instant they show.
    Latency,
    /// Joint zeros, link lengths and backlash.
    Arm,
    /// Wheel slip and radius, the floor's slope.
    Base,
}

impl FaultGroup {
    /// Every group, in the report's order.
    pub const ALL: [FaultGroup; 7] = [
        FaultGroup::Mounting,
        FaultGroup::Position,
        FaultGroup::Intrinsics,
        FaultGroup::Depth,
        FaultGroup::Latency,
        FaultGroup::Arm,
        FaultGroup::Base,
    ];

    /// The group's name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            FaultGroup::Mounting => "mounting",
            FaultGroup::Position => "position",
            FaultGroup::Intrinsics => "intrinsics",
            FaultGroup::Depth => "depth",
            FaultGroup::Latency => "latency",
            FaultGroup::Arm => "arm",
            FaultGroup::Base => "base",
        }
    }
}

impl FromStr for FaultGroup {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        FaultGroup::ALL.into_iter().find(|g| g.name() == s).ok_or_else(|| {
            let names: Vec<_> = FaultGroup::ALL.iter().map(|g| g.name()).collect();
            format!("`{s}` is not a fault group: give one of {}", names.join(", "))
        })
    }
}

impl fmt::Display for FaultGroup {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The realistic size of each fault (half-widths of uniform draws).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultSizes {
    /// The camera's pitch, roll and yaw on its mount, each within +- this (deg).
    pub mounting_angle_deg: f64,
    /// The camera's position on its mount, each axis within +- this (m).
    pub mounting_position_m: f64,
    /// fx and fy, each within +- this fraction of the nominal camera_info's.
    pub focal_length_fraction: f64,
    /// cx and cy, each within +- this of the nominal (px).
    pub principal_point_px: f64,
    /// The lens's radial distortion k1 within +- this (plumb_bob), absent from the nominal
    /// camera_info.
    pub distortion_k1: f64,
    /// Depth reads (1 + s) times the true depth, s within +- this (fraction).
    pub depth_scale_fraction: f64,
    /// Depth reads this much more, within +- this (m).
    pub depth_offset_m: f64,
    /// Each depth frame fails (the projector's pattern not decoded) with this probability.
    pub failed_depth_frame_probability: f64,
    /// Images are stamped this long after the instant they show, uniform in the interval (s).
    pub stamp_delay_s: [f64; 2],
    /// Each arm joint's zero is off by up to +- this (deg).
    pub joint_zero_deg: f64,
    /// Each arm link is longer or shorter than the URDF says by up to +- this (m).
    pub link_length_m: f64,
    /// Each arm joint's backlash, the dead band between motor and link (deg).
    pub backlash_deg: f64,
    /// Each wheel's ground travel is (1 + s) times its rolled distance, s within +- this.
    pub wheel_slip_fraction: f64,
    /// Both wheels' true radius is (1 + r) times the nominal, r within +- this.
    pub wheel_radius_fraction: f64,
    /// The floor's slope against gravity about each horizontal axis, within +- this (deg).
    pub floor_tilt_deg: f64,
}

impl FaultSizes {
    /// No fault at all.
    pub const ZERO: FaultSizes = FaultSizes {
        mounting_angle_deg: 0.0,
        mounting_position_m: 0.0,
        focal_length_fraction: 0.0,
        principal_point_px: 0.0,
        distortion_k1: 0.0,
        depth_scale_fraction: 0.0,
        depth_offset_m: 0.0,
        failed_depth_frame_probability: 0.0,
        stamp_delay_s: [0.0, 0.0],
        joint_zero_deg: 0.0,
        link_length_m: 0.0,
        backlash_deg: 0.0,
        wheel_slip_fraction: 0.0,
        wheel_radius_fraction: 0.0,
        floor_tilt_deg: 0.0,
    };

    /// Every size times `k` (a probability capped at 1).
    pub fn scaled(&self, k: f64) -> FaultSizes {
        let mut out = FaultSizes::ZERO;
        for group in FaultGroup::ALL {
            out = out.with_group(self, group, k);
        }
        out
    }

    /// These sizes with `group`'s taken from `from` times `k`.
    pub fn with_group(mut self, from: &FaultSizes, group: FaultGroup, k: f64) -> FaultSizes {
        match group {
            FaultGroup::Mounting => self.mounting_angle_deg = from.mounting_angle_deg * k,
            FaultGroup::Position => self.mounting_position_m = from.mounting_position_m * k,
            FaultGroup::Intrinsics => {
                self.focal_length_fraction = from.focal_length_fraction * k;
                self.principal_point_px = from.principal_point_px * k;
                self.distortion_k1 = from.distortion_k1 * k;
            }
            FaultGroup::Depth => {
                self.depth_scale_fraction = from.depth_scale_fraction * k;
                self.depth_offset_m = from.depth_offset_m * k;
                self.failed_depth_frame_probability = (from.failed_depth_frame_probability * k).min(1.0);
            }
            FaultGroup::Latency => self.stamp_delay_s = from.stamp_delay_s.map(|t| t * k),
            FaultGroup::Arm => {
                self.joint_zero_deg = from.joint_zero_deg * k;
                self.link_length_m = from.link_length_m * k;
                self.backlash_deg = from.backlash_deg * k;
            }
            FaultGroup::Base => {
                self.wheel_slip_fraction = from.wheel_slip_fraction * k;
                self.wheel_radius_fraction = from.wheel_radius_fraction * k;
                self.floor_tilt_deg = from.floor_tilt_deg * k;
            }
        }
        self
    }

    /// `group`'s sizes in words.
    ///
    /// ```
    /// let sizes = rung_sim::TrialConfig::default().faults.realistic;
    /// assert_eq!(sizes.describe(rung_sim::FaultGroup::Latency), "stamped 30-60 ms late");
    /// ```
    pub fn describe(&self, group: FaultGroup) -> String {
        match group {
            FaultGroup::Mounting => format!("pitch, roll, yaw +-{:.2} deg", self.mounting_angle_deg),
            FaultGroup::Position => format!("+-{:.1} mm each axis", self.mounting_position_m * 1e3),
            FaultGroup::Intrinsics => format!(
                "f +-{:.2} %, c +-{:.1} px, k1 +-{:.3}",
                self.focal_length_fraction * 100.0,
                self.principal_point_px,
                self.distortion_k1
            ),
            FaultGroup::Depth => format!(
                "scale +-{:.2} %, offset +-{:.1} mm, {:.1} % failed",
                self.depth_scale_fraction * 100.0,
                self.depth_offset_m * 1e3,
                self.failed_depth_frame_probability * 100.0
            ),
            FaultGroup::Latency => {
                format!("stamped {:.0}-{:.0} ms late", self.stamp_delay_s[0] * 1e3, self.stamp_delay_s[1] * 1e3)
            }
            FaultGroup::Arm => format!(
                "zeros +-{:.2} deg, links +-{:.1} mm, backlash {:.2} deg",
                self.joint_zero_deg,
                self.link_length_m * 1e3,
                self.backlash_deg
            ),
            FaultGroup::Base => format!(
                "slip +-{:.1} %, radius +-{:.1} %, floor +-{:.1} deg",
                self.wheel_slip_fraction * 100.0,
                self.wheel_radius_fraction * 100.0,
                self.floor_tilt_deg
            ),
        }
    }

    /// Checks every size; the error names the field.
    pub fn validate(&self, section: &str) -> Result<(), SimError> {
        let bad = |message: String| Err(SimError::Config { what: "trials config".into(), message });
        for (name, v, max) in [
            ("mounting_angle_deg", self.mounting_angle_deg, 10.0),
            ("mounting_position_m", self.mounting_position_m, 0.1),
            ("focal_length_fraction", self.focal_length_fraction, 0.2),
            ("principal_point_px", self.principal_point_px, 50.0),
            ("distortion_k1", self.distortion_k1, 0.5),
            ("depth_scale_fraction", self.depth_scale_fraction, 0.2),
            ("depth_offset_m", self.depth_offset_m, 0.1),
            ("failed_depth_frame_probability", self.failed_depth_frame_probability, 1.0),
            ("joint_zero_deg", self.joint_zero_deg, 10.0),
            ("link_length_m", self.link_length_m, 0.05),
            ("backlash_deg", self.backlash_deg, 10.0),
            ("wheel_slip_fraction", self.wheel_slip_fraction, 0.5),
            ("wheel_radius_fraction", self.wheel_radius_fraction, 0.5),
            ("floor_tilt_deg", self.floor_tilt_deg, 10.0),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return bad(format!("`{section}.{name}` = {v}: give 0 to {max}"));
            }
        }
        let [lo, hi] = self.stamp_delay_s;
        if !(lo.is_finite() && hi.is_finite() && 0.0 <= lo && lo <= hi && hi <= 1.0) {
            return bad(format!("`{section}.stamp_delay_s` = [{lo}, {hi}]: give 0 <= low <= high <= 1 s"));
        }
        Ok(())
    }
}

/// Errors the simulator injects and the robot is not told (`[faults]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FaultConfig {
    /// Which faults the trials draw (`rung trials --faults`).
    pub preset: FaultPreset,
    /// Added to every diameter the robot measures (m): 0, except to show that the judge
    /// depends on the truth (`rung trials --diameter-bias-mm`).
    pub diameter_bias_m: f64,
    /// The realistic size of each fault.
    pub realistic: FaultSizes,
}

impl FaultConfig {
    /// The sizes the preset draws from.
    pub fn sizes(&self) -> FaultSizes {
        self.realistic.scaled(self.preset.scale())
    }
}

/// The faults of one trial, as drawn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrialFaults {
    /// The camera's true optical frame in its nominal one: rotated about the optical x
    /// (pitch), y (yaw) and z (roll) axes by these (rad), in that order...
    pub mounting_rad: [f64; 3],
    /// ... and moved by this (m, optical frame).
    pub mounting_offset_m: [f64; 3],
    /// The true fx, fy over the nominal, minus 1.
    pub focal_error: [f64; 2],
    /// The true cx, cy minus the nominal (px).
    pub principal_point_error_px: [f64; 2],
    /// The lens's true k1.
    pub distortion_k1: f64,
    /// Depth reads (1 + this) times the truth...
    pub depth_scale_error: f64,
    /// ... plus this (m).
    pub depth_offset_m: f64,
    /// Each depth frame fails with this probability.
    pub failed_depth_frame_probability: f64,
    /// Images are stamped this long after the instant they show (s).
    pub stamp_delay_s: f64,
    /// True joint zero minus the encoder's, per joint (rad).
    pub joint_zero_rad: Vec<f64>,
    /// Each joint's backlash (rad).
    pub backlash_rad: f64,
    /// Each arm joint stands this much (m) farther from its parent than the URDF says: the
    /// links as built.
    pub link_length_m: Vec<f64>,
    /// Each wheel's slip (fraction), left and right.
    pub wheel_slip: (f64, f64),
    /// The wheels' true radius over the nominal, minus 1.
    pub wheel_radius_error: f64,
    /// The floor's slope against gravity about the start's x and y axes (rad).
    pub floor_tilt_rad: [f64; 2],
}

impl TrialFaults {
    /// No fault: the world as the robot believes it.
    pub fn none(joints: usize) -> TrialFaults {
        TrialFaults::draw(&FaultSizes::ZERO, joints, 0)
    }

    /// The faults of trial `seed` within `sizes`, for an arm of `joints` joints.
    ///
    /// ```
    /// use rung_sim::{FaultConfig, TrialConfig, TrialFaults};
    /// let sizes = TrialConfig::default().faults.realistic;
    /// let f = TrialFaults::draw(&sizes, 6, 7);
    /// assert!(f.camera_error().rotation.angle() <= 3f64.sqrt() * sizes.mounting_angle_deg.to_radians());
    /// assert!(f.stamp_delay_s >= sizes.stamp_delay_s[0] && f.stamp_delay_s <= sizes.stamp_delay_s[1]);
    /// assert_eq!(f, TrialFaults::draw(&sizes, 6, 7));
    /// ```
    pub fn draw(sizes: &FaultSizes, joints: usize, seed: u64) -> TrialFaults {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xfa17_5eed_0000_0001);
        let mut within = |h: f64| if h > 0.0 { rng.random_range(-h..=h) } else { 0.0 };
        let a = sizes.mounting_angle_deg.to_radians();
        // Optical frame: x right (pitch), y down (yaw), z forward (roll).
        let (pitch, yaw, roll) = (within(a), within(a), within(a));
        let p = sizes.mounting_position_m;
        let mounting_offset_m = [within(p), within(p), within(p)];
        let f = sizes.focal_length_fraction;
        let focal_error = [within(f), within(f)];
        let c = sizes.principal_point_px;
        let principal_point_error_px = [within(c), within(c)];
        let distortion_k1 = within(sizes.distortion_k1);
        let depth_scale_error = within(sizes.depth_scale_fraction);
        let depth_offset_m = within(sizes.depth_offset_m);
        let j = sizes.joint_zero_deg.to_radians();
        let joint_zero_rad = (0..joints).map(|_| within(j)).collect();
        let s = sizes.wheel_slip_fraction;
        let wheel_slip = (within(s), within(s));
        let wheel_radius_error = within(sizes.wheel_radius_fraction);
        let [lo, hi] = sizes.stamp_delay_s;
        let stamp_delay_s = if hi > lo { rng.random_range(lo..=hi) } else { lo };
        // Drawn last, so that the draws above are those of a config without it.
        let l = sizes.link_length_m;
        let link_length_m = (0..joints).map(|_| if l > 0.0 { rng.random_range(-l..=l) } else { 0.0 }).collect();
        let t = sizes.floor_tilt_deg.to_radians();
        let floor_tilt_rad = [0, 1].map(|_| if t > 0.0 { rng.random_range(-t..=t) } else { 0.0 });
        TrialFaults {
            mounting_rad: [pitch, yaw, roll],
            mounting_offset_m,
            focal_error,
            principal_point_error_px,
            distortion_k1,
            depth_scale_error,
            depth_offset_m,
            failed_depth_frame_probability: sizes.failed_depth_frame_probability,
            stamp_delay_s,
            joint_zero_rad,
            backlash_rad: sizes.backlash_deg.to_radians(),
            link_length_m,
            wheel_slip,
            wheel_radius_error,
            floor_tilt_rad,
        }
    }

    /// How the world built to gravity stands on the robot's floor: turned about the start's x
    /// and y axes by the floor's slope, reversed.
    pub fn floor_tilt(&self) -> UnitQuaternion<f64> {
        let [x, y] = self.floor_tilt_rad;
        UnitQuaternion::from_axis_angle(&Vector3::x_axis(), -x)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -y)
    }

    /// The camera's true optical frame in its nominal one.
    pub fn camera_error(&self) -> Isometry3<f64> {
        let [pitch, yaw, roll] = self.mounting_rad;
        let rotation = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), yaw)
            * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), roll);
        Isometry3::from_parts(Translation3::from(Vector3::from(self.mounting_offset_m)), rotation)
    }

    /// The sensor as it truly is: `nominal` with this trial's focal lengths and principal point.
    pub fn true_sensor(&self, nominal: &SensorConfig) -> SensorConfig {
        let mut sensor = nominal.clone();
        sensor.camera.fx_px *= 1.0 + self.focal_error[0];
        sensor.camera.fy_px *= 1.0 + self.focal_error[1];
        sensor.camera.cx_px += self.principal_point_error_px[0];
        sensor.camera.cy_px += self.principal_point_error_px[1];
        sensor
    }

    /// The camera as it truly images: the true sensor's pinhole with this trial's lens
    /// distortion.
    pub fn true_camera(&self, nominal: &SensorConfig) -> CameraModel {
        let mut camera = self.true_sensor(nominal).camera_model();
        if self.distortion_k1 != 0.0 {
            camera.distortion_model = "plumb_bob".into();
            camera.distortion = vec![self.distortion_k1, 0.0, 0.0, 0.0, 0.0];
        }
        camera
    }

    /// Whether depth frame `frame` of trial `seed` fails.
    pub fn depth_frame_fails(&self, seed: u64, frame: u64) -> bool {
        if self.failed_depth_frame_probability <= 0.0 {
            return false;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ frame.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xdead_f4a3);
        rng.random_bool(self.failed_depth_frame_probability.min(1.0))
    }

    /// A true depth `z` (m) as the sensor reads it, scale and offset applied (0 stays 0).
    pub fn read_depth(&self, z: f32) -> f32 {
        if z > 0.0 {
            (z as f64 * (1.0 + self.depth_scale_error) + self.depth_offset_m).max(0.0) as f32
        } else {
            z
        }
    }
}
