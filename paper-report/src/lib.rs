//! paper-report: the paper's reproduction, run as `firmware-sim report`: the paper's Table 1, Table 2, Figure 6 and eqs. 9–10, reproduced on
//! the simulated neck over several seeds (one seed = one neck with its own manufacturing
//! offsets, sensor maps, calibration set, test set and trajectory).
//!
//! Per seed: 220 static poses (Latin hypercube over the tensions); 180 of them, drawn at
//! random, are the test set, the other 40 the training pool, whose first 5 / 10 / 20 / 40 rows
//! are the nested training sets. A 300 Hz trajectory (holds and minimum-jerk moves, started
//! from the mid-range tensions) is the dynamic test; no sample of it is used in training.
//!
//! What is evaluated, always through the `estimator-core` that the firmware runs:
//! - 8 sensors: [`Estimator::step`](estimator_core::Estimator::step) (a fresh estimator per
//!   static pose, one estimator along the trajectory). With no fault the pose is the mean of
//!   the 28 stage-2 models; if the detector raises a false alarm the pose comes from the
//!   sub-ensemble it picked, and that is counted.
//! - 3 and 4 sensors: the single stage-5 / stage-4 models
//!   ([`ModelSet::predict`](estimator_core::ModelSet::predict)), every one of the 56 triples
//!   and 70 quadruples.
//! - The model-based baseline: [`ModelBased`](crate::baseline::ModelBased) on the nominal
//!   geometry, linear reading maps fitted on the same 20 training poses; static poses start
//!   from the straight pose, the trajectory is warm-started from the previous estimate.
//!
//! Errors are against the noise-free true pose: position = Euclidean distance (mm),
//! orientation = angle of the relative rotation (deg).
//!
//! The files, one concern each: `rows` (the tables' rows as types), `paper` (the paper's
//! values keyed by them), `experiments` (the seeds, on worker threads), `timing`, `geometry`
//! (eqs. 9–10 and the blind directions), `stats`, `render` (markdown, CSV, Figure 6) and
//! `files` (the outputs staged and put in place together); [`baseline`] is the model-based
//! method the tables compare with.
#![deny(missing_docs)]

pub mod baseline;

mod experiments;
mod files;
mod geometry;
pub mod options;
mod paper;
mod render;
mod results;
mod rows;
mod stats;
#[cfg(test)]
mod tests;
mod timing;

use std::path::PathBuf;
use std::time::Instant;

use neck_io::DataError;

use files::Staged;
use neck_host::progress::{OnProgress, WorkCounter};
use neck_host::SimError;
use options::ReportOptions;

/// The report: markdown text and the files written.
#[derive(Clone, Debug)]
pub struct Report {
    /// The whole report as markdown.
    pub markdown: String,
    /// Files written into the output directory.
    pub files: Vec<PathBuf>,
    /// Wall-clock time of the run (s).
    pub seconds: f64,
}

/// Runs the report: simulate, fit, evaluate, write `report.md`, CSV files and the figure.
/// The files are written together at the end (each to a temporary file renamed into place):
/// a report that fails leaves the old files as they were and no partial file.
pub fn run(opts: &ReportOptions) -> Result<Report, SimError> {
    run_counted(opts, None)
}

/// Units of work of [`run`] as its progress counts them: every fitted configuration of every
/// seed, the timing and the coefficients.
pub fn work(opts: &ReportOptions) -> u64 {
    opts.seeds.len() as u64 * rows::configs().len() as u64 + 2
}

/// [`run`], telling `progress` (if any) the units of work done ([`work`]).
pub fn run_counted(
    opts: &ReportOptions,
    progress: Option<OnProgress<'_>>,
) -> Result<Report, SimError> {
    let start = Instant::now();
    if opts.seeds.is_empty() {
        return Err(SimError::Usage("the report needs at least one seed".into()));
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| DataError::io(&opts.out, "create directory", &e))?;
    let progress = WorkCounter::new(work(opts), progress);
    let per_seed = experiments::run_seeds(opts, &progress)?;
    let timing = timing::timing(&opts.params, opts.dynamic_seconds)?;
    progress.add(1);
    let coef = geometry::coefficients(&opts.params)?;
    progress.add(1);
    let mut files = Staged::default();
    let md = render::render(opts, &per_seed, &timing, &coef, &mut files, start)?;
    files.text(&opts.out.join("report.md"), &md)?;
    let mut files = files.commit()?;
    // report.md first.
    files.rotate_right(1);
    Ok(Report {
        markdown: md,
        files,
        seconds: start.elapsed().as_secs_f64(),
    })
}
