//! The fixture the evaluation tools and their tests share: a simulated neck of one seed, a
//! quadratic ridge blob fitted on `train_rows` of its 200 calibration poses, and a clean
//! trajectory to inject faults into.

use estimator_core::ModelKind;
use neck_host::calibration::to_calibration;
use neck_host::BlobBuf;
use neck_sim::neck::{Neck, NeckParams};
use neck_sim::trajectory::{calibration_poses, trajectory, Sample};

use crate::simulation::{fit_blob, split};

/// A fitted neck for one seed: blob from `train_rows` of 200 calibration poses, and a
/// trajectory.
pub struct FittedNeck {
    /// The blob.
    pub blob: BlobBuf,
    /// The simulated neck.
    pub neck: Neck,
    /// A clean trajectory.
    pub trajectory: Vec<Sample>,
}

/// The fitted neck of one seed on a given neck design, with a trajectory of `seconds` at
/// `rate_hz`.
pub fn fitted_neck_at(
    params: NeckParams,
    seed: u64,
    train_rows: usize,
    rate_hz: f64,
    seconds: f64,
) -> FittedNeck {
    let mut neck = Neck::with_params(params, seed);
    let calib = calibration_poses(&mut neck, 200, seed);
    let c = to_calibration(&calib, std::path::Path::new("calib.csv"));
    let (train, _) = split(&c, train_rows, seed);
    let blob = BlobBuf::new(
        &fit_blob(&train, ModelKind::Quadratic, seed).expect("simulated calibration fits"),
    );
    neck.reset_warm_start();
    let traj = trajectory(&mut neck, seconds, rate_hz, seed.wrapping_add(1000));
    FittedNeck {
        blob,
        neck,
        trajectory: traj,
    }
}
