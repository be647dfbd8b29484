//! What the page shows besides the image, as the JSON the server sends: the mission's phase
//! and progress, the estimate with each method's statistics and the fusion weights, the plan
//! waiting for confirmation, the robot and the rung from above, an outside judge's verdict.
//! Lengths in the JSON are in metres unless the name says mm; angles in radians.

use serde::Serialize;

/// One method's diameters over the frames fused (mm).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MethodView {
    /// Mean diameter (mm).
    pub mean_mm: f64,
    /// Sample standard deviation (mm; 0 for one frame).
    pub std_mm: f64,
    /// Frames with a valid measurement.
    pub frames: usize,
}

/// The rung's estimate as the page shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateView {
    /// The fused diameter (mm).
    pub diameter_mm: f64,
    /// Its standard deviation (mm).
    pub diameter_std_mm: f64,
    /// The centre (m, odom).
    pub centre: [f64; 3],
    /// The centre's standard deviation across the axis (mm).
    pub centre_std_mm: f64,
    /// The range from the camera to the centre (m).
    pub range_m: f64,
    /// Frames fused so far, and how many the measurement takes.
    pub frames: usize,
    /// Frames the measurement takes.
    pub frames_wanted: usize,
    /// The point count.
    pub point: Option<MethodView>,
    /// The image edges.
    pub edge: Option<MethodView>,
    /// eq. 3's weights.
    pub weight_point: f64,
    /// eq. 3's weight of the edges.
    pub weight_edge: f64,
    /// Whether this is the measurement's final estimate (all frames in).
    pub complete: bool,
}

/// A plan waiting for the operator, from above (odom, m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanPreview {
    /// `approach` or `hook`.
    pub motion: &'static str,
    /// The whole motion's duration (s).
    pub total_s: f64,
    /// The base path's poses (x, y).
    pub base_path: Vec<[f64; 2]>,
    /// The base goal (x, y, heading).
    pub goal: [f64; 3],
    /// The claw's pre-insert, insertion and lift positions (x, y).
    pub claw: Vec<[f64; 2]>,
    /// The lateral margin of the claw between the rails (mm).
    pub lateral_margin_mm: f64,
}

/// The robot and the rung from above (odom, m).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopView {
    /// The base (x, y, heading).
    pub robot: [f64; 3],
    /// The estimated rung's axis as a segment (x, y ends), when measured.
    pub rung: Option<[[f64; 2]; 2]>,
    /// The base path driven so far (x, y), decimated.
    pub trail: Vec<[f64; 2]>,
}

/// The robot's motion now.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RobotView {
    /// Forward speed of the base (m/s).
    pub v_m_per_s: f64,
    /// Turn rate of the base (rad/s).
    pub omega_rad_per_s: f64,
    /// Whether a motion is under way.
    pub moving: bool,
}

/// What an outside judge said of the hook (the simulator's judge; none on a robot).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// Whether the hook succeeded by the judge's criteria.
    pub success: bool,
    /// The judge's words.
    pub detail: String,
}

/// Everything the page shows about the mission.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MissionStatus {
    /// `idle`, `measuring`, `waiting for confirmation`, `base path`, `move to pre-insert`,
    /// `insertion`, `lift`, `hooked`, `refused` or `stopped`.
    pub phase: String,
    /// Which motion the phase belongs to (`approach` or `hook`), when one.
    pub motion: Option<&'static str>,
    /// The fraction of the phase done (0 to 1).
    pub progress: f64,
    /// What happened last, in words (a refusal's reason, why the robot stopped).
    pub message: String,
    /// The rung's estimate.
    pub estimate: Option<EstimateView>,
    /// The plan waiting for confirmation.
    pub plan: Option<PlanPreview>,
    /// From above.
    pub top: TopView,
    /// The robot's motion.
    pub robot: RobotView,
    /// The judge's verdict, once given.
    pub verdict: Option<Verdict>,
}
