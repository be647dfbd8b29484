//! The seed grid (§V-E): per cell the nearest reading, the foreground within a depth band of it,
//! and the PCA of the foreground's 3-D points.

use nalgebra::{Matrix3, Point3, Unit, Vector3};
use rung_rgbd::{DepthImage, PixelRays};
use wide::f32x4;

use crate::backdrop::{self, BackdropSplit, PlaneSums};
use crate::{GridConfig, HorizontalityConfig};

/// Why a cell was kept or not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CellVerdict {
    /// Fewer foreground readings than `min_cell_points`.
    Empty,
    /// The surface continues behind the foreground band (a floor, a wall, a box top).
    NotFree,
    /// The foreground is not elongated.
    Blob,
    /// The principal axis is not horizontal.
    Tilted,
    /// The foreground is wider across its axis than a rung.
    Thick,
    /// The foreground fills the cell and continues, as full and at its depth, over the cell
    /// above or below: a surface taller than any rung (a wall, a box's face).
    Surface,
    /// A horizontal, elongated, free-standing foreground: a rung seed.
    Kept,
}

/// First and second moments of a set of 3-D points (sums, so that cells merge by addition).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    /// How many points.
    pub count: usize,
    /// The sum of the points, m.
    pub sum: Vector3<f64>,
    /// The sum of the points' outer products `p p^T`, m^2.
    pub outer: Matrix3<f64>,
}

impl Default for Moments {
    fn default() -> Self {
        Moments { count: 0, sum: Vector3::zeros(), outer: Matrix3::zeros() }
    }
}

impl Moments {
    /// Adds point `p`.
    pub fn add(&mut self, p: &Vector3<f64>) {
        self.count += 1;
        self.sum += p;
        self.outer += p * p.transpose();
    }

    /// Adds the points of `other`.
    pub fn merge(&mut self, other: &Moments) {
        self.count += other.count;
        self.sum += other.sum;
        self.outer += other.outer;
    }

    /// The points' mean (the origin when there is none).
    pub fn mean(&self) -> Point3<f64> {
        Point3::from(self.sum / self.count.max(1) as f64)
    }

    /// The principal axes: unit eigenvectors and eigenvalues (m^2), largest first.
    ///
    /// ```
    /// let mut m = rung_detect::Moments::default();
    /// for i in 0..11 {
    ///     m.add(&nalgebra::Vector3::new(0.01 * i as f64, 0.0, 1.0));
    ///     m.add(&nalgebra::Vector3::new(0.01 * i as f64, 0.002, 1.0));
    /// }
    /// let (axes, values) = m.principal_axes();
    /// assert!((axes[0].x.abs() - 1.0).abs() < 1e-9 && (values[0] - 0.001).abs() < 1e-9);
    /// ```
    pub fn principal_axes(&self) -> ([Unit<Vector3<f64>>; 3], [f64; 3]) {
        let n = self.count.max(1) as f64;
        let mean = self.sum / n;
        let covariance = self.outer / n - mean * mean.transpose();
        let eigen = covariance.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
        let axis = |i: usize| {
            let mut v: Vector3<f64> = eigen.eigenvectors.column(order[i]).into_owned();
            if v.x < 0.0 || (v.x == 0.0 && v.y < 0.0) {
                v = -v;
            }
            Unit::new_normalize(v)
        };
        ([axis(0), axis(1), axis(2)], order.map(|i| eigen.eigenvalues[i].max(0.0)))
    }
}

/// One grid cell: its pixel rectangle, its foreground and the verdict on it.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// First pixel column (the pixel ranges are inclusive).
    pub u0: u32,
    /// Last pixel column.
    pub u1: u32,
    /// First pixel row.
    pub v0: u32,
    /// Last pixel row.
    pub v1: u32,
    /// The cell's nearest reading (m; 0 when the cell has none).
    pub nearest_m: f64,
    /// Valid readings on the rows read.
    pub readings: usize,
    /// The foreground: readings within the band of the nearest.
    pub moments: Moments,
    /// Readings in the gap just behind the band.
    pub gap_points: usize,
    /// The foreground's principal axis (unit, optical frame; `x` when the cell is empty).
    pub axis: Unit<Vector3<f64>>,
    /// The principal axis' angle from the horizontal plane, rad.
    pub tilt_rad: f64,
    /// The elongation: principal over second standard deviation.
    pub elongation: f64,
    /// The foreground's width across the axis, `sqrt(12 * second eigenvalue)`, m.
    pub thickness_m: f64,
    /// Whether the cell was kept, and if not why.
    pub verdict: CellVerdict,
    /// For the clustering (kept cells only): the foreground points on a grid of
    /// `sample_step_px` (and the cell's last row read and last column).
    pub samples: Vec<[f32; 3]>,
    /// A kept cell's backdrop: the sums of the readings of the plane behind its foreground (a
    /// wall close behind a rung), from which the cluster takes its wall. A cell kept only in
    /// front of that plane (the wall filling its gap or its band) has as its foreground what
    /// lies more than the noise in front of it.
    pub backdrop: Option<PlaneSums>,
}

/// Cuts `depth` into cells and judges each; `down` is gravity in the optical frame.
/// `max_rung_diameter_m` bounds a rung's height, above which a full foreground is a surface; a
/// kept cell's backdrop is kept when it lies within `backdrop_reach_m` behind the foreground
/// (farther, nothing the cluster measures reaches it).
#[allow(clippy::too_many_arguments)]
pub(crate) fn analyse_cells(
    depth: &DepthImage,
    rays: &PixelRays,
    grid: &GridConfig,
    shape: &HorizontalityConfig,
    sample_step_px: u32,
    max_rung_diameter_m: f64,
    backdrop_reach_m: f64,
    down: &Unit<Vector3<f64>>,
) -> Vec<Cell> {
    let (w, h) = (depth.width, depth.height);
    let mut cells = Vec::new();
    let step = sample_step_px.max(1);
    let mut samples: Vec<[f32; 3]> = Vec::new();
    let max_tilt = shape.max_tilt_deg.to_radians();
    for v0 in (0..h).step_by(grid.cell_height_px as usize) {
        for u0 in (0..w).step_by(grid.cell_width_px as usize) {
            let (u1, v1) = ((u0 + grid.cell_width_px).min(w) - 1, (v0 + grid.cell_height_px).min(h) - 1);
            // The nearest reading (0, negative values and NaN are no reading), four at a time.
            let mut nearest4 = f32x4::splat(f32::INFINITY);
            let mut nearest = f32::INFINITY;
            for v in v0..=v1 {
                let row = &depth.data[(v * w) as usize..][u0 as usize..=u1 as usize];
                let chunks = row.chunks_exact(4);
                for &z in chunks.remainder() {
                    nearest = if z > 0.0 { nearest.min(z) } else { nearest };
                }
                for chunk in chunks {
                    let z = f32x4::from(<[f32; 4]>::try_from(chunk).expect("chunks of 4"));
                    nearest4 = nearest4.min(z.simd_gt(f32x4::ZERO).select(z, f32x4::splat(f32::INFINITY)));
                }
            }
            let nearest = nearest4.to_array().into_iter().fold(nearest, f32::min);
            let mut cell = Cell {
                u0,
                u1,
                v0,
                v1,
                nearest_m: 0.0,
                readings: 0,
                moments: Moments::default(),
                gap_points: 0,
                axis: Vector3::x_axis(),
                tilt_rad: 0.0,
                elongation: 0.0,
                thickness_m: 0.0,
                verdict: CellVerdict::Empty,
                samples: Vec::new(),
                backdrop: None,
            };
            if nearest.is_finite() {
                cell.nearest_m = nearest as f64;
                let band = (nearest as f64 + grid.band_m(nearest as f64)) as f32;
                let gap = band + grid.gap_m as f32;
                samples.clear();
                let mut stats = RowStats::default();
                let row_step = grid.row_step_px.max(1);
                for v in (v0..=v1).step_by(row_step as usize) {
                    let row = &depth.data[(v * w + u0) as usize..=(v * w + u1) as usize];
                    let (xs, ys) = rays.row(v, u0, u1);
                    stats.add_row(row, xs, ys, band, gap);
                    if on_sample_row(v, (v0, v1), row_step, step) {
                        let last = row.len() - 1;
                        for i in (0..row.len())
                            .step_by(step as usize)
                            .chain((!last.is_multiple_of(step as usize)).then_some(last))
                        {
                            let z = row[i];
                            if z > 0.0 && z <= band {
                                samples.push([xs[i] * z, ys[i] * z, z]);
                            }
                        }
                    }
                }
                let (s, n, readings) = (stats.sums, stats.foreground as usize, stats.readings as usize);
                cell.gap_points = stats.gap as usize;
                cell.readings = readings;
                cell.moments = Moments {
                    count: n,
                    sum: Vector3::new(s[0], s[1], s[2]),
                    outer: Matrix3::new(s[3], s[4], s[5], s[4], s[6], s[7], s[5], s[7], s[8]),
                };
                judge(&mut cell, grid, shape, max_tilt, down);
                if cell.verdict == CellVerdict::Kept {
                    cell.samples = samples.clone();
                } else if matches!(cell.verdict, CellVerdict::NotFree | CellVerdict::Tilted | CellVerdict::Thick)
                    // A foreground with an empty gap and readings beyond it stands apart from
                    // what is behind: no backdrop plane changes it.
                    && !(cell.gap_points == 0 && cell.readings > cell.moments.count)
                {
                    judge_before_backdrop(&mut cell, (depth, rays), (grid, shape), (max_tilt, down), step);
                }
            }
            cells.push(cell);
        }
    }
    mark_surfaces(&mut cells, w.div_ceil(grid.cell_width_px) as usize, rays, grid, max_rung_diameter_m);
    for cell in cells.iter_mut().filter(|c| c.verdict == CellVerdict::Kept && c.backdrop.is_none()) {
        cell.backdrop = backdrop_behind(cell, depth, rays, grid, step, backdrop_reach_m);
    }
    cells
}

/// Kept cells that are part of a surface taller than a rung become [`CellVerdict::Surface`]: a
/// full cell whose full neighbours above and below at its depth (itself included) make a
/// foreground taller than `max_rung_diameter_m`.
fn mark_surfaces(cells: &mut [Cell], columns: usize, rays: &PixelRays, grid: &GridConfig, max_rung_diameter_m: f64) {
    let fill = grid.surface_fill_fraction;
    // Full: the foreground covers `fill` of the pixels read, not merely of the readings: a
    // rung against a background out of range (or lost to the sensor) has no readings around it,
    // yet covers only its own rows of the cell.
    let row_step = grid.row_step_px.max(1);
    let full = |cell: &Cell| {
        let rows = (cell.v1 - cell.v0) / row_step + 1;
        let pixels = (cell.u1 - cell.u0 + 1) * rows;
        cell.moments.count as f64 >= fill * pixels as f64
    };
    let surfaces: Vec<usize> = (0..cells.len())
        .filter(|&i| {
            let cell = &cells[i];
            if cell.verdict != CellVerdict::Kept || !full(cell) {
                return false;
            }
            let band = grid.band_m(cell.nearest_m);
            let continues = |other: Option<&Cell>| {
                other.is_some_and(|o| o.nearest_m > 0.0 && (o.nearest_m - cell.nearest_m).abs() <= band && full(o))
            };
            let above = i.checked_sub(columns).map(|k| &cells[k]);
            let run = 1 + usize::from(continues(above)) + usize::from(continues(cells.get(i + columns)));
            // The cell's height seen at its depth, of which at least `fill` is foreground.
            let cell_height = (rays.get(cell.u0, cell.v1).1 - rays.get(cell.u0, cell.v0).1) as f64
                * (cell.v1 - cell.v0 + 1) as f64
                / (cell.v1 - cell.v0).max(1) as f64
                * cell.nearest_m;
            run as f64 * fill * cell_height > max_rung_diameter_m
        })
        .collect();
    for i in surfaces {
        cells[i].verdict = CellVerdict::Surface;
        cells[i].samples = Vec::new();
    }
}

/// A cell's foreground sums (x, y, z, xx, xy, xz, yy, yz, zz; in f64 across rows) and counts.
#[derive(Default)]
struct RowStats {
    sums: [f64; 9],
    foreground: u32,
    readings: u32,
    gap: u32,
}

impl RowStats {
    /// Adds a row's readings `z` (with their rays `x`, `y`): foreground within `band` (of the
    /// readings above 0), gap within `gap`. Four pixels at a time: strict floating-point order
    /// keeps the compiler from vectorising a single accumulator.
    fn add_row(&mut self, z: &[f32], x: &[f32], y: &[f32], band: f32, gap: f32) {
        let zero = f32x4::ZERO;
        let (band4, gap4) = (f32x4::splat(band), f32x4::splat(gap));
        let mut acc = [zero; 9];
        let mut counts = [zero; 3];
        let mut add = |z: f32x4, x: f32x4, y: f32x4| {
            let valid = z.simd_gt(zero);
            let near = valid & z.simd_le(band4);
            let behind = z.simd_gt(band4) & z.simd_le(gap4);
            let zf = near.select(z, zero);
            let (px, py) = (x * zf, y * zf);
            let terms = [px, py, zf, px * px, px * py, px * zf, py * py, py * zf, zf * zf];
            for (a, t) in acc.iter_mut().zip(terms) {
                *a += t;
            }
            let one = f32x4::ONE;
            counts[0] += near.select(one, zero);
            counts[1] += valid.select(one, zero);
            counts[2] += behind.select(one, zero);
        };
        let lanes = |s: &[f32]| f32x4::from(<[f32; 4]>::try_from(s).expect("chunks of 4"));
        let tail = z.len() - z.len() % 4;
        for ((z, x), y) in z.chunks_exact(4).zip(x.chunks_exact(4)).zip(y.chunks_exact(4)) {
            add(lanes(z), lanes(x), lanes(y));
        }
        for i in tail..z.len() {
            let lane0 = |v: f32| f32x4::new([v, 0.0, 0.0, 0.0]);
            add(lane0(z[i]), lane0(x[i]), lane0(y[i]));
        }
        for (s, a) in self.sums.iter_mut().zip(acc) {
            *s += a.reduce_add() as f64;
        }
        // Counts of at most a cell's width per lane: exact in f32.
        self.foreground += counts[0].reduce_add() as u32;
        self.readings += counts[1].reduce_add() as u32;
        self.gap += counts[2].reduce_add() as u32;
    }
}

/// Whether row `v` of a cell spanning rows `v0..=v1`, read every `row_step` rows, holds
/// clustering samples: the sample grid includes the cell's last row and column, so that
/// neighbouring cells' samples are a pixel or two apart: every `sample_step` pixel rows (at
/// least every row read), and the last.
fn on_sample_row(v: u32, (v0, v1): (u32, u32), row_step: u32, sample_step: u32) -> bool {
    (v - v0).is_multiple_of(sample_step.max(row_step)) || v + row_step > v1
}

/// The readings of the pixels `u0..=u1` x `v0..=v1`, every `row_step`-th row from `v0` and
/// every `column_step`-th column from `u0`, as `(x, y, 1 / z, on the sample grid)` for
/// [`backdrop::split`]: the grid of [`analyse_cells`]'s samples for a cell of that rectangle
/// with `sample_step`, or none marked.
pub(crate) fn inverse_depth_readings(
    (depth, rays): (&DepthImage, &PixelRays),
    (u0, u1, v0, v1): (u32, u32, u32, u32),
    (row_step, column_step): (u32, usize),
    sample_step: Option<u32>,
) -> Vec<(f32, f32, f32, bool)> {
    let mut out = Vec::new();
    for v in (v0..=v1).step_by(row_step as usize) {
        let sampled = sample_step.filter(|&step| on_sample_row(v, (v0, v1), row_step, step));
        let row = &depth.data[(v * depth.width + u0) as usize..=(v * depth.width + u1) as usize];
        let (xs, ys) = rays.row(v, u0, u1);
        let last = row.len() - 1;
        for (i, &z) in row.iter().enumerate().step_by(column_step) {
            if z > 0.0 {
                let sample = sampled.is_some_and(|step| i % step as usize == 0 || i == last);
                out.push((xs[i], ys[i], 1.0 / z, sample));
            }
        }
    }
    out
}

/// The cell's readings split by a backdrop plane ([`backdrop::split`]), with those on the
/// clustering's sample grid marked as [`analyse_cells`] takes its samples.
fn split_by_backdrop(
    cell: &Cell,
    depth: &DepthImage,
    rays: &PixelRays,
    grid: &GridConfig,
    sample_step: u32,
) -> Option<BackdropSplit> {
    let readings = |column_step: usize| {
        let rect = (cell.u0, cell.u1, cell.v0, cell.v1);
        inverse_depth_readings((depth, rays), rect, (grid.row_step_px.max(1), column_step), Some(sample_step))
    };
    let (noise, min_points) = (grid.depth_noise_at_1m_m, grid.min_cell_points.max(3));
    // Most cells hold no backdrop with something in front (a floor, a wall alone, a rail):
    // every second column tells so at half the cost.
    backdrop::split(&readings(2), noise, min_points.div_ceil(2))?;
    backdrop::split(&readings(1), noise, min_points)
}

/// A cell kept: the backdrop plane behind its foreground, if one fills the rest of the cell
/// with the foreground in front of it, within `reach_m` behind (a wall a few centimetres behind
/// a rung fills the shell around it, where a rung's end meets its rail).
fn backdrop_behind(
    cell: &Cell,
    depth: &DepthImage,
    rays: &PixelRays,
    grid: &GridConfig,
    sample_step: u32,
    reach_m: f64,
) -> Option<PlaneSums> {
    let split = split_by_backdrop(cell, depth, rays, grid, sample_step)?;
    let centre = cell.moments.mean();
    let behind = split.sums.solve()?.depth_at(centre.x / centre.z, centre.y / centre.z) - centre.z;
    // Most of the foreground in front of it: a plane through the rung's own front is not one.
    (behind <= reach_m && 2 * split.foreground.len() >= cell.moments.count).then_some(split.sums)
}

/// A cell not kept for its gap, tilt or thickness may hold a rung in front of a wall close
/// behind it, the wall filling its gap (not free) or its band (the wall's noisy readings tilt
/// and thicken the foreground): what stands in front of the cell's backdrop plane is judged as a
/// foreground of its own, the plane standing for the free space behind. The cell is kept so, or
/// left as it was.
fn judge_before_backdrop(
    cell: &mut Cell,
    (depth, rays): (&DepthImage, &PixelRays),
    (grid, shape): (&GridConfig, &HorizontalityConfig),
    (max_tilt, down): (f64, &Unit<Vector3<f64>>),
    sample_step: u32,
) {
    let Some(split) = split_by_backdrop(cell, depth, rays, grid, sample_step) else { return };
    // Of what stands in front of the plane, the band of its nearest reading and the gap behind
    // the band, as for the whole cell: a floor or a box top in front of the wall still
    // continues behind its nearest edge.
    let nearest = split.foreground.iter().map(|(p, _)| p[2]).fold(f32::INFINITY, f32::min);
    let band = (nearest as f64 + grid.band_m(nearest as f64)) as f32;
    let gap = band + grid.gap_m as f32;
    let mut moments = Moments::default();
    let mut gap_points = 0;
    for (p, _) in &split.foreground {
        if p[2] <= band {
            moments.add(&Vector3::new(p[0] as f64, p[1] as f64, p[2] as f64));
        } else if p[2] <= gap {
            gap_points += 1;
        }
    }
    let mut trial = Cell { moments, gap_points, ..cell.clone() };
    judge(&mut trial, grid, shape, max_tilt, down);
    if trial.verdict == CellVerdict::Kept {
        trial.samples =
            split.foreground.iter().filter(|(p, sample)| *sample && p[2] <= band).map(|(p, _)| *p).collect();
        trial.backdrop = Some(split.sums);
        *cell = trial;
    }
}

fn judge(cell: &mut Cell, grid: &GridConfig, shape: &HorizontalityConfig, max_tilt: f64, down: &Unit<Vector3<f64>>) {
    let n = cell.moments.count;
    if n < grid.min_cell_points.max(3) {
        cell.verdict = CellVerdict::Empty;
        return;
    }
    let (axes, values) = cell.moments.principal_axes();
    cell.axis = axes[0];
    cell.tilt_rad = axes[0].dot(down).abs().clamp(0.0, 1.0).asin();
    cell.elongation = (values[0] / values[1].max(1e-12)).sqrt();
    cell.thickness_m = (12.0 * values[1]).sqrt();
    cell.verdict = if cell.gap_points as f64 > grid.max_gap_fraction * n as f64 {
        CellVerdict::NotFree
    } else if cell.elongation < shape.min_elongation {
        CellVerdict::Blob
    } else if cell.tilt_rad > max_tilt {
        CellVerdict::Tilted
    } else if cell.thickness_m > shape.max_thickness_m {
        CellVerdict::Thick
    } else {
        CellVerdict::Kept
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// The four-lane row sums equal plain sums in f64, and the counts are exact, for rows
        /// of any length with missing (0), negative and NaN readings.
        #[test]
        fn row_stats_equal_plain_sums(
            row in proptest::collection::vec((prop_oneof![Just(0.0f32), Just(-1.0), Just(f32::NAN), 0.5f32..3.0], -0.6f32..0.6, -0.5f32..0.5), 1..60),
            band in 0.8f32..2.0,
        ) {
            let (z, (x, y)): (Vec<f32>, (Vec<f32>, Vec<f32>)) = row.iter().map(|&(z, x, y)| (z, (x, y))).unzip();
            let gap = band + 0.06;
            let mut stats = RowStats::default();
            stats.add_row(&z, &x, &y, band, gap);
            let mut expected = [0f64; 9];
            let (mut near, mut valid, mut behind) = (0, 0, 0);
            for i in 0..z.len() {
                valid += u32::from(z[i] > 0.0);
                behind += u32::from(z[i] > band && z[i] <= gap);
                if z[i] > 0.0 && z[i] <= band {
                    near += 1;
                    let p = [(x[i] * z[i]) as f64, (y[i] * z[i]) as f64, z[i] as f64];
                    let terms = [p[0], p[1], p[2], p[0] * p[0], p[0] * p[1], p[0] * p[2], p[1] * p[1], p[1] * p[2], p[2] * p[2]];
                    expected.iter_mut().zip(terms).for_each(|(e, t)| *e += t);
                }
            }
            prop_assert_eq!((stats.foreground, stats.readings, stats.gap), (near, valid, behind));
            for (s, e) in stats.sums.iter().zip(expected) {
                prop_assert!((s - e).abs() <= 1e-5 * (1.0 + e.abs()), "{} vs {}", s, e);
            }
        }
    }
}
