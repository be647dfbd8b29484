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
    /// Per distorted pixel, the pinhole pixels its colour is interpolated from.
    taps: Vec<Option<Bilinear>>,
}

/// One distorted pixel's bilinear interpolation in the pinhole image: the index of its upper
/// left pinhole pixel, the steps to the pixel right of it and below it (0 on the image's last
/// column or row) and the fractions along each axis.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bilinear {
    index: u32,
    right: u32,
    down: u32,
    fu: f32,
    fv: f32,
}

impl Bilinear {
    /// The interpolation at pinhole point `(pu, pv)`, clamped into a `width` x `height` image.
    fn at(pu: f32, pv: f32, width: u32, height: u32) -> Bilinear {
        let (pu, pv) = (pu.clamp(0.0, width as f32 - 1.0), pv.clamp(0.0, height as f32 - 1.0));
        let (u0, v0) = (pu.floor(), pv.floor());
        let (fu, fv) = (pu - u0, pv - v0);
        let (u0, v0) = (u0 as u32, v0 as u32);
        let right = u32::from(u0 + 1 < width);
        let down = if v0 + 1 < height { width } else { 0 };
        Bilinear { index: v0 * width + u0, right, down, fu, fv }
    }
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
            .collect::<Vec<_>>();
        let taps = source.iter().map(|src| src.map(|(pu, pv)| Bilinear::at(pu, pv, w, h))).collect();
        Some(LensWarp { width: w, height: h, source, taps })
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
        let p = &pinhole.data;
        for (rgb, tap) in out.data.chunks_exact_mut(3).zip(&self.taps) {
            let Some(Bilinear { index, right, down, fu, fv }) = *tap else { continue };
            let a = 3 * index as usize;
            let (b, c) = (a + 3 * right as usize, a + 3 * down as usize);
            let d = c + 3 * right as usize;
            for (i, out) in rgb.iter_mut().enumerate() {
                let top = p[a + i] as f32 * (1.0 - fu) + p[b + i] as f32 * fu;
                let bottom = p[c + i] as f32 * (1.0 - fu) + p[d + i] as f32 * fu;
                // Non-negative: adding a half and truncating rounds to the nearest level.
                *out = (top * (1.0 - fv) + bottom * fv + 0.5) as u8;
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A 64 x 48 camera whose lens pulls the corners in (`k1` > 0).
    fn barrel() -> CameraModel {
        let mut c = CameraModel::pinhole(64, 48, 57.0, 57.0, 31.5, 23.5);
        c.distortion_model = "plumb_bob".into();
        c.distortion = vec![0.05, 0.0, 0.0, 0.0, 0.0];
        c
    }

    #[test]
    fn the_warped_colour_is_the_pinhole_image_interpolated_where_each_ray_lands() {
        let warp = LensWarp::new(&barrel()).unwrap();
        // Linear in both axes, so bilinear interpolation is exact up to the rounding.
        let mut pinhole = ColorImage::new(64, 48);
        for v in 0..48u32 {
            for u in 0..64u32 {
                let i = 3 * (v * 64 + u) as usize;
                pinhole.data[i..i + 3].copy_from_slice(&[(2 * u) as u8, (5 * v) as u8, 77]);
            }
        }
        let warped = warp.color(&pinhole);
        let mut compared = 0;
        for v in 0..48u32 {
            for u in 0..64u32 {
                let i = 3 * (v * 64 + u) as usize;
                let got = &warped.data[i..i + 3];
                match warp.source(u, v) {
                    Some((pu, pv)) => {
                        let (pu, pv) = (pu.clamp(0.0, 63.0), pv.clamp(0.0, 47.0));
                        assert!((got[0] as f32 - 2.0 * pu).abs() <= 0.5 + 1e-3, "({u}, {v}) red {got:?} at {pu}");
                        assert!((got[1] as f32 - 5.0 * pv).abs() <= 0.5 + 1e-3, "({u}, {v}) green {got:?} at {pv}");
                        assert_eq!(got[2], 77);
                        compared += 1;
                    }
                    None => assert_eq!(got, [0, 0, 0], "({u}, {v}) has no source"),
                }
            }
        }
        assert!(compared > 64 * 48 * 9 / 10, "{compared}");
    }

    #[test]
    fn the_warped_depth_takes_the_nearest_pinhole_reading() {
        let warp = LensWarp::new(&barrel()).unwrap();
        let mut pinhole = DepthImage::new(64, 48);
        for (k, z) in pinhole.data.iter_mut().enumerate() {
            *z = 1.0 + k as f32 * 1e-4;
        }
        let warped = warp.depth(&pinhole);
        for (k, z) in warped.data.iter().enumerate() {
            let (u, v) = (k as u32 % 64, k as u32 / 64);
            match warp.source(u, v) {
                Some((pu, pv)) => {
                    let nearest = ((pv + 0.5) as u32).min(47) * 64 + ((pu + 0.5) as u32).min(63);
                    assert_eq!(*z, pinhole.data[nearest as usize], "({u}, {v})");
                }
                None => assert_eq!(*z, 0.0),
            }
        }
    }
}
