//! The robot's own logic, the same on a real robot and in simulation: perception of the target
//! rung over frames ([`Perception`]: detection, the paper's diameter fusion, the estimate in
//! `odom` with its uncertainty, carried while the base moves), the planner's obstacles from
//! depth ([`planner_obstacles`]), the hooking mission as events in and commands out
//! ([`Mission`]) and the stack built from config ([`RobotStack`], [`StackConfig`]).
//!
//! It depends on no simulator and no ROS: the simulator's robot and the ROS nodes both drive a
//! [`Mission`] by its [`Event`]s and carry out its [`Command`]s.
//!
//! Frames are REP-105: `odom` with z up and the floor at z = 0; camera frames are optical
//! (REP-103: x right, y down, z forward); SI units.

mod claw_look;
mod config;
mod error;
mod frame;
mod mission;
mod mounting;
mod occupancy;
mod perception;
mod stack;

pub use claw_look::{register_claw, ClawLookSettings, ClawModel, ClawPart, ClawSighting};
pub use config::{HookConfig, MissionConfig, OccupancySettings, PerceptionConfig};
pub use error::HookError;
pub use frame::{RgbdFrame, RobotSnapshot};
pub use mission::{
    ClawLook, ClawView, Command, Ending, Event, Look, Mission, MissionMode, MissionRecord, MissionTimes, Motion,
    Refusal, TargetChoice,
};
pub use mounting::{estimate_mounting, mounting_from_scene, MountingEstimate, MountingSettings};
pub use occupancy::{candidate_obstacles, occupancy_obstacles, planner_obstacles};
pub use perception::{Measured, Perception, Sighting};
pub use stack::{diameter_model, RobotStack, StackConfig, StackPaths};
