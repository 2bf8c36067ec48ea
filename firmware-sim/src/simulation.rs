//! The simulated data sets and the helpers the tools and tests build on: a calibration set and
//! fault streams on one trajectory (`firmware-sim simulate`), the split into training and test
//! rows, the default blob fit, the estimate CSV.

use std::path::Path;

use estimator_core::{Estimate, ModelKind};
use host_trainer::fit::FitMethod;
use host_trainer::train::{train, TrainOptions};
use host_trainer::TrainError;
use neck_io::{Calibration, DataError};
use rand::seq::SliceRandom;
use rand::SeedableRng;

use crate::scenario::{demo_scenarios, Scenario};
use crate::stream::Stream;
use neck_host::calibration::to_calibration;
use neck_host::RATE_HZ;
use neck_io::EstimateWriter;
use neck_sim::neck::{Neck, NeckParams};
use neck_sim::trajectory::{calibration_poses, trajectory, Sample};

/// A simulated data set: calibration poses and fault streams on one trajectory.
pub struct Simulation {
    /// The simulated neck (true geometry).
    pub neck: Neck,
    /// Static calibration poses.
    pub calib: Vec<Sample>,
    /// Static test poses, drawn apart from the calibration poses ([`TEST_POSES`]).
    pub test: Vec<Sample>,
    /// The clean trajectory.
    pub trajectory: Vec<Sample>,
    /// Scenarios and their streams.
    pub streams: Vec<(Scenario, Stream)>,
}

/// Static test poses `simulate` writes next to the calibration (`test.csv`): enough for the
/// error quantiles `eval` prints.
pub const TEST_POSES: usize = 50;

/// Simulates `poses` calibration poses and the demo scenarios on one trajectory of the
/// default neck at 300 Hz.
pub fn simulate(seed: u64, poses: usize, seconds: f64) -> Simulation {
    simulate_with(NeckParams::default(), seed, poses, seconds, RATE_HZ)
}

/// The same for a neck of parameters `params` (a [`neck_sim::design::Design`]'s) sampled at
/// `rate_hz`.
pub fn simulate_with(
    params: NeckParams,
    seed: u64,
    poses: usize,
    seconds: f64,
    rate_hz: f64,
) -> Simulation {
    let mut neck = Neck::with_params(params, seed);
    let calib = calibration_poses(&mut neck, poses, seed);
    neck.reset_warm_start();
    let traj = trajectory(&mut neck, seconds, rate_hz, seed.wrapping_add(1));
    let streams = demo_scenarios()
        .into_iter()
        .map(|sc| {
            let st = Stream::from_samples(&traj, &sc.faults, &neck.units(), seed);
            (sc, st)
        })
        .collect();
    // Drawn after the streams, with a seed of their own, so that the calibration and the
    // streams are those of a simulation without them.
    neck.reset_warm_start();
    let test = calibration_poses(&mut neck, TEST_POSES, seed.wrapping_add(7));
    neck.reset_warm_start();
    Simulation {
        neck,
        calib,
        test,
        trajectory: traj,
        streams,
    }
}

/// Writes `calib.csv`, `test.csv` (the test poses, for `host-trainer eval`) and one
/// `<scenario>.csv` per stream into `dir`.
pub fn write_simulation(sim: &Simulation, dir: &Path) -> Result<(), DataError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| DataError::file(dir, format!("cannot create directory: {e}")))?;
    let calib_path = dir.join("calib.csv");
    to_calibration(&sim.calib, &calib_path).write(&calib_path)?;
    let test_path = dir.join("test.csv");
    to_calibration(&sim.test, &test_path).write(&test_path)?;
    for (sc, st) in &sim.streams {
        st.write(&dir.join(format!("{}.csv", sc.name)))?;
    }
    Ok(())
}

/// Splits a calibration set into `n` random training rows and the rest.
pub fn split(calib: &Calibration, n: usize, seed: u64) -> (Calibration, Calibration) {
    let mut idx: Vec<usize> = (0..calib.len()).collect();
    idx.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
    let (a, b) = idx.split_at(n.min(idx.len()));
    let (mut a, mut b) = (a.to_vec(), b.to_vec());
    a.sort_unstable();
    b.sort_unstable();
    (calib.select(&a), calib.select(&b))
}

/// Fits a quadratic ridge blob on `calib` with the default options.
pub fn fit_blob(calib: &Calibration, kind: ModelKind, seed: u64) -> Result<Vec<u8>, TrainError> {
    let opts = TrainOptions {
        kind,
        method: FitMethod::default(),
        seed,
        ..TrainOptions::default()
    };
    train(calib, &opts)?.to_blob()
}

/// Writes estimates as the estimate CSV.
pub fn write_estimates(path: &Path, t: &[f64], est: &[Estimate]) -> Result<(), DataError> {
    let mut out = neck_io::Output::create(path, &[])?;
    let mut w = EstimateWriter::new(&mut out).map_err(|e| DataError::io(path, "write", &e))?;
    for (t, e) in t.iter().zip(est) {
        w.row(*t, e).map_err(|e| DataError::io(path, "write", &e))?;
    }
    w.into_inner()
        .map_err(|e| DataError::io(path, "write", &e))?;
    out.commit()
}
