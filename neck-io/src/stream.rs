//! The sensor stream CSV (input of `firmware-sim replay`): `l1..l8` required, `t` (s)
//! optional, other columns ignored. A reading may be `NaN`, empty or `NA`: a missing reading,
//! which the estimator treats as a fault. `t` must be finite.

use std::path::Path;

use crate::calibration::SENSOR_COLUMNS;
use crate::error::{DataError, ErrorKind};
use crate::read::{CsvReader, ReadOptions};

/// A sensor stream read row by row, as firmware would: one record buffer, fixed-size readings.
#[derive(Debug)]
pub struct StreamReader {
    csv: CsvReader,
    sensor_col: [usize; 8],
    t_col: Option<usize>,
    line: usize,
}

impl StreamReader {
    /// Opens `path` (`-`: standard input) and reads its header.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, DataError> {
        let csv = CsvReader::open(path, opts).map_err(|e| match e.kind {
            ErrorKind::Empty { .. } => DataError::new(
                &e.file,
                None,
                None,
                ErrorKind::Empty {
                    expected: " with l1..l8",
                },
            ),
            _ => e,
        })?;
        let mut sensor_col = [0; 8];
        for (k, want) in SENSOR_COLUMNS.iter().enumerate() {
            sensor_col[k] = csv.require(want)?;
        }
        let t_col = csv.find("t")?;
        Ok(StreamReader {
            csv,
            sensor_col,
            t_col,
            line: 0,
        })
    }

    /// The file's name in messages.
    pub fn file(&self) -> &Path {
        self.csv.file()
    }

    /// Whether the stream has a `t` column.
    pub fn has_t(&self) -> bool {
        self.t_col.is_some()
    }

    /// Line in the file of the last row read.
    pub fn line(&self) -> usize {
        self.line
    }

    /// Reads the next row's readings into `readings` (each cell read as `f32`; empty or `NA`
    /// is NaN); `Ok(None)` at the end, else the row's `t` (`None` without a `t` column).
    pub fn next_row(&mut self, readings: &mut [f32; 8]) -> Result<Option<Option<f64>>, DataError> {
        let Some(row) = self.csv.next_row()? else {
            return Ok(None);
        };
        for (r, &c) in readings.iter_mut().zip(&self.sensor_col) {
            *r = row.reading(c)?;
        }
        let t = match self.t_col {
            Some(c) => Some(row.finite(c, "time")?),
            None => None,
        };
        self.line = row.line();
        Ok(Some(t))
    }
}
