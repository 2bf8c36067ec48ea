//! firmware-sim: the host side of the firmware: replay of the no_std estimator core sample by
//! sample, the fault scenarios, the fault matrix and the fault-size sweep, plots and reports, on
//! data from the simulated neck of [`neck_sim`]. The paper's report is the `paper-report`
//! crate; the binary runs it as `firmware-sim report`.
#![deny(missing_docs)]

pub mod demo;
pub mod fitted;
pub mod matrix;
pub mod multi;
pub mod plot;
pub mod replay;
pub mod scenario;
pub mod simulation;
pub mod stream;
pub mod sweep;
