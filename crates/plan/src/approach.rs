//! The approach: the base path from the robot's pose to the base goal (robot's `DiffDrive`),
//! and the poses along it from which the camera re-measures the rung (in range and in view),
//! whose estimates the caller fuses with [`crate::RungEstimate::fuse`] before replanning.

use nalgebra::{Isometry3, Point3};
use rung_robot::{BaseTrajectory, DiffDrive, Pose2};

use crate::config::{ApproachConfig, BasePathKind};
use crate::error::Result;

/// The base paths to try, in order: the configured kind, then turn-drive-turn as the fallback.
pub(crate) fn base_paths(
    drive: &DiffDrive,
    kind: BasePathKind,
    start: Pose2,
    goal: Pose2,
) -> Result<Vec<BaseTrajectory>> {
    let mut out = Vec::new();
    if kind == BasePathKind::Smooth {
        if let Ok(t) = drive.smooth_path(start, goal) {
            out.push(t);
        }
    }
    out.push(drive.turn_drive_turn(start, goal)?);
    Ok(out)
}

/// Where the camera sees the rung's centre from `base`: its range (m) when in range and in view.
pub(crate) fn sight(
    base: &Pose2,
    camera_in_base: &Isometry3<f64>,
    centre: &Point3<f64>,
    config: &ApproachConfig,
) -> Option<f64> {
    let camera = base.isometry() * camera_in_base;
    let p = camera.inverse_transform_point(centre);
    let in_range = p.z >= config.camera_min_range_m && p.z <= config.camera_max_range_m;
    let in_view = (p.x / p.z).abs() <= (0.5 * config.camera_horizontal_fov_rad).tan()
        && (p.y / p.z).abs() <= (0.5 * config.camera_vertical_fov_rad).tan();
    (in_range && in_view).then(|| p.coords.norm())
}

/// Up to `config.observation_count` samples of `path`, evenly spread over those from which the
/// camera sees the rung: (sample index, range in m).
pub(crate) fn observation_samples(
    path: &BaseTrajectory,
    camera_in_base: &Isometry3<f64>,
    centre: &Point3<f64>,
    config: &ApproachConfig,
) -> Vec<(usize, f64)> {
    let valid: Vec<(usize, f64)> = path
        .samples
        .iter()
        .enumerate()
        .filter_map(|(i, s)| sight(&s.pose, camera_in_base, centre, config).map(|r| (i, r)))
        .collect();
    let n = config.observation_count;
    if valid.len() <= n || n == 0 {
        return if n == 0 { Vec::new() } else { valid };
    }
    if n == 1 {
        return vec![valid[0]];
    }
    (0..n).map(|k| valid[(k * (valid.len() - 1) + (n - 1) / 2) / (n - 1)]).collect()
}
