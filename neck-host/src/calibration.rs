//! Simulated calibration samples as the calibration CSV holds them.

use std::path::Path;

use neck_io::Calibration;
use neck_sim::trajectory::Sample;

/// Calibration samples as the calibration CSV holds them (readings and tracked poses), as if
/// read from `file` (rows from line 2).
pub fn to_calibration(samples: &[Sample], file: &Path) -> Calibration {
    Calibration {
        readings: samples.iter().map(|s| s.readings).collect(),
        poses: samples.iter().map(|s| s.tracked).collect(),
        lines: (2..samples.len() + 2).collect(),
        file: file.to_path_buf(),
    }
}
