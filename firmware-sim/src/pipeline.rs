//! The simulate → fit → blob → core → replay pipeline behind `simulate` and `demo`.

use std::path::Path;

use estimator_core::{Estimate, ModelKind};
use host_trainer::fit::FitMethod;
use host_trainer::train::{train, TrainOptions};
use host_trainer::TrainError;
use neck_host::accuracy::{static_accuracy, Accuracy};
use neck_host::BlobBuf;
use neck_io::{write_file, Calibration, DataError};
use rand::seq::SliceRandom;
use rand::SeedableRng;

use crate::plot::{fault_figure, EstimatePoint};
use crate::replay::{replay, sim_config};
use crate::scenario::{demo_scenarios, evaluate, Grace, Scenario, ScenarioResult};
use crate::stream::Stream;
use neck_host::calibration::to_calibration;
use neck_host::SimError;
use neck_host::RATE_HZ;
use neck_io::EstimateWriter;
use neck_sim::neck::{Neck, NeckParams};
use neck_sim::trajectory::{calibration_poses, trajectory, Sample};

/// Length of the demo's fault streams (s).
pub const STREAM_SECONDS: f64 = 12.0;

/// A simulated data set: calibration poses and fault streams on one trajectory.
pub struct Simulation {
    /// The simulated neck (true geometry).
    pub neck: Neck,
    /// Static calibration poses.
    pub calib: Vec<Sample>,
    /// The clean trajectory.
    pub trajectory: Vec<Sample>,
    /// Scenarios and their streams.
    pub streams: Vec<(Scenario, Stream)>,
}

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
    Simulation {
        neck,
        calib,
        trajectory: traj,
        streams,
    }
}

/// Writes `calib.csv` and one `<scenario>.csv` per stream into `dir`.
pub fn write_simulation(sim: &Simulation, dir: &Path) -> Result<(), DataError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| DataError::file(dir, format!("cannot create directory: {e}")))?;
    let calib_path = dir.join("calib.csv");
    to_calibration(&sim.calib, &calib_path).write(&calib_path)?;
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

/// The demo's results.
pub struct DemoReport {
    /// Static accuracy on the held-out poses, nominal.
    pub static_nominal: Accuracy,
    /// Blob size (bytes).
    pub blob_len: usize,
    /// Training rows and test rows.
    pub rows: (usize, usize),
    /// Per scenario.
    pub scenarios: Vec<(Scenario, ScenarioResult)>,
}

/// Runs the whole pipeline; writes every file into `dir`.
pub fn demo(dir: &Path, seed: u64, train_rows: usize) -> Result<DemoReport, SimError> {
    let sim = simulate(seed, 200, STREAM_SECONDS);
    write_simulation(&sim, dir)?;
    let calib = Calibration::read(&dir.join("calib.csv"))?;
    let (train_set, test_set) = split(&calib, train_rows, seed);
    let blob = fit_blob(&train_set, ModelKind::Quadratic, seed)?;
    let blob_path = dir.join("models.bin");
    write_file(&blob_path, &blob, &[])?;
    let buf = BlobBuf::read(&blob_path)?;
    let set = buf.models(&blob_path)?;
    let static_nominal = static_accuracy(&set, &test_set, 0);
    let mut scenarios = Vec::new();
    for (sc, st) in &sim.streams {
        let est = replay(&set, sim_config(), st);
        write_estimates(&dir.join(format!("{}.estimates.csv", sc.name)), &st.t, &est)?;
        let points: Vec<EstimatePoint> =
            st.t.iter()
                .zip(&est)
                .map(|(t, e)| EstimatePoint::new(*t, e))
                .collect();
        fault_figure(
            &dir.join(format!("{}.png", sc.name)),
            &sc.name,
            &points,
            Some(&st.true_pose),
            Some(&st.fault_mask),
        )?;
        scenarios.push((sc.clone(), evaluate(st, &est, Grace::default())));
    }
    Ok(DemoReport {
        static_nominal,
        blob_len: blob.len(),
        rows: (train_set.len(), test_set.len()),
        scenarios,
    })
}
