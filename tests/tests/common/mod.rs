//! Shared fixture of the core's property and integrity tests: a simulated neck, blobs fitted by
//! host-trainer on 20 of its static poses, held-out poses and a clean trajectory.
#![allow(dead_code)]

use std::sync::OnceLock;

use estimator_core::{ModelKind, ModelSet};
use firmware_sim::simulation::{fit_blob, simulate, split};
use neck_host::calibration::to_calibration;
use neck_host::BlobBuf;

/// Seed of the fixture neck.
pub const SEED: u64 = 11;

pub struct Fixture {
    /// Quadratic blob (the default model), 4-byte aligned.
    pub quadratic: BlobBuf,
    /// Linear blob, 4-byte aligned.
    pub linear: BlobBuf,
    /// Readings of the held-out static poses (not used for fitting).
    pub test_poses: Vec<[f32; 8]>,
    /// Readings of a clean, moving trajectory at 300 Hz.
    pub trajectory: Vec<[f32; 8]>,
    /// Its true poses.
    pub trajectory_truth: Vec<[f64; 6]>,
}

pub fn fixture() -> &'static Fixture {
    static F: OnceLock<Fixture> = OnceLock::new();
    F.get_or_init(|| {
        let sim = simulate(SEED, 120, 4.0);
        let calib = to_calibration(&sim.calib, std::path::Path::new("calib.csv"));
        let (train, test) = split(&calib, 20, SEED);
        let blob = |kind| BlobBuf::new(&fit_blob(&train, kind, SEED).expect("fit"));
        let f32s = |r: &[f64; 8]| r.map(|v| v as f32);
        Fixture {
            quadratic: blob(ModelKind::Quadratic),
            linear: blob(ModelKind::Linear),
            test_poses: test.readings.iter().map(f32s).collect(),
            trajectory: sim.trajectory.iter().map(|s| f32s(&s.readings)).collect(),
            trajectory_truth: sim.trajectory.iter().map(|s| s.true_pose).collect(),
        }
    })
}

pub fn quadratic() -> ModelSet<'static> {
    ModelSet::from_bytes(fixture().quadratic.bytes()).expect("valid quadratic blob")
}

pub fn linear() -> ModelSet<'static> {
    ModelSet::from_bytes(fixture().linear.bytes()).expect("valid linear blob")
}
