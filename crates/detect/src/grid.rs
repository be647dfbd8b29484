//! The seed grid (§V-E): per cell the nearest reading, the foreground within a depth band of it,
//! and the PCA of the foreground's 3-D points.

use nalgebra::{Matrix3, Point3, Unit, Vector3};
use rung_rgbd::{DepthImage, PixelRays};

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
    /// A horizontal, elongated, free-standing foreground: a rung seed.
    Kept,
}

/// First and second moments of a set of 3-D points (sums, so that cells merge by addition).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Moments {
    pub count: usize,
    pub sum: Vector3<f64>,
    pub outer: Matrix3<f64>,
}

impl Default for Moments {
    fn default() -> Self {
        Moments { count: 0, sum: Vector3::zeros(), outer: Matrix3::zeros() }
    }
}

impl Moments {
    pub fn add(&mut self, p: &Vector3<f64>) {
        self.count += 1;
        self.sum += p;
        self.outer += p * p.transpose();
    }

    pub fn merge(&mut self, other: &Moments) {
        self.count += other.count;
        self.sum += other.sum;
        self.outer += other.outer;
    }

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
    /// Inclusive pixel ranges.
    pub u0: u32,
    pub u1: u32,
    pub v0: u32,
    pub v1: u32,
    /// The cell's nearest reading (m; 0 when the cell has none).
    pub nearest_m: f64,
    /// The foreground: readings within the band of the nearest.
    pub moments: Moments,
    /// Readings in the gap just behind the band.
    pub gap_points: usize,
    /// Principal axis (unit, optical frame), its angle from the horizontal plane (rad), the
    /// elongation (principal over second standard deviation) and the width across the axis
    /// (`sqrt(12 * second eigenvalue)`, m).
    pub axis: Unit<Vector3<f64>>,
    pub tilt_rad: f64,
    pub elongation: f64,
    pub thickness_m: f64,
    pub verdict: CellVerdict,
    /// For the clustering (kept cells only): the foreground points on a grid of
    /// `sample_step_px` (and the cell's last row read and last column).
    pub samples: Vec<[f32; 3]>,
}

/// Cuts `depth` into cells and judges each; `down` is gravity in the optical frame.
pub(crate) fn analyse_cells(
    depth: &DepthImage,
    rays: &PixelRays,
    grid: &GridConfig,
    shape: &HorizontalityConfig,
    sample_step_px: u32,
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
            // The nearest reading: positive finite f32 order as their bit patterns do, so the
            // minimum is an integer minimum (which vectorises); 0, negative values, infinity and
            // NaN map to or above the infinity's pattern and mean no reading.
            let mut nearest_bits = u32::MAX;
            for v in v0..=v1 {
                let row = &depth.data[(v * w) as usize..][u0 as usize..=u1 as usize];
                nearest_bits = row.iter().fold(nearest_bits, |m, &z| {
                    let b = z.to_bits();
                    m.min(if b == 0 { u32::MAX } else { b })
                });
            }
            let nearest =
                if nearest_bits < f32::INFINITY.to_bits() { f32::from_bits(nearest_bits) } else { f32::INFINITY };
            let mut cell = Cell {
                u0,
                u1,
                v0,
                v1,
                nearest_m: 0.0,
                moments: Moments::default(),
                gap_points: 0,
                axis: Vector3::x_axis(),
                tilt_rad: 0.0,
                elongation: 0.0,
                thickness_m: 0.0,
                verdict: CellVerdict::Empty,
                samples: Vec::new(),
            };
            if nearest.is_finite() {
                cell.nearest_m = nearest as f64;
                let band = (nearest as f64 + grid.band_m(nearest as f64)) as f32;
                let gap = band + grid.gap_m as f32;
                samples.clear();
                // Per row in f32 (at most a cell's width of terms), per cell in f64.
                let mut s = [0f64; 9];
                let mut n = 0usize;
                let row_step = grid.row_step_px.max(1);
                for v in (v0..=v1).step_by(row_step as usize) {
                    // Sampled rows: every `step` pixel rows (at least every row read), and the last.
                    let sample_row = (v - v0) % step.max(row_step) == 0 || v + row_step > v1;
                    let row = &depth.data[(v * w + u0) as usize..=(v * w + u1) as usize];
                    let mut column_countdown = 0;
                    let mut r = [0f32; 9];
                    for (i, &z) in row.iter().enumerate() {
                        let sample_column = column_countdown == 0 || i as u32 == u1 - u0;
                        column_countdown = if column_countdown == 0 { step - 1 } else { column_countdown - 1 };
                        if z <= 0.0 {
                            continue;
                        }
                        if z <= band {
                            let u = u0 + i as u32;
                            let (x, y) = rays.get(u, v);
                            let (px, py) = (x * z, y * z);
                            n += 1;
                            r[0] += px;
                            r[1] += py;
                            r[2] += z;
                            r[3] += px * px;
                            r[4] += px * py;
                            r[5] += px * z;
                            r[6] += py * py;
                            r[7] += py * z;
                            r[8] += z * z;
                            // Samples on a grid that includes the cell's last row and column, so
                            // that neighbouring cells' samples are a pixel or two apart.
                            if sample_row && sample_column {
                                samples.push([px, py, z]);
                            }
                        } else if z <= gap {
                            cell.gap_points += 1;
                        }
                    }
                    s.iter_mut().zip(r).for_each(|(s, r)| *s += r as f64);
                }
                cell.moments = Moments {
                    count: n,
                    sum: Vector3::new(s[0], s[1], s[2]),
                    outer: Matrix3::new(s[3], s[4], s[5], s[4], s[6], s[7], s[5], s[7], s[8]),
                };
                judge(&mut cell, grid, shape, max_tilt, down);
                if cell.verdict == CellVerdict::Kept {
                    cell.samples = samples.clone();
                }
            }
            cells.push(cell);
        }
    }
    cells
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
