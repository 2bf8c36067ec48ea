//! host-trainer: fits the 210-model ensemble of neck-pose from static calibration poses,
//! calibrates its fault-detection thresholds, and writes the model blob the core reads.
#![deny(missing_docs)]

pub mod fit;
pub mod influence;
pub mod parity;
pub mod quantile;
pub mod reliability;
pub mod sanity;
pub mod screens;
pub mod train;

pub use screens::TrainWarning;
pub use train::{train, TrainError, TrainOptions, Trained};
