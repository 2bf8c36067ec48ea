//! neck-io: the data contracts of neck-pose on the host (docs/DESIGN.md, README "Data
//! formats"): the one CSV reader and the one CSV writer of the calibration, sensor stream and
//! estimate files, output files that are never lost nor half-written, and typed errors that
//! name the file, the row (1-based line in the file) and the column.
#![deny(missing_docs)]

pub mod calibration;
pub mod error;
pub mod estimate;
pub mod output;
pub mod read;
pub mod stream;
pub mod write;

pub use calibration::{Calibration, POSE_COLUMNS, SENSOR_COLUMNS};
pub use error::{DataError, ErrorKind};
pub use estimate::{status_word, EstimateWriter, ESTIMATE_COLUMNS, ESTIMATE_HEADER};
pub use output::{check_not_input, write_file, Output, PendingPath};
pub use read::{read_columns, CsvReader, Missing, ReadOptions};
pub use stream::StreamReader;
pub use write::{CsvWriter, Record};
