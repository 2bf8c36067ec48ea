//! Calibration sanity, checked by `fit` before fitting (the reader has already refused empty,
//! `NA`, `NaN` and infinite cells, naming their row and column):
//!
//! - fewer than [`MIN_ROWS`] rows (the paper's smallest calibration set) is an error, fewer
//!   than [`FEW_ROWS`] a warning, and fewer than [`DETECTION_ROWS`] (what detection is
//!   measured with) a warning giving the number of poses to record;
//! - a value beyond the range of `f32` (the core computes in it: `1e39` would be infinite
//!   there) is an error naming its row and column;
//! - a value far outside the rest of its column (beyond median ± [`FENCE_K`] robust
//!   standard deviations, [`fence`]) is reported by row and column: for a sensor, through the
//!   range screen ([`crate::screens::range_screen`]), which never lets it widen the range;
//!   for a pose, beyond twice that fence;
//! - a sensor that barely varies across the rows (standard deviation below
//!   [`MIN_RELATIVE_SPREAD`] of its magnitude) is reported.

use neck_io::{Calibration, DataError, POSE_COLUMNS, SENSOR_COLUMNS};

use crate::screens::{fence, range_screen, FENCE_K};

/// Fewest calibration rows `fit` accepts.
pub const MIN_ROWS: usize = 5;
/// Fewer rows than this get a warning (the paper calibrates on about 20 poses).
pub const FEW_ROWS: usize = 20;
/// Calibration poses that fault detection is measured and judged with (power
/// goals with 200 poses, as the paper recorded). Fewer cost detection: on a neck never
/// tuned on, two simultaneous biases isolated within 0.5 s in 40 of 224
/// pairs with 20 poses against 92 with 200, and docs/results.md's 200-pose sweep tables have a
/// clean error 1.6–10× below the 20-pose ones. `fit` warns below this size and names it.
pub const DETECTION_ROWS: usize = 200;
/// A sensor whose standard deviation over the rows is below this fraction of
/// `max(|mean|, 1)` barely varies.
pub const MIN_RELATIVE_SPREAD: f64 = 1e-4;

/// What the checks found, for stderr.
#[derive(Debug, Clone, PartialEq)]
pub struct Sanity {
    /// One line per finding.
    pub warnings: Vec<String>,
    /// What was checked, in one line.
    pub summary: String,
}

/// Checks `calib` (see the module documentation).
pub fn check(calib: &Calibration) -> Result<Sanity, DataError> {
    let file = calib.file.display();
    let n = calib.len();
    if n < MIN_ROWS {
        return Err(DataError::file(
            &calib.file,
            format!(
                "{n} calibration rows: at least {MIN_ROWS} are needed (the paper's smallest calibration set; about {FEW_ROWS} give its accuracy)"
            ),
        ));
    }
    let names: Vec<&str> = SENSOR_COLUMNS
        .iter()
        .chain(&POSE_COLUMNS)
        .copied()
        .collect();
    let value = |r: usize, c: usize| {
        if c < 8 {
            calib.readings[r][c]
        } else {
            calib.poses[r][c - 8]
        }
    };
    for r in 0..n {
        for (c, name) in names.iter().enumerate() {
            let v = value(r, c);
            if v.abs() > f64::from(f32::MAX) {
                return Err(DataError::at(
                    &calib.file,
                    calib.lines[r],
                    Some(name),
                    format!("{v:e} is beyond the range of the 32-bit floats the estimator computes in (±3.4e38)"),
                ));
            }
        }
    }
    let mut warnings = Vec::new();
    if n < FEW_ROWS {
        warnings.push(format!(
            "{file}: only {n} calibration rows: fewer than {FEW_ROWS}, the models and their thresholds may be poor"
        ));
    }
    if n < DETECTION_ROWS {
        warnings.push(format!(
            "{n} calibration poses: detection (docs/detection.md) is measured with {DETECTION_ROWS}; with fewer, faults of a few mm can go unisolated — record at least {DETECTION_ROWS} static poses"
        ));
    }
    let screen = range_screen(&calib.file, &calib.readings, &calib.lines);
    let mut outliers = screen.outliers.len();
    for (c, name) in names.iter().enumerate().skip(8) {
        let col: Vec<f64> = (0..n).map(|r| value(r, c)).collect();
        // Poses are spread less evenly than readings: only the gross outliers (a wrong unit,
        // a tracking glitch) are reported, beyond twice the sensors' fence.
        let (a, b) = fence(&col);
        if !(a.is_finite() && b.is_finite()) {
            continue; // MAD 0: not fenced
        }
        let m = 0.5 * (a + b);
        let (lo, hi) = (m - 2.0 * (m - a), m + 2.0 * (b - m));
        for (r, v) in col.iter().enumerate() {
            if !(lo..=hi).contains(v) {
                outliers += 1;
                warnings.push(format!(
                    "{file}: row {}, column {name}: {v} is far outside the rest of the column (median ± {} robust standard deviations: [{lo:.3}, {hi:.3}])",
                    calib.lines[r],
                    2.0 * FENCE_K
                ));
            }
        }
    }
    let flat = flat_sensors(calib, &mut warnings);
    let summary = format!(
        "{file}: checked {n} rows × {} columns: all finite and within f32; {outliers} value(s) beyond median ± {FENCE_K} robust standard deviations of their column; {flat} sensor(s) barely varying",
        names.len()
    );
    Ok(Sanity { warnings, summary })
}

/// The sensors whose column barely varies (a warning each, into `warnings`): their count.
fn flat_sensors(calib: &Calibration, warnings: &mut Vec<String>) -> usize {
    let file = calib.file.display();
    let n = calib.len();
    let mut flat = 0;
    for (s, name) in SENSOR_COLUMNS.iter().enumerate() {
        let mean = calib.readings.iter().map(|r| r[s]).sum::<f64>() / n as f64;
        let var = calib
            .readings
            .iter()
            .map(|r| (r[s] - mean).powi(2))
            .sum::<f64>()
            / n as f64;
        if var.sqrt() < MIN_RELATIVE_SPREAD * mean.abs().max(1.0) {
            flat += 1;
            warnings.push(format!(
                "{file}: column {name} barely varies across the {n} calibration rows (standard deviation {:.3e} around {mean:.3}): the models that read it are poorly conditioned; is the sensor connected?",
                var.sqrt()
            ));
        }
    }
    flat
}
