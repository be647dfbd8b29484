//! The rungs drawn on the live image: the detector runs beside the robot's loop, on the newest
//! frame offered, at most once per period (it takes tens of milliseconds a frame, and the
//! robot's loop must not wait for it). Its latest rungs are drawn on every frame, moved into
//! that frame through the two frames' camera poses in odom.

use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3};
use rung_detect::{Candidate, Detector, MountingConfig};
use rung_hook::RgbdFrame;
use rung_rgbd::CameraModel;

use crate::overlay::{project_segment, ImageSegment};

/// The rungs of the last detection, in odom.
#[derive(Debug, Clone)]
struct Found {
    /// Each rung's axis ends (odom) and whether it is the detector's target.
    rungs: Vec<([Point3<f64>; 2], bool)>,
}

#[derive(Debug, Default)]
struct WorkerState {
    pending: Option<Arc<RgbdFrame>>,
    latest: Option<Found>,
    stop: bool,
}

/// The detector on its own thread.
#[derive(Debug)]
pub struct DetectionWorker {
    shared: Arc<(Mutex<WorkerState>, Condvar)>,
    thread: Option<JoinHandle<()>>,
}

/// A candidate's visible axis (odom): `extent_m` along its axis about its centre.
fn axis_ends(candidate: &Candidate, camera_odom: &Isometry3<f64>) -> [Point3<f64>; 2] {
    let half = candidate.axis.into_inner() * (0.5 * candidate.extent_m);
    [camera_odom * (candidate.center_m - half), camera_odom * (candidate.center_m + half)]
}

impl DetectionWorker {
    /// Starts `detector` on its own thread, detecting at most once per `period`.
    pub fn start(detector: Detector, period: Duration) -> Self {
        let shared = Arc::new((Mutex::new(WorkerState::default()), Condvar::new()));
        let inner = shared.clone();
        let thread = std::thread::spawn(move || {
            let (lock, wake) = &*inner;
            loop {
                let frame = {
                    let mut state = lock.lock().unwrap_or_else(|e| e.into_inner());
                    loop {
                        if state.stop {
                            return;
                        }
                        if let Some(f) = state.pending.take() {
                            break f;
                        }
                        state = wake.wait(state).unwrap_or_else(|e| e.into_inner());
                    }
                };
                let started = Instant::now();
                let mounting = MountingConfig::from_camera_pose(&frame.camera_odom);
                match detector.detect(&frame.depth, &mounting) {
                    Ok(found) => {
                        let target = found.target.as_ref().map(|t| t.index);
                        let rungs = found
                            .candidates
                            .iter()
                            .enumerate()
                            .map(|(k, c)| (axis_ends(c, &frame.camera_odom), Some(k) == target))
                            .collect();
                        lock.lock().unwrap_or_else(|e| e.into_inner()).latest = Some(Found { rungs });
                    }
                    Err(e) => tracing::warn!("web: detection on the live image: {e}"),
                }
                if let Some(rest) = period.checked_sub(started.elapsed()) {
                    std::thread::sleep(rest);
                }
            }
        });
        DetectionWorker { shared, thread: Some(thread) }
    }

    /// Offers the newest frame; one not yet taken is replaced.
    pub fn offer(&self, frame: &Arc<RgbdFrame>) {
        let (lock, wake) = &*self.shared;
        lock.lock().unwrap_or_else(|e| e.into_inner()).pending = Some(frame.clone());
        wake.notify_one();
    }

    /// The last detection's rungs in the pixels of a camera at `camera_odom`.
    pub fn segments(&self, camera: &CameraModel, camera_odom: &Isometry3<f64>) -> Vec<ImageSegment> {
        let (lock, _) = &*self.shared;
        let state = lock.lock().unwrap_or_else(|e| e.into_inner());
        let Some(found) = &state.latest else { return Vec::new() };
        found
            .rungs
            .iter()
            .filter_map(|([a, b], target)| {
                project_segment(camera, camera_odom, a, b, if *target { "target" } else { "rung" })
            })
            .collect()
    }
}

impl Drop for DetectionWorker {
    fn drop(&mut self) {
        let (lock, wake) = &*self.shared;
        lock.lock().unwrap_or_else(|e| e.into_inner()).stop = true;
        wake.notify_all();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
