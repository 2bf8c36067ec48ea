//! firmware-sim: a simulated tendon-driven neck with sensor faults, and the host side of the
//! firmware: replay of the no_std estimator core sample by sample, scenarios and reports.
#![deny(missing_docs)]

pub mod baseline;
pub mod design;
pub mod error;
pub mod faults;
pub mod matrix;
pub mod neck;
pub mod pipeline;
pub mod plot;
pub mod progress;
pub mod replay;
pub mod report;
mod report_files;
pub mod scenario;
pub mod stream;
pub mod sweep;
pub mod trajectory;
