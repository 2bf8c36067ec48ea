//! The fault-size sweep: how detection is judged (docs/detection.md).
//!
//! On a clean trajectory, every sensor gets, one case at a time, a step bias of each size and
//! sign, a drift of each sign, a freeze and a zero, with onsets during holds and during moves.
//! Each case is scored by what a controller would trust: the pose error on the samples
//! reported `nominal` or `degraded`, next to the worst trusted error of the clean stream.
//!
//! The estimator runs the clean stream once; at each onset its state is cloned (as a
//! firmware snapshot would be) and each case continues from there with the fault injected,
//! so that every case sees exactly the history a real stream would have given it.
//!
//! It runs on simulated necks of a [`Design`] ([`run`]: sizes in mm of length) or on a
//! recorded stream with its reference poses and the user's own blob ([`run_recorded`]: sizes
//! in standard deviations of each channel over the blob's calibration, since a recording's
//! readings have no known gain in mm).
//!
//! The multi-fault sweep ([`run_sets`], `sweep --faults pairs|triples|groups`)
//! runs fault sets on several sensors at once the same way: `sets.rs` says what is injected,
//! `set_run.rs` runs it, `set_summary.rs` and `set_goals.rs` judge it.

use estimator_core::{Config, Estimate, Estimator, ModelSet, Status};
use neck_host::metrics::pose_error;

use crate::fitted::{fitted_neck_at, FittedNeck};
use neck_host::progress::{OnProgress, WorkCounter};
use neck_sim::design::Design;
use neck_sim::faults::{inject, Fault, FaultMode};
use neck_sim::neck::{Pose, Units};
use neck_sim::trajectory::trajectory;

/// Seconds scored after an onset for steps (the "following second").
pub const STEP_WINDOW_S: f64 = 1.0;
/// Start of the late window (s after onset): a fault not isolated by then must not matter.
pub const LATE_S: f64 = 0.5;
/// Seconds scored after the onset of a drift or a freeze.
pub const SLOW_WINDOW_S: f64 = 3.0;
/// A frozen sensor is due once its true reading is this far (mm) from the frozen value.
pub const FREEZE_DUE_MM: f64 = 2.0;
/// The same on a recording, in standard deviations of the channel (about 2 mm on the
/// simulated necks, whose readings spread over 6–12 mm of length across the workspace).
pub const FREEZE_DUE_SD: f64 = 0.25;
/// Length of each seed's trajectory (s).
pub const TRAJECTORY_S: f64 = 12.0;

/// What is injected in one case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A step bias of this many mm of length (signed).
    Step(f64),
    /// A drift of this many mm/s (signed).
    Drift(f64),
    /// The reading freezes at its value at the onset.
    Freeze,
    /// The reading drops to 0.
    Zero,
}

impl Kind {
    /// Row label; steps and drifts by magnitude (both signs in one row), in `unit`
    /// ([`Source::unit`]).
    pub fn label(&self, unit: &str) -> String {
        match self {
            Kind::Step(s) => format!("step {} {unit}", s.abs()),
            Kind::Drift(r) => format!("drift {} {unit}/s", r.abs()),
            Kind::Freeze => "freeze".into(),
            Kind::Zero => "zero".into(),
        }
    }

    fn fault(&self) -> FaultMode {
        match *self {
            Kind::Step(s) => FaultMode::Bias(s),
            Kind::Drift(r) => FaultMode::Drift(r),
            Kind::Freeze => FaultMode::Freeze,
            Kind::Zero => FaultMode::Zero,
        }
    }

    fn window_s(&self) -> f64 {
        match self {
            Kind::Step(_) | Kind::Zero => STEP_WINDOW_S,
            Kind::Drift(_) | Kind::Freeze => SLOW_WINDOW_S,
        }
    }
}

/// What a sweep runs on.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Simulated necks of a design, one per seed; sizes in mm of length (for a count sensor
    /// the same length change at its gain at rest).
    Design(Design),
    /// A recorded stream and a blob ([`run_recorded`]), named for the summary; sizes in
    /// standard deviations of each channel over the blob's calibration.
    Recorded {
        /// The recording (file name).
        data: String,
        /// The blob (file name).
        models: String,
    },
}

impl Source {
    /// Unit of the sizes: `mm`, or `sd` (standard deviations of the channel).
    pub fn unit(&self) -> &'static str {
        match self {
            Source::Design(_) => "mm",
            Source::Recorded { .. } => "sd",
        }
    }

    /// How far (in [`Source::unit`]) a frozen sensor's true reading must move to be due.
    pub fn freeze_due(&self) -> f64 {
        match self {
            Source::Design(_) => FREEZE_DUE_MM,
            Source::Recorded { .. } => FREEZE_DUE_SD,
        }
    }
}

/// What the sweep runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// What it runs on.
    pub source: Source,
    /// Sample rate of the streams (Hz).
    pub rate_hz: f64,
    /// Seeds: each a neck (manufacturing offsets), a calibration set and a trajectory (a
    /// recording is one, seed 0).
    pub seeds: Vec<u64>,
    /// Step sizes ([`Source::unit`]), each injected with both signs.
    pub steps: Vec<f64>,
    /// Drift rates ([`Source::unit`] per second), both signs.
    pub drifts: Vec<f64>,
    /// Onsets per seed during holds, and as many during moves.
    pub onsets: usize,
    /// Calibration poses (of 200) the blob is fitted on (a recording: the blob's).
    pub train_rows: usize,
    /// Sensors swept (0-based).
    pub sensors: Vec<usize>,
    /// Seconds of extra clean motion per seed, only counted for flags.
    pub clean_seconds: f64,
    /// A sensor (0-based) that reads NaN throughout, clean streams included (as one resting
    /// at its rail); not swept.
    pub left_out: Option<usize>,
}

impl SweepOptions {
    /// The full sweep of a design at a rate: 3 seeds, steps 0.25 … 8 mm, drifts of 1 mm/s.
    pub fn full(design: Design, rate_hz: f64) -> Self {
        SweepOptions {
            source: Source::Design(design),
            rate_hz,
            seeds: vec![1, 2, 3],
            steps: vec![0.25, 0.5, 1.0, 2.0, 4.0, 8.0],
            drifts: vec![1.0],
            onsets: 2,
            train_rows: 20,
            sensors: (0..8).collect(),
            clean_seconds: 0.0,
            left_out: None,
        }
    }

    /// The sweep of a recording (`data`) read through a blob (`models`, fitted on
    /// `train_rows`) at `rate_hz`: steps of 0.05 … 3 standard deviations of the channel (on
    /// the simulated necks 0.05 is about 0.4 mm, 0.25 about 2 mm), drifts of 0.1 per second,
    /// freezes and zeros, at 4 onsets where the neck holds (or moves slowly) and 4 where it moves.
    pub fn recorded(data: String, models: String, train_rows: usize, rate_hz: f64) -> Self {
        SweepOptions {
            source: Source::Recorded { data, models },
            seeds: vec![0],
            steps: vec![0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 3.0],
            drifts: vec![0.1],
            onsets: 4,
            train_rows,
            ..SweepOptions::full(Design::Default, rate_hz)
        }
    }

    /// The same with `sensor` (0-based) reading NaN throughout and not swept.
    pub fn with_left_out(mut self, sensor: Option<usize>) -> Self {
        self.left_out = sensor;
        self.sensors.retain(|&s| Some(s) != sensor);
        self
    }

    /// The sensor left out, as a mask.
    fn known(&self) -> u8 {
        self.left_out.map_or(0, |s| 1 << s)
    }

    /// A reading as the sweep delivers it: NaN on the sensor left out.
    fn deliver(&self, r: &[f64; 8]) -> [f32; 8] {
        let mut x = r.map(|v| v as f32);
        if let Some(x) = self.left_out.and_then(|s| x.get_mut(s)) {
            *x = f32::NAN;
        }
        x
    }

    /// The fault kinds of every sensor and onset: steps and drifts of both signs, freeze, zero.
    pub fn kinds(&self) -> Vec<Kind> {
        let mut kinds = Vec::new();
        for &s in &self.steps {
            kinds.extend([Kind::Step(s), Kind::Step(-s)]);
        }
        for &d in &self.drifts {
            kinds.extend([Kind::Drift(d), Kind::Drift(-d)]);
        }
        kinds.extend([Kind::Freeze, Kind::Zero]);
        kinds
    }

    /// Units of work of the sweep, as its progress counts them: per seed, the clean pass,
    /// every case, and the extra clean motion if any.
    pub fn work(&self) -> u64 {
        let cases = 2 * self.onsets * self.sensors.len() * self.kinds().len();
        let per_seed = 1 + cases + usize::from(self.clean_seconds > 0.0);
        (self.seeds.len() * per_seed) as u64
    }
}

/// The outcome of one case.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Seed of the fitted neck.
    pub seed: u64,
    /// Faulty sensor (0-based).
    pub sensor: usize,
    /// What was injected.
    pub kind: Kind,
    /// Onset (s) and whether the neck was moving then.
    pub onset_s: f64,
    /// The neck was moving at the onset.
    pub moving: bool,
    /// Samples from when the fault is due to the first sample with exactly the faulty sensor
    /// flagged and status `degraded`.
    pub latency: Option<usize>,
    /// Samples from the onset until the fault is due (`None`: never in the window): for a
    /// freeze, until the true reading is [`FREEZE_DUE_MM`] from the frozen value; for a step or
    /// a drift, until the faulty reading lies inside its converter's rails (at a rail it is
    /// screened as saturated and left out of the pose, and the fault cannot be seen: a step
    /// that pushes a sensor resting at its rail further is never due); a zero at once.
    pub due: Option<usize>,
    /// Worst trusted error over the window (mm, deg).
    pub trusted_max: (f64, f64),
    /// Worst trusted error from [`LATE_S`] to [`STEP_WINDOW_S`] after the onset (mm, deg).
    pub trusted_late: (f64, f64),
    /// Samples `unreliable` in the window, and the window's length.
    pub unreliable: usize,
    /// Samples in the window.
    pub samples: usize,
    /// Samples with another sensor flagged.
    pub other_flagged: usize,
    /// The zero reading was screened out of range by the estimator at the onset.
    pub out_of_range: bool,
}

/// A sweep's results with the clean reference of each seed.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// What ran.
    pub options: SweepOptions,
    /// Worst trusted error of each seed's clean stream (mm, deg).
    pub clean_max: Vec<(u64, (f64, f64))>,
    /// Worst trusted error of each seed's clean stream with one sensor left out (reading
    /// NaN throughout), per sensor swept (0 for the others): what losing that sensor costs
    /// the pose, whatever the detector does.
    pub without: Vec<(u64, [(f64, f64); 8])>,
    /// The clean streams (the sweep's trajectories and the long clean streams).
    pub clean: CleanStats,
    /// Every case.
    pub cases: Vec<CaseResult>,
    /// On a recording, each sensor's minimal detectable bias under the blob's parity check
    /// ([`Source::unit`]; `None` inside: undetectable); `None` on a design or without a check.
    pub mdb: Option<[Option<f64>; 8]>,
}

fn trusted(e: &Estimate) -> bool {
    e.status != Status::Unreliable
}

fn error(e: &Estimate, truth: &Pose) -> (f64, f64) {
    pose_error(&e.pose.map(f64::from), truth)
}

fn max2(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0.max(b.0), a.1.max(b.1))
}

/// What one seed gave.
struct SeedSweep {
    cases: Vec<CaseResult>,
    clean_max: (f64, f64),
    without: [(f64, f64); 8],
    clean: CleanStats,
}

/// What the clean streams showed: flagged samples (a sensor faulty, or unreliable), and the
/// episodes of flags by what started them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CleanStats {
    /// Samples seen.
    pub samples: usize,
    /// Samples flagged.
    pub flagged: usize,
    /// Largest influence-test score.
    pub influence_max: f32,
    /// Episodes started by: the influence level, its step test, a screen (invalid or stale),
    /// the variance search, a detection without isolation (unreliable).
    pub episodes: [usize; 5],
    was_flagged: bool,
}

impl CleanStats {
    /// Names of [`CleanStats::episodes`].
    pub const CAUSES: [&'static str; 5] = [
        "influence level",
        "step",
        "screen",
        "variances",
        "unreliable",
    ];

    /// Takes one estimate; `known` are the sensors left out on purpose (not a flag).
    pub fn observe(&mut self, e: &Estimate, known: u8) {
        let flagged = e.faulty & !known != 0 || e.status == Status::Unreliable;
        self.samples += 1;
        self.flagged += usize::from(flagged);
        self.influence_max = self.influence_max.max(e.influence_score);
        if flagged && !self.was_flagged {
            let cause = if e.status == Status::Unreliable {
                4
            } else if (e.invalid | e.stale) & !known != 0 {
                2
            } else if e.influence_score >= 1.0 {
                0
            } else if e.step_score >= 1.0 {
                1
            } else {
                3
            };
            self.episodes[cause] += 1;
        }
        self.was_flagged = flagged;
    }

    fn add(&mut self, o: &CleanStats) {
        self.samples += o.samples;
        self.flagged += o.flagged;
        self.influence_max = self.influence_max.max(o.influence_max);
        for (a, b) in self.episodes.iter_mut().zip(&o.episodes) {
            *a += b;
        }
    }
}

/// Runs the sweep on a design's simulated necks (seeds in parallel). A recorded source runs
/// through [`run_recorded`]; here it has no seeds to run and gives no cases.
pub fn run(opts: &SweepOptions, config: Config) -> Sweep {
    run_simulated(opts, config, None)
}

/// [`run`], telling `progress` (if any) the units of work done ([`SweepOptions::work`]).
pub fn run_simulated(
    opts: &SweepOptions,
    config: Config,
    progress: Option<OnProgress<'_>>,
) -> Sweep {
    let progress = WorkCounter::new(opts.work(), progress);
    let progress = &progress;
    let design = match opts.source {
        Source::Design(d) => Some(d),
        Source::Recorded { .. } => None,
    };
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = design
            .iter()
            .flat_map(|&d| opts.seeds.iter().map(move |&seed| (d, seed)))
            .map(|(d, seed)| {
                scope.spawn(move || (seed, sweep_seed(opts, d, seed, config, progress)))
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("sweep worker"))
            .collect()
    });
    Sweep::gather(opts, results)
}

impl Sweep {
    /// The sweep of `opts` from each seed's result.
    fn gather(opts: &SweepOptions, results: Vec<(u64, SeedSweep)>) -> Sweep {
        let mut sweep = Sweep {
            options: opts.clone(),
            clean_max: Vec::new(),
            without: Vec::new(),
            clean: CleanStats::default(),
            cases: Vec::new(),
            mdb: None,
        };
        for (seed, r) in results {
            sweep.clean_max.push((seed, r.clean_max));
            sweep.without.push((seed, r.without));
            sweep.clean.add(&r.clean);
            sweep.cases.extend(r.cases);
        }
        sweep
    }
}

mod motion;
mod pool;
mod recorded;
mod run;
mod set_goals;
mod set_run;
mod set_summary;
mod sets;
mod summary;
mod verdict;
use motion::{is_moving, moving_recorded, onsets};
pub use recorded::{run_recorded, Recording};
use run::sweep_seed;
pub use set_goals::{case_name, SetGoal, POWER_ROWS};
pub use set_run::{run_sets, SetOptions, SetResult, SetSweep};
pub use set_summary::{SetRow, BOUND_FACTOR, SET_COLUMNS};
pub use sets::{
    group_sets, pair_sets, sets_of, subsets, triple_sets, Family, Faults, SetFault, SetSizes,
};
pub use summary::{Row, SWEEP_COLUMNS};
pub use verdict::{SensorVerdict, LAYOUT_LIMIT_RATIO, RELIABLE_SHARE, RELIABLE_WITHIN_S};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_recording_moves_where_its_tracked_pose_changes_most() {
        // GIVEN tracked poses that jitter by up to 0.01 mm / 0.01° while holding and move by
        // 1 mm and 1° per sample in between, THEN exactly the moving samples are flagged as
        // moving (the first and last of the move by their neighbours).
        let mut poses = Vec::new();
        for i in 0..30 {
            let j = 0.01 * (1.7 * i as f64).sin();
            let m = if (10..20).contains(&i) {
                (i - 9) as f64
            } else if i >= 20 {
                10.0
            } else {
                0.0
            };
            poses.push([m + j, 0.0, 100.0, j, 0.0, m]);
        }
        let moving = moving_recorded(&poses);
        for (i, &m) in moving.iter().enumerate() {
            assert_eq!(m, (9..=19).contains(&i), "sample {i}");
        }
    }
}
