//! The paper's measurement protocol as scenes and dataset folders.
//!
//! A cell is one pipe diameter at one distance; each measurement is a fresh placement of the
//! pipe (position in the image, a small random roll and yaw, the wall's distance and angle,
//! colours, the camera's height) seen for a few frames of sensor noise. **Distance** is the
//! depth, along the optical axis, of the point of the pipe's axis at the middle of the pipe; the
//! operator clicks (with about a pixel of error) where that point images.

use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Point3, Rotation3, Vector3};
use rand::Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use rung_rgbd::{CameraModel, Dataset};

use crate::seed::{row_rng, Stream};
use crate::{trace, LightingPreset, Material, Scene, SensorConfig, Shape, SimError};

/// The paper's two protocols.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// Fig. 3 and 4: 18, 26, 32, 48 mm at 0.8 to 1.6 m in 0.2 m steps.
    PaperCalibration,
    /// Table I: the same pipes at 0.9 to 1.5 m in 0.2 m steps.
    PaperEvaluation,
}

impl Preset {
    /// The preset's name on the command line (`--preset`).
    pub fn name(self) -> &'static str {
        match self {
            Preset::PaperCalibration => "paper-calibration",
            Preset::PaperEvaluation => "paper-evaluation",
        }
    }
}

impl FromStr for Preset {
    type Err = SimError;

    /// ```
    /// use rung_sim::Preset;
    /// assert_eq!("paper-evaluation".parse::<Preset>().unwrap(), Preset::PaperEvaluation);
    /// assert!("paper".parse::<Preset>().unwrap_err().to_string().contains("paper-calibration"));
    /// ```
    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "paper-calibration" => Ok(Preset::PaperCalibration),
            "paper-evaluation" => Ok(Preset::PaperEvaluation),
            _ => Err(SimError::UnknownPreset { name: s.to_string() }),
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// How the pipe lies before any tilt: along the camera's x axis or its y axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Orientation {
    /// Along the camera's x axis: level, across the image.
    Horizontal,
    /// Along the camera's y axis: upright in the image.
    Vertical,
}

impl Orientation {
    /// The orientation's name on the command line and in `frames.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Orientation::Horizontal => "horizontal",
            Orientation::Vertical => "vertical",
        }
    }
}

impl FromStr for Orientation {
    type Err = SimError;

    fn from_str(s: &str) -> Result<Self, SimError> {
        match s {
            "horizontal" => Ok(Orientation::Horizontal),
            "vertical" => Ok(Orientation::Vertical),
            _ => Err(SimError::UnknownOrientation { name: s.to_string() }),
        }
    }
}

impl fmt::Display for Orientation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A measurement protocol: which pipes, where, how often, and how they are placed.
#[derive(Debug, Clone, PartialEq)]
pub struct Protocol {
    /// The pipes' diameters (m).
    pub diameters_m: Vec<f64>,
    /// Depths of the pipe's axis at its middle (see the module docs).
    pub distances_m: Vec<f64>,
    /// Placements per (diameter, distance) cell.
    pub measurements_per_cell: usize,
    /// Frames rendered of each placement.
    pub frames_per_measurement: usize,
    /// How the pipes lie before any tilt.
    pub orientation: Orientation,
    /// Rotation of the axis in the image plane, counter-clockwise as the image is viewed (a
    /// horizontal pipe's right end goes up, a vertical pipe's top goes left).
    pub tilt_image_deg: f64,
    /// Rotation of the axis toward the camera (a horizontal pipe's right end, a vertical pipe's
    /// top end comes nearer).
    pub tilt_toward_deg: f64,
    /// The pipes' length (m).
    pub pipe_length_m: f64,
    /// Random roll (in the image plane) and yaw (toward the camera) of each placement, uniform
    /// within +- this: nobody places a pipe perfectly level.
    pub placement_jitter_deg: f64,
    /// The wall's distance behind the pipe, uniform in this range.
    pub wall_gap_m: (f64, f64),
    /// The wall's random yaw about the vertical, uniform within +- this.
    pub wall_yaw_jitter_deg: f64,
    /// The camera's height above the floor, uniform in this range (raised where a pipe would
    /// reach the floor).
    pub camera_height_m: (f64, f64),
    /// The true click lies uniformly in the central `fraction` of the image's width and height.
    pub central_region_fraction: f64,
    /// Standard deviation of the operator's click error per image axis (clipped at 3 sigma).
    pub click_error_std_px: f64,
    /// The room's lighting and the colour camera's exposure.
    pub lighting: LightingPreset,
    /// Background edges the edge estimator must reject: a wall corner, a second pipe parallel
    /// to the measured one (at least [`SECOND_PIPE_MIN_GAP_M`] from its axis, so never inside
    /// the 160 mm sphere, but near it in the image) and the cast shadows of the light.
    pub clutter: bool,
    /// Every `K`-th frame of the dataset, counted over all frames in order (the 15th, 30th, ...
    /// for 15), has failed depth (see [`crate::Trace::sense_failed_depth`]); `None`: never.
    pub depth_failure_every: Option<usize>,
}

/// The least distance from the second pipe's surface to the measured pipe's axis: the sphere of
/// 160 mm around a point on the measured pipe's surface stays clear of it.
pub const SECOND_PIPE_MIN_GAP_M: f64 = 0.15;

impl Protocol {
    /// The paper's protocol: 4 PVC pipes, 10 measurements of 5 frames per cell, horizontal.
    ///
    /// ```
    /// use rung_sim::{Preset, Protocol};
    /// let p = Protocol::preset(Preset::PaperCalibration);
    /// assert_eq!(p.distances_m, vec![0.8, 1.0, 1.2, 1.4, 1.6]);
    /// assert_eq!(p.frame_count(), 4 * 5 * 10 * 5);
    /// ```
    pub fn preset(preset: Preset) -> Protocol {
        let distances_m = match preset {
            Preset::PaperCalibration => vec![0.8, 1.0, 1.2, 1.4, 1.6],
            Preset::PaperEvaluation => vec![0.9, 1.1, 1.3, 1.5],
        };
        Protocol {
            diameters_m: vec![0.018, 0.026, 0.032, 0.048],
            distances_m,
            measurements_per_cell: 10,
            frames_per_measurement: 5,
            orientation: Orientation::Horizontal,
            tilt_image_deg: 0.0,
            tilt_toward_deg: 0.0,
            pipe_length_m: 1.0,
            placement_jitter_deg: 2.0,
            wall_gap_m: (0.5, 1.0),
            wall_yaw_jitter_deg: 3.0,
            camera_height_m: (0.6, 1.0),
            central_region_fraction: 0.5,
            click_error_std_px: 0.5,
            lighting: LightingPreset::Room,
            clutter: true,
            depth_failure_every: None,
        }
    }

    /// True when frame `frame_index` (counted over the whole dataset from 0) has failed depth.
    ///
    /// ```
    /// use rung_sim::{Preset, Protocol};
    /// let mut p = Protocol::preset(Preset::PaperEvaluation);
    /// p.depth_failure_every = Some(15);
    /// let failed: Vec<usize> = (0..50).filter(|&i| p.depth_fails(i)).collect();
    /// assert_eq!(failed, vec![14, 29, 44]);
    /// ```
    pub fn depth_fails(&self, frame_index: usize) -> bool {
        self.depth_failure_every.is_some_and(|k| (frame_index + 1).is_multiple_of(k))
    }

    /// Frames the protocol writes.
    pub fn frame_count(&self) -> usize {
        self.diameters_m.len() * self.distances_m.len() * self.measurements_per_cell * self.frames_per_measurement
    }

    /// Checks every value; the error names the value and what to give instead.
    pub fn validate(&self) -> Result<(), SimError> {
        let fail = |what: &str, value: String, expected: &str| {
            Err(SimError::InvalidProtocol { what: what.into(), value, expected: expected.into() })
        };
        if self.diameters_m.is_empty() {
            return fail("the list of pipe diameters", "empty".into(), "give at least one diameter");
        }
        for &d in &self.diameters_m {
            if !(d.is_finite() && (0.001..=0.3).contains(&d)) {
                return fail("pipe diameter", format!("{} mm", d * 1e3), "give diameters between 1 and 300 mm");
            }
        }
        if self.distances_m.is_empty() {
            return fail("the list of distances", "empty".into(), "give at least one distance");
        }
        for &z in &self.distances_m {
            if !(z.is_finite() && (0.3..=5.0).contains(&z)) {
                return fail("distance", format!("{z} m"), "give distances between 0.3 and 5 m");
            }
        }
        if self.measurements_per_cell == 0 {
            return fail("measurements per cell", "0".into(), "give at least 1");
        }
        if self.frames_per_measurement == 0 {
            return fail("frames per measurement", "0".into(), "give at least 1");
        }
        if self.frame_count() > 1_000_000 {
            return fail("the frame count", self.frame_count().to_string(), "write at most 1000000 frames");
        }
        if !self.tilt_image_deg.is_finite() {
            return fail("tilt in the image plane", format!("{} deg", self.tilt_image_deg), "give a finite angle");
        }
        if !(self.tilt_toward_deg.is_finite() && self.tilt_toward_deg.abs() <= 80.0) {
            return fail(
                "tilt toward the camera",
                format!("{} deg", self.tilt_toward_deg),
                "give an angle within +-80 deg",
            );
        }
        if !(self.pipe_length_m.is_finite() && (0.05..=5.0).contains(&self.pipe_length_m)) {
            return fail("pipe length", format!("{} m", self.pipe_length_m), "give a length between 0.05 and 5 m");
        }
        if !(self.placement_jitter_deg.is_finite() && (0.0..=10.0).contains(&self.placement_jitter_deg)) {
            return fail("placement jitter", format!("{} deg", self.placement_jitter_deg), "give 0 to 10 deg");
        }
        if !(self.wall_yaw_jitter_deg.is_finite() && (0.0..=30.0).contains(&self.wall_yaw_jitter_deg)) {
            return fail("wall yaw jitter", format!("{} deg", self.wall_yaw_jitter_deg), "give 0 to 30 deg");
        }
        for (what, (lo, hi)) in [("wall gap", self.wall_gap_m), ("camera height", self.camera_height_m)] {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi && hi <= 10.0) {
                return fail(what, format!("{lo}..{hi} m"), "give a range 0 < min <= max <= 10 m");
            }
        }
        if !(self.central_region_fraction > 0.0 && self.central_region_fraction <= 1.0) {
            return fail(
                "central region fraction",
                self.central_region_fraction.to_string(),
                "give a fraction in (0, 1]",
            );
        }
        if !(self.click_error_std_px.is_finite() && (0.0..=20.0).contains(&self.click_error_std_px)) {
            return fail("click error", format!("{} px", self.click_error_std_px), "give 0 to 20 px");
        }
        if self.depth_failure_every == Some(0) {
            return fail("depth failure period", "0 frames".into(), "give a period of at least 1 frame");
        }
        Ok(())
    }

    /// One placement per measurement, cells in the order diameters x distances; deterministic
    /// per `seed`.
    pub fn placements(&self, camera: &CameraModel, seed: u64) -> Result<Vec<Placement>, SimError> {
        self.validate()?;
        let mut out = Vec::new();
        let mut cell = 0;
        for &diameter_m in &self.diameters_m {
            for &distance_m in &self.distances_m {
                for measurement in 0..self.measurements_per_cell {
                    let index = out.len();
                    out.push(self.place(camera, seed, cell, measurement, index, diameter_m, distance_m));
                }
                cell += 1;
            }
        }
        Ok(out)
    }

    #[allow(clippy::too_many_arguments)]
    fn place(
        &self,
        camera: &CameraModel,
        seed: u64,
        cell: usize,
        measurement: usize,
        index: usize,
        diameter_m: f64,
        distance_m: f64,
    ) -> Placement {
        let mut rng = row_rng(seed, index as u64, Stream::Placement, 0);
        let mut uniform = |lo: f64, hi: f64| if hi > lo { rng.random_range(lo..hi) } else { lo };
        let half_w = 0.5 * self.central_region_fraction * camera.width as f64;
        let half_h = 0.5 * self.central_region_fraction * camera.height as f64;
        let centre_u = (camera.width as f64 - 1.0) / 2.0;
        let centre_v = (camera.height as f64 - 1.0) / 2.0;
        let true_click = (uniform(centre_u - half_w, centre_u + half_w), uniform(centre_v - half_h, centre_v + half_h));
        let jitter = self.placement_jitter_deg;
        let roll = (self.tilt_image_deg + uniform(-jitter, jitter)).to_radians();
        let yaw = (self.tilt_toward_deg + uniform(-jitter, jitter)).to_radians();
        let (base, toward) = match self.orientation {
            Orientation::Horizontal => (Vector3::x(), Rotation3::from_axis_angle(&Vector3::y_axis(), yaw)),
            Orientation::Vertical => (-Vector3::y(), Rotation3::from_axis_angle(&Vector3::x_axis(), yaw)),
        };
        // Counter-clockwise in the image (y down) is a negative rotation about the optical axis.
        let in_image = Rotation3::from_axis_angle(&Vector3::z_axis(), -roll);
        let axis = (in_image * toward * base).normalize();
        let center = camera.back_project(true_click.0, true_click.1, distance_m);
        let half = self.pipe_length_m / 2.0;
        let radius = diameter_m / 2.0;
        let wall_yaw_rad = uniform(-self.wall_yaw_jitter_deg, self.wall_yaw_jitter_deg).to_radians();
        let clearance = half * axis.z.abs() + radius + half * wall_yaw_rad.tan().abs() + 0.05;
        let wall_gap_m = uniform(self.wall_gap_m.0, self.wall_gap_m.1).max(clearance);
        let lowest_below_camera = center.y + half * axis.y.abs() + radius;
        let camera_height_m = uniform(self.camera_height_m.0, self.camera_height_m.1).max(lowest_below_camera + 0.05);
        let sigma = self.click_error_std_px;
        let mut click_error = || {
            let e: f64 = rng.sample(StandardNormal);
            (e * sigma).clamp(-3.0 * sigma, 3.0 * sigma)
        };
        let click = (true_click.0 + click_error(), true_click.1 + click_error());
        let pick =
            |palette: &[[f64; 3]], rng: &mut rand_chacha::ChaCha8Rng| palette[rng.random_range(0..palette.len())];
        let pipe_albedo = pick(&PIPE_COLOURS, &mut rng);
        let wall_albedo = pick(&WALL_COLOURS, &mut rng);
        let floor_albedo = pick(&FLOOR_COLOURS, &mut rng);
        let clamp_u = |u: f64, n: u32| u.clamp(0.0, n as f64 - 1.0);
        let mut placement = Placement {
            cell,
            measurement,
            index,
            diameter_m,
            distance_m,
            orientation: self.orientation,
            tilt_image_deg: self.tilt_image_deg,
            tilt_toward_deg: self.tilt_toward_deg,
            pipe_length_m: self.pipe_length_m,
            axis,
            center,
            wall_gap_m,
            wall_yaw_rad,
            camera_height_m,
            true_click,
            click: (clamp_u(click.0, camera.width), clamp_u(click.1, camera.height)),
            pipe_albedo,
            wall_albedo,
            floor_albedo,
            lighting: self.lighting,
            clutter: None,
        };
        if self.clutter {
            placement.add_clutter(camera, &mut rng);
        }
        placement
    }
}

/// PVC grey, light grey, white; orange and blue pipes.
const PIPE_COLOURS: [[f64; 3]; 5] =
    [[0.40, 0.42, 0.45], [0.60, 0.61, 0.62], [0.80, 0.80, 0.78], [0.78, 0.36, 0.10], [0.18, 0.32, 0.62]];
const WALL_COLOURS: [[f64; 3]; 4] = [[0.78, 0.75, 0.68], [0.62, 0.64, 0.66], [0.86, 0.85, 0.82], [0.55, 0.50, 0.44]];
/// Diameters of the second (background) pipe.
const SECOND_PIPE_DIAMETERS_M: [f64; 4] = [0.022, 0.032, 0.04, 0.05];
const FLOOR_COLOURS: [[f64; 3]; 3] = [[0.35, 0.33, 0.30], [0.50, 0.45, 0.38], [0.24, 0.25, 0.27]];

/// One measurement's placement, in the camera's optical frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Index of the (diameter, distance) cell.
    pub cell: usize,
    /// Measurement within the cell.
    pub measurement: usize,
    /// Measurement within the whole protocol.
    pub index: usize,
    /// The pipe's diameter (m).
    pub diameter_m: f64,
    /// The depth of the pipe's axis at its middle (m).
    pub distance_m: f64,
    /// How the pipe lies before any tilt.
    pub orientation: Orientation,
    /// The requested tilts (the random jitter comes on top, see `axis`).
    pub tilt_image_deg: f64,
    /// The requested tilt toward the camera (deg).
    pub tilt_toward_deg: f64,
    /// The pipe's length (m).
    pub pipe_length_m: f64,
    /// Unit axis of the pipe, optical frame.
    pub axis: Vector3<f64>,
    /// Middle of the pipe's axis, optical frame (`center.z == distance_m`).
    pub center: Point3<f64>,
    /// The wall's distance behind `center` along the optical axis.
    pub wall_gap_m: f64,
    /// The wall's turn about the vertical from facing the camera (rad).
    pub wall_yaw_rad: f64,
    /// The camera's height above the floor (m).
    pub camera_height_m: f64,
    /// Where `center` images.
    pub true_click: (f64, f64),
    /// The operator's click: `true_click` plus the click error (clamped into the image).
    pub click: (f64, f64),
    /// The pipe's colour (linear RGB reflectance).
    pub pipe_albedo: [f64; 3],
    /// The wall's colour.
    pub wall_albedo: [f64; 3],
    /// The floor's colour.
    pub floor_albedo: [f64; 3],
    /// The room's lighting.
    pub lighting: LightingPreset,
    /// The background edges, when the protocol has them.
    pub clutter: Option<Clutter>,
}

/// A placement's background edges (optical frame).
#[derive(Debug, Clone, PartialEq)]
pub struct Clutter {
    /// Middle of the second pipe's axis; the pipe is parallel to the measured one, as long.
    pub second_pipe_center: Point3<f64>,
    /// The second pipe's diameter (m).
    pub second_pipe_diameter_m: f64,
    /// The second pipe's colour.
    pub second_pipe_albedo: [f64; 3],
    /// Shortest distance from the second pipe's surface to the measured pipe's axis (at least
    /// [`SECOND_PIPE_MIN_GAP_M`]).
    pub second_pipe_gap_m: f64,
    /// The column where the wall corner's vertical edge crosses the click's row.
    pub corner_u: f64,
    /// Angle between the two walls' normals (0: no corner fitted behind the pipes, no side wall).
    pub corner_angle_rad: f64,
    /// The side wall: a point on the corner's edge and its unit normal toward the camera.
    pub side_wall_point: Point3<f64>,
    /// The side wall's unit normal toward the camera.
    pub side_wall_normal: Vector3<f64>,
    /// The side wall's colour.
    pub side_wall_albedo: [f64; 3],
}

impl Placement {
    /// The pipe, a wall behind it and the floor below, seen by a level camera.
    ///
    /// ```
    /// use rung_sim::{Preset, Protocol, SensorConfig};
    /// let camera = SensorConfig::default().camera_model();
    /// let placement = &Protocol::preset(Preset::PaperEvaluation).placements(&camera, 1).unwrap()[0];
    /// let traced = rung_sim::trace(&placement.scene().unwrap(), &SensorConfig::default()).unwrap();
    /// let (u, v) = placement.true_click;
    /// assert_eq!(traced.primitive_at(u.round() as u32, v.round() as u32), Some(0)); // the pipe
    /// ```
    pub fn scene(&self) -> Result<Scene, SimError> {
        let mut scene = Scene::new(Scene::level_camera_pose(self.camera_height_m));
        scene.lighting = self.lighting.lighting();
        let pose = scene.camera_pose;
        let pipe = Shape::pipe(pose * self.center, pose * self.axis, self.diameter_m, self.pipe_length_m)?;
        scene.add(pipe, Material::pvc(self.pipe_albedo));
        let (wall_point, wall_normal) = self.wall();
        scene.add(Shape::plane(pose * wall_point, pose * wall_normal)?, Material::matte(self.wall_albedo));
        scene.add(Shape::plane(Point3::origin(), Vector3::z())?, Material::matte(self.floor_albedo));
        if let Some(c) = &self.clutter {
            let second = Shape::pipe(
                pose * c.second_pipe_center,
                pose * self.axis,
                c.second_pipe_diameter_m,
                self.pipe_length_m,
            )?;
            scene.add(second, Material::pvc(c.second_pipe_albedo));
            if c.corner_angle_rad > 0.0 {
                let side_wall = Shape::plane(pose * c.side_wall_point, pose * c.side_wall_normal)?;
                scene.add(side_wall, Material::matte(c.side_wall_albedo));
            }
        }
        Ok(scene)
    }

    /// Draws the second pipe and the wall corner and makes room for them (wall gap, camera
    /// height).
    fn add_clutter(&mut self, camera: &CameraModel, rng: &mut rand_chacha::ChaCha8Rng) {
        let f = camera.fx;
        let z = self.center.z;
        let radius = self.diameter_m / 2.0;
        let half = self.pipe_length_m / 2.0;
        let diameter2 = SECOND_PIPE_DIAMETERS_M[rng.random_range(0..SECOND_PIPE_DIAMETERS_M.len())];
        let r2 = diameter2 / 2.0;
        // Behind the measured pipe and beside it in the image, across its axis.
        let mut depth_gap: f64 = rng.random_range(0.2..0.35);
        let across = self.axis.cross(&Vector3::z()).normalize();
        let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let spare_px: f64 = rng.random_range(0.0..25.0);
        let (center2, gap) = loop {
            let z2 = z + depth_gap;
            // Apart in the image by both half-widths and a few pixels.
            let offset_px = f * radius / z + f * r2 / z2 + 6.0 + spare_px;
            let c2 = self.center + Vector3::new(0.0, 0.0, depth_gap) + across * (sign * offset_px * z2 / f);
            let d = c2 - self.center;
            let gap = (d - self.axis * d.dot(&self.axis)).norm() - r2;
            if gap >= SECOND_PIPE_MIN_GAP_M {
                break (c2, gap);
            }
            depth_gap += 0.02;
        };
        let clearance =
            |depth: f64, r: f64| depth + half * self.axis.z.abs() + r + half * self.wall_yaw_rad.tan().abs() + 0.05;
        self.wall_gap_m = self.wall_gap_m.max(clearance(center2.z - z, r2));
        let lowest2 = center2.y + half * self.axis.y.abs() + r2;
        self.camera_height_m = self.camera_height_m.max(lowest2 + 0.05);
        // The corner: a vertical edge on the wall, 120-220 px to one side of the click, the
        // second wall turning toward the camera beyond it.
        let w = camera.width as f64;
        let shift: f64 = rng.random_range(120.0..220.0);
        let mut corner_u = self.true_click.0 + if rng.random_bool(0.5) { shift } else { -shift };
        if !(30.0..=w - 30.0).contains(&corner_u) {
            corner_u = 2.0 * self.true_click.0 - corner_u;
        }
        let angle: f64 = rng.random_range(25f64..45.0).to_radians();
        let side_wall_albedo = WALL_COLOURS[rng.random_range(0..WALL_COLOURS.len())];
        let second_pipe_albedo = PIPE_COLOURS[rng.random_range(0..PIPE_COLOURS.len())];
        let corner_u = corner_u.clamp(0.0, w - 1.0);
        // The edge: where the ray through the corner column on the click's row meets the wall.
        let (wall_point, wall_normal) = self.wall();
        let (x, y) = camera.normalized(corner_u, self.true_click.1);
        let ray = Vector3::new(x, y, 1.0);
        let edge = Point3::from(ray * (wall_normal.dot(&wall_point.coords) / wall_normal.dot(&ray)));
        // Both pipes stay in front of the side wall (5 cm to spare), else a shallower corner.
        let ends = |c: Point3<f64>, r: f64| [c + self.axis * half, c - self.axis * half].map(|p| (p, r));
        let points: Vec<(Point3<f64>, f64)> = ends(self.center, radius).into_iter().chain(ends(center2, r2)).collect();
        // Beyond the edge (left or right in the image) the side wall comes toward the camera.
        let turn = if corner_u < self.true_click.0 { 1.0 } else { -1.0 };
        let side_wall = |angle: f64| Rotation3::from_axis_angle(&-Vector3::y_axis(), turn * angle) * wall_normal;
        let angle = std::iter::successors(Some(angle), |a| Some(a / 2.0))
            .take(6)
            .find(|&a| points.iter().all(|(p, r)| side_wall(a).dot(&(p - edge)) > r + 0.05))
            .unwrap_or(0.0);
        self.clutter = Some(Clutter {
            second_pipe_center: center2,
            second_pipe_diameter_m: diameter2,
            second_pipe_albedo,
            second_pipe_gap_m: gap,
            corner_u,
            corner_angle_rad: angle,
            side_wall_point: edge,
            side_wall_normal: side_wall(angle),
            side_wall_albedo,
        });
    }

    /// The main wall (a point on it and its unit normal toward the camera), optical frame.
    fn wall(&self) -> (Point3<f64>, Vector3<f64>) {
        let point = self.center + Vector3::new(0.0, 0.0, self.wall_gap_m);
        // A yaw about the world's vertical, which is the level camera's -y.
        let normal = Rotation3::from_axis_angle(&-Vector3::y_axis(), self.wall_yaw_rad) * -Vector3::z();
        (point, normal)
    }

    /// Depth of the wall along the optical axis behind the pipe's middle.
    pub fn wall_distance_m(&self) -> f64 {
        self.center.z + self.wall_gap_m
    }
}

/// What [`write_dataset`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct DatasetSummary {
    /// The dataset's folder.
    pub root: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// Placements written.
    pub measurements: usize,
    /// (diameter, distance) cells written.
    pub cells: usize,
}

const COLUMNS: [&str; 26] = [
    "diameter_mm",
    "sequence",
    "true_distance_m",
    "orientation",
    "tilt_image_deg",
    "tilt_toward_deg",
    "seed",
    "measurement",
    "frame",
    "true_u",
    "true_v",
    "wall_distance_m",
    "camera_height_m",
    "pipe_length_m",
    "axis_x",
    "axis_y",
    "axis_z",
    "center_x_m",
    "center_y_m",
    "center_z_m",
    "depth_failed",
    "lighting",
    "clutter",
    "second_pipe_gap_m",
    "corner_u",
    "depth_model",
];

/// Renders the protocol and writes it as a dataset folder at `root` (`camera.yaml`,
/// `frames.csv`, one colour and one 16-bit depth PNG per frame). Frames are rendered and
/// encoded in parallel; `progress(done, total)` is called after each frame. `frames.csv` is
/// written last, so a folder without it is incomplete.
///
/// ```
/// use rung_sim::{write_dataset, Preset, Protocol, SensorConfig};
/// let dir = tempfile::tempdir().unwrap();
/// let mut protocol = Protocol::preset(Preset::PaperEvaluation);
/// protocol.diameters_m = vec![0.022];
/// protocol.distances_m = vec![1.1];
/// protocol.measurements_per_cell = 1;
/// protocol.frames_per_measurement = 2;
/// let summary = write_dataset(&protocol, &SensorConfig::default(), 3, dir.path(), &|_, _| {}).unwrap();
/// assert_eq!(summary.frames, 2);
/// let dataset = rung_rgbd::Dataset::open(dir.path()).unwrap();
/// assert_eq!(dataset.rows[1].diameter_mm, Some(22.0));
/// assert_eq!(dataset.sequences(), vec![vec![0, 1]]);
/// ```
pub fn write_dataset(
    protocol: &Protocol,
    sensor: &SensorConfig,
    seed: u64,
    root: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<DatasetSummary, SimError> {
    sensor.validate("sensor config")?;
    let camera = sensor.camera_model();
    let placements = protocol.placements(&camera, seed)?;
    let mut sensor = sensor.clone();
    sensor.color.exposure_gain *= protocol.lighting.exposure_gain();
    let sensor = &sensor;
    let stale = root.join(rung_rgbd::FRAMES_FILE);
    if stale.exists() {
        std::fs::remove_file(&stale).map_err(|error| SimError::OutputIo { path: stale.clone(), error })?;
    }
    let mut dataset = Dataset::create(root, camera, &COLUMNS)?;
    let total = protocol.frame_count();
    let done = AtomicUsize::new(0);
    let frames = protocol.frames_per_measurement;
    let rows: Vec<Vec<Vec<(&str, String)>>> = placements
        .par_iter()
        .map(|p| {
            let traced = trace(&p.scene()?, sensor)?;
            let mut rows = Vec::with_capacity(frames);
            for f in 0..frames {
                let frame_index = p.index * frames + f;
                let depth_failed = protocol.depth_fails(frame_index);
                let frame = if depth_failed {
                    traced.sense_failed_depth(seed, frame_index as u64)
                } else {
                    traced.sense(seed, frame_index as u64)
                };
                let stem = format!(
                    "c{:02}_d{:.0}_z{:.0}_m{:02}_f{:02}",
                    p.cell,
                    p.diameter_m * 1e3,
                    p.distance_m * 1e3,
                    p.measurement,
                    f
                );
                let (color, depth) = dataset.write_frame_images(&stem, &frame.color, &frame.depth)?;
                let mut row = row(p, f, seed, depth_failed, color, depth);
                row.push(("depth_model", sensor.depth.model.name().to_string()));
                rows.push(row);
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
            }
            Ok(rows)
        })
        .collect::<Result<_, SimError>>()?;
    for row in rows.into_iter().flatten() {
        dataset.push(&row)?;
    }
    dataset.write()?;
    Ok(DatasetSummary {
        root: root.to_path_buf(),
        frames: total,
        measurements: placements.len(),
        cells: protocol.diameters_m.len() * protocol.distances_m.len(),
    })
}

fn row(
    p: &Placement,
    frame: usize,
    seed: u64,
    depth_failed: bool,
    color: String,
    depth: String,
) -> Vec<(&'static str, String)> {
    let sequence = format!("c{:02}_m{:02}", p.cell, p.measurement);
    let flag = |b: bool| if b { "1" } else { "0" }.to_string();
    let clutter = p.clutter.as_ref();
    vec![
        ("color", color),
        ("depth", depth),
        ("u", format!("{:.3}", p.click.0)),
        ("v", format!("{:.3}", p.click.1)),
        ("diameter_mm", trim(p.diameter_m * 1e3, 3)),
        ("sequence", sequence),
        ("true_distance_m", trim(p.distance_m, 4)),
        ("orientation", p.orientation.name().to_string()),
        ("tilt_image_deg", trim(p.tilt_image_deg, 3)),
        ("tilt_toward_deg", trim(p.tilt_toward_deg, 3)),
        ("seed", seed.to_string()),
        ("measurement", p.measurement.to_string()),
        ("frame", frame.to_string()),
        ("true_u", format!("{:.3}", p.true_click.0)),
        ("true_v", format!("{:.3}", p.true_click.1)),
        ("wall_distance_m", format!("{:.4}", p.wall_distance_m())),
        ("camera_height_m", format!("{:.4}", p.camera_height_m)),
        ("pipe_length_m", trim(p.pipe_length_m, 4)),
        ("axis_x", format!("{:.6}", p.axis.x)),
        ("axis_y", format!("{:.6}", p.axis.y)),
        ("axis_z", format!("{:.6}", p.axis.z)),
        ("center_x_m", format!("{:.5}", p.center.x)),
        ("center_y_m", format!("{:.5}", p.center.y)),
        ("center_z_m", format!("{:.5}", p.center.z)),
        ("depth_failed", flag(depth_failed)),
        ("lighting", p.lighting.name().to_string()),
        ("clutter", flag(clutter.is_some())),
        ("second_pipe_gap_m", clutter.map_or(String::new(), |c| format!("{:.4}", c.second_pipe_gap_m))),
        (
            "corner_u",
            clutter.filter(|c| c.corner_angle_rad > 0.0).map_or(String::new(), |c| format!("{:.1}", c.corner_u)),
        ),
    ]
}

/// `x` with at most `decimals` decimals, trailing zeros dropped.
fn trim(x: f64, decimals: usize) -> String {
    let s = format!("{x:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(orientation: Orientation) -> Protocol {
        let mut p = Protocol::preset(Preset::PaperEvaluation);
        p.diameters_m = vec![0.018, 0.048];
        p.distances_m = vec![0.9, 1.5];
        p.measurements_per_cell = 6;
        p.orientation = orientation;
        p
    }

    #[test]
    fn placements_follow_the_protocol() {
        let camera = SensorConfig::default().camera_model();
        let protocol = small(Orientation::Horizontal);
        let placements = protocol.placements(&camera, 5).unwrap();
        assert_eq!(placements.len(), 2 * 2 * 6);
        assert_eq!(placements, protocol.placements(&camera, 5).unwrap(), "deterministic per seed");
        assert_ne!(placements, protocol.placements(&camera, 6).unwrap());
        let mut click_errors = Vec::new();
        for p in &placements {
            // Distance is the depth of the axis at the pipe's middle, which images at the true click.
            assert!((p.center.z - p.distance_m).abs() < 1e-12);
            let (u, v) = camera.project(&p.center).unwrap();
            assert!((u - p.true_click.0).abs() < 1e-9 && (v - p.true_click.1).abs() < 1e-9);
            assert!((159.5..=479.5).contains(&u) && (119.5..=359.5).contains(&v), "central region: {u} {v}");
            let (du, dv) = (p.click.0 - p.true_click.0, p.click.1 - p.true_click.1);
            assert!(du.abs() <= 1.5 + 1e-9 && dv.abs() <= 1.5 + 1e-9);
            click_errors.push(du.hypot(dv));
            // Horizontal within the +-2 deg jitter, both in the image and toward the camera.
            assert!(p.axis.x.abs() > 2f64.to_radians().cos().powi(2) - 1e-9);
            assert!(
                p.axis.y.abs() <= 2f64.to_radians().sin() + 1e-9 && p.axis.z.abs() <= 2f64.to_radians().sin() + 1e-9
            );
            assert!((0.5..=1.0).contains(&p.wall_gap_m));
            // The pipe stays above the floor: its lowest point below the camera is less than the height.
            assert!(p.center.y + 0.5 * p.axis.y.abs() + p.diameter_m / 2.0 < p.camera_height_m);
        }
        // About a pixel: the mean radial error of a 0.5 px std per axis is 0.63 px.
        let mean = click_errors.iter().sum::<f64>() / click_errors.len() as f64;
        assert!((0.35..0.95).contains(&mean), "{mean}");
    }

    #[test]
    fn tilts_rotate_the_axis_as_documented() {
        let camera = SensorConfig::default().camera_model();
        let mut protocol = small(Orientation::Horizontal);
        protocol.placement_jitter_deg = 0.0;
        protocol.tilt_toward_deg = 30.0;
        let p = &protocol.placements(&camera, 1).unwrap()[0];
        // The right end (+x) comes nearer: axis (cos 30, 0, -sin 30).
        assert!((p.axis - Vector3::new(30f64.to_radians().cos(), 0.0, -0.5)).norm() < 1e-12);
        protocol.tilt_toward_deg = 0.0;
        protocol.tilt_image_deg = 20.0;
        protocol.orientation = Orientation::Vertical;
        let p = &protocol.placements(&camera, 1).unwrap()[0];
        // Counter-clockwise in the image: the top (-y) goes left (-x).
        assert!((p.axis - Vector3::new(-20f64.to_radians().sin(), -20f64.to_radians().cos(), 0.0)).norm() < 1e-12);
    }

    #[test]
    fn the_scene_puts_the_pipe_under_the_click_at_the_distance() {
        let sensor = SensorConfig::default();
        let camera = sensor.camera_model();
        for orientation in [Orientation::Horizontal, Orientation::Vertical] {
            // Without the background clutter, so that the wall is what lies beside the pipe.
            let mut protocol = small(orientation);
            protocol.clutter = false;
            for p in protocol.placements(&camera, 2).unwrap().iter().step_by(5) {
                let traced = trace(&p.scene().unwrap(), &sensor).unwrap();
                let (u, v) = (p.true_click.0.round() as u32, p.true_click.1.round() as u32);
                assert_eq!(traced.primitive_at(u, v), Some(0), "{orientation}: pipe under the click");
                // The front surface, a radius nearer than the axis (less where the pixel is off-axis).
                let z = traced.true_depth(u, v).unwrap();
                let r = p.diameter_m / 2.0;
                assert!(z < p.distance_m && z > p.distance_m - r - 1e-9, "{z} vs {}", p.distance_m);
                // The wall behind, beside the pipe.
                let side = if orientation == Orientation::Horizontal { (u, v.saturating_sub(40)) } else { (u + 40, v) };
                let wall = traced.true_depth(side.0, side.1).unwrap();
                assert!(wall > p.distance_m + 0.45 && wall < p.wall_distance_m() + 0.2, "{wall}");
            }
        }
    }

    #[test]
    fn bad_protocols_and_names_are_refused_with_one_line() {
        let mut p = Protocol::preset(Preset::PaperCalibration);
        p.measurements_per_cell = 0;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("measurements per cell is 0") && e.contains("at least 1"), "{e}");
        let mut p = Protocol::preset(Preset::PaperCalibration);
        p.diameters_m = vec![0.022, -0.04];
        assert!(p.validate().unwrap_err().to_string().contains("-40 mm"));
        let mut p = Protocol::preset(Preset::PaperCalibration);
        p.distances_m.clear();
        assert!(p.validate().unwrap_err().to_string().contains("distances"));
        let mut p = Protocol::preset(Preset::PaperCalibration);
        p.tilt_toward_deg = 95.0;
        assert!(p.validate().unwrap_err().to_string().contains("+-80"));
        assert!("sideways".parse::<Orientation>().unwrap_err().to_string().contains("horizontal or vertical"));
        assert_eq!("vertical".parse::<Orientation>().unwrap(), Orientation::Vertical);
        assert_eq!(Protocol::preset(Preset::PaperEvaluation).distances_m, vec![0.9, 1.1, 1.3, 1.5]);
    }

    #[test]
    fn writes_a_readable_dataset_with_truth_columns_deterministically() {
        let sensor = SensorConfig::default();
        let mut protocol = small(Orientation::Vertical);
        protocol.diameters_m = vec![0.026];
        protocol.distances_m = vec![1.2];
        protocol.measurements_per_cell = 2;
        protocol.frames_per_measurement = 2;
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        let calls = AtomicUsize::new(0);
        let summary = write_dataset(&protocol, &sensor, 9, a.path(), &|done, total| {
            assert!(done <= total && total == 4);
            calls.fetch_add(1, Ordering::Relaxed);
        })
        .unwrap();
        assert_eq!((summary.frames, summary.measurements, summary.cells), (4, 2, 1));
        assert_eq!(calls.load(Ordering::Relaxed), 4);
        write_dataset(&protocol, &sensor, 9, b.path(), &|_, _| {}).unwrap();
        let dataset = Dataset::open(a.path()).unwrap();
        assert_eq!(dataset.rows.len(), 4);
        assert_eq!(dataset.sequences(), vec![vec![0, 1], vec![2, 3]]);
        for name in ["true_distance_m", "orientation", "tilt_image_deg", "tilt_toward_deg", "seed", "true_u", "axis_y"]
        {
            assert!(dataset.headers.iter().any(|h| h == name), "{name}");
        }
        let row = &dataset.rows[0];
        assert_eq!(dataset.column(row, "orientation"), Some("vertical"));
        assert_eq!(dataset.column(row, "true_distance_m"), Some("1.2"));
        assert_eq!(row.diameter_mm, Some(26.0));
        // The depth at the click reads the pipe (or nothing), never the wall.
        let depth = dataset.depth(row).unwrap();
        let (u, v) = row.pixel.unwrap();
        let z = depth.get(u.round() as u32, v.round() as u32) as f64;
        assert!(z == 0.0 || (z - 1.2).abs() < 0.08, "{z}");
        // Same seed, same bytes.
        for r in &dataset.rows {
            for file in [&r.color, &r.depth] {
                assert_eq!(std::fs::read(a.path().join(file)).unwrap(), std::fs::read(b.path().join(file)).unwrap());
            }
        }
        assert_eq!(
            std::fs::read(a.path().join("frames.csv")).unwrap(),
            std::fs::read(b.path().join("frames.csv")).unwrap()
        );
        // Frames of one measurement share the placement but not the noise.
        assert_ne!(dataset.depth(&dataset.rows[1]).unwrap(), depth);
    }

    /// Shortest distance between the segments `a0-a1` and `b0-b1` (sampled finely enough for
    /// parallel segments, where every point of the overlap is nearest).
    fn segment_distance(a0: Point3<f64>, a1: Point3<f64>, b0: Point3<f64>, b1: Point3<f64>) -> f64 {
        let n = 400;
        let mut best = f64::INFINITY;
        for i in 0..=n {
            let p = a0 + (a1 - a0) * (i as f64 / n as f64);
            let d = b1 - b0;
            let t = ((p - b0).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            best = best.min((p - (b0 + d * t)).norm());
        }
        best
    }

    #[test]
    fn the_second_pipe_keeps_out_of_the_sphere_but_near_it_in_the_image() {
        let sensor = SensorConfig::default();
        let camera = sensor.camera_model();
        let mut near_in_image = 0;
        let mut total = 0;
        let mut corners = 0;
        for orientation in [Orientation::Horizontal, Orientation::Vertical] {
            let mut protocol = small(orientation);
            protocol.measurements_per_cell = 10;
            for p in protocol.placements(&camera, 3).unwrap() {
                let c = p.clutter.as_ref().expect("clutter is on by default");
                let half = p.pipe_length_m / 2.0;
                let (a0, a1) = (p.center - p.axis * half, p.center + p.axis * half);
                let (b0, b1) = (c.second_pipe_center - p.axis * half, c.second_pipe_center + p.axis * half);
                let gap = segment_distance(a0, a1, b0, b1) - c.second_pipe_diameter_m / 2.0;
                assert!(gap >= SECOND_PIPE_MIN_GAP_M - 1e-9, "{gap} m");
                assert!((gap - c.second_pipe_gap_m).abs() < 1e-3, "{gap} vs {}", c.second_pipe_gap_m);
                // Behind the measured pipe, in front of the wall and above the floor.
                assert!(
                    c.second_pipe_center.z > p.center.z + 0.15 && c.second_pipe_center.z < p.wall_distance_m() - 0.05
                );
                assert!(
                    c.second_pipe_center.y + half * p.axis.y.abs() + c.second_pipe_diameter_m / 2.0 < p.camera_height_m
                );
                // Its nearer edge inside the pixel window of the 160 mm sphere around the click.
                let (u2, v2) = camera.project(&c.second_pipe_center).unwrap();
                let offset = (u2 - p.true_click.0).hypot(v2 - p.true_click.1);
                let edge = offset - camera.fx * c.second_pipe_diameter_m / 2.0 / c.second_pipe_center.z;
                let window = camera.fx * 0.08 / p.distance_m;
                near_in_image += usize::from(edge < window);
                total += 1;
                corners += usize::from(c.corner_angle_rad > 0.0);
            }
        }
        assert!(near_in_image * 2 > total, "{near_in_image} of {total}");
        assert!(corners * 10 > total * 8, "{corners} of {total} corners");
    }

    #[test]
    fn the_scene_shows_the_second_pipe_and_the_wall_corner() {
        let sensor = SensorConfig::default();
        let camera = sensor.camera_model();
        let protocol = small(Orientation::Horizontal);
        let p = protocol
            .placements(&camera, 4)
            .unwrap()
            .into_iter()
            .find(|p| p.clutter.as_ref().is_some_and(|c| c.corner_angle_rad > 0.0))
            .unwrap();
        let c = p.clutter.as_ref().unwrap();
        let scene = p.scene().unwrap();
        assert_eq!(scene.primitives.len(), 5);
        let traced = trace(&scene, &sensor).unwrap();
        let (u2, v2) = camera.project(&c.second_pipe_center).unwrap();
        assert_eq!(traced.primitive_at(u2.round() as u32, v2.round() as u32), Some(3), "second pipe at ({u2}, {v2})");
        // Across the corner's column (a vertical edge images as a column) the wall changes from
        // the main to the side wall: on a row 80 px from the click, away from the second pipe.
        let v = if v2 > p.true_click.1 { p.true_click.1 - 80.0 } else { p.true_click.1 + 80.0 }.round() as u32;
        let (beyond, inside) = if c.corner_u < p.true_click.0 { (-8.0, 8.0) } else { (8.0, -8.0) };
        let at = |du: f64| traced.primitive_at((c.corner_u + du).round() as u32, v);
        assert_eq!((at(inside), at(beyond)), (Some(1), Some(4)), "corner at {}", c.corner_u);
        // The walls meet: the same depth on both sides of the edge, within a depth-edge jump.
        let z = |du: f64| traced.true_depth((c.corner_u + du).round() as u32, v).unwrap();
        assert!((z(-1.0) - z(1.0)).abs() < 0.02, "{} vs {}", z(-1.0), z(1.0));
    }

    #[test]
    fn every_kth_frame_fails_and_the_next_is_normal() {
        let sensor = SensorConfig::default();
        let mut protocol = small(Orientation::Horizontal);
        protocol.diameters_m = vec![0.032];
        protocol.distances_m = vec![1.1];
        protocol.measurements_per_cell = 2;
        protocol.frames_per_measurement = 5;
        protocol.depth_failure_every = Some(3);
        protocol.lighting = LightingPreset::Dim;
        let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
        write_dataset(&protocol, &sensor, 5, a.path(), &|_, _| {}).unwrap();
        write_dataset(&protocol, &sensor, 5, b.path(), &|_, _| {}).unwrap();
        let dataset = Dataset::open(a.path()).unwrap();
        let failed: Vec<usize> = (0..dataset.rows.len())
            .filter(|&i| dataset.column(&dataset.rows[i], "depth_failed") == Some("1"))
            .collect();
        assert_eq!(failed, vec![2, 5, 8]);
        let pixels = 640.0 * 480.0;
        for (i, row) in dataset.rows.iter().enumerate() {
            let valid = dataset.depth(row).unwrap().valid_count() as f64 / pixels;
            if failed.contains(&i) {
                assert!(valid < 0.01 && valid > 0.0, "frame {i}: {valid}");
            } else {
                assert!(valid > 0.9, "frame {i}: {valid}");
            }
            assert_eq!(dataset.column(row, "lighting"), Some("dim"));
            assert_eq!(dataset.column(row, "clutter"), Some("1"));
        }
        // Same seed, same bytes, failed frames included.
        for r in &dataset.rows {
            for file in [&r.color, &r.depth] {
                assert_eq!(std::fs::read(a.path().join(file)).unwrap(), std::fs::read(b.path().join(file)).unwrap());
            }
        }
        protocol.depth_failure_every = Some(0);
        assert!(protocol.validate().unwrap_err().to_string().contains("at least 1 frame"));
    }
}
