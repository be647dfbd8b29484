//! The camera as it truly is on one trial's robot: mounted off its URDF pose, with its own
//! focal lengths, principal point and lens distortion, a depth scale and offset, frames whose
//! depth fails now and then. The robot is told none of it: it reads the frames with the
//! nominal `camera_info` and the URDF's mounting.
//!
//! The lens's distortion is applied to the rendered pinhole frames as a remap (each distorted
//! pixel takes the pinhole pixel its ray goes through, depth by nearest neighbour so that no
//! reading is invented between two surfaces, colour bilinearly): the same images a distorted
//! lens makes, to within the pinhole image's own sampling.

use nalgebra::{Isometry3, Point3};
use rung_rgbd::{CameraModel, ColorImage, DepthImage};
use rung_robot::Pose2;

use crate::{trace, Frame, Scene, SensorConfig, SimError, Trace, TrialFaults};

/// For each pixel of a distorted image, where its ray lands in the pinhole image of the same
/// intrinsics (`None` outside it).
#[derive(Debug, Clone, PartialEq)]
pub struct LensWarp {
    width: u32,
    height: u32,
    source: Vec<Option<(f32, f32)>>,
}

impl LensWarp {
    /// The remap of `distorted` onto its own pinhole (its intrinsics without distortion);
    /// `None` when it has no distortion.
    ///
    /// ```
    /// let mut c = rung_rgbd::CameraModel::pinhole(64, 48, 57.0, 57.0, 31.5, 23.5);
    /// assert!(rung_sim::LensWarp::new(&c).is_none());
    /// c.distortion_model = "plumb_bob".into();
    /// c.distortion = vec![0.05, 0.0, 0.0, 0.0, 0.0];
    /// let warp = rung_sim::LensWarp::new(&c).unwrap();
    /// // k1 > 0 images a ray farther out than the pinhole does: a corner pixel's ray lands
    /// // nearer the centre of the pinhole image; the centre stays.
    /// let (u, v) = warp.source(0, 0).unwrap();
    /// assert!(u > 0.5 && v > 0.3, "{u} {v}");
    /// let (u, v) = warp.source(31, 23).unwrap();
    /// assert!((u - 31.0).abs() < 1e-3 && (v - 23.0).abs() < 1e-3);
    /// ```
    pub fn new(distorted: &CameraModel) -> Option<LensWarp> {
        if !distorted.is_distorted() {
            return None;
        }
        let mut pinhole = distorted.clone();
        pinhole.distortion.clear();
        pinhole.distortion_model = "plumb_bob".into();
        let (w, h) = (distorted.width, distorted.height);
        let source = (0..h)
            .flat_map(|v| (0..w).map(move |u| (u, v)))
            .map(|(u, v)| {
                let (x, y) = distorted.normalized(u as f64, v as f64);
                let (pu, pv) = (pinhole.cx + pinhole.fx * x, pinhole.cy + pinhole.fy * y);
                let inside = pu > -0.5 && pv > -0.5 && pu < w as f64 - 0.5 && pv < h as f64 - 0.5;
                inside.then_some((pu as f32, pv as f32))
            })
            .collect();
        Some(LensWarp { width: w, height: h, source })
    }

    /// Where pixel `(u, v)` of the distorted image looks in the pinhole image.
    pub fn source(&self, u: u32, v: u32) -> Option<(f32, f32)> {
        self.source.get((v * self.width + u) as usize).copied().flatten()
    }

    /// The distorted depth image of a pinhole one (nearest neighbour).
    pub fn depth(&self, pinhole: &DepthImage) -> DepthImage {
        let mut out = DepthImage::new(self.width, self.height);
        for (dst, src) in out.data.iter_mut().zip(&self.source) {
            if let Some((pu, pv)) = src {
                let (u, v) = ((pu + 0.5) as u32, (pv + 0.5) as u32);
                *dst = pinhole.get(u.min(self.width - 1), v.min(self.height - 1));
            }
        }
        out
    }

    /// The distorted colour image of a pinhole one (bilinear, edge pixels clamped).
    pub fn color(&self, pinhole: &ColorImage) -> ColorImage {
        let mut out = ColorImage::new(self.width, self.height);
        let (wm, hm) = (self.width as f32 - 1.0, self.height as f32 - 1.0);
        for (k, src) in self.source.iter().enumerate() {
            let Some((pu, pv)) = src else { continue };
            let (pu, pv) = (pu.clamp(0.0, wm), pv.clamp(0.0, hm));
            let (u0, v0) = (pu.floor(), pv.floor());
            let (fu, fv) = (pu - u0, pv - v0);
            let (u0, v0) = (u0 as u32, v0 as u32);
            let (u1, v1) = ((u0 + 1).min(self.width - 1), (v0 + 1).min(self.height - 1));
            let [a, b, c, d] = [pinhole.get(u0, v0), pinhole.get(u1, v0), pinhole.get(u0, v1), pinhole.get(u1, v1)];
            let mut rgb = [0u8; 3];
            for i in 0..3 {
                let top = a[i] as f32 * (1.0 - fu) + b[i] as f32 * fu;
                let bottom = c[i] as f32 * (1.0 - fu) + d[i] as f32 * fu;
                rgb[i] = (top * (1.0 - fv) + bottom * fv).round() as u8;
            }
            let i = k * 3;
            out.data[i..i + 3].copy_from_slice(&rgb);
        }
        out
    }
}

/// The camera of one trial's robot as it truly is.
#[derive(Debug, Clone)]
pub struct TrueCamera {
    /// The sensor's true settings (its true focal lengths and principal point).
    pub sensor: SensorConfig,
    /// The camera's true optical frame in base_link.
    pub camera_in_base: Isometry3<f64>,
    /// The lens's distortion, when it has one.
    pub lens: Option<LensWarp>,
    /// The trial's faults.
    pub faults: TrialFaults,
}

impl TrueCamera {
    /// The camera of `nominal` settings mounted at `nominal_in_base`, as `faults` make it.
    pub fn new(nominal: &SensorConfig, nominal_in_base: &Isometry3<f64>, faults: TrialFaults) -> TrueCamera {
        TrueCamera {
            sensor: faults.true_sensor(nominal),
            camera_in_base: nominal_in_base * faults.camera_error(),
            lens: LensWarp::new(&faults.true_camera(nominal)),
            faults,
        }
    }

    /// The scene traced from this camera on a base truly standing at `base` (world).
    pub fn trace(&self, scene: &Scene, base: &Pose2) -> Result<Trace, SimError> {
        let mut scene = scene.clone();
        scene.camera_pose = base.isometry() * self.camera_in_base;
        trace(&scene, &self.sensor)
    }

    /// Frame `frame` of trial `seed` as the sensor delivers it: its depth failed when the
    /// faults say so, scaled and offset, both images through the lens.
    pub fn sense(&self, traced: &Trace, seed: u64, frame: u64) -> Frame {
        let fails = self.faults.depth_frame_fails(seed, frame);
        let Frame { mut depth, color } =
            if fails { traced.sense_failed_depth(seed, frame) } else { traced.sense(seed, frame) };
        if self.faults.depth_scale_error != 0.0 || self.faults.depth_offset_m != 0.0 {
            for z in &mut depth.data {
                *z = self.faults.read_depth(*z);
            }
        }
        match &self.lens {
            Some(lens) => Frame { depth: lens.depth(&depth), color: lens.color(&color) },
            None => Frame { depth, color },
        }
    }

    /// Where a world point images in this camera on a base at `base` (true pixel, lens
    /// included), `None` behind it.
    pub fn project(&self, base: &Pose2, point: &Point3<f64>, nominal: &SensorConfig) -> Option<(f64, f64)> {
        let optical = (base.isometry() * self.camera_in_base).inverse_transform_point(point);
        self.faults.true_camera(nominal).project(&optical)
    }
}
