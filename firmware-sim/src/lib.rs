//! firmware-sim: the host side of the firmware: replay of the no_std estimator core sample by
//! sample, the fault scenarios, the fault matrix and the fault-size sweep, plots and reports, on
//! data from the simulated neck of [`neck_sim`] (re-exported here as `design`, `faults`, `neck`
//! and `trajectory`).
#![deny(missing_docs)]

pub use neck_sim::{design, faults, neck, trajectory};

pub mod baseline;
pub mod error;
pub mod matrix;
pub mod multi;
pub mod pipeline;
pub mod plot;
pub mod progress;
pub mod replay;
pub mod report;
pub mod scenario;
pub mod stream;
pub mod sweep;
