//! Accuracy tables as the paper prints them: per diameter and distance, the mean and standard
//! deviation of the measurements and the mean's error against the truth.

use std::fmt;

use crate::{group_by_gaps, mean_std};

/// One measurement (a fused sequence of frames) of a cylinder of known diameter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measured {
    /// The cylinder's true diameter (mm): the table's row.
    pub true_diameter_mm: f64,
    /// The measured distance (representative depth), m: groups the table's columns.
    pub distance_m: f64,
    /// The true distance if known, m: labels the columns.
    pub true_distance_m: Option<f64>,
    /// The measured diameter (mm).
    pub estimate_mm: f64,
}

/// One cell of the table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccuracyCell {
    /// The true diameter (mm).
    pub diameter_mm: f64,
    /// The column's distance (mm, rounded): its measurements' mean true distance when all know
    /// it, else their mean measured one.
    pub distance_mm: f64,
    /// Measurements in the cell.
    pub measurements: usize,
    /// Their mean (mm).
    pub mean_mm: f64,
    /// Their standard deviation (mm).
    pub std_mm: f64,
    /// `mean - truth`, mm.
    pub error_mm: f64,
}

/// The table of cells, diameters in rows and distances in columns.
#[derive(Debug, Clone, PartialEq)]
pub struct AccuracyTable {
    /// The rows' diameters (mm), ascending.
    pub diameters_mm: Vec<f64>,
    /// The columns' distances (mm), one per group of depths.
    pub distances_mm: Vec<f64>,
    /// The cells that hold measurements.
    pub cells: Vec<AccuracyCell>,
}

impl AccuracyTable {
    /// Groups measurements by true diameter and by distance (depths closer than `gap_m` are one
    /// distance) and summarises each cell.
    ///
    /// ```
    /// use rung_cylinder::{AccuracyTable, Measured};
    /// let m = |d, e| Measured { true_diameter_mm: d, distance_m: 0.9, true_distance_m: None, estimate_mm: e };
    /// let t = AccuracyTable::new(&[m(18.0, 18.5), m(18.0, 17.9), m(48.0, 47.0)], 0.06);
    /// assert_eq!(t.cells.len(), 2);
    /// assert!((t.cells[0].error_mm - 0.2).abs() < 1e-9);
    /// assert!((t.worst_error().unwrap().error_mm + 1.0).abs() < 1e-9);
    /// ```
    pub fn new(measured: &[Measured], gap_m: f64) -> Self {
        let depths: Vec<f64> = measured.iter().map(|m| m.distance_m).collect();
        let labels = group_by_gaps(&depths, gap_m);
        let groups = labels.iter().max().map_or(0, |m| m + 1);
        let distances_mm: Vec<f64> = (0..groups)
            .map(|g| {
                let members: Vec<&Measured> =
                    measured.iter().zip(&labels).filter(|(_, &l)| l == g).map(|(m, _)| m).collect();
                let truth: Vec<f64> = members.iter().filter_map(|m| m.true_distance_m).collect();
                let source =
                    if truth.len() == members.len() { truth } else { members.iter().map(|m| m.distance_m).collect() };
                (mean_std(&source).0 * 1e3).round()
            })
            .collect();
        let mut diameters_mm: Vec<f64> = measured.iter().map(|m| m.true_diameter_mm).collect();
        diameters_mm.sort_by(f64::total_cmp);
        diameters_mm.dedup();
        let mut cells = Vec::new();
        for &d in &diameters_mm {
            for (g, &distance_mm) in distances_mm.iter().enumerate() {
                let values: Vec<f64> = measured
                    .iter()
                    .zip(&labels)
                    .filter(|(m, &l)| l == g && m.true_diameter_mm == d)
                    .map(|(m, _)| m.estimate_mm)
                    .collect();
                if values.is_empty() {
                    continue;
                }
                let (mean_mm, std_mm) = mean_std(&values);
                cells.push(AccuracyCell {
                    diameter_mm: d,
                    distance_mm,
                    measurements: values.len(),
                    mean_mm,
                    std_mm,
                    error_mm: mean_mm - d,
                });
            }
        }
        AccuracyTable { diameters_mm, distances_mm, cells }
    }

    /// The cell with the largest `|mean error|`.
    pub fn worst_error(&self) -> Option<&AccuracyCell> {
        self.cells.iter().max_by(|a, b| a.error_mm.abs().total_cmp(&b.error_mm.abs()))
    }

    /// The cell with the largest standard deviation.
    pub fn worst_std(&self) -> Option<&AccuracyCell> {
        self.cells.iter().max_by(|a, b| a.std_mm.total_cmp(&b.std_mm))
    }

    fn cell(&self, d: f64, z: f64) -> Option<&AccuracyCell> {
        self.cells.iter().find(|c| c.diameter_mm == d && c.distance_mm == z)
    }
}

impl fmt::Display for AccuracyTable {
    /// Diameters in rows, distances in columns; each cell `mean / std (error)` in mm.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:>13}", "diameter \\ z")?;
        for z in &self.distances_mm {
            write!(f, " | {:^22}", format!("{z:.0} mm"))?;
        }
        writeln!(f)?;
        write!(f, "{:>13}", "")?;
        for _ in &self.distances_mm {
            write!(f, " | {:^22}", "mean / std (error)")?;
        }
        writeln!(f)?;
        for &d in &self.diameters_mm {
            write!(f, "{:>10.1} mm", d)?;
            for &z in &self.distances_mm {
                match self.cell(d, z) {
                    Some(c) => write!(f, " | {:>6.2} / {:>4.2} ({:>+5.2})", c.mean_mm, c.std_mm, c.error_mm)?,
                    None => write!(f, " | {:^22}", "-")?,
                }
            }
            writeln!(f)?;
        }
        if let (Some(e), Some(s)) = (self.worst_error(), self.worst_std()) {
            write!(
                f,
                "worst |error| {:.2} mm ({:.0} mm at {:.0} mm); worst std {:.2} mm ({:.0} mm at {:.0} mm)",
                e.error_mm.abs(),
                e.diameter_mm,
                e.distance_mm,
                s.std_mm,
                s.diameter_mm,
                s.distance_mm
            )?;
        }
        Ok(())
    }
}
