//! Whether a calibration's residuals are noise or a pattern its model does not capture.
//!
//! The unit is one measurement (the mean residual of its frames, which share a placement and so
//! a systematic error). The residuals are regressed on the diameter and the distance (linear
//! and quadratic terms) and on the shadow-border fraction; a term is structure when it differs
//! from zero by more than [`SIGNIFICANCE`] standard errors and changes the estimate by more than
//! [`PRACTICAL_MM`] across the calibrated range. A cell (diameter x distance) is outlying on the
//! same two counts.

use crate::{least_squares, mean_std};

/// Standard errors a term or a cell must lie from zero to count as structure.
pub const SIGNIFICANCE: f64 = 3.0;
/// Smallest effect over the calibrated range that counts as structure, mm (half the 0.5 mm a
/// calibrated estimate should hold).
pub const PRACTICAL_MM: f64 = 0.25;

/// One measurement's residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResidualUnit {
    /// The true diameter, mm.
    pub diameter_mm: f64,
    /// The measurement's distance, m.
    pub distance_m: f64,
    /// Its shadow-border fraction (0 along the baseline, 1 across it).
    pub shadow_border: f64,
    /// Mean of the measurement's frames' residuals (model minus truth), mm.
    pub residual_mm: f64,
}

/// A fitted dependence of the residuals on one variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Trend {
    /// What the residuals depend on, as a user reads it ("diameter", "diameter^2", ...).
    pub variable: &'static str,
    /// The residual's change across the calibrated range of the variable, mm.
    pub change_mm: f64,
    /// Its standard error, mm.
    pub standard_error_mm: f64,
}

impl Trend {
    /// True when the trend is significant and large enough to matter.
    pub fn is_structure(&self) -> bool {
        self.change_mm.abs() > SIGNIFICANCE * self.standard_error_mm && self.change_mm.abs() > PRACTICAL_MM
    }
}

/// A cell whose mean residual is structure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutlyingCell {
    /// The cell's true diameter, mm.
    pub diameter_mm: f64,
    /// Its distance, m.
    pub distance_m: f64,
    /// Its mean residual, mm.
    pub mean_mm: f64,
    /// That mean's standard error, mm.
    pub standard_error_mm: f64,
    /// Measurements in it.
    pub measurements: usize,
}

/// The residuals' structure.
#[derive(Debug, Clone, PartialEq)]
pub struct ResidualReport {
    /// Standard deviation of the measurements' residuals about the regression, mm.
    pub noise_mm: f64,
    /// The residuals' dependence on each variable.
    pub trends: Vec<Trend>,
    /// The cells whose mean residual is structure.
    pub outlying_cells: Vec<OutlyingCell>,
}

impl ResidualReport {
    /// True when nothing is structure.
    pub fn is_noise(&self) -> bool {
        self.outlying_cells.is_empty() && self.trends.iter().all(|t| !t.is_structure())
    }
}

/// The structure of `units`' residuals (cells grouped by diameter and by distances closer than
/// `distance_gap_m`).
///
/// ```
/// use rung_cylinder::{residual_structure, ResidualUnit};
/// // Residuals that grow by 1 mm from 18 to 48 mm: a trend with the diameter.
/// let units: Vec<ResidualUnit> = (0..80)
///     .map(|i| {
///         let d = [18.0, 26.0, 32.0, 48.0][i % 4];
///         let z = [0.8, 1.2, 1.6][i % 3];
///         let noise = [0.05, -0.05, 0.02, -0.02, 0.0][i % 5];
///         ResidualUnit { diameter_mm: d, distance_m: z, shadow_border: 0.0, residual_mm: (d - 33.0) / 30.0 + noise }
///     })
///     .collect();
/// let report = residual_structure(&units, 0.06);
/// assert!(!report.is_noise());
/// let trend = report.trends.iter().find(|t| t.variable == "diameter").unwrap();
/// assert!(trend.is_structure() && (trend.change_mm - 1.0).abs() < 0.05);
/// ```
pub fn residual_structure(units: &[ResidualUnit], distance_gap_m: f64) -> ResidualReport {
    let n = units.len();
    let span = |f: &dyn Fn(&ResidualUnit) -> f64| {
        let lo = units.iter().map(f).fold(f64::INFINITY, f64::min);
        let hi = units.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let (d0, d1) = span(&|u| u.diameter_mm);
    let (z0, z1) = span(&|u| u.distance_m);
    let (b0, b1) = span(&|u| u.shadow_border);
    // Each variable scaled to [-1, 1] over its range, so that a coefficient is half the change.
    let scaled = |x: f64, lo: f64, hi: f64| if hi > lo { 2.0 * (x - lo) / (hi - lo) - 1.0 } else { 0.0 };
    let mut names: Vec<&'static str> = Vec::new();
    let mut columns: Vec<Vec<f64>> = vec![vec![1.0; n]];
    let mut changes: Vec<f64> = Vec::new();
    let mut add = |name: &'static str, column: Vec<f64>, change: f64| {
        names.push(name);
        columns.push(column);
        changes.push(change);
    };
    if d1 > d0 {
        add("diameter", units.iter().map(|u| scaled(u.diameter_mm, d0, d1)).collect(), 2.0);
    }
    if z1 > z0 {
        add("distance", units.iter().map(|u| scaled(u.distance_m, z0, z1)).collect(), 2.0);
    }
    let distinct = |f: &dyn Fn(&ResidualUnit) -> f64| {
        let mut v: Vec<f64> = units.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        v.len()
    };
    if distinct(&|u| u.diameter_mm) >= 3 {
        add("diameter^2 (curvature)", units.iter().map(|u| scaled(u.diameter_mm, d0, d1).powi(2)).collect(), 1.0);
    }
    if distinct(&|u| (u.distance_m / distance_gap_m).round()) >= 3 {
        add("distance^2 (curvature)", units.iter().map(|u| scaled(u.distance_m, z0, z1).powi(2)).collect(), 1.0);
    }
    if b1 - b0 > 0.5 {
        add("shadow border", units.iter().map(|u| scaled(u.shadow_border, b0, b1)).collect(), 2.0);
    }
    let y: Vec<f64> = units.iter().map(|u| u.residual_mm).collect();
    let mut trends = Vec::new();
    let mut noise_mm = mean_std(&y).1;
    if let Some((coefficients, residuals)) = (n > columns.len() + 2).then(|| least_squares(&columns, &y)).flatten() {
        let dof = (n - columns.len()) as f64;
        let sigma2 = residuals.iter().map(|r| r * r).sum::<f64>() / dof;
        noise_mm = sigma2.sqrt();
        let a = nalgebra::DMatrix::from_fn(n, columns.len(), |i, j| columns[j][i]);
        if let Some(inverse) = (a.transpose() * &a).try_inverse() {
            for (k, name) in names.iter().enumerate() {
                let j = k + 1;
                trends.push(Trend {
                    variable: name,
                    change_mm: coefficients[j] * changes[k],
                    standard_error_mm: (sigma2 * inverse[(j, j)]).max(0.0).sqrt() * changes[k],
                });
            }
        }
    }
    let depths: Vec<f64> = units.iter().map(|u| u.distance_m).collect();
    let labels = crate::group_by_gaps(&depths, distance_gap_m);
    let mut outlying_cells = Vec::new();
    let groups = labels.iter().max().map_or(0, |m| m + 1);
    let mut diameters: Vec<f64> = units.iter().map(|u| u.diameter_mm).collect();
    diameters.sort_by(f64::total_cmp);
    diameters.dedup();
    for g in 0..groups {
        for &d in &diameters {
            let cell: Vec<&ResidualUnit> =
                units.iter().zip(&labels).filter(|(u, &l)| l == g && u.diameter_mm == d).map(|(u, _)| u).collect();
            if cell.len() < 3 {
                continue;
            }
            let (mean, std) = mean_std(&cell.iter().map(|u| u.residual_mm).collect::<Vec<_>>());
            let se = std / (cell.len() as f64).sqrt();
            if mean.abs() > SIGNIFICANCE * se && mean.abs() > PRACTICAL_MM {
                let distance_m = cell.iter().map(|u| u.distance_m).sum::<f64>() / cell.len() as f64;
                outlying_cells.push(OutlyingCell {
                    diameter_mm: d,
                    distance_m,
                    mean_mm: mean,
                    standard_error_mm: se,
                    measurements: cell.len(),
                });
            }
        }
    }
    ResidualReport { noise_mm, trends, outlying_cells }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(f: impl Fn(f64, f64, usize) -> f64) -> Vec<ResidualUnit> {
        let mut units = Vec::new();
        for (i, d) in [18.0, 26.0, 32.0, 48.0].into_iter().enumerate() {
            for (j, z) in [0.8, 1.0, 1.2, 1.4, 1.6].into_iter().enumerate() {
                for k in 0..10 {
                    let noise = 0.3 * (((i * 7 + j * 13 + k * 29) % 11) as f64 / 10.0 - 0.5);
                    units.push(ResidualUnit {
                        diameter_mm: d,
                        distance_m: z,
                        shadow_border: 0.0,
                        residual_mm: f(d, z, k) + noise,
                    });
                }
            }
        }
        units
    }

    #[test]
    fn noise_alone_is_noise() {
        let report = residual_structure(&grid(|_, _, _| 0.0), 0.06);
        assert!(report.is_noise(), "{report:?}");
        assert!(report.noise_mm > 0.05 && report.noise_mm < 0.2, "{}", report.noise_mm);
    }

    #[test]
    fn a_trend_with_distance_and_an_outlying_cell_are_structure() {
        let report = residual_structure(&grid(|_, z, _| 1.5 * (z - 1.2)), 0.06);
        let trend = report.trends.iter().find(|t| t.variable == "distance").unwrap();
        assert!(trend.is_structure() && (trend.change_mm - 1.2).abs() < 0.05, "{trend:?}");
        let bump = residual_structure(&grid(|d, z, _| if d == 48.0 && z == 1.6 { 0.8 } else { 0.0 }), 0.06);
        assert_eq!(bump.outlying_cells.len(), 1, "{bump:?}");
        assert_eq!((bump.outlying_cells[0].diameter_mm, bump.outlying_cells[0].measurements), (48.0, 10));
    }
}
