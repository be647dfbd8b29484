//! Small least-squares and summary statistics used by the calibration and the reports.

use nalgebra::{DMatrix, DVector};

/// Mean and sample standard deviation (`n - 1` in the denominator; 0 for fewer than 2 values).
///
/// ```
/// let (m, s) = rung_cylinder::mean_std(&[1.0, 2.0, 3.0]);
/// assert_eq!((m, s), (2.0, 1.0));
/// ```
pub fn mean_std(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

/// The median of `values` (NaN for none).
pub fn median(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// A polynomial least-squares fit `y = c[0] + c[1] x + c[2] x^2 + ...` with its goodness.
#[derive(Debug, Clone, PartialEq)]
pub struct PolyFit {
    /// Coefficients, constant term first.
    pub coefficients: Vec<f64>,
    /// Standard errors of the coefficients (NaN when there are no spare degrees of freedom).
    pub standard_errors: Vec<f64>,
    /// `y - fit` for each sample.
    pub residuals: Vec<f64>,
    /// Coefficient of determination.
    pub r2: f64,
}

impl PolyFit {
    /// The fitted value at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        self.coefficients.iter().rev().fold(0.0, |acc, c| acc * x + c)
    }

    /// Root mean square of the residuals.
    pub fn rms(&self) -> f64 {
        (self.residuals.iter().map(|r| r * r).sum::<f64>() / self.residuals.len().max(1) as f64).sqrt()
    }
}

/// Least-squares fit of `y` against `x` with the powers `powers` of `x` (e.g. `[0, 1]` a line,
/// `[1]` a line through the origin, `[0, 1, 2]` a quadratic); `None` when the samples cannot
/// determine the coefficients.
///
/// ```
/// let fit = rung_cylinder::fit_powers(&[0.0, 1.0, 2.0], &[1.0, 3.0, 5.0], &[0, 1]).unwrap();
/// assert!((fit.coefficients[0] - 1.0).abs() < 1e-12 && (fit.coefficients[1] - 2.0).abs() < 1e-12);
/// assert!((fit.r2 - 1.0).abs() < 1e-12);
/// ```
pub fn fit_powers(x: &[f64], y: &[f64], powers: &[i32]) -> Option<PolyFit> {
    let (n, k) = (x.len(), powers.len());
    if n != y.len() || n < k || k == 0 {
        return None;
    }
    let a = DMatrix::from_fn(n, k, |i, j| x[i].powi(powers[j]));
    let b = DVector::from_column_slice(y);
    let ata = a.transpose() * &a;
    let inverse = ata.clone().try_inverse()?;
    let solution = &inverse * (a.transpose() * &b);
    if solution.iter().any(|c| !c.is_finite()) {
        return None;
    }
    let fitted = &a * &solution;
    let residuals: Vec<f64> = (0..n).map(|i| y[i] - fitted[i]).collect();
    let ss_res: f64 = residuals.iter().map(|r| r * r).sum();
    let mean_y = y.iter().sum::<f64>() / n as f64;
    let ss_tot: f64 = y.iter().map(|v| (v - mean_y).powi(2)).sum();
    let r2 = if ss_tot > 0.0 { 1.0 - ss_res / ss_tot } else { 1.0 };
    let dof = n as f64 - k as f64;
    let sigma2 = if dof > 0.0 { ss_res / dof } else { f64::NAN };
    let standard_errors: Vec<f64> = (0..k).map(|j| (sigma2 * inverse[(j, j)]).sqrt()).collect();
    // Coefficients indexed by power so that `eval` works for any set of powers.
    let degree = *powers.iter().max().expect("non-empty") as usize;
    let mut coefficients = vec![0.0; degree + 1];
    let mut errors = vec![0.0; degree + 1];
    for (j, &p) in powers.iter().enumerate() {
        coefficients[p as usize] = solution[j];
        errors[p as usize] = standard_errors[j];
    }
    Some(PolyFit { coefficients, standard_errors: errors, residuals, r2 })
}

/// Least squares `y ~ sum_j coefficient_j * columns[j]`, by SVD on unit-scaled columns (so that
/// counts in the thousands and depths near 1 do not spoil the conditioning); `None` when the
/// columns are dependent. Returns the coefficients and the residuals.
///
/// ```
/// let x = [1.0, 2.0, 3.0, 4.0];
/// let (c, r) = rung_cylinder::least_squares(&[x.to_vec(), vec![1.0; 4]], &[3.0, 5.0, 7.0, 9.0]).unwrap();
/// assert!((c[0] - 2.0).abs() < 1e-12 && (c[1] - 1.0).abs() < 1e-12 && r.iter().all(|e| e.abs() < 1e-12));
/// ```
pub fn least_squares(columns: &[Vec<f64>], y: &[f64]) -> Option<(Vec<f64>, Vec<f64>)> {
    let (n, k) = (y.len(), columns.len());
    if k == 0 || n < k || columns.iter().any(|c| c.len() != n) {
        return None;
    }
    let scales: Vec<f64> = columns.iter().map(|c| c.iter().map(|v| v * v).sum::<f64>().sqrt().max(1e-300)).collect();
    let a = DMatrix::from_fn(n, k, |i, j| columns[j][i] / scales[j]);
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    if svd.singular_values.min() <= smax * 1e-12 {
        return None;
    }
    let b = DVector::from_column_slice(y);
    let solution = svd.solve(&b, 0.0).ok()?;
    let fitted = &a * &solution;
    let coefficients = (0..k).map(|j| solution[j] / scales[j]).collect();
    let residuals = (0..n).map(|i| y[i] - fitted[i]).collect();
    Some((coefficients, residuals))
}

/// Labels values into groups separated by gaps wider than `gap` (sorted order; labels count
/// from 0 upward with the value).
///
/// ```
/// assert_eq!(rung_cylinder::group_by_gaps(&[1.01, 0.8, 1.0, 0.79], 0.05), vec![1, 0, 1, 0]);
/// ```
pub fn group_by_gaps(values: &[f64], gap: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut labels = vec![0; values.len()];
    let mut label = 0;
    for w in 0..order.len() {
        if w > 0 && values[order[w]] - values[order[w - 1]] > gap {
            label += 1;
        }
        labels[order[w]] = label;
    }
    labels
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_fit_recovers_exact_coefficients() {
        let x: Vec<f64> = (0..6).map(|i| 0.8 + 0.2 * i as f64).collect();
        let y: Vec<f64> = x.iter().map(|z| 0.5 - 0.25 * z + 2.0 * z * z).collect();
        let fit = fit_powers(&x, &y, &[0, 1, 2]).unwrap();
        for (c, e) in fit.coefficients.iter().zip([0.5, -0.25, 2.0]) {
            assert!((c - e).abs() < 1e-9, "{c} vs {e}");
        }
        assert!((fit.eval(1.1) - (0.5 - 0.275 + 2.42)).abs() < 1e-9);
    }

    #[test]
    fn line_through_origin_and_residuals() {
        // y = 2x with residuals +-1 around it: slope stays 2, R^2 below 1.
        let fit = fit_powers(&[1.0, 2.0, 3.0, 4.0], &[3.0, 3.0, 7.0, 7.0], &[1]).unwrap();
        assert!((fit.coefficients[1] - 58.0 / 30.0).abs() < 1e-12);
        assert_eq!(fit.coefficients[0], 0.0);
        assert!(fit.r2 < 1.0 && fit.rms() > 0.9);
    }

    #[test]
    fn underdetermined_fits_are_refused() {
        assert!(fit_powers(&[1.0], &[2.0], &[0, 1]).is_none());
        assert!(fit_powers(&[1.0, 1.0, 1.0], &[2.0, 3.0, 4.0], &[0, 1]).is_none());
    }

    #[test]
    fn summaries() {
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), 2.5);
        let (m, s) = mean_std(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0]);
        assert_eq!(m, 5.0);
        assert!((s - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
    }
}
