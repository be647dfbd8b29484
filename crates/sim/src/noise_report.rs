//! Depth repeatability: the standard deviation over frames of a pixel's depth on a flat wall
//! facing the camera, averaged over the pixels, against the paper's figures.

use nalgebra::{Point3, Vector3};

use crate::{trace, Material, Scene, SensorConfig, Shape, SimError};

/// The paper's repeatability (§V-D): about 5 mm at 0.8 m and 12 mm at 1.5 m, as
/// `(distance_m, std_m)`.
pub const PAPER_REPEATABILITY: [(f64, f64); 2] = [(0.8, 0.005), (1.5, 0.012)];

/// The noise report at one distance.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseReportRow {
    /// The wall's distance (m).
    pub distance_m: f64,
    /// Mean over pixels of the standard deviation of the pixel's depth over frames.
    pub std_m: f64,
    /// One disparity step in depth at this distance.
    pub depth_step_m: f64,
    /// The paper's repeatability at this distance, where it gives one.
    pub paper_std_m: Option<f64>,
    /// Share of pixels that read in every frame (the others are left out of `std_m`).
    pub valid_fraction: f64,
}

/// Renders `frames` frames of a wall facing the camera at each distance and measures the
/// per-pixel depth standard deviation.
///
/// ```
/// let sensor = rung_sim::SensorConfig::default();
/// let rows = rung_sim::noise_report(&sensor, &[1.0], 4, 7).unwrap();
/// assert!(rows[0].std_m > 0.003 && rows[0].std_m < 0.012 && rows[0].valid_fraction > 0.95);
/// ```
pub fn noise_report(
    sensor: &SensorConfig,
    distances_m: &[f64],
    frames: usize,
    seed: u64,
) -> Result<Vec<NoiseReportRow>, SimError> {
    if frames < 2 {
        return Err(SimError::InvalidProtocol {
            what: "noise report frames".into(),
            value: frames.to_string(),
            expected: "give at least 2 frames".into(),
        });
    }
    if distances_m.is_empty() {
        return Err(SimError::InvalidProtocol {
            what: "noise report distances".into(),
            value: "empty".into(),
            expected: "give at least one distance in metres".into(),
        });
    }
    let mut rows = Vec::new();
    for &z in distances_m {
        if !(z.is_finite() && z > 0.0 && z <= 20.0) {
            return Err(SimError::InvalidProtocol {
                what: "noise report distance".into(),
                value: format!("{z} m"),
                expected: "give a distance in (0, 20] m".into(),
            });
        }
        let mut scene = Scene::new(Scene::level_camera_pose(1.0));
        scene.add(Shape::plane(Point3::new(z, 0.0, 0.0), -Vector3::x())?, Material::matte([0.7; 3]));
        let traced = trace(&scene, sensor)?;
        let n = traced.width * traced.height;
        let (mut count, mut mean, mut m2) = (vec![0u32; n], vec![0f64; n], vec![0f64; n]);
        for k in 0..frames {
            let depth = traced.sense_depth(seed, k as u64);
            for (i, &d) in depth.data.iter().enumerate() {
                if d > 0.0 {
                    // Welford's running variance.
                    count[i] += 1;
                    let x = d as f64;
                    let delta = x - mean[i];
                    mean[i] += delta / count[i] as f64;
                    m2[i] += delta * (x - mean[i]);
                }
            }
        }
        let full: Vec<usize> = (0..n).filter(|&i| count[i] as usize == frames).collect();
        let std_m = if full.is_empty() {
            f64::NAN
        } else {
            full.iter().map(|&i| (m2[i] / (frames - 1) as f64).sqrt()).sum::<f64>() / full.len() as f64
        };
        rows.push(NoiseReportRow {
            distance_m: z,
            std_m,
            depth_step_m: sensor.depth_step_m(z),
            paper_std_m: PAPER_REPEATABILITY.iter().find(|(d, _)| (d - z).abs() < 1e-9).map(|p| p.1),
            valid_fraction: full.len() as f64 / n as f64,
        });
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn repeatability_is_within_30_percent_of_the_paper() {
        let rows = noise_report(&SensorConfig::default(), &[0.8, 1.5], 12, 11).unwrap();
        for row in &rows {
            let paper = row.paper_std_m.unwrap();
            let ratio = row.std_m / paper;
            assert!((0.7..=1.3).contains(&ratio), "{row:?}");
            assert!(row.valid_fraction > 0.95, "{row:?}");
        }
        // The noise grows about with z^2 (plus quantisation).
        let growth = rows[1].std_m / rows[0].std_m;
        assert!((growth - (1.5f64 / 0.8).powi(2)).abs() < 0.5, "{growth}");
        assert!((rows[1].depth_step_m - 2.25 * 0.125 / (570.3 * 0.075)).abs() < 1e-9);
    }

    #[test]
    fn refuses_too_few_frames_and_bad_distances() {
        let c = SensorConfig::default();
        assert!(noise_report(&c, &[1.0], 1, 0).unwrap_err().to_string().contains("at least 2 frames"));
        assert!(noise_report(&c, &[-1.0], 5, 0).unwrap_err().to_string().contains("-1 m"));
        assert!(noise_report(&c, &[], 5, 0).is_err());
    }
}
