//! `firmware-sim demo`: the whole pipeline, simulate → fit → blob → core → replay, end to end.

use std::path::Path;

use estimator_core::ModelKind;
use neck_host::accuracy::{static_accuracy, Accuracy};
use neck_host::{BlobBuf, SimError};
use neck_io::{write_file, Calibration};

use crate::plot::{fault_figure, EstimatePoint};
use crate::replay::{replay, sim_config};
use crate::scenario::{evaluate, Grace, Scenario, ScenarioResult};
use crate::simulation::{fit_blob, simulate, split, write_estimates, write_simulation};

/// Length of the demo's fault streams (s).
pub const STREAM_SECONDS: f64 = 12.0;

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
    // The poses held out of the fit, for `host-trainer eval --data heldout.csv`.
    test_set.write(&dir.join("heldout.csv"))?;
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
