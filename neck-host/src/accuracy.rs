//! Static accuracy of a blob on test poses, through the same core the firmware runs.

use estimator_core::{Estimator, ModelSet};

use crate::metrics::{pose_error, MeanSd};
use neck_io::Calibration;

/// Accuracy on a set of static poses.
#[derive(Debug, Clone, Default)]
pub struct Accuracy {
    /// Position error (mm).
    pub position: MeanSd,
    /// Orientation error (deg).
    pub orientation: MeanSd,
    /// Poses estimated nominal / degraded / unreliable.
    pub status: [usize; 3],
    /// Poses whose faulty mask equals the sensors made invalid.
    pub mask_correct: usize,
}

/// Estimates every pose of `test` with a fresh estimator (static poses are independent),
/// held until the search has ended ([`Estimator::settle`]);
/// the sensors in `masked` read NaN, as a failed sensor would.
pub fn static_accuracy(models: &ModelSet<'_>, test: &Calibration, masked: u8) -> Accuracy {
    let mut pos = Vec::with_capacity(test.len());
    let mut ang = Vec::with_capacity(test.len());
    let mut acc = Accuracy::default();
    for (r, truth) in test.readings.iter().zip(&test.poses) {
        let mut readings: [f32; 8] = r.map(|v| v as f32);
        for (i, v) in readings.iter_mut().enumerate() {
            if masked & (1 << i) != 0 {
                *v = f32::NAN;
            }
        }
        let e = Estimator::new(models).settle(&readings);
        let est = e.pose.map(f64::from);
        let (p, a) = pose_error(&est, truth);
        pos.push(p);
        ang.push(a);
        acc.status[e.status as usize] += 1;
        acc.mask_correct += usize::from(e.faulty == masked);
    }
    acc.position = MeanSd::of(&pos);
    acc.orientation = MeanSd::of(&ang);
    acc
}
