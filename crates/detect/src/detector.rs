//! The detector: grid cells, clustering, each cluster's geometry and diameter, the target.

use nalgebra::{Point3, Unit, Vector3};
use rung_cylinder::{
    DiameterModel, EdgeEstimator, EdgeSeed, IntrinsicsModel, PointCountConfig, PointCounter, SensorLosses,
};
use rung_rgbd::{CameraModel, ColorImage, DepthImage, PixelRays};

use crate::backdrop::FRONT_SIGMAS;
use crate::beside::Beside;
use crate::grid::{analyse_cells, inverse_depth_readings};
use crate::{
    euclidean_clusters, Backdrop, Cell, CellVerdict, DetectError, DetectionConfig, Moments, MountingConfig, PlaneSums,
    TargetRule,
};

/// A rung found in a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The middle of the rung's axis (optical frame, m): the visible surface's middle moved one
    /// radius' worth back along the viewing ray.
    pub center_m: Point3<f64>,
    /// Unit axis (optical frame), x >= 0.
    pub axis: Unit<Vector3<f64>>,
    /// The principal axis of the rung's pixels as fitted, before it is laid level (optical
    /// frame, x >= 0): what tells the camera's roll against the level rungs.
    pub principal_axis: Unit<Vector3<f64>>,
    /// Length along the axis over which the rung is seen (m).
    pub extent_m: f64,
    /// Foreground points of the cluster's cells.
    pub points: usize,
    /// Kept grid cells in the cluster (with those of clusters of the same rung merged into it).
    pub cells: usize,
    /// The representative pixel: where the middle of the visible surface images.
    pub pixel: (f64, f64),
    /// The rung's diameter (m): the point count's at `pixel`, or with a colour image
    /// ([`Detector::measure_edges`]) the outlines' where the count is short of them.
    pub diameter_m: f64,
    /// The point-count diameter at `pixel` (m).
    pub point_diameter_m: f64,
    /// The diameter between the rung's outlines in the colour image (m), once measured.
    pub edge_diameter_m: Option<f64>,
    /// Where the outlines are looked for: the point count's sphere at `pixel`.
    pub edge_seed: EdgeSeed,
    /// Points in the point-count sphere.
    pub sphere_points: usize,
    /// The axis's angle from the horizontal plane (rad).
    pub tilt_rad: f64,
    /// Height of the axis (at `center_m`) above the floor, m.
    pub height_m: f64,
    /// Horizontal distance of `center_m` from the camera, m.
    pub horizontal_distance_m: f64,
}

/// A cluster that is not a rung, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// Centroid of its points (optical frame, m).
    pub centroid_m: Point3<f64>,
    /// Foreground points of the cluster's cells.
    pub points: usize,
    /// Kept grid cells in the cluster.
    pub cells: usize,
    /// Why it is not a rung, one phrase (`axis 14.2 deg from horizontal`, ...).
    pub reason: String,
}

/// The chosen candidate and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Index into [`Detection::candidates`].
    pub index: usize,
    /// Why the rule chose it, one phrase.
    pub reason: String,
}

/// Everything found in one depth image.
#[derive(Debug, Clone, PartialEq)]
pub struct Detection {
    /// Every grid cell, row by row from the top, each row left to right.
    pub cells: Vec<Cell>,
    /// For each cell, the index of its cluster (`None`: not kept).
    pub cell_cluster: Vec<Option<usize>>,
    /// The rungs found, one per rung (clusters of one rung are merged).
    pub candidates: Vec<Candidate>,
    /// The clusters that are not rungs.
    pub rejected: Vec<Rejected>,
    /// The chosen candidate; `None` when there is none (or, under
    /// [`TargetRule::NearestHeight`], none is reachable).
    pub target: Option<Target>,
}

impl Detection {
    /// The target candidate, if any.
    pub fn target_candidate(&self) -> Option<&Candidate> {
        self.target.as_ref().map(|t| &self.candidates[t.index])
    }
}

/// The widths, as multiples of the point count's, at which [`Detector::measure_edges`] looks
/// for a candidate's outlines: a dark rung at 1.5-2 m can lose a third of its width in depth,
/// a polished one more than half (it reads near its highlight only).
pub const OUTLINE_WIDENINGS: [f64; 5] = [1.0, 4.0 / 3.0, 5.0 / 3.0, 2.0, 2.5];

/// Finds rungs in depth images of one camera.
#[derive(Debug, Clone)]
pub struct Detector {
    /// The camera whose depth images it reads.
    pub camera: CameraModel,
    /// Its settings, validated by [`Detector::new`].
    pub config: DetectionConfig,
    /// The model from a point count to a diameter.
    pub model: DiameterModel,
    counter: PointCounter,
    rays: PixelRays,
}

impl Detector {
    /// A detector for images of `camera`, measuring diameters with `point_count` and `model`.
    pub fn new(
        camera: CameraModel,
        config: DetectionConfig,
        point_count: PointCountConfig,
        model: DiameterModel,
    ) -> Result<Self, DetectError> {
        config.validate()?;
        let rays = PixelRays::new(&camera);
        let counter = PointCounter::new(camera.clone(), point_count);
        Ok(Detector { camera, config, model, counter, rays })
    }

    /// A detector with the default point count and the intrinsics-only diameter model.
    ///
    /// ```
    /// use rung_rgbd::{CameraModel, DepthImage};
    /// let camera = CameraModel::pinhole(640, 480, 570.3, 570.3, 319.5, 239.5);
    /// let detector = rung_detect::Detector::with_defaults(camera).unwrap();
    /// let mut depth = DepthImage::new(640, 480);
    /// depth.data.fill(2.0); // a wall: no rung
    /// let found = detector.detect(&depth, &Default::default()).unwrap();
    /// assert!(found.candidates.is_empty() && found.target.is_none());
    /// ```
    pub fn with_defaults(camera: CameraModel) -> Result<Self, DetectError> {
        let point_count = PointCountConfig::default();
        let model = DiameterModel::Intrinsics(IntrinsicsModel {
            sphere_radius_m: 0.5 * point_count.sphere_diameter_m,
            losses: SensorLosses::default(),
        });
        Detector::new(camera, DetectionConfig::default(), point_count, model)
    }

    /// Measures each candidate's diameter between its outlines in `color` (registered to the
    /// depth image) as well, and takes it where the point count falls short of it by more than
    /// `[rung] count_short_px`: readings lost on a dark or polished rung's flanks shorten the
    /// count, not the outline. The outlines are looked for at the count's width first, then at
    /// the wider ones of [`OUTLINE_WIDENINGS`] while none is found or only a pair narrower than
    /// the count; the first pair that agrees with the count or is wider is kept. The centre and
    /// height stay the count's (a rung whose flanks were lost lies a few millimetres farther).
    pub fn measure_edges(&self, detection: &mut Detection, color: &ColorImage, edges: &EdgeEstimator) {
        let short_px = self.config.rung.count_short_px;
        if short_px <= 0.0 {
            return;
        }
        let max_radius = 0.5e-3 * self.config.rung.max_diameter_mm;
        for c in &mut detection.candidates {
            let pixel_m = c.center_m.coords.norm() / (0.5 * (self.camera.fx + self.camera.fy));
            let outline = OUTLINE_WIDENINGS.iter().find_map(|widening| {
                let radius_m = (c.edge_seed.radius_m * widening).min(max_radius);
                let e = edges.estimate_seeded(color, &EdgeSeed { radius_m, ..c.edge_seed }).ok()?;
                ((e.diameter_m - c.point_diameter_m) / pixel_m >= -short_px).then_some(e.diameter_m)
            });
            c.edge_diameter_m = outline;
            if let Some(d) = outline.filter(|d| (d - c.point_diameter_m) / pixel_m > short_px) {
                c.diameter_m = d;
            }
        }
    }

    /// Detects the rungs in `depth` seen with the camera mounted as `mounting`.
    pub fn detect(&self, depth: &DepthImage, mounting: &MountingConfig) -> Result<Detection, DetectError> {
        if (depth.width, depth.height) != (self.camera.width, self.camera.height) {
            return Err(DetectError::SizeMismatch {
                what: "depth image".into(),
                found_width: depth.width,
                found_height: depth.height,
                width: self.camera.width,
                height: self.camera.height,
            });
        }
        if !depth.data.iter().any(|&z| z > 0.0) {
            return Err(DetectError::NoDepth { what: "depth image".into() });
        }
        let c = &self.config;
        let down = mounting.down();
        let max_diameter_m = 1e-3 * c.rung.max_diameter_mm;
        let cells = analyse_cells(
            depth,
            &self.rays,
            &c.grid,
            &c.horizontality,
            c.cluster.sample_step_px,
            max_diameter_m,
            // The line scans' shell and the point count's sphere reach no farther behind.
            2.0 * self.counter.radius() + c.grid.gap_m,
            &down,
        );

        // Cluster the kept cells' samples; a cell joins the cluster most of its samples are in.
        let mut samples = Vec::new();
        let mut owner = Vec::new();
        for (i, cell) in cells.iter().enumerate() {
            if cell.verdict == CellVerdict::Kept {
                samples.extend_from_slice(&cell.samples);
                owner.extend(std::iter::repeat_n(i, cell.samples.len()));
            }
        }
        let (labels, count) = euclidean_clusters(&samples, c.cluster.radius_m);
        let mut votes: Vec<Vec<u32>> = vec![Vec::new(); cells.len()];
        for (&cell, &label) in owner.iter().zip(&labels) {
            votes[cell].push(label);
        }
        let mut cell_cluster = vec![None; cells.len()];
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); count as usize];
        for (i, v) in votes.iter_mut().enumerate() {
            if v.is_empty() {
                continue;
            }
            v.sort_unstable();
            let (mut best, mut best_n, mut run) = (v[0], 0, 0);
            for k in 0..v.len() {
                run = if k > 0 && v[k] == v[k - 1] { run + 1 } else { 1 };
                if run > best_n {
                    (best, best_n) = (v[k], run);
                }
            }
            cell_cluster[i] = Some(best as usize);
            members[best as usize].push(i);
        }

        let mut candidates = Vec::new();
        let mut rejected = Vec::new();
        let mut cluster_index = vec![None; count as usize];
        for (label, cell_ids) in members.iter().enumerate() {
            if cell_ids.is_empty() {
                continue;
            }
            let mut moments = Moments::default();
            cell_ids.iter().for_each(|&i| moments.merge(&cells[i].moments));
            let cluster_samples: Vec<[f32; 3]> =
                cell_ids.iter().flat_map(|&i| cells[i].samples.iter().copied()).collect();
            // The wall behind the cells kept in front of one: one plane for the cluster, the
            // largest cell backdrop's with those of the others that are the same plane (their
            // inliers within the noise they were taken in).
            let max_rms = BACKDROP_MAX_RMS_SIGMAS * c.grid.depth_noise_at_1m_m;
            let mut backdrops: Vec<PlaneSums> = cell_ids.iter().filter_map(|&i| cells[i].backdrop).collect();
            backdrops.sort_by_key(|b| std::cmp::Reverse(b.count()));
            let backdrop = backdrops.split_first().and_then(|(first, rest)| {
                let mut wall = *first;
                for other in rest {
                    let mut merged = wall;
                    merged.merge(other);
                    if merged.single_plane(max_rms).is_some() {
                        wall = merged;
                    }
                }
                wall.single_plane(max_rms)
            });
            let found = |plane: Option<&Backdrop>| {
                self.candidate(depth, mounting, &down, &moments, cell_ids.len(), &cluster_samples, plane)
            };
            let mut outcome = found(backdrop.as_ref());
            // A surface behind it that no cell's backdrop told: the plane of the readings around
            // the cluster, if one, in front of which it may stand free.
            if outcome.as_ref().is_err_and(|reason| reason.starts_with(NOT_FREE)) {
                if let Some(plane) = self.backdrop_around(depth, &cells, cell_ids) {
                    outcome = found(Some(&plane)).or(outcome);
                }
            }
            match outcome {
                Ok(candidate) => {
                    cluster_index[label] = Some(candidates.len());
                    candidates.push(candidate);
                }
                Err(reason) => rejected.push(Rejected {
                    centroid_m: moments.mean(),
                    points: moments.count,
                    cells: cell_ids.len(),
                    reason,
                }),
            }
        }
        // Clusters of one rung (split where the samples did not chain) are one candidate: the
        // one with the most points, which takes the others' points and cells.
        let mut order: Vec<usize> = (0..candidates.len()).collect();
        order.sort_by_key(|&i| std::cmp::Reverse(candidates[i].points));
        let mut merged_into: Vec<Option<usize>> = vec![None; candidates.len()];
        let mut kept: Vec<usize> = Vec::new();
        for &i in &order {
            match kept.iter().copied().find(|&k| same_rung(&candidates[k], &candidates[i])) {
                Some(k) => merged_into[i] = Some(k),
                None => kept.push(i),
            }
        }
        for i in 0..candidates.len() {
            if let Some(k) = merged_into[i] {
                candidates[k].points += candidates[i].points;
                candidates[k].cells += candidates[i].cells;
            }
        }
        kept.sort_unstable();
        let new_index: Vec<Option<usize>> =
            (0..candidates.len()).map(|i| kept.binary_search(&merged_into[i].unwrap_or(i)).ok()).collect();
        let candidates: Vec<Candidate> = kept.iter().map(|&i| candidates[i].clone()).collect();
        let cell_cluster =
            cell_cluster.into_iter().map(|l| l.and_then(|l| cluster_index[l]).and_then(|i| new_index[i])).collect();
        let target = self.choose(&candidates);
        Ok(Detection { cells, cell_cluster, candidates, rejected, target })
    }

    /// A cluster's geometry and diameter, or why it is not a rung. With a `backdrop` (a wall
    /// close behind it), the readings on that plane or behind it are left out of the line scans
    /// and the point count: they are the free space behind the rung.
    #[allow(clippy::too_many_arguments)]
    fn candidate(
        &self,
        depth: &DepthImage,
        mounting: &MountingConfig,
        down: &Unit<Vector3<f64>>,
        moments: &Moments,
        cells: usize,
        samples: &[[f32; 3]],
        backdrop: Option<&Backdrop>,
    ) -> Result<Candidate, String> {
        let c = &self.config;
        if cells < c.cluster.min_cells {
            return Err(format!("{cells} cell(s), at least {} needed", c.cluster.min_cells));
        }
        let (axes, _) = moments.principal_axes();
        let axis = axes[0];
        let tilt = axis.dot(down).abs().clamp(0.0, 1.0).asin();
        if tilt > c.horizontality.max_tilt_deg.to_radians() {
            return Err(format!("axis {:.1} deg from horizontal", tilt.to_degrees()));
        }
        // The cells' line, extended pixel by pixel; the line refitted to every pixel near it
        // over that extent; extended again along the refitted line.
        let centroid = moments.mean();
        let (mut s_lo, mut s_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in samples {
            let t = (Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64) - centroid.coords).dot(&axis);
            s_lo = s_lo.min(t);
            s_hi = s_hi.max(t);
        }
        let first =
            self.scan(depth, &centroid, &axis, (s_lo, s_hi), down, backdrop).ok_or("its axis leaves the view")?;
        let (lo, hi) = first.extent();
        let fit = first.sum_within(&first.inliers, lo, hi);
        if fit.count < 3 {
            return Err("too few pixels near its axis".into());
        }
        let shift = (fit.mean() - centroid).dot(&axis);
        let (centroid, (axis, _)) = (fit.mean(), self.fitted_axis(&fit, down)?);
        let second = self
            .scan(depth, &centroid, &axis, (lo - shift, hi - shift), down, backdrop)
            .ok_or("its axis leaves the view")?;
        let (lo, hi) = second.extent();
        let extent = hi - lo;
        if extent < c.cluster.min_extent_m {
            return Err(format!("{:.0} mm long, at least {:.0} mm needed", extent * 1e3, c.cluster.min_extent_m * 1e3));
        }
        // Its length is known when both its ends are seen: one cut by the image's border may
        // run on beyond it (a pipe across the whole view).
        let seen = |t: f64| {
            let end = centroid + axis.as_ref() * t;
            self.camera.project(&end).is_some_and(|(u, v)| {
                let m = END_BORDER_PX;
                end.z > 0.0
                    && u >= m
                    && v >= m
                    && u <= self.camera.width as f64 - 1.0 - m
                    && v <= self.camera.height as f64 - 1.0 - m
            })
        };
        if extent > c.cluster.max_extent_m && seen(lo) && seen(hi) {
            return Err(format!(
                "{:.0} mm long, longer than a ladder is wide ({:.0} mm, cluster.max_extent_m): a shelf's or a table's edge",
                extent * 1e3,
                c.cluster.max_extent_m * 1e3
            ));
        }
        let (near, shell, [above, below]) = second.counts_within(lo + 0.25 * extent, hi - 0.25 * extent);
        // A wall close behind the rung (a ladder leaning on it) fills the shell straight behind
        // the axis above and below it alike; an edge's own faces continue on one side, or
        // beside it.
        let wall_behind = (above + below) as f64 >= BACKDROP_SHARE * shell as f64
            && above.min(below) as f64 >= c.cluster.min_backdrop_balance * above.max(below) as f64;
        if shell as f64 > c.cluster.max_shell_fraction * near.max(1) as f64 && !wall_behind {
            return Err(format!(
                "{NOT_FREE}: {shell} readings just behind its {near} (a surface continues behind it: an edge, not a rung)"
            ));
        }
        // Each side of the axis on its own: a cylinder rises to both outlines, a face seen
        // edge-on with another receding behind it (a table top's lip and its underside) to one.
        let sides = if c.rung.min_roundness > 0.0 {
            second.cross_section(lo + 0.25 * extent, hi - 0.25 * extent)
        } else {
            [None; 2]
        };
        for (side, x) in ["one", "the other"].into_iter().zip(sides) {
            let Some(x) = x else { continue };
            let round = c.rung.min_roundness * CYLINDER_RISE * x.half_width_m;
            if x.rise_m + 3.0 * x.rise_error_m < round {
                return Err(format!(
                    "flat across its axis on {side} side: its depth rises {:.1} +- {:.1} mm over its {:.0} mm half-width, a cylinder's {:.1} mm (a face seen edge-on, not a rung)",
                    x.rise_m * 1e3,
                    x.rise_error_m * 1e3,
                    x.half_width_m * 1e3,
                    CYLINDER_RISE * x.half_width_m * 1e3
                ));
            }
        }
        let surface = centroid + axis.as_ref() * (0.5 * (lo + hi));
        // The cells' axis can be off by several degrees (one short cell sees little of the
        // rung's yaw), so the first scan's tube misses the rung's ends; the second scan, along
        // the refitted axis, holds the whole rung: the axis is fitted once more to its pixels.
        let refit = second.sum_within(&second.inliers, lo, hi);
        let (axis, tilt) = self.fitted_axis(&refit, down)?;
        let principal = refit.principal_axes().0[0];
        let principal_axis = if principal.x < 0.0 { -principal } else { principal };
        let axis =
            if c.horizontality.level_axis { fused_level_axis(&second, &refit, lo, hi, &axis, down) } else { axis };
        // Rungs are seen from the approach, across the line of sight; an edge receding from the
        // camera (a box's top, a table's side) is not one.
        let inclination = axis.dot(&surface.coords.normalize()).abs().clamp(0.0, 1.0).asin();
        if inclination > c.rung.max_inclination_deg.to_radians() {
            return Err(format!(
                "its axis is {:.0} deg from across the line of sight (at most {:.0}): an edge receding from the camera",
                inclination.to_degrees(),
                c.rung.max_inclination_deg
            ));
        }
        let Some((u, v)) = self.camera.project(&surface).filter(|&(u, v)| self.camera.contains(u, v)) else {
            return Err("its middle is out of view".into());
        };
        // The point count needs the sphere's whole strip of the rung in the image.
        let radius = self.counter.radius();
        let ends = [surface + axis.as_ref() * radius, surface - axis.as_ref() * radius];
        let inside = |p: &Point3<f64>| self.camera.project(p).is_some_and(|(u, v)| self.camera.contains(u, v));
        let border = c.rung.border_px;
        if !ends.iter().all(inside) || v < border || v > self.camera.height as f64 - 1.0 - border {
            return Err("too near the image border for the point count".into());
        }
        let measurement = match backdrop {
            None => self.counter.measure(depth, u, v),
            Some(plane) => self.counter.measure(&self.without_backdrop(depth, &surface, plane), u, v),
        }
        .map_err(|e| format!("point count failed: {e}"))?;
        let diameter = self.model.diameter_m(&measurement);
        let r = &c.rung;
        if !(diameter * 1e3 >= r.min_diameter_mm && diameter * 1e3 <= r.max_diameter_mm) {
            return Err(format!(
                "point-count diameter {:.1} mm outside {:.0}-{:.0} mm: not a rung",
                diameter * 1e3,
                r.min_diameter_mm,
                r.max_diameter_mm
            ));
        }
        let ray = self.camera.ray(u, v);
        let center = measurement.sphere.center + ray * (0.5 * diameter * std::f64::consts::FRAC_PI_4);
        if r.receding_surface_deg > 0.0 {
            let beside = Beside {
                camera: &self.camera,
                rays: &self.rays,
                center,
                axis,
                half_length: 0.25 * extent,
                diameter,
                sigma: c.grid.depth_noise_at_1m_m * center.z * center.z,
            };
            if let Some(s) = beside.receding_surface(depth, r.receding_surface_deg) {
                return Err(format!(
                    "a surface recedes beside it: {} readings turning {:.0} deg from facing the camera, {:.0} mm behind its axis at its outline (a board's or a table's edge seen with its top or underside, not a rung)",
                    s.readings,
                    s.angle_deg,
                    s.behind_m * 1e3
                ));
            }
        }
        let along_down = center.coords.dot(down);
        Ok(Candidate {
            center_m: center,
            axis,
            principal_axis,
            extent_m: extent,
            points: moments.count,
            cells,
            pixel: (u, v),
            diameter_m: diameter,
            point_diameter_m: diameter,
            edge_diameter_m: None,
            edge_seed: EdgeSeed::new(&measurement, diameter),
            sphere_points: measurement.points,
            tilt_rad: tilt,
            height_m: mounting.camera_height_m - along_down,
            horizontal_distance_m: (center.coords - down.as_ref() * along_down).norm(),
        })
    }

    /// The backdrop plane of the readings around a cluster's cells (their rectangle and a cell
    /// above and below, every second pixel of every second row), if one holds as large a share
    /// of them as a cell's must (40 %) with some in front of it, and is one plane.
    fn backdrop_around(&self, depth: &DepthImage, cells: &[Cell], cell_ids: &[usize]) -> Option<Backdrop> {
        let g = &self.config.grid;
        let (mut u0, mut v0, mut u1, mut v1) = (u32::MAX, u32::MAX, 0, 0);
        for &i in cell_ids {
            let c = &cells[i];
            (u0, v0, u1, v1) = (u0.min(c.u0), v0.min(c.v0), u1.max(c.u1), v1.max(c.v1));
        }
        let (v0, v1) = (v0.saturating_sub(g.cell_height_px), (v1 + g.cell_height_px).min(depth.height - 1));
        let readings =
            inverse_depth_readings((depth, &self.rays), (u0, u1, v0, v1), (2 * g.row_step_px.max(1), 2), None);
        let split = crate::backdrop::split(&readings, g.depth_noise_at_1m_m, g.min_cell_points.max(3))?;
        split.sums.single_plane(BACKDROP_MAX_RMS_SIGMAS * g.depth_noise_at_1m_m)
    }

    /// `depth` with the readings of the sphere's window around `surface` that lie on `plane` or
    /// behind it, near enough to be inside the sphere, moved just beyond its reach: the point
    /// count then takes the wall for the background it is, not for readings of the rung (nor
    /// for pixels without depth beside it).
    fn without_backdrop(&self, depth: &DepthImage, surface: &Point3<f64>, plane: &Backdrop) -> DepthImage {
        let mut masked = depth.clone();
        let radius = self.counter.radius();
        // The sphere is re-centred behind the surface by a fraction of the rung's radius: the
        // window of one half again as large holds it, and nothing beyond two radii is inside.
        let Some((u0, v0, u1, v1)) = rung_cylinder::sphere_window(&self.camera, surface, 1.5 * radius) else {
            return masked;
        };
        let reach = (surface.z + 2.0 * radius) as f32;
        let margin = (FRONT_SIGMAS * self.config.grid.depth_noise_at_1m_m) as f32;
        for v in v0..=v1 {
            for u in u0..=u1 {
                let z = masked.get(u, v);
                let (x, y) = self.rays.get(u, v);
                if z > 0.0 && z < reach && !plane.in_front(x, y, z, margin) {
                    masked.set(u, v, reach);
                }
            }
        }
        masked
    }

    /// The principal axis of a line scan's inliers, laid level when so configured (rungs are
    /// level, the paper's premise: the depth noise along the viewing rays then tilts it no
    /// more), with the fitted axis' angle from the horizontal plane; or why it is not a rung's.
    fn fitted_axis(&self, fit: &Moments, down: &Unit<Vector3<f64>>) -> Result<(Unit<Vector3<f64>>, f64), String> {
        let h = &self.config.horizontality;
        let (axes, _) = fit.principal_axes();
        let axis = axes[0];
        let tilt = axis.dot(down).abs().clamp(0.0, 1.0).asin();
        if tilt > h.max_tilt_deg.to_radians() {
            return Err(format!("refitted axis {:.1} deg from horizontal", tilt.to_degrees()));
        }
        if !h.level_axis {
            return Ok((axis, tilt));
        }
        let level = axis.into_inner() - down.as_ref() * axis.dot(down);
        let level = if level.x < 0.0 { -level } else { level };
        Ok((Unit::try_new(level, 1e-9).unwrap_or(axis), tilt))
    }

    /// The pixels near the line `centroid + t axis` for `t` within `span` widened by 0.15 m:
    /// per 1 cm of `t` the count and moments of the inliers (within `axis_inlier_m` of the
    /// line) and the count of the shell (beyond a rung's radius plus 3 depth-noise sigmas, within
    /// `gap_m` more). `None` when the segment leaves the front of the camera.
    fn scan(
        &self,
        depth: &DepthImage,
        centroid: &Point3<f64>,
        axis: &Unit<Vector3<f64>>,
        span: (f64, f64),
        down: &Unit<Vector3<f64>>,
        backdrop: Option<&Backdrop>,
    ) -> Option<LineScan> {
        const REACH_M: f64 = 0.15;
        let c = &self.config.cluster;
        let g = &self.config.grid;
        let (a, b) = (centroid + axis.as_ref() * (span.0 - REACH_M), centroid + axis.as_ref() * (span.1 + REACH_M));
        if a.z < 0.05 || b.z < 0.05 {
            return None;
        }
        let (pa, pb) = (self.camera.project(&a)?, self.camera.project(&b)?);
        let sigma = g.depth_noise_at_1m_m * centroid.z * centroid.z;
        let inner = c.axis_inlier_m.max(0.5e-3 * self.config.rung.max_diameter_mm + 3.0 * sigma);
        let outer = inner + g.gap_m;
        // Only pixels within `margin` of the line's image (perpendicular to its longer image
        // direction) can be within `reach` of the line.
        let reach = outer;
        let z_near = a.z.min(b.z).max(0.2);
        let margin = (self.camera.fx.max(self.camera.fy) * reach / (z_near - reach).max(0.1)).ceil() + 1.0;
        let (w, h) = (depth.width as f64, depth.height as f64);
        let mostly_across = (pb.0 - pa.0).abs() >= (pb.1 - pa.1).abs();
        let (along, across) = if mostly_across { ((pa.0, pb.0), (pa.1, pb.1)) } else { ((pa.1, pb.1), (pa.0, pb.0)) };
        let (along_max, across_max) = if mostly_across { (w - 1.0, h - 1.0) } else { (h - 1.0, w - 1.0) };
        let (s0, s1) = (along.0.min(along.1).max(0.0).floor(), along.0.max(along.1).min(along_max).ceil());
        let offset = span.0 - REACH_M;
        let bins = ((span.1 - span.0 + 2.0 * REACH_M) / BIN_M).ceil().max(1.0) as usize + 1;
        let mut scan = LineScan {
            offset,
            inliers: vec![Moments::default(); bins],
            image: vec![Moments::default(); bins],
            shell: vec![0; bins],
            behind: vec![[0; 2]; bins],
            profile: vec![[[0.0; 6]; 2]; bins],
            max_gap_bins: (c.max_gap_m / BIN_M).round() as usize,
        };
        // Per pixel in f32, relative to the centroid (distances of centimetres, to well under
        // a millimetre); the inliers' moments in f64.
        let (inlier2, inner2, outer2) =
            ((c.axis_inlier_m * c.axis_inlier_m) as f32, (inner * inner) as f32, (outer * outer) as f32);
        let (cx, cy, cz) = (centroid.x as f32, centroid.y as f32, centroid.z as f32);
        let (ax, ay, az) = (axis.x as f32, axis.y as f32, axis.z as f32);
        let view = centroid.coords.normalize();
        let (vx, vy, vz) = (view.x as f32, view.y as f32, view.z as f32);
        let side_dir = axis.cross(&view);
        let (ex, ey, ez) = (side_dir.x as f32, side_dir.y as f32, side_dir.z as f32);
        let (dx, dy, dz) = (down.x as f32, down.y as f32, down.z as f32);
        let backdrop_margin = (FRONT_SIGMAS * g.depth_noise_at_1m_m) as f32;
        let (offset32, per_bin, bins32) = (offset as f32, (1.0 / BIN_M) as f32, bins as f32);
        let mut visit = |u: u32, v: u32| {
            let z = depth.data[(v * depth.width + u) as usize];
            // 0 (no reading), negative and NaN readings are skipped, and those of the backdrop.
            if z.is_nan() || z <= 0.0 {
                return;
            }
            let (x, y) = self.rays.get(u, v);
            if backdrop.is_some_and(|plane| !plane.in_front(x, y, z, backdrop_margin)) {
                return;
            }
            let (wx, wy, wz) = (x * z - cx, y * z - cy, z - cz);
            let t = wx * ax + wy * ay + wz * az;
            let k = (t - offset32) * per_bin;
            if !(k >= 0.0 && k < bins32) {
                return;
            }
            let d2 = wx * wx + wy * wy + wz * wz - t * t;
            if d2 <= inlier2 {
                scan.inliers[k as usize].add(&Vector3::new((x * z) as f64, (y * z) as f64, z as f64));
                scan.image[k as usize].add(&Vector3::new(x as f64, y as f64, 0.0));
                // Across the axis: along the line of sight (depth behind the line) and across it,
                // on one side of the axis or the other.
                let (px, py, pz) = (wx - t * ax, wy - t * ay, wz - t * az);
                let q = (px * vx + py * vy + pz * vz) as f64;
                let s2 = ((d2 as f64) - q * q).max(0.0);
                let side = usize::from(px * ex + py * ey + pz * ez > 0.0);
                let p = &mut scan.profile[k as usize][side];
                for (acc, term) in p.iter_mut().zip([1.0, s2, s2 * s2, q, q * s2, q * q]) {
                    *acc += term;
                }
            } else if d2 > inner2 && d2 <= outer2 {
                scan.shell[k as usize] += 1;
                // From the axis to the reading, across the axis: mostly straight behind the
                // rung along the line of sight, above or below its axis?
                let (px, py, pz) = (wx - t * ax, wy - t * ay, wz - t * az);
                let along_view = px * vx + py * vy + pz * vz;
                if along_view > BEHIND_COS * d2.sqrt() {
                    let below = px * dx + py * dy + pz * dz > 0.0;
                    scan.behind[k as usize][usize::from(below)] += 1;
                }
            }
        };
        let slope = if (along.1 - along.0).abs() > 1e-9 { (across.1 - across.0) / (along.1 - along.0) } else { 0.0 };
        // Every second pixel of every second row (a rung 6 px tall still gives a few per bin),
        // row by row: within `margin` of the line's image across its longer image direction.
        if mostly_across {
            // Each column `u` of the lattice reads every second row from `j0(u)` to `j1(u)`;
            // visited row by row (the image's memory order), the same pixels.
            let rows = |u: f64| {
                let centre = across.0 + slope * (u - along.0);
                ((centre - margin).max(0.0).floor(), (centre + margin).min(across_max).ceil())
            };
            let ((a0, a1), (b0, b1)) = (rows(s0), rows(s1.max(s0)));
            let columns: Vec<(u32, u32, u32)> = (s0 as u32..=(s1.max(s0)) as u32)
                .step_by(SCAN_STEP)
                .filter_map(|u| {
                    let (j0, j1) = rows(u as f64);
                    (j0 <= j1).then_some((u, j0 as u32, j1 as u32))
                })
                .collect();
            for v in (a0.min(b0) as u32)..=(a1.max(b1) as u32) {
                for &(u, j0, j1) in &columns {
                    if v >= j0 && v <= j1 && (v - j0) % SCAN_STEP as u32 == 0 {
                        visit(u, v);
                    }
                }
            }
        } else {
            for v in (s0 as u32..=(s1.max(s0)) as u32).step_by(SCAN_STEP) {
                let centre = across.0 + slope * (v as f64 - along.0);
                let (j0, j1) = ((centre - margin).max(0.0).floor(), (centre + margin).min(across_max).ceil());
                if j0 > j1 {
                    continue;
                }
                for u in (j0 as u32..=j1 as u32).step_by(SCAN_STEP) {
                    visit(u, v);
                }
            }
        }
        Some(scan)
    }

    /// The target under the configured rule, among the candidates on a ladder when
    /// [`TargetConfig::prefer_ladder_rungs`](crate::TargetConfig) says so and there are any.
    fn choose(&self, candidates: &[Candidate]) -> Option<Target> {
        let t = &self.config.target;
        let siblings: Vec<usize> = (0..candidates.len())
            .map(|i| candidates.iter().filter(|c| ladder_siblings(&candidates[i], c)).count())
            .collect();
        let on_ladder = t.prefer_ladder_rungs && siblings.iter().any(|&n| n > 0);
        let eligible = |i: usize| !on_ladder || siblings[i] > 0;
        let among = if on_ladder { ", on a ladder (a rung parallel to it a spacing away)" } else { "" };
        match t.rule {
            TargetRule::MostPoints => {
                candidates.iter().enumerate().filter(|&(i, _)| eligible(i)).max_by_key(|(_, c)| c.points).map(
                    |(index, c)| Target {
                        index,
                        reason: format!(
                            "most points ({}) of {} candidate(s){among}: the paper's rule",
                            c.points,
                            candidates.len()
                        ),
                    },
                )
            }
            TargetRule::NearestHeight => candidates
                .iter()
                .enumerate()
                .filter(|&(i, c)| {
                    eligible(i)
                        && c.height_m >= t.min_height_m
                        && c.height_m <= t.max_height_m
                        && c.horizontal_distance_m <= t.max_distance_m
                })
                .min_by(|(_, a), (_, b)| (a.height_m - t.height_m).abs().total_cmp(&(b.height_m - t.height_m).abs()))
                .map(|(index, c)| Target {
                    index,
                    reason: format!(
                        "reachable and nearest {:.2} m high (axis at {:.2} m, {:.2} m away){among}",
                        t.height_m, c.height_m, c.horizontal_distance_m
                    ),
                }),
        }
    }
}

/// A slope and its standard error, by least squares of `h` on `t` weighted by `w` (a bin's
/// point count: its centroid's variance goes as one over it).
fn weighted_slope(samples: &[(f64, f64, f64)]) -> Option<(f64, f64)> {
    if samples.len() < 4 {
        return None;
    }
    let sw: f64 = samples.iter().map(|s| s.2).sum();
    let (tm, hm) = samples.iter().fold((0.0, 0.0), |(a, b), &(t, h, w)| (a + w * t, b + w * h));
    let (tm, hm) = (tm / sw, hm / sw);
    let stt: f64 = samples.iter().map(|&(t, _, w)| w * (t - tm) * (t - tm)).sum();
    if stt <= 0.0 {
        return None;
    }
    let slope = samples.iter().map(|&(t, h, w)| w * (t - tm) * (h - hm)).sum::<f64>() / stt;
    let residual: f64 = samples.iter().map(|&(t, h, w)| w * (h - hm - slope * (t - tm)).powi(2)).sum();
    // Residual variance of a unit weight over the degrees of freedom, as the slope's variance.
    let unit_variance = residual / (sw * (samples.len() - 2) as f64 / samples.len() as f64);
    Some((slope, (unit_variance / stt).sqrt()))
}

/// The rung's level axis from two independent views of its yaw, weighted by their standard
/// errors: the depth (the bins' 3-D centroids across the axis, against depth noise), and the
/// image (the bins' pixel centroids give the axis' image line; a level line is the plane
/// through it and the camera centre cut by the horizontal, which depth noise does not touch,
/// undetermined as that plane nears the horizontal). `axis` is the level depth fit of `fit`
/// (the inliers within `[lo, hi]`); it is returned as is when either view has too few bins.
fn fused_level_axis(
    scan: &LineScan,
    fit: &Moments,
    lo: f64,
    hi: f64,
    axis: &Unit<Vector3<f64>>,
    down: &Unit<Vector3<f64>>,
) -> Unit<Vector3<f64>> {
    let bins = scan.bins_within(lo, hi);
    let across = Unit::new_normalize(axis.cross(down));
    let centre = fit.mean();
    let depth: Vec<(f64, f64, f64)> = bins
        .clone()
        .filter(|&k| scan.inliers[k].count >= 3)
        .map(|k| {
            let d = scan.inliers[k].mean() - centre;
            (d.dot(axis), d.dot(&across), scan.inliers[k].count as f64)
        })
        .collect();
    let Some((depth_slope, depth_error)) = weighted_slope(&depth) else {
        return *axis;
    };
    let depth_axis = Unit::new_normalize(axis.as_ref() + across.as_ref() * depth_slope);
    let image = scan.sum_within(&scan.image, lo, hi);
    if image.count < 3 {
        return depth_axis;
    }
    let (image_axes, _) = image.principal_axes();
    let (e, m) = (image_axes[0].into_inner(), image.mean());
    let e_across = Vector3::new(-e.y, e.x, 0.0);
    let pixels: Vec<(f64, f64, f64)> = bins
        .filter(|&k| scan.image[k].count >= 3)
        .map(|k| {
            let d = scan.image[k].mean() - m;
            (d.dot(&e), d.dot(&e_across), scan.image[k].count as f64)
        })
        .collect();
    let Some((image_slope, image_error)) = weighted_slope(&pixels) else {
        return depth_axis;
    };
    // The level line imaged along direction `dir` through the pixels' centroid.
    let level_line = |dir: Vector3<f64>| {
        let normal = Vector3::new(m.x, m.y, 1.0).cross(&dir);
        let d = normal.cross(down);
        Unit::try_new(if d.dot(&depth_axis) < 0.0 { -d } else { d }, 1e-12)
    };
    let yaw_of = |d: &Unit<Vector3<f64>>| d.dot(&depth_axis.cross(down)).atan2(d.dot(&depth_axis));
    let (Some(image_axis), Some(perturbed)) =
        (level_line(e + e_across * image_slope), level_line(e + e_across * (image_slope + image_error)))
    else {
        return depth_axis;
    };
    let (image_yaw, image_yaw_error) = (yaw_of(&image_axis), (yaw_of(&perturbed) - yaw_of(&image_axis)).abs());
    let (wd, wi) = (1.0 / depth_error.atan().powi(2).max(1e-12), 1.0 / image_yaw_error.powi(2).max(1e-12));
    let yaw = image_yaw * wi / (wi + wd);
    let turned = depth_axis.as_ref() * yaw.cos() + depth_axis.cross(down) * yaw.sin();
    let turned = Unit::new_normalize(turned);
    if turned.x < 0.0 {
        -turned
    } else {
        turned
    }
}

/// True when `a` and `b` are two rungs of one ladder: parallel within 5 deg, diameters within
/// 5 mm or a fifth of the larger, side by side along their axes (each centre within the other's
/// half-length) and 0.15-0.75 m apart across them (a rung spacing, or two with one missed).
fn ladder_siblings(a: &Candidate, b: &Candidate) -> bool {
    let d = b.center_m - a.center_m;
    let along = d.dot(&a.axis);
    let across = (d - a.axis.as_ref() * along).norm();
    let diameters = (a.diameter_m - b.diameter_m).abs() <= 0.005f64.max(0.2 * a.diameter_m.max(b.diameter_m));
    a.axis.dot(&b.axis).abs() >= 5f64.to_radians().cos()
        && diameters
        && along.abs() <= 0.5 * a.extent_m.min(b.extent_m)
        && (0.15..=0.75).contains(&across)
}

/// True when `b`'s centre lies on `a` (within 30 mm of its axis, inside its extent) and their
/// axes are within 10 deg.
fn same_rung(a: &Candidate, b: &Candidate) -> bool {
    let d = b.center_m - a.center_m;
    let along = d.dot(&a.axis);
    (d - a.axis.as_ref() * along).norm() <= 0.03
        && along.abs() <= 0.5 * a.extent_m
        && a.axis.dot(&b.axis).abs() >= 10f64.to_radians().cos()
}

impl MountingConfig {
    /// Gravity (unit, pointing down) in the optical frame of a camera pitched down by
    /// `camera_pitch_down_deg` and rolled by `camera_roll_deg` about its forward axis.
    ///
    /// ```
    /// let m = rung_detect::MountingConfig { camera_pitch_down_deg: 0.0, camera_roll_deg: 0.0, camera_height_m: 1.0 };
    /// assert!((m.down().into_inner() - nalgebra::Vector3::y()).norm() < 1e-12); // level: down is +y
    /// ```
    pub fn down(&self) -> Unit<Vector3<f64>> {
        let (p, r) = (self.camera_pitch_down_deg.to_radians(), self.camera_roll_deg.to_radians());
        Unit::new_normalize(Vector3::new(p.cos() * r.sin(), p.cos() * r.cos(), p.sin()))
    }

    /// The mounting of a camera whose optical frame sits at `camera` in a frame whose z axis
    /// points up from the floor at z = 0 (REP-105 `odom` or `base_link`): its height, and the
    /// pitch and roll that put gravity where [`MountingConfig::down`] says.
    ///
    /// ```
    /// use nalgebra::{Isometry3, UnitQuaternion, Vector3};
    /// // Optical frame (z forward, x right, y down) of a camera 1.2 m up, pitched down 0.3 rad.
    /// let level = UnitQuaternion::from_basis_unchecked(&[-Vector3::y(), -Vector3::z(), Vector3::x()]);
    /// let pitched = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.3) * level;
    /// let m = rung_detect::MountingConfig::from_camera_pose(&Isometry3::from_parts(Vector3::new(0.1, 0.0, 1.2).into(), pitched));
    /// assert!((m.camera_height_m - 1.2).abs() < 1e-12);
    /// assert!((m.camera_pitch_down_deg - 0.3f64.to_degrees()).abs() < 1e-9);
    /// assert!(m.camera_roll_deg.abs() < 1e-9);
    /// ```
    pub fn from_camera_pose(camera: &nalgebra::Isometry3<f64>) -> Self {
        let down = camera.inverse_transform_vector(&-Vector3::z());
        MountingConfig {
            camera_pitch_down_deg: down.z.clamp(-1.0, 1.0).asin().to_degrees(),
            camera_roll_deg: down.x.atan2(down.y).to_degrees(),
            camera_height_m: camera.translation.vector.z,
        }
    }

    /// A camera pose (odom, z up, the floor at z = 0) with this mounting: its height, pitch
    /// and roll (its heading is arbitrary).
    ///
    /// ```
    /// let m = rung_detect::MountingConfig { camera_pitch_down_deg: 12.0, camera_roll_deg: -1.5, camera_height_m: 0.9 };
    /// let back = rung_detect::MountingConfig::from_camera_pose(&m.camera_pose());
    /// assert!((back.camera_pitch_down_deg - 12.0).abs() < 1e-9 && (back.camera_roll_deg + 1.5).abs() < 1e-9);
    /// assert!((back.camera_height_m - 0.9).abs() < 1e-12);
    /// ```
    pub fn camera_pose(&self) -> nalgebra::Isometry3<f64> {
        let (p, r) = (self.camera_pitch_down_deg.to_radians(), self.camera_roll_deg.to_radians());
        let down = Vector3::new(p.cos() * r.sin(), p.cos() * r.cos(), p.sin());
        let rotation = nalgebra::UnitQuaternion::rotation_between(&down, &-Vector3::z())
            .unwrap_or_else(|| nalgebra::UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
        nalgebra::Isometry3::from_parts(Vector3::new(0.0, 0.0, self.camera_height_m).into(), rotation)
    }
}

/// How a cluster with a surface continuing behind it is refused.
const NOT_FREE: &str = "not free-standing";

/// The backdrops of a cluster's cells are one plane when their inliers lie about the plane
/// fitted to them all within this many noise sigmas (rms; one plane's inliers, taken within 2.5
/// sigmas, give about 0.8).
const BACKDROP_MAX_RMS_SIGMAS: f64 = 1.5;

/// A shell reading is straight behind the axis when its offset from the axis is within
/// acos(0.7) = 46 deg of the line of sight.
const BEHIND_COS: f32 = 0.7;

/// A shell whose readings are at least this share straight behind the axis may be a wall.
const BACKDROP_SHARE: f64 = 0.8;

/// A candidate's end this near the image's border may be cut by it, px.
const END_BORDER_PX: f64 = 8.0;

/// The line scans read every this many pixels along and across the line.
const SCAN_STEP: usize = 2;

/// Bin width along a cluster's axis, m.
const BIN_M: f64 = 0.01;

/// What [`Detector::scan`] found along a line.
struct LineScan {
    /// `t` of the first bin's start.
    offset: f64,
    inliers: Vec<Moments>,
    /// The inliers' normalised image coordinates `(x, y, 0)`, per bin.
    image: Vec<Moments>,
    shell: Vec<usize>,
    /// Of the shell, the readings straight behind the axis along the line of sight, above and
    /// below it, per bin.
    behind: Vec<[usize; 2]>,
    /// The inliers' cross-section per bin, each side of the axis apart: sums of `1, s^2, s^4,
    /// q, q s^2, q^2` with `s` a reading's offset across the axis and the line of sight and `q`
    /// its depth behind the axis line along the line of sight (see
    /// [`LineScan::cross_section`]).
    profile: Vec<[[f64; 6]; 2]>,
    max_gap_bins: usize,
}

/// A candidate's cross-section: how far its depth rises from its middle to its outline.
#[derive(Debug, Clone, Copy, PartialEq)]
struct CrossSection {
    /// The rise `b r^2` of the fit `q = a + b s^2` over the half-width `r`, m.
    rise_m: f64,
    /// Its standard error, m.
    rise_error_m: f64,
    /// The half-width, `sqrt(3 mean(s^2))` (the readings spread evenly across it), m.
    half_width_m: f64,
}

/// A cylinder's rise over its half-width `r` in the fit of [`CrossSection`]: `0.736 r` for
/// readings spread evenly across its image (the least-squares `b` of `1 - sqrt(1 - s^2)` on
/// `s^2` over `[-1, 1]`).
const CYLINDER_RISE: f64 = 0.736;

impl LineScan {
    fn bin(&self, t: f64) -> usize {
        (((t - self.offset) / BIN_M).floor().max(0.0) as usize).min(self.inliers.len() - 1)
    }

    /// The run of bins with inliers through `t = 0` (gaps up to `max_gap_bins` bridged), ending
    /// before a bin whose shell holds more readings than its inliers (a rail or a post: what
    /// the rung ends at), as `(lo, hi)` in `t`.
    fn extent(&self) -> (f64, f64) {
        let n = self.inliers.len() as isize;
        let start = self.bin(0.0) as isize;
        let walk = |step: isize| {
            let (mut k, mut last, mut gap) = (start, start, 0usize);
            while k >= 0 && k < n {
                let (on, around) = (self.inliers[k as usize].count, self.shell[k as usize]);
                if around > on && k != start {
                    break;
                }
                if on > 0 {
                    last = k;
                    gap = 0;
                } else {
                    gap += 1;
                    if gap > self.max_gap_bins {
                        break;
                    }
                }
                k += step;
            }
            last
        };
        let (lo, hi) = (walk(-1), walk(1));
        (self.offset + lo as f64 * BIN_M, self.offset + (hi + 1) as f64 * BIN_M)
    }

    /// The bins within `[lo, hi]`.
    fn bins_within(&self, lo: f64, hi: f64) -> std::ops::RangeInclusive<usize> {
        self.bin(lo)..=self.bin(hi - 1e-9)
    }

    /// The moments of `per_bin` (the inliers' or their image's) summed over `[lo, hi]`.
    fn sum_within(&self, per_bin: &[Moments], lo: f64, hi: f64) -> Moments {
        let mut m = Moments::default();
        self.bins_within(lo, hi).for_each(|k| m.merge(&per_bin[k]));
        m
    }

    /// The inliers' cross-section over `[lo, hi]`: `None` with fewer than 8 readings or no
    /// spread across the axis.
    fn cross_section(&self, lo: f64, hi: f64) -> [Option<CrossSection>; 2] {
        [0, 1].map(|side| {
            if hi <= lo {
                return None;
            }
            let mut s = [0f64; 6];
            for k in self.bins_within(lo, hi) {
                s.iter_mut().zip(&self.profile[k][side]).for_each(|(a, b)| *a += b);
            }
            let [n, s2, s4, q, qs2, qq] = s;
            let det = n * s4 - s2 * s2;
            if n < 8.0 || det <= 1e-18 * n * n {
                return None;
            }
            let b = (n * qs2 - s2 * q) / det;
            let a = (q - b * s2) / n;
            let residual = (qq - 2.0 * a * q - 2.0 * b * qs2 + n * a * a + 2.0 * a * b * s2 + b * b * s4).max(0.0);
            let sigma2 = residual / (n - 2.0);
            let b_error = (sigma2 * n / det).sqrt();
            let r2 = 3.0 * s2 / n;
            Some(CrossSection { rise_m: b * r2, rise_error_m: b_error * r2, half_width_m: r2.sqrt() })
        })
    }

    /// Inlier and shell counts of the bins within `[lo, hi]`, and of the shell the readings
    /// straight behind the axis above and below it.
    fn counts_within(&self, lo: f64, hi: f64) -> (usize, usize, [usize; 2]) {
        if hi <= lo {
            return (0, 0, [0; 2]);
        }
        let range = self.bins_within(lo, hi);
        let behind = range.clone().fold([0; 2], |acc, k| [acc[0] + self.behind[k][0], acc[1] + self.behind[k][1]]);
        (range.clone().map(|k| self.inliers[k].count).sum(), range.map(|k| self.shell[k]).sum(), behind)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix3, Rotation3};
    use proptest::prelude::*;

    #[test]
    fn weighted_slope_is_exact_on_a_line_and_its_error_grows_with_the_scatter() {
        let line: Vec<(f64, f64, f64)> = (0..10).map(|i| (i as f64, 0.5 + 0.1 * i as f64, 1.0 + i as f64)).collect();
        let (slope, error) = weighted_slope(&line).unwrap();
        assert!((slope - 0.1).abs() < 1e-12 && error < 1e-9, "{slope} {error}");
        // +-1 alternating about the line: the slope's error is the scatter over the spread of t.
        let scattered: Vec<(f64, f64, f64)> =
            (0..10).map(|i| (i as f64, 0.1 * i as f64 + if i % 2 == 0 { 1.0 } else { -1.0 }, 1.0)).collect();
        let (_, error) = weighted_slope(&scattered).unwrap();
        let stt: f64 = (0..10).map(|i| (i as f64 - 4.5).powi(2)).sum();
        assert!(error > 0.5 / stt.sqrt() && error < 2.0 / stt.sqrt(), "{error}");
        assert!(weighted_slope(&line[..3]).is_none());
    }

    /// A line scan of one bin whose inliers' cross-section is `q(s)` on each side of the axis.
    fn scan_of(profile: impl Fn(f64) -> f64) -> LineScan {
        let mut sums = [[0.0; 6]; 2];
        for (side, sign) in [(0, -1.0), (1, 1.0)] {
            for i in 0..200 {
                let s = sign * 0.015 * (i as f64 + 0.5) / 200.0;
                let (q, s2) = (profile(s), s * s);
                for (acc, term) in sums[side].iter_mut().zip([1.0, s2, s2 * s2, q, q * s2, q * q]) {
                    *acc += term;
                }
            }
        }
        LineScan {
            offset: 0.0,
            inliers: vec![Moments::default()],
            image: vec![Moments::default()],
            shell: vec![0],
            behind: vec![[0; 2]],
            profile: vec![sums],
            max_gap_bins: 0,
        }
    }

    #[test]
    fn a_cylinder_rises_to_both_outlines_and_an_edge_to_one() {
        let r = 0.015;
        let cylinder = |s: f64| -(r * r - s * s).max(0.0).sqrt();
        let [a, b] = scan_of(cylinder).cross_section(0.0, 0.01).map(Option::unwrap);
        for x in [a, b] {
            assert!((x.half_width_m - r).abs() < 1e-4, "{x:?}");
            assert!((x.rise_m - CYLINDER_RISE * r).abs() < 0.05 * CYLINDER_RISE * r, "{x:?}");
        }
        // A face seen edge-on with its other face receding on one side: flat there.
        let edge = |s: f64| if s < 0.0 { 0.0 } else { 0.8 * s };
        let [flat, rising] = scan_of(edge).cross_section(0.0, 0.01).map(Option::unwrap);
        assert!(flat.rise_m.abs() < 1e-6 && rising.rise_m > 0.5 * CYLINDER_RISE * r, "{flat:?} {rising:?}");
    }

    proptest! {
        /// Gravity from the mounting formula equals the one from composing the rotations
        /// (heading, pitch down about y, roll about the forward x, then the optical axes).
        #[test]
        fn down_matches_the_composed_rotation(pitch in -30.0f64..45.0, roll in -10.0f64..10.0, heading in -3.0f64..3.0) {
            #[rustfmt::skip]
            let optical = Rotation3::from_matrix_unchecked(Matrix3::new(
                0.0, 0.0, 1.0,
                -1.0, 0.0, 0.0,
                0.0, -1.0, 0.0,
            ));
            let world_from_optical = Rotation3::from_axis_angle(&Vector3::z_axis(), heading)
                * Rotation3::from_axis_angle(&Vector3::y_axis(), pitch.to_radians())
                * Rotation3::from_axis_angle(&Vector3::x_axis(), roll.to_radians())
                * optical;
            let expected = world_from_optical.inverse() * -Vector3::z();
            let m = MountingConfig { camera_pitch_down_deg: pitch, camera_roll_deg: roll, camera_height_m: 1.0 };
            prop_assert!((m.down().into_inner() - expected).norm() < 1e-12);
        }
    }
}
