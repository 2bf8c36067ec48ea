//! What a report run is asked for, and the sizes of its data sets.

use std::path::PathBuf;

use neck_sim::neck::NeckParams;

/// Static test poses per seed (as in the paper: 200 poses, 20 for training, 180 for testing).
pub const TEST_POSES: usize = 180;
/// Training pool per seed; training sets are its first rows.
pub const POOL_POSES: usize = 40;
/// Training-set sizes of the ablation (Table 2).
pub const TRAIN_SIZES: [usize; 4] = [5, 10, 20, 40];
/// Training-set size of Table 1 and of the baselines (as in the paper).
pub const BASE_TRAIN: usize = 20;

/// Options of the report.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// The seeds (necks), each with its own manufacturing offsets; run in this order.
    pub seeds: Vec<u64>,
    /// Output directory (report.md, CSV files, figure).
    pub out: PathBuf,
    /// Length of the dynamic test trajectory (s) at 300 Hz.
    pub dynamic_seconds: f64,
    /// Worker threads for the seeds.
    pub threads: usize,
    /// Neck design (every seed draws its own manufacturing offsets and sensor maps).
    pub params: NeckParams,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            seeds: (1..=10).collect(),
            out: PathBuf::from("report-out"),
            dynamic_seconds: 20.0,
            threads: 2,
            params: NeckParams::default(),
        }
    }
}
