//! Ladder scenes for automatic rung detection (issue 5): a ladder of PVC rungs between two side
//! rails, upright or leaning, against a wall on a floor, among distractors (a vertical pipe, a
//! handrail at an angle, boxes, a table), seen by the robot's mast camera.
//!
//! World frame: z up, the robot at the origin facing +x; the camera stands about 1.0 m above the
//! floor pitched down about 0.2 rad (`urdf/rung_robot.urdf`, `camera_color_optical_frame`), with
//! a small random offset, heading, pitch and roll. The ladder's foot line is 0.8 to 1.6 m ahead.
//!
//! Each frame's ground truth goes in a sidecar `<stem>_truth.toml` ([`LadderTruth`]): per rung
//! its axis end points (the visible part between the rails' inner faces), centre, diameter and
//! visible pixel count, all in the camera's optical frame (REP-103), and the distractors. A rung
//! is **visible** when at least [`LadderProtocol::visible_min_pixels`] of its pixels are seen,
//! the centre of its axis images inside the frame on the rung itself (not occluded), at least
//! [`VISIBLE_BORDER_PX`] from the top and bottom, and the point-count sphere's strip of it (the
//! axis within 80 mm of the centre) images inside the frame: its diameter can be measured.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Isometry3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use rung_rgbd::{CameraModel, Dataset};

use crate::seed::{row_rng, Stream};
use crate::{trace, Material, Scene, SensorConfig, Shape, SimError};

/// A visible rung's centre images at least this far from the image's top and bottom.
pub const VISIBLE_BORDER_PX: f64 = 16.0;
/// Half the point-count sphere (160 mm): a visible rung's axis this far either side of its
/// centre images inside the frame.
const VISIBLE_STRIP_HALF_M: f64 = 0.08;

/// The random stream row of ladder placements (the paper's protocol uses row 0).
const LADDER_ROW: u64 = 0x1add;
/// The random row of the wall clutter (`LadderProtocol::wall_clutter`).
const CLUTTER_ROW: u64 = 0xc1a7;
/// The random row of the second ladder (`LadderProtocol::second_ladder_fraction`).
const SECOND_LADDER_ROW: u64 = 0x2add;
/// The random row of the ladders' surfaces (`LadderProtocol::dark_or_shiny_fraction`).
const SURFACE_ROW: u64 = 0x5afe;
/// The camera's pitch in `urdf/rung_robot.urdf` (`camera_joint`, rpy 0 0.2 0), radians.
pub const URDF_CAMERA_PITCH_DOWN_RAD: f64 = 0.2;
/// The camera's height above the floor in `urdf/rung_robot.urdf` (mast 0.175 m + 0.825 m).
pub const URDF_CAMERA_HEIGHT_M: f64 = 1.0;

/// The ranges ladder scenes are drawn from (uniform unless stated).
#[derive(Debug, Clone, PartialEq)]
pub struct LadderProtocol {
    /// Frames (scenes) drawn.
    pub frames: usize,
    /// Horizontal distance from the camera to the ladder's foot line.
    pub distance_m: (f64, f64),
    /// The ladder's lateral offset from the camera's line of sight, within +- this.
    pub lateral_m: f64,
    /// The robot's heading relative to the ladder's normal, within +- this.
    pub heading_deg: f64,
    /// The camera's height above the floor (m).
    pub camera_height_m: (f64, f64),
    /// The camera's pitch below the horizontal (deg; negative looks up).
    pub camera_pitch_down_deg: (f64, f64),
    /// Camera roll about its forward axis, within +- this.
    pub camera_roll_deg: f64,
    /// The ladder's number of rungs.
    pub rungs: (usize, usize),
    /// The rungs' diameter (m), one per ladder.
    pub rung_diameter_m: (f64, f64),
    /// Spacing of the rungs along the rails.
    pub rung_spacing_m: (f64, f64),
    /// Height of the lowest rung's axis above the floor.
    pub lowest_rung_m: (f64, f64),
    /// Distance between the rails' centre lines.
    pub ladder_width_m: (f64, f64),
    /// The share of ladders that lean (the rest stand upright), and how far they lean.
    pub leaning_fraction: f64,
    /// A leaning ladder's angle from the vertical (deg).
    pub lean_deg: (f64, f64),
    /// A rung must show this many pixels (and its centre) to be visible.
    pub visible_min_pixels: usize,
    /// Every distractor stands at least this much farther aside from the rails (m): 0 for the
    /// detection scenes; trials keep the base's corridor clear of what its camera cannot see.
    pub distractor_clearance_m: f64,
    /// The wall stands at least this far behind every rung (m); a leaning ladder rests on it
    /// with its rails' tops either way.
    pub rung_wall_clearance_m: f64,
    /// Cables along the wall and shelves on it beside the ladder.
    pub wall_clutter: bool,
    /// The share of scenes with a second ladder beside the first, resting on the same wall.
    pub second_ladder_fraction: f64,
    /// The share of ladders whose rails and rungs are dark (black rubber or paint) or shiny
    /// (polished metal), half each: surfaces where a structured-light sensor loses depth.
    pub dark_or_shiny_fraction: f64,
    /// Whether `frames.csv` gets the camera's true mounting (height, pitch, roll) per frame.
    pub record_mounting: bool,
}

impl Default for LadderProtocol {
    /// The issue's ranges: 3-8 rungs of 18-48 mm, 0.25-0.35 m apart, the lowest at 0.2 m or
    /// more, upright or leaning up to 15 deg; the camera as on the robot's mast, 0.8-1.6 m from
    /// the ladder, +-0.3 m laterally, heading +-10 deg.
    fn default() -> Self {
        LadderProtocol {
            frames: 100,
            distance_m: (0.8, 1.6),
            lateral_m: 0.3,
            heading_deg: 10.0,
            camera_height_m: (URDF_CAMERA_HEIGHT_M - 0.02, URDF_CAMERA_HEIGHT_M + 0.02),
            camera_pitch_down_deg: (
                URDF_CAMERA_PITCH_DOWN_RAD.to_degrees() - 1.0,
                URDF_CAMERA_PITCH_DOWN_RAD.to_degrees() + 1.0,
            ),
            camera_roll_deg: 1.0,
            rungs: (3, 8),
            rung_diameter_m: (0.018, 0.048),
            rung_spacing_m: (0.25, 0.35),
            lowest_rung_m: (0.2, 0.35),
            ladder_width_m: (0.35, 0.5),
            leaning_fraction: 0.6,
            lean_deg: (3.0, 15.0),
            visible_min_pixels: 150,
            distractor_clearance_m: 0.0,
            rung_wall_clearance_m: 0.15,
            wall_clutter: false,
            second_ladder_fraction: 0.0,
            dark_or_shiny_fraction: 0.0,
            record_mounting: true,
        }
    }
}

impl LadderProtocol {
    /// The scenes of the world rather than of the robot's own mast: cameras 0.5-1.2 m high
    /// pitched from 15 deg up to 20 deg down and rolled up to 2 deg, leaning ladders resting on
    /// the wall (their top rungs centimetres from it), cables along the wall and shelves
    /// beside the ladder, a second ladder beside the first in 30 % of the scenes, dark or shiny
    /// ladders in 30 %, and no mounting in `frames.csv`: the detector must find it.
    pub fn world() -> LadderProtocol {
        LadderProtocol {
            camera_height_m: (0.5, 1.2),
            camera_pitch_down_deg: (-15.0, 20.0),
            camera_roll_deg: 2.0,
            lean_deg: (5.0, 15.0),
            rung_wall_clearance_m: 0.0,
            wall_clutter: true,
            second_ladder_fraction: 0.3,
            dark_or_shiny_fraction: 0.3,
            record_mounting: false,
            ..LadderProtocol::default()
        }
    }
}

impl LadderProtocol {
    /// Checks every range; the error names the value and what to give instead.
    pub fn validate(&self) -> Result<(), SimError> {
        let fail = |what: &str, value: String, expected: &str| {
            Err(SimError::InvalidProtocol { what: what.into(), value, expected: expected.into() })
        };
        if self.frames == 0 || self.frames > 1_000_000 {
            return fail("the ladder frame count", self.frames.to_string(), "give 1 to 1000000 frames");
        }
        let ranges = [
            ("ladder distance", self.distance_m, 0.3, 5.0),
            ("camera height", self.camera_height_m, 0.2, 3.0),
            ("camera pitch", self.camera_pitch_down_deg, -45.0, 60.0),
            ("rung diameter", self.rung_diameter_m, 0.005, 0.1),
            ("rung spacing", self.rung_spacing_m, 0.1, 1.0),
            ("lowest rung height", self.lowest_rung_m, 0.05, 2.0),
            ("ladder width", self.ladder_width_m, 0.2, 1.5),
            ("lean", self.lean_deg, 0.0, 30.0),
        ];
        for (what, (lo, hi), min, max) in ranges {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi && lo >= min && hi <= max) {
                return fail(what, format!("{lo}..{hi}"), &format!("give a range within {min}..{max}"));
            }
        }
        if !(self.rungs.0 >= 1 && self.rungs.0 <= self.rungs.1 && self.rungs.1 <= 30) {
            return fail("rung count", format!("{}..{}", self.rungs.0, self.rungs.1), "give 1 <= min <= max <= 30");
        }
        for (what, fraction) in [
            ("leaning fraction", self.leaning_fraction),
            ("second ladder fraction", self.second_ladder_fraction),
            ("dark or shiny fraction", self.dark_or_shiny_fraction),
        ] {
            if !(0.0..=1.0).contains(&fraction) {
                return fail(what, fraction.to_string(), "give a fraction in [0, 1]");
            }
        }
        for (what, v, max) in [
            ("lateral offset", self.lateral_m, 2.0),
            ("heading", self.heading_deg, 45.0),
            ("roll", self.camera_roll_deg, 20.0),
            ("distractor clearance", self.distractor_clearance_m, 3.0),
            ("rung to wall clearance", self.rung_wall_clearance_m, 2.0),
        ] {
            if !(v.is_finite() && (0.0..=max).contains(&v)) {
                return fail(what, v.to_string(), &format!("give 0 to {max}"));
            }
        }
        Ok(())
    }
}

/// One rung's ground truth, in the camera's optical frame (metres).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RungTruth {
    /// The rung's index from the bottom of its ladder.
    pub index: usize,
    /// Which ladder: 0 the first, 1 the second beside it.
    #[serde(default)]
    pub ladder: usize,
    /// The rung's surface: `plastic` (PVC), `dark` or `shiny` ([`Surface`]).
    #[serde(default = "plastic")]
    pub surface: String,
    /// The rung's diameter (mm).
    pub diameter_mm: f64,
    /// End points of the axis between the rails' inner faces.
    pub end_a_m: [f64; 3],
    /// The other end point.
    pub end_b_m: [f64; 3],
    /// The middle of the axis.
    pub center_m: [f64; 3],
    /// Unit axis direction.
    pub axis: [f64; 3],
    /// Height of the axis above the floor.
    pub height_m: f64,
    /// The gap from the rung's back to the wall behind it, horizontally (m): a ladder leaning
    /// on the wall has its top rungs centimetres from it.
    #[serde(default)]
    pub wall_gap_m: f64,
    /// Where the centre images (may lie outside the image; `[-1, -1]` behind the camera).
    pub center_px: [f64; 2],
    /// Pixels whose centre ray hits this rung first.
    pub visible_pixels: usize,
    /// The centre images inside the frame and the ray to it hits this rung first.
    pub center_visible: bool,
    /// Both end points image inside the frame.
    pub ends_in_view: bool,
    /// At least `visible_min_pixels` pixels, the centre visible and away from the top and
    /// bottom, and the sphere's strip in view (see the module docs).
    pub visible: bool,
}

/// One distractor's ground truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DistractorTruth {
    /// `vertical-pipe`, `handrail`, `box`, `table` or `rail`.
    pub kind: String,
    /// Pixels whose centre ray hits it first.
    pub visible_pixels: usize,
}

/// A ladder frame's ground truth: the sidecar `<stem>_truth.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LadderTruth {
    /// The camera's height above the floor (m).
    pub camera_height_m: f64,
    /// The camera's pitch below the horizontal (deg).
    pub camera_pitch_down_deg: f64,
    /// The camera's roll about its forward axis (deg).
    pub camera_roll_deg: f64,
    /// Horizontal distance from the camera to the ladder's foot line (m).
    pub ladder_distance_m: f64,
    /// The ladder's lean from the vertical (deg; 0 upright).
    pub lean_deg: f64,
    /// A second ladder stands beside the first (its rungs follow the first's in `rungs`).
    #[serde(default)]
    pub second_ladder: bool,
    /// Index (into `rungs`) of the visible rung with the most pixels, whose centre pixel is the
    /// frame's `u,v`.
    pub target: Option<usize>,
    /// Every rung of the scene, seen or not.
    pub rungs: Vec<RungTruth>,
    /// Every distractor of the scene.
    pub distractors: Vec<DistractorTruth>,
}

/// A ladder scene and what it holds.
#[derive(Debug, Clone)]
pub struct LadderScene {
    /// The scene to render.
    pub scene: Scene,
    /// The primitive index of each rung, in the order of `truth.rungs`.
    pub rung_primitives: Vec<usize>,
    /// The primitive indices of each distractor, in the order of `truth.distractors`.
    pub distractor_primitives: Vec<Vec<usize>>,
    /// Truth before the pixel counts (filled by [`LadderScene::count_pixels`]).
    pub truth: LadderTruth,
}

const PIPE_COLOURS: [[f64; 3]; 5] =
    [[0.40, 0.42, 0.45], [0.60, 0.61, 0.62], [0.80, 0.80, 0.78], [0.78, 0.36, 0.10], [0.18, 0.32, 0.62]];
const WALL_COLOURS: [[f64; 3]; 4] = [[0.78, 0.75, 0.68], [0.62, 0.64, 0.66], [0.86, 0.85, 0.82], [0.55, 0.50, 0.44]];
const FLOOR_COLOURS: [[f64; 3]; 3] = [[0.35, 0.33, 0.30], [0.50, 0.45, 0.38], [0.24, 0.25, 0.27]];
const THING_COLOURS: [[f64; 3]; 4] = [[0.55, 0.40, 0.25], [0.30, 0.30, 0.32], [0.70, 0.68, 0.60], [0.45, 0.20, 0.18]];

/// Dark surfaces: black rubber and carbon-black paint reflect 2-5 % in the near infrared.
const DARK_COLOURS: [[f64; 3]; 3] = [[0.02, 0.02, 0.022], [0.035, 0.033, 0.03], [0.05, 0.045, 0.04]];
/// Polished metal's diffuse part (stainless steel, chrome, polished aluminium): little light
/// leaves it but in the mirror direction.
const METAL_COLOURS: [[f64; 3]; 3] = [[0.015, 0.015, 0.017], [0.025, 0.025, 0.024], [0.04, 0.04, 0.04]];

fn plastic() -> String {
    Surface::Plastic.name().to_string()
}

/// What a ladder's rails and rungs are made of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// PVC or painted wood, with a soft sheen.
    Plastic,
    /// Black rubber or paint: little light returns to the sensor from far or oblique parts.
    Dark([f64; 3]),
    /// Polished metal: a dark diffuse part and a narrow, bright mirror highlight.
    Shiny([f64; 3]),
}

impl Surface {
    /// The name the truth gives: `plastic`, `dark` or `shiny`.
    pub fn name(self) -> &'static str {
        match self {
            Surface::Plastic => "plastic",
            Surface::Dark(_) => "dark",
            Surface::Shiny(_) => "shiny",
        }
    }

    /// The material of a part whose plastic colour would be `colour`.
    fn material(self, colour: [f64; 3]) -> Material {
        match self {
            Surface::Plastic => Material::pvc(colour),
            Surface::Dark(albedo) => Material::matte(albedo),
            Surface::Shiny(albedo) => Material::polished_metal(albedo),
        }
    }
}

/// One ladder's random shape, drawn before it is placed.
struct LadderDraw {
    lean_deg: f64,
    width: f64,
    rung_count: usize,
    diameter: f64,
    spacing: f64,
    lowest: f64,
    pipe_rails: bool,
    rail_depth: f64,
    rail_width: f64,
    rail_length: f64,
    rail_colour: [f64; 3],
    rung_colour: [f64; 3],
}

/// A placed ladder's primitives and its rungs' truth.
struct PlacedLadder {
    rails: Vec<usize>,
    rung_primitives: Vec<usize>,
    rungs: Vec<RungTruth>,
    /// Each rung's axis' world x (its gap to the wall follows once the wall stands).
    rung_world_x: Vec<f64>,
}

impl LadderDraw {
    fn draw(d: &mut Draw, protocol: &LadderProtocol) -> LadderDraw {
        let lean_deg = if d.chance(protocol.leaning_fraction) { d.uniform(protocol.lean_deg) } else { 0.0 };
        let width = d.uniform(protocol.ladder_width_m);
        let rung_count = d.rng.random_range(protocol.rungs.0..=protocol.rungs.1);
        let diameter = d.uniform(protocol.rung_diameter_m);
        let spacing = d.uniform(protocol.rung_spacing_m);
        let lowest = d.uniform(protocol.lowest_rung_m);
        let pipe_rails = d.chance(0.4);
        let (rail_depth, rail_width) = if pipe_rails {
            (d.uniform((0.035, 0.05)), 0.0)
        } else {
            (d.uniform((0.05, 0.08)), d.uniform((0.025, 0.04)))
        };
        let rail_width = if pipe_rails { rail_depth } else { rail_width };
        let s_top_rung = lowest / lean_deg.to_radians().cos() + spacing * (rung_count - 1) as f64;
        let rail_length = s_top_rung + d.uniform((0.2, 0.5));
        let rail_colour = d.pick(&PIPE_COLOURS);
        let rung_colour = d.pick(&PIPE_COLOURS);
        LadderDraw {
            lean_deg,
            width,
            rung_count,
            diameter,
            spacing,
            lowest,
            pipe_rails,
            rail_depth,
            rail_width,
            rail_length,
            rail_colour,
            rung_colour,
        }
    }

    /// The rails' direction from the foot (leaning back toward +x).
    fn up(&self) -> Vector3<f64> {
        let lean = self.lean_deg.to_radians();
        Vector3::new(lean.sin(), 0.0, lean.cos())
    }

    /// How far along the rails rung `k` is.
    fn rung_along(&self, k: usize) -> f64 {
        self.lowest / self.lean_deg.to_radians().cos() + self.spacing * k as f64
    }

    /// The top rung's axis' x ahead of the foot.
    fn top_rung_x(&self) -> f64 {
        self.rung_along(self.rung_count - 1) * self.lean_deg.to_radians().sin()
    }

    /// Adds the rails and rungs with their feet about `foot`.
    fn place(
        &self,
        scene: &mut Scene,
        foot: Point3<f64>,
        ladder: usize,
        surface: Surface,
        world_to_optical: &Isometry3<f64>,
    ) -> Result<PlacedLadder, SimError> {
        let up = self.up();
        let mut rails = Vec::new();
        for side in [-1.0, 1.0] {
            let centre = foot + Vector3::new(0.0, side * self.width / 2.0, 0.0) + up * (self.rail_length / 2.0);
            let shape = if self.pipe_rails {
                Shape::pipe(centre, up, self.rail_depth, self.rail_length)?
            } else {
                let rotation = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), self.lean_deg.to_radians());
                Shape::cuboid(
                    Isometry3::from_parts(Translation3::from(centre.coords), rotation),
                    Vector3::new(self.rail_depth, self.rail_width, self.rail_length),
                )?
            };
            rails.push(scene.add(shape, surface.material(self.rail_colour)));
        }
        let mut placed =
            PlacedLadder { rails, rung_primitives: Vec::new(), rungs: Vec::new(), rung_world_x: Vec::new() };
        for k in 0..self.rung_count {
            let centre = foot + up * self.rung_along(k);
            let shape = Shape::pipe(centre, Vector3::y(), self.diameter, self.width)?;
            placed.rung_primitives.push(scene.add(shape, surface.material(self.rung_colour)));
            let half_visible = self.width / 2.0 - self.rail_width / 2.0;
            let a = world_to_optical * (centre - Vector3::y() * half_visible);
            let b = world_to_optical * (centre + Vector3::y() * half_visible);
            let c = world_to_optical * centre;
            placed.rung_world_x.push(centre.x);
            placed.rungs.push(RungTruth {
                index: k,
                ladder,
                surface: surface.name().to_string(),
                diameter_mm: self.diameter * 1e3,
                end_a_m: a.coords.into(),
                end_b_m: b.coords.into(),
                center_m: c.coords.into(),
                axis: (b - a).normalize().into(),
                height_m: centre.z,
                wall_gap_m: 0.0,
                center_px: [-1.0; 2],
                visible_pixels: 0,
                center_visible: false,
                ends_in_view: false,
                visible: false,
            });
        }
        Ok(placed)
    }
}

/// The camera's optical frame in the world: at `position`, heading `heading` about world z,
/// pitched down by `pitch_down`, rolled by `roll` about its forward axis (radians).
///
/// ```
/// use nalgebra::{Point3, Vector3};
/// let pose = rung_sim::mast_camera_pose(Point3::new(0.0, 0.0, 1.0), 0.0, 0.2, 0.0);
/// // The optical axis points forward and 0.2 rad down.
/// let z = pose * Vector3::z();
/// assert!((z - Vector3::new(0.2f64.cos(), 0.0, -0.2f64.sin())).norm() < 1e-12);
/// ```
pub fn mast_camera_pose(position: Point3<f64>, heading: f64, pitch_down: f64, roll: f64) -> Isometry3<f64> {
    let level = Scene::level_camera_pose(0.0).rotation;
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), pitch_down)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), roll)
        * level;
    Isometry3::from_parts(Translation3::from(position.coords), rotation)
}

struct Draw {
    rng: ChaCha8Rng,
}

impl Draw {
    fn uniform(&mut self, (lo, hi): (f64, f64)) -> f64 {
        if hi > lo {
            self.rng.random_range(lo..hi)
        } else {
            lo
        }
    }
    fn sym(&mut self, half: f64) -> f64 {
        self.uniform((-half, half))
    }
    fn chance(&mut self, p: f64) -> bool {
        self.rng.random_bool(p.clamp(0.0, 1.0))
    }
    fn pick(&mut self, palette: &[[f64; 3]]) -> [f64; 3] {
        palette[self.rng.random_range(0..palette.len())]
    }
    fn sign(&mut self) -> f64 {
        if self.chance(0.5) {
            1.0
        } else {
            -1.0
        }
    }
    /// A ladder's surface: dark or shiny (half each) with probability `fraction`, else plastic.
    fn surface(&mut self, fraction: f64) -> Surface {
        if !self.chance(fraction) {
            Surface::Plastic
        } else if self.chance(0.5) {
            Surface::Dark(self.pick(&DARK_COLOURS))
        } else {
            Surface::Shiny(self.pick(&METAL_COLOURS))
        }
    }
}

impl LadderScene {
    /// Frame `index` of the ladder protocol under `seed` (deterministic).
    ///
    /// ```
    /// use rung_sim::{LadderProtocol, LadderScene};
    /// let s = LadderScene::generate(&LadderProtocol::default(), 7, 0).unwrap();
    /// assert!((3..=8).contains(&s.truth.rungs.len()));
    /// assert!(s.truth.rungs.iter().all(|r| r.height_m >= 0.2 && (18.0..=48.0).contains(&r.diameter_mm)));
    /// ```
    pub fn generate(protocol: &LadderProtocol, seed: u64, index: usize) -> Result<LadderScene, SimError> {
        protocol.validate()?;
        let mut d = Draw { rng: row_rng(seed, index as u64, Stream::Placement, LADDER_ROW) };
        let camera_height = d.uniform(protocol.camera_height_m);
        let pitch_down_deg = d.uniform(protocol.camera_pitch_down_deg);
        let roll_deg = d.sym(protocol.camera_roll_deg);
        let heading = d.sym(protocol.heading_deg).to_radians();
        let distance = d.uniform(protocol.distance_m);
        let lateral = d.sym(protocol.lateral_m);
        let pose = mast_camera_pose(
            Point3::new(0.0, 0.0, camera_height),
            heading,
            pitch_down_deg.to_radians(),
            roll_deg.to_radians(),
        );
        let mut scene = Scene::new(pose);

        // The ladder: rails leaning back (toward +x) by `lean`, rungs along world y.
        let first = LadderDraw::draw(&mut d, protocol);
        let (lean_deg, lean, width, rail_width) =
            (first.lean_deg, first.lean_deg.to_radians(), first.width, first.rail_width);
        let foot = Point3::new(distance, lateral, 0.0);
        let world_to_optical = pose.inverse();
        let mut distractors: Vec<(String, Vec<usize>)> = Vec::new();
        let mut surfaces = Draw { rng: row_rng(seed, index as u64, Stream::Placement, SURFACE_ROW) };
        let placed =
            first.place(&mut scene, foot, 0, surfaces.surface(protocol.dark_or_shiny_fraction), &world_to_optical)?;
        distractors.push(("rail".into(), placed.rails));
        let (mut rungs, mut rung_primitives, mut rung_world_x) =
            (placed.rungs, placed.rung_primitives, placed.rung_world_x);

        // The wall: touching the rails' top when leaning, never nearer than the clearance behind
        // a rung.
        let top_touch = foot.x + first.rail_length * lean.sin() + first.rail_depth / 2.0;
        let rung_clear = foot.x + first.top_rung_x() + first.diameter / 2.0 + protocol.rung_wall_clearance_m;
        let wall_x = if lean_deg > 0.0 { top_touch.max(rung_clear) } else { rung_clear + d.uniform((0.0, 0.35)) };
        scene.add(Shape::plane(Point3::new(wall_x, 0.0, 0.0), -Vector3::x())?, Material::matte(d.pick(&WALL_COLOURS)));
        scene.add(Shape::plane(Point3::origin(), Vector3::z())?, Material::matte(d.pick(&FLOOR_COLOURS)));

        // A second ladder beside the first, resting on the same wall (its own stream, so that the
        // rest of a scene stays as it was); the distractors on its side stand beyond it.
        let mut beyond_second = (0.0, 0.0);
        let mut second_ladder = false;
        let mut s = Draw { rng: row_rng(seed, index as u64, Stream::Placement, SECOND_LADDER_ROW) };
        if s.chance(protocol.second_ladder_fraction) {
            let side = s.sign();
            let gap = s.uniform((0.2, 0.6));
            let other = LadderDraw::draw(&mut s, protocol);
            let y =
                lateral + side * (width / 2.0 + rail_width / 2.0 + gap + other.rail_width / 2.0 + other.width / 2.0);
            let lean2 = other.lean_deg.to_radians();
            let x = if other.lean_deg > 0.0 {
                wall_x - other.rail_length * lean2.sin() - other.rail_depth / 2.0
            } else {
                wall_x - other.diameter / 2.0 - protocol.rung_wall_clearance_m - s.uniform((0.0, 0.3))
            };
            let foot2 = Point3::new(
                x.min(wall_x - other.top_rung_x() - other.diameter / 2.0 - protocol.rung_wall_clearance_m),
                y,
                0.0,
            );
            if foot2.x > 0.5 {
                let placed = other.place(
                    &mut scene,
                    foot2,
                    1,
                    surfaces.surface(protocol.dark_or_shiny_fraction),
                    &world_to_optical,
                )?;
                distractors.push(("rail".into(), placed.rails));
                rungs.extend(placed.rungs);
                rung_primitives.extend(placed.rung_primitives);
                rung_world_x.extend(placed.rung_world_x);
                beyond_second = (side, gap + other.width + other.rail_width);
                second_ladder = true;
            }
        }
        for (r, x) in rungs.iter_mut().zip(&rung_world_x) {
            r.wall_gap_m = wall_x - x - r.diameter_mm * 0.5e-3;
        }

        // Distractors beside the ladder, one side or the other.
        let (second_side, second_extent) = beyond_second;
        let past_second = |side: f64| if side == second_side { second_extent } else { 0.0 };
        let beside = |d: &mut Draw, clearance: f64| {
            let side = d.sign();
            let reach =
                width / 2.0 + rail_width / 2.0 + protocol.distractor_clearance_m + clearance + past_second(side);
            (side, lateral + side * reach)
        };
        if d.chance(0.75) {
            let dia = d.uniform((0.02, 0.06));
            let (_, y) = {
                let c = d.uniform((0.08, 0.3));
                beside(&mut d, c)
            };
            let x = wall_x - d.uniform((0.03, 0.25)) - dia / 2.0;
            let id = scene.add(
                Shape::pipe(Point3::new(x, y, 1.25), Vector3::z(), dia, 2.5)?,
                Material::pvc(d.pick(&PIPE_COLOURS)),
            );
            distractors.push(("vertical-pipe".into(), vec![id]));
        }
        if d.chance(0.75) {
            let angle = d.uniform((30.0, 45.0)).to_radians();
            let length = d.uniform((1.0, 1.6));
            let dia = d.uniform((0.035, 0.05));
            let half_y = 0.5 * length * angle.cos();
            let (side, y) = {
                let c = d.uniform((0.05, 0.25)) + 0.6 * half_y;
                beside(&mut d, c)
            };
            let x = wall_x - d.uniform((0.05, 0.3));
            let z = d.uniform((0.6, 1.1));
            let dir = Vector3::new(d.sym(0.15), side * angle.cos(), angle.sin());
            let id =
                scene.add(Shape::pipe(Point3::new(x, y, z), dir, dia, length)?, Material::pvc(d.pick(&PIPE_COLOURS)));
            distractors.push(("handrail".into(), vec![id]));
        }
        for _ in 0..2 {
            if !d.chance(0.6) {
                continue;
            }
            let size = Vector3::new(d.uniform((0.2, 0.5)), d.uniform((0.2, 0.5)), d.uniform((0.15, 0.5)));
            let (_, y) = {
                let c = d.uniform((0.02, 0.3)) + size.y / 2.0;
                beside(&mut d, c)
            };
            let x = d.uniform((foot.x - 0.3, wall_x - size.x / 2.0 - 0.01)).max(0.6);
            let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), d.sym(0.5));
            let pose = Isometry3::from_parts(Translation3::new(x, y, size.z / 2.0), yaw);
            let id = scene.add(Shape::cuboid(pose, size)?, Material::matte(d.pick(&THING_COLOURS)));
            distractors.push(("box".into(), vec![id]));
        }
        if d.chance(0.5) {
            let (tx, ty, top) = (d.uniform((0.5, 0.9)), d.uniform((0.45, 0.7)), d.uniform((0.025, 0.04)));
            let height = d.uniform((0.7, 0.76));
            let (_, y) = {
                let c = d.uniform((0.05, 0.3)) + ty / 2.0;
                beside(&mut d, c)
            };
            let x = d.uniform((foot.x - 0.2, foot.x + 0.3)).max(0.5 + tx / 2.0);
            let yaw = d.sym(15f64.to_radians());
            let rotation = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
            let quat = UnitQuaternion::from_rotation_matrix(&rotation);
            let centre = Point3::new(x, y, height - top / 2.0);
            let colour = d.pick(&THING_COLOURS);
            let mut ids = vec![scene.add(
                Shape::cuboid(
                    Isometry3::from_parts(Translation3::from(centre.coords), quat),
                    Vector3::new(tx, ty, top),
                )?,
                Material::matte(colour),
            )];
            for (sx, sy) in [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)] {
                let offset = rotation * Vector3::new(sx * (tx / 2.0 - 0.04), sy * (ty / 2.0 - 0.04), 0.0);
                let leg = Point3::new(x + offset.x, y + offset.y, (height - top) / 2.0);
                let size = Vector3::new(0.04, 0.04, height - top);
                ids.push(scene.add(
                    Shape::cuboid(Isometry3::from_parts(Translation3::from(leg.coords), quat), size)?,
                    Material::matte(colour),
                ));
            }
            distractors.push(("table".into(), ids));
        }

        if protocol.wall_clutter {
            // Drawn from a stream of their own, so that the rest of a scene stays as it was.
            let mut c = Draw { rng: row_rng(seed, index as u64, Stream::Placement, CLUTTER_ROW) };
            for _ in 0..c.rng.random_range(1..=3usize) {
                // A cable: 6-12 mm, level, 1-3 cm in front of the wall, across the whole view.
                let dia = c.uniform((0.006, 0.012));
                let x = wall_x - c.uniform((0.01, 0.03)) - dia / 2.0;
                let id = scene.add(
                    Shape::pipe(Point3::new(x, lateral + c.sym(0.5), c.uniform((0.3, 1.6))), Vector3::y(), dia, 3.0)?,
                    Material::pvc(c.pick(&PIPE_COLOURS)),
                );
                distractors.push(("cable".into(), vec![id]));
            }
            if c.chance(0.6) {
                // A shelf on the wall beside the ladder: a board 0.25-0.35 m deep.
                let size = Vector3::new(c.uniform((0.25, 0.35)), c.uniform((0.6, 1.2)), c.uniform((0.018, 0.03)));
                let side = c.sign();
                let reach = width / 2.0 + rail_width / 2.0 + c.uniform((0.1, 0.3)) + size.y / 2.0 + past_second(side);
                let y = lateral + side * reach;
                let pose = Isometry3::from_parts(
                    Translation3::new(wall_x - size.x / 2.0, y, c.uniform((0.4, 1.4))),
                    UnitQuaternion::identity(),
                );
                let id = scene.add(Shape::cuboid(pose, size)?, Material::matte(c.pick(&THING_COLOURS)));
                distractors.push(("shelf".into(), vec![id]));
            }
        }

        let (kinds, distractor_primitives): (Vec<String>, Vec<Vec<usize>>) = distractors.into_iter().unzip();
        let truth = LadderTruth {
            camera_height_m: camera_height,
            camera_pitch_down_deg: pitch_down_deg,
            camera_roll_deg: roll_deg,
            ladder_distance_m: distance,
            lean_deg,
            second_ladder,
            target: None,
            rungs,
            distractors: kinds.into_iter().map(|kind| DistractorTruth { kind, visible_pixels: 0 }).collect(),
        };
        Ok(LadderScene { scene, rung_primitives, distractor_primitives, truth })
    }

    /// Fills the truth's pixel counts, visibility and target from a trace of the scene.
    pub fn count_pixels(&mut self, traced: &crate::Trace, visible_min_pixels: usize) {
        let camera = traced.camera().clone();
        let mut counts = vec![0usize; self.scene.primitives.len()];
        for v in 0..camera.height {
            for u in 0..camera.width {
                if let Some(p) = traced.primitive_at(u, v) {
                    counts[p] += 1;
                }
            }
        }
        for (rung, &id) in self.truth.rungs.iter_mut().zip(&self.rung_primitives) {
            rung.visible_pixels = counts[id];
            let project = |p: [f64; 3]| camera.project(&Point3::from(p)).filter(|&(u, v)| camera.contains(u, v));
            rung.ends_in_view = project(rung.end_a_m).is_some() && project(rung.end_b_m).is_some();
            if let Some((u, v)) = camera.project(&Point3::from(rung.center_m)) {
                rung.center_px = [u, v];
                rung.center_visible =
                    camera.pixel_index(u, v).is_some_and(|(pu, pv)| traced.primitive_at(pu, pv) == Some(id));
            }
            let (c, a) = (Vector3::from(rung.center_m), Vector3::from(rung.axis));
            let strip_in_view =
                [-VISIBLE_STRIP_HALF_M, VISIBLE_STRIP_HALF_M].iter().all(|s| project((c + a * *s).into()).is_some());
            let away_from_edges = rung.center_px[1] >= VISIBLE_BORDER_PX
                && rung.center_px[1] <= camera.height as f64 - 1.0 - VISIBLE_BORDER_PX;
            rung.visible =
                rung.center_visible && strip_in_view && away_from_edges && rung.visible_pixels >= visible_min_pixels;
        }
        for (distractor, ids) in self.truth.distractors.iter_mut().zip(&self.distractor_primitives) {
            distractor.visible_pixels = ids.iter().map(|&i| counts[i]).sum();
        }
        self.truth.target = self
            .truth
            .rungs
            .iter()
            .enumerate()
            .filter(|(_, r)| r.visible)
            .max_by_key(|(_, r)| r.visible_pixels)
            .map(|(i, _)| i);
    }
}

/// What [`write_ladder_dataset`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct LadderSummary {
    /// The dataset's folder.
    pub root: PathBuf,
    /// Frames written.
    pub frames: usize,
    /// Rungs over all frames.
    pub rungs: usize,
    /// Visible rungs over all frames.
    pub visible_rungs: usize,
    /// Frames without a visible rung.
    pub frames_without_rung: usize,
}

/// The columns ladder datasets add to `color,depth,u,v`.
pub const LADDER_COLUMNS: [&str; 10] = [
    "diameter_mm",
    "truth",
    "camera_pitch_down_deg",
    "camera_roll_deg",
    "camera_height_m",
    "seed",
    "frame",
    "rungs",
    "visible_rungs",
    "lean_deg",
];

/// Renders `protocol.frames` ladder scenes under `seed` into a dataset folder at `root`: per
/// frame a colour and 16-bit depth PNG and the truth sidecar `<stem>_truth.toml`; `u,v` is the
/// true target rung's centre pixel (the image centre when no rung is visible), `diameter_mm` its
/// diameter, `camera_pitch_down_deg` and `camera_roll_deg` the camera's true mounting.
///
/// ```
/// use rung_sim::{write_ladder_dataset, LadderProtocol, SensorConfig};
/// let dir = tempfile::tempdir().unwrap();
/// let protocol = LadderProtocol { frames: 1, ..Default::default() };
/// let summary = write_ladder_dataset(&protocol, &SensorConfig::default(), 3, dir.path(), &|_, _| {}).unwrap();
/// let dataset = rung_rgbd::Dataset::open(dir.path()).unwrap();
/// assert_eq!(summary.frames, 1);
/// assert_eq!(dataset.column(&dataset.rows[0], "truth"), Some("l00000_truth.toml"));
/// ```
pub fn write_ladder_dataset(
    protocol: &LadderProtocol,
    sensor: &SensorConfig,
    seed: u64,
    root: &Path,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<LadderSummary, SimError> {
    protocol.validate()?;
    sensor.validate("sensor config")?;
    let camera: CameraModel = sensor.camera_model();
    let stale = root.join(rung_rgbd::FRAMES_FILE);
    if stale.exists() {
        std::fs::remove_file(&stale).map_err(|error| SimError::OutputIo { path: stale.clone(), error })?;
    }
    const MOUNTING: [&str; 3] = ["camera_pitch_down_deg", "camera_roll_deg", "camera_height_m"];
    let columns: Vec<&str> =
        LADDER_COLUMNS.iter().copied().filter(|c| protocol.record_mounting || !MOUNTING.contains(c)).collect();
    let mut dataset = Dataset::create(root, camera.clone(), &columns)?;
    let done = AtomicUsize::new(0);
    let rows: Vec<(Vec<(&str, String)>, LadderTruth)> = (0..protocol.frames)
        .into_par_iter()
        .map(|index| {
            let mut ladder = LadderScene::generate(protocol, seed, index)?;
            let traced = trace(&ladder.scene, sensor)?;
            ladder.count_pixels(&traced, protocol.visible_min_pixels);
            let frame = traced.sense(seed, index as u64);
            let stem = format!("l{index:05}");
            let (color, depth) = dataset.write_frame_images(&stem, &frame.color, &frame.depth)?;
            let truth_name = format!("{stem}_truth.toml");
            let truth_path = root.join(&truth_name);
            let text = toml::to_string(&ladder.truth).map_err(|e| SimError::InvalidScene { message: e.to_string() })?;
            std::fs::write(&truth_path, text).map_err(|error| SimError::OutputIo { path: truth_path, error })?;
            let t = &ladder.truth;
            let (u, v, diameter) = match t.target {
                Some(i) => {
                    let r = &t.rungs[i];
                    (r.center_px[0], r.center_px[1], format!("{:.3}", r.diameter_mm))
                }
                None => ((camera.width as f64 - 1.0) / 2.0, (camera.height as f64 - 1.0) / 2.0, String::new()),
            };
            let mut row = vec![
                ("color", color),
                ("depth", depth),
                ("u", format!("{u:.3}")),
                ("v", format!("{v:.3}")),
                ("diameter_mm", diameter),
                ("truth", truth_name),
                ("camera_pitch_down_deg", format!("{:.4}", t.camera_pitch_down_deg)),
                ("camera_roll_deg", format!("{:.4}", t.camera_roll_deg)),
                ("camera_height_m", format!("{:.4}", t.camera_height_m)),
                ("seed", seed.to_string()),
                ("frame", index.to_string()),
                ("rungs", t.rungs.len().to_string()),
                ("visible_rungs", t.rungs.iter().filter(|r| r.visible).count().to_string()),
                ("lean_deg", format!("{:.3}", t.lean_deg)),
            ];
            if !protocol.record_mounting {
                row.retain(|(name, _)| !MOUNTING.contains(name));
            }
            progress(done.fetch_add(1, Ordering::Relaxed) + 1, protocol.frames);
            Ok((row, ladder.truth))
        })
        .collect::<Result<_, SimError>>()?;
    let mut summary = LadderSummary {
        root: root.to_path_buf(),
        frames: protocol.frames,
        rungs: 0,
        visible_rungs: 0,
        frames_without_rung: 0,
    };
    for (row, truth) in rows {
        summary.rungs += truth.rungs.len();
        summary.visible_rungs += truth.rungs.iter().filter(|r| r.visible).count();
        summary.frames_without_rung += usize::from(truth.target.is_none());
        dataset.push(&row)?;
    }
    dataset.write()?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_follow_the_protocol_and_see_their_rungs() {
        let protocol = LadderProtocol::default();
        let sensor = SensorConfig::default();
        let mut visible = 0;
        let mut total = 0;
        for index in 0..6 {
            let mut ladder = LadderScene::generate(&protocol, 11, index).unwrap();
            let t = &ladder.truth;
            assert!((3..=8).contains(&t.rungs.len()) && t.lean_deg <= 15.0);
            for pair in t.rungs.windows(2) {
                let gap = (Vector3::from(pair[1].center_m) - Vector3::from(pair[0].center_m)).norm();
                assert!((0.25..=0.35).contains(&gap), "{gap}");
            }
            for r in &t.rungs {
                // Level in the world: the axis is perpendicular to gravity seen by the camera.
                let down = ladder.scene.camera_pose.inverse() * -Vector3::z();
                assert!(Vector3::from(r.axis).dot(&down).abs() < 1e-9);
            }
            let traced = trace(&ladder.scene, &sensor).unwrap();
            ladder.count_pixels(&traced, protocol.visible_min_pixels);
            total += ladder.truth.rungs.len();
            visible += ladder.truth.rungs.iter().filter(|r| r.visible).count();
            if let Some(i) = ladder.truth.target {
                let r = &ladder.truth.rungs[i];
                let (u, v) = (r.center_px[0].round() as u32, r.center_px[1].round() as u32);
                assert_eq!(traced.primitive_at(u, v), Some(ladder.rung_primitives[i]));
            }
        }
        assert!(visible * 2 > total, "{visible} of {total} rungs visible");
        assert_eq!(
            LadderScene::generate(&protocol, 11, 2).unwrap().truth,
            LadderScene::generate(&protocol, 11, 2).unwrap().truth
        );
    }

    #[test]
    fn world_scenes_hold_a_second_ladder_on_the_wall_and_dark_or_shiny_ladders() {
        let protocol = LadderProtocol::world();
        let (mut seconds, mut surfaces) = (0, std::collections::BTreeSet::new());
        for index in 0..40 {
            let ladder = LadderScene::generate(&protocol, 21, index).unwrap();
            let t = &ladder.truth;
            let first = t.rungs.iter().filter(|r| r.ladder == 0).count();
            assert_eq!(t.second_ladder, first < t.rungs.len(), "frame {index}");
            for r in &t.rungs {
                // Every rung stands in front of the wall, the rungs of the first ladder first.
                assert!(r.wall_gap_m > -1e-9, "frame {index}: a rung {:.3} m into the wall", r.wall_gap_m);
                assert!(r.ladder <= 1 && (r.ladder == 1) == (t.rungs.iter().position(|q| q == r).unwrap() >= first));
                // Its material is what the truth says.
                let m = &ladder.scene.primitives[ladder.rung_primitives[t.rungs.iter().position(|q| q == r).unwrap()]];
                let albedo = m.material.albedo.iter().sum::<f64>() / 3.0;
                match r.surface.as_str() {
                    "plastic" => assert!(albedo > 0.15 && m.material.specular < 1.0),
                    "dark" => assert!(albedo <= 0.05 && m.material.specular == 0.0),
                    "shiny" => assert!(albedo <= 0.05 && m.material.specular > 1.0),
                    other => panic!("surface {other}"),
                }
                surfaces.insert(r.surface.clone());
            }
            // The second ladder stands beside the first, apart by at least the gap drawn.
            if t.second_ladder {
                seconds += 1;
                let centre_y = |which: usize| {
                    let ys: Vec<f64> = t
                        .rungs
                        .iter()
                        .filter(|r| r.ladder == which)
                        .map(|r| (ladder.scene.camera_pose * Point3::from(r.center_m)).y)
                        .collect();
                    ys.iter().sum::<f64>() / ys.len() as f64
                };
                // Half of each ladder's width (0.35 m at least) and a gap of 0.2 m at least.
                assert!((centre_y(0) - centre_y(1)).abs() > 0.55 - 1e-9, "frame {index}");
            }
        }
        assert!((5..=20).contains(&seconds), "{seconds} of 40 with a second ladder");
        assert_eq!(surfaces.len(), 3, "{surfaces:?}");
        // The robot's own scenes are unchanged: one plastic ladder.
        let own = LadderScene::generate(&LadderProtocol::default(), 21, 0).unwrap();
        assert!(!own.truth.second_ladder && own.truth.rungs.iter().all(|r| r.surface == "plastic"));
    }

    #[test]
    fn the_camera_pose_matches_the_urdf_mounting() {
        let pose = mast_camera_pose(Point3::new(0.0, 0.0, 1.0), 0.0, URDF_CAMERA_PITCH_DOWN_RAD, 0.0);
        // Optical x is the robot's right (-y), optical y points down and forward.
        assert!((pose * Vector3::x() - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        let down = pose.inverse() * -Vector3::z();
        assert!((down - Vector3::new(0.0, 0.2f64.cos(), 0.2f64.sin())).norm() < 1e-12);
        let bad = LadderProtocol { rungs: (5, 2), ..Default::default() };
        assert!(bad.validate().unwrap_err().to_string().contains("rung count"));
    }
}
