//! The CSV contracts, re-exported from `neck-io` (their one implementation) for the users of
//! `host_trainer::csv`.

use std::path::Path;

pub use neck_io::read::{Columns, ReadOptions};
pub use neck_io::{Calibration, DataError, ErrorKind, POSE_COLUMNS, SENSOR_COLUMNS};

/// Reads numeric columns with `,` between cells ([`neck_io::read_columns`]).
pub fn read_columns(
    path: &Path,
    required: &[&str],
    optional: &[&str],
    nan_ok: &[&str],
) -> Result<Columns, DataError> {
    neck_io::read_columns(path, required, optional, nan_ok, &ReadOptions::default())
}

/// Writes a file all or nothing ([`neck_io::write_file`]).
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), DataError> {
    neck_io::write_file(path, bytes, &[])
}
