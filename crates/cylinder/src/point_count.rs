//! The point count of §IV-A for one frame: representative point, sphere, axis, and the count
//! brought to the viewing geometry the models are written for.

use rung_rgbd::{CameraModel, DepthImage, PixelRays};

/// For a cylinder seen across the view, the mean depth of its visible surface lies this
/// fraction of a radius behind the front: `1 - pi/4`, the mean of `1 - cos(phi)` over a
/// projected width uniform in `sin(phi)`.
pub const CENTROID_DEPTH_FRACTION: f64 = 1.0 - std::f64::consts::FRAC_PI_4;

use crate::{
    representative_point, sample_sphere, CylinderAxis, CylinderError, PointCountConfig, ProjectorGeometry,
    RepresentativePoint, SphereSample,
};

/// One frame's point-count measurement, before any diameter model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointCountMeasurement {
    /// The clicked pixel and its point on the surface.
    pub representative: RepresentativePoint,
    /// The points in the sphere.
    pub sphere: SphereSample,
    /// The cylinder's axis from their principal directions, when they are elongated.
    pub axis: Option<CylinderAxis>,
    /// Depth of the sphere's centre (the paper's distance), metres: on the click's ray, at the
    /// depth of the centroid of the points inside, about a fifth of a radius behind the front.
    pub distance_m: f64,
    /// Points inside the sphere, as measured.
    pub points: usize,
    /// The cylinder's share of the pixels without depth in the sphere (see
    /// [`crate::undecided_share`]), included in `equivalent_points`.
    pub undecided: f64,
    /// The count this cylinder would give lying across the optical axis at the same depth,
    /// facing the camera: `points * cos(beta) / cos(inclination)` where `beta` is the angle of
    /// the representative ray from the optical axis (pixel density falls as `cos^3 beta / rho^2`
    /// on a surface facing the ray) and the inclination foreshortens the strip along the axis.
    pub equivalent_points: f64,
    /// `fx * fy` of the camera, px^2 (counts scale with it).
    pub focal_px2: f64,
    /// `(fx, fy)` of the camera, px.
    pub focal_px: (f64, f64),
    /// Median depth of the readings behind the sphere in its pixel window (the background the
    /// projector's shadow falls on), m; `None` when fewer than [`MIN_BACKGROUND_READINGS`].
    pub background_m: Option<f64>,
}

/// Readings behind the sphere needed to say where the background is.
pub const MIN_BACKGROUND_READINGS: usize = 20;

/// The median depth of the readings of `depth` in the pixel window of the sphere `(centre,
/// radius)` that lie behind the sphere, if there are at least [`MIN_BACKGROUND_READINGS`].
fn background_depth(
    camera: &CameraModel,
    depth: &DepthImage,
    centre: &nalgebra::Point3<f64>,
    radius: f64,
) -> Option<f64> {
    let (u0, v0, u1, v1) = crate::sphere_window(camera, centre, radius)?;
    let behind = (centre.z + radius) as f32;
    let mut values: Vec<f32> = (v0..=v1)
        .flat_map(|v| (u0..=u1).map(move |u| (u, v)))
        .map(|(u, v)| depth.get(u, v))
        .filter(|&z| z > behind)
        .collect();
    if values.len() < MIN_BACKGROUND_READINGS {
        return None;
    }
    let mid = values.len() / 2;
    let (_, median, _) = values.select_nth_unstable_by(mid, f32::total_cmp);
    Some(*median as f64)
}

impl PointCountMeasurement {
    /// The axis's inclination toward the camera at the sphere's centre, radians (0 without an
    /// axis).
    pub fn inclination(&self) -> f64 {
        self.axis.map_or(0.0, |a| a.inclination_toward(&self.sphere.center.coords))
    }
}

/// Counts points in a sphere around clicked pixels of one camera's depth images.
#[derive(Debug, Clone)]
pub struct PointCounter {
    /// The depth camera's model.
    pub camera: CameraModel,
    /// Its settings.
    pub config: PointCountConfig,
    /// The depth sensor's projector (for the undecided pixels beside its shadow).
    pub geometry: ProjectorGeometry,
    rays: PixelRays,
}

impl PointCounter {
    /// A counter for images of `camera`.
    pub fn new(camera: CameraModel, config: PointCountConfig) -> Self {
        let rays = PixelRays::new(&camera);
        PointCounter { camera, config, geometry: ProjectorGeometry::default(), rays }
    }

    /// The counter for a sensor of projector geometry `geometry` (the default: an Xtion's).
    pub fn with_geometry(mut self, geometry: ProjectorGeometry) -> Self {
        self.geometry = geometry;
        self
    }

    /// The sphere's radius in metres.
    pub fn radius(&self) -> f64 {
        0.5 * self.config.sphere_diameter_m
    }

    /// Measures the count at the click `(u, v)` of `depth`.
    ///
    /// ```
    /// use rung_rgbd::{CameraModel, DepthImage};
    /// let camera = CameraModel::pinhole(64, 48, 50.0, 50.0, 31.5, 23.5);
    /// let mut depth = DepthImage::new(64, 48);
    /// for u in 0..64 { for v in 20..24 { depth.set(u, v, 1.0); } } // a 4-row band at 1 m
    /// let counter = rung_cylinder::PointCounter::new(camera, Default::default());
    /// let m = counter.measure(&depth, 31.5, 21.5).unwrap();
    /// assert_eq!(m.points, 4 * 8); // 8 columns (2 cm apart) within the 16 cm sphere
    /// ```
    pub fn measure(&self, depth: &DepthImage, u: f64, v: f64) -> Result<PointCountMeasurement, CylinderError> {
        if (depth.width, depth.height) != (self.camera.width, self.camera.height) {
            return Err(rung_rgbd::RgbdError::SizeMismatch {
                what: "depth image".into(),
                found_width: depth.width,
                found_height: depth.height,
                against: "the camera".into(),
                width: self.camera.width,
                height: self.camera.height,
            }
            .into());
        }
        let representative = representative_point(&self.camera, depth, u, v, &self.config)?;
        let first = sample_sphere(&self.camera, &self.rays, depth, &representative.point, self.radius());
        // The clicked pixel's own reading is as noisy as one pixel (12 mm at 1.5 m), and a
        // sphere centred that far in front of or behind the surface cuts a shorter strip. The
        // centroid of the points in the sphere has the depth noise of hundreds of points:
        // re-centre the sphere on the click's ray at the centroid's depth (about
        // `CENTROID_DEPTH_FRACTION` of a radius behind the front surface).
        let sphere = if first.count >= self.config.min_points {
            let centre = self.camera.back_project(u, v, first.mean.z);
            sample_sphere(&self.camera, &self.rays, depth, &centre, self.radius())
        } else {
            first
        };
        if sphere.count < self.config.min_points {
            return Err(CylinderError::TooFewPoints {
                u,
                v,
                found: sphere.count,
                needed: self.config.min_points,
                sphere_mm: self.config.sphere_diameter_m * 1e3,
            });
        }
        let axis = CylinderAxis::from_sample(&sphere);
        let elongation = axis.map_or(0.0, |a| a.elongation);
        if elongation < self.config.min_elongation {
            return Err(CylinderError::NotACylinder { u, v, elongation, needed: self.config.min_elongation });
        }
        let p = sphere.center.coords;
        let undecided = match self.config.undecided_reach_px {
            0 => 0.0,
            reach => crate::undecided_share(
                &self.camera,
                &self.rays,
                depth,
                &sphere,
                sphere.pixels.long_axis().0,
                reach,
                &self.geometry,
            ),
        };
        let mut equivalent_points = sphere.count as f64 + undecided;
        if self.config.correct_inclination {
            let cos_beta = p.z / p.norm();
            let inclination = axis.map_or(0.0, |a| a.inclination_toward(&p));
            if inclination.to_degrees() > self.config.max_inclination_deg {
                return Err(CylinderError::AlongTheRay {
                    u,
                    v,
                    angle_deg: 90.0 - inclination.to_degrees(),
                    limit_deg: 90.0 - self.config.max_inclination_deg,
                });
            }
            equivalent_points *= cos_beta / inclination.cos();
        }
        let background_m = background_depth(&self.camera, depth, &sphere.center, self.radius());
        Ok(PointCountMeasurement {
            background_m,
            representative,
            sphere,
            axis,
            distance_m: p.z,
            points: sphere.count,
            undecided,
            equivalent_points,
            focal_px2: self.camera.fx * self.camera.fy,
            focal_px: (self.camera.fx, self.camera.fy),
        })
    }
}
