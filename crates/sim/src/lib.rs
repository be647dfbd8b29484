//! The simulated world, and only the world: scenes of primitives ray-cast into Xtion-like
//! colour + depth frames, the paper's measurement protocol written as dataset folders, ladder
//! scenes, the simulated robot executing commands (slipping wheels, lagging servos), the judge
//! of a hook and the trials' summary. The robot's own logic is `rung-hook`'s: a trial is the
//! world, a simulated robot answering the robot's mission, and the judge.
//!
//! Frames are in the camera's optical frame (REP-103: x right, y down, z forward); depth is z in
//! metres, 0 = no reading. Every sensor effect is a named parameter of [`SensorConfig`]
//! (`config/sensor.toml`).
//!
//! ```
//! use nalgebra::{Point3, Vector3};
//! use rung_sim::{trace, Material, Scene, SensorConfig, Shape};
//! let mut scene = Scene::new(Scene::level_camera_pose(1.0));
//! scene.add(Shape::plane(Point3::new(2.0, 0.0, 0.0), -Vector3::x()).unwrap(), Material::matte([0.8; 3]));
//! // A 32 mm pipe, 1 m long, across the view 1.2 m ahead at the camera's height.
//! scene.add(Shape::pipe(Point3::new(1.2, 0.0, 1.0), Vector3::y(), 0.032, 1.0).unwrap(), Material::pvc([0.5; 3]));
//! let traced = trace(&scene, &SensorConfig::default()).unwrap();
//! assert_eq!(traced.primitive_at(320, 240), Some(1));
//! let frames: Vec<_> = (0..5).map(|k| traced.sense(42, k)).collect();
//! assert_ne!(frames[0].depth, frames[1].depth); // fresh noise per frame
//! ```

mod config;
mod depth_model;
mod error;
mod faults;
mod filter;
mod judge;
mod ladder;
mod noise_report;
mod presets;
mod primitive;
mod ray;
mod render;
mod robot;
mod robot_body;
mod scene;
mod seed;
mod shading;
mod speckle;
mod stepped;
mod trial;
mod trial_summary;
mod true_camera;
mod world;

pub use config::{CameraConfig, ColorConfig, DepthConfig, DepthModel, ProjectorSide, SensorConfig, SpeckleConfig};
pub use depth_model::{grazing_dropout_probability, return_read_probability};
pub use error::SimError;
pub use faults::{FaultConfig, FaultGroup, FaultPreset, FaultSizes, TrialFaults};
pub use judge::{
    Failure, FailureReason, HookFigures, Judge, JudgeCriteria, Verdict, BASE_CHECK_STEP_M, JOINT_CHECK_STEP_RAD,
};
pub use ladder::{
    mast_camera_pose, write_ladder_dataset, DistractorTruth, LadderProtocol, LadderScene, LadderSummary, LadderTruth,
    RungTruth, Surface, LADDER_COLUMNS, URDF_CAMERA_HEIGHT_M, URDF_CAMERA_PITCH_DOWN_RAD, VISIBLE_BORDER_PX,
};
pub use noise_report::{noise_report, NoiseReportRow, PAPER_REPEATABILITY};
pub use presets::{
    write_dataset, Clutter, DatasetSummary, Orientation, Placement, Preset, Protocol, SECOND_PIPE_MIN_GAP_M,
};
pub use primitive::{Primitive, Shape};
pub use ray::{Hit, Ray};
pub use render::{render, trace, Frame, Trace};
pub use robot::{path_pose_at, MotionConfig, MotionSample, SimRobot};
pub use robot_body::RobotBody;
pub use scene::Scene;
pub use shading::{Light, Lighting, LightingPreset, Material};
pub use stepped::{MotionStepper, StepOutcome};
pub use trial::{
    BudgetConfig, ClawLookOutcome, ClawViewOutcome, Evidence, LadderConfig, Simulator, StageTimes, StartConfig,
    TargetTruth, TrialConfig, TrialOutcome, TrialRunner,
};
pub use trial_summary::{wilson_interval, DiameterBin, ErrorStats, SurfaceStats, TrialSummary};
pub use true_camera::{LensWarp, TrueCamera};
pub use world::{RungGeometry, TrialWorld};
