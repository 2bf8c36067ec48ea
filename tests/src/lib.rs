//! Shared fixtures of the end-to-end tests: one simulated neck, one blob fitted on 20 poses.

use std::sync::OnceLock;

use estimator_core::ModelKind;
use firmware_sim::simulation::{fit_blob, simulate, split, Simulation};
use neck_host::calibration::to_calibration;
use neck_host::BlobBuf;
use neck_io::Calibration;

/// Seed of the fixture neck.
pub const SEED: u64 = 7;

/// The fixture: simulation, training and test split, and the blob.
pub struct Fixture {
    /// Simulated neck, calibration set and demo streams.
    pub sim: Simulation,
    /// The 20 training poses.
    pub train: Calibration,
    /// The other 180 poses.
    pub test: Calibration,
    /// The quadratic blob fitted on `train`, in aligned memory.
    pub blob: BlobBuf,
}

/// Built once per test binary.
pub fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let sim = simulate(SEED, 200, 12.0);
        let calib = to_calibration(&sim.calib, std::path::Path::new("calib.csv"));
        let (train, test) = split(&calib, 20, SEED);
        let blob = BlobBuf::new(&fit_blob(&train, ModelKind::Quadratic, SEED).expect("fit"));
        Fixture {
            sim,
            train,
            test,
            blob,
        }
    })
}
