//! The calibration CSV (input of `host-trainer fit` and `eval`): one static pose per row,
//! `l1..l8` and `x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg`, any column order, every value finite.

use std::path::{Path, PathBuf};

use crate::error::DataError;
use crate::read::{read_columns, ReadOptions};
use crate::write::{CsvWriter, Record};

/// The sensor columns `l1`..`l8`.
pub const SENSOR_COLUMNS: [&str; 8] = ["l1", "l2", "l3", "l4", "l5", "l6", "l7", "l8"];
/// The pose columns of a calibration file.
pub const POSE_COLUMNS: [&str; 6] = ["x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg"];

/// Calibration data: readings and tracked poses, one static pose per row.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Readings `l1..l8` (mm).
    pub readings: Vec<[f64; 8]>,
    /// Poses (mm, deg).
    pub poses: Vec<[f64; 6]>,
    /// File line of each row, for messages.
    pub lines: Vec<usize>,
    /// Where it came from.
    pub file: PathBuf,
}

impl Calibration {
    /// Reads a calibration CSV (`-`: standard input) with `,` between cells.
    pub fn read(path: &Path) -> Result<Self, DataError> {
        Self::read_with(path, &ReadOptions::default())
    }

    /// Reads a calibration CSV: every value must be a finite number (an empty or `NA` cell,
    /// `NaN` or an infinity is an error naming its row and column).
    pub fn read_with(path: &Path, opts: &ReadOptions) -> Result<Self, DataError> {
        let cols: Vec<&str> = SENSOR_COLUMNS
            .iter()
            .chain(&POSE_COLUMNS)
            .copied()
            .collect();
        let c = read_columns(path, &cols, &[], &[], opts)?;
        let get = |k: usize, r: usize| c.values[k].as_ref().map_or(0.0, |v| v[r]);
        let n = c.len();
        Ok(Calibration {
            readings: (0..n).map(|r| std::array::from_fn(|k| get(k, r))).collect(),
            poses: (0..n)
                .map(|r| std::array::from_fn(|k| get(8 + k, r)))
                .collect(),
            lines: c.lines,
            file: c.file,
        })
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The rows at `idx`.
    pub fn select(&self, idx: &[usize]) -> Calibration {
        Calibration {
            readings: idx.iter().map(|&i| self.readings[i]).collect(),
            poses: idx.iter().map(|&i| self.poses[i]).collect(),
            lines: idx.iter().map(|&i| self.lines[i]).collect(),
            file: self.file.clone(),
        }
    }

    /// The calibration CSV text (6 decimals).
    pub fn to_csv(&self) -> String {
        crate::write::to_string(|w: &mut CsvWriter<&mut Vec<u8>>| {
            w.header(SENSOR_COLUMNS.iter().chain(&POSE_COLUMNS))?;
            let mut rec = Record::new();
            for (r, p) in self.readings.iter().zip(&self.poses) {
                rec.clear();
                for v in r.iter().chain(p) {
                    rec.fixed(v, 6);
                }
                w.row(&rec)?;
            }
            Ok(())
        })
    }

    /// Writes the calibration CSV to `path` (all or nothing, see [`crate::output`]).
    pub fn write(&self, path: &Path) -> Result<(), DataError> {
        crate::output::write_file(path, self.to_csv().as_bytes(), &[])
    }
}
