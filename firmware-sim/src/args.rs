//! The command line of `firmware-sim`: one clap `Args` struct per subcommand, the options that
//! several subcommands take as shared structs flattened into them, each checked once.

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use firmware_sim::demo::STREAM_SECONDS;
use firmware_sim::sweep::Faults;
use neck_sim::design::Design;

/// A neck design on the command line, by its name (`--help` lists them).
#[derive(Clone, Copy, Debug)]
pub(crate) struct DesignArg(pub(crate) Design);

/// Every design, as the command line offers them.
const DESIGNS: [DesignArg; Design::ALL.len()] = {
    let mut all = [DesignArg(Design::ALL[0]); Design::ALL.len()];
    let mut i = 1;
    while i < all.len() {
        all[i] = DesignArg(Design::ALL[i]);
        i += 1;
    }
    all
};

impl ValueEnum for DesignArg {
    fn value_variants<'a>() -> &'a [Self] {
        &DESIGNS
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(clap::builder::PossibleValue::new(self.0.name()))
    }
}

/// The options of `firmware-sim simulate`.
#[derive(Args)]
pub(crate) struct SimulateArgs {
    /// Output directory (created; existing files in it are replaced).
    #[arg(long)]
    pub(crate) out: PathBuf,
    /// Seed of the simulated neck, poses and noise.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Static calibration poses.
    #[arg(long, default_value_t = 200)]
    pub(crate) poses: usize,
    /// Length of each stream (s).
    #[arg(long, default_value_t = STREAM_SECONDS)]
    pub(crate) duration: f64,
    /// Neck design
    #[arg(long, value_enum, default_value = "default")]
    pub(crate) design: DesignArg,
    /// Sample rate of the streams (Hz).
    #[arg(long, default_value_t = 300.0)]
    pub(crate) rate: f64,
}

/// The options of `firmware-sim replay`.
#[derive(Args)]
pub(crate) struct ReplayArgs {
    /// Model blob written by `host-trainer fit`.
    #[arg(long)]
    pub(crate) models: PathBuf,
    /// Stream CSV with l1..l8 (NaN, empty or NA: a missing reading) and optional t; other
    /// columns are ignored. `-`: standard input.
    #[arg(long)]
    pub(crate) input: PathBuf,
    /// Estimate CSV to write (`-`: standard output); an existing file is replaced.
    #[arg(long)]
    pub(crate) output: PathBuf,
    #[command(flatten)]
    pub(crate) config: ConfigArgs,
    /// Cell separator of the stream CSV: one character (e.g. ';'), or `tab`.
    #[arg(long, default_value = ",", value_parser = neck_io::read::parse_delimiter)]
    pub(crate) delimiter: u8,
    #[command(flatten)]
    pub(crate) display: ProgressDisplay,
    /// Sample rate of the stream (Hz). Default: from the stream's `t` column (median
    /// of its first differences over the first rows), else 300 Hz. Sets the estimator's
    /// sample period (stale and re-admission times) and the output `t` without `t`.
    #[arg(long)]
    pub(crate) rate: Option<f64>,
    /// Also draw estimate vs truth, test ratio and fault flags (as the paper's Figures 8
    /// and 9) into this PNG or SVG (by extension; replaced if it exists); truth and
    /// injected faults are taken from the input when it has the simulator's columns, so
    /// the input must be a file, not `-`.
    #[arg(long)]
    pub(crate) plot: Option<PathBuf>,
}

/// The options of `firmware-sim matrix`.
#[derive(Args)]
pub(crate) struct MatrixArgs {
    /// Seeds (each: a new neck, calibration, blob and trajectory).
    #[arg(long, default_value = "1,2,3", value_delimiter = ',')]
    pub(crate) seeds: Vec<u64>,
    /// Seconds of clean motion per seed.
    #[arg(long, default_value_t = 600.0)]
    pub(crate) clean_seconds: f64,
    #[command(flatten)]
    pub(crate) train_rows: TrainRows,
    /// Neck design
    #[arg(long, value_enum, default_value = "default")]
    pub(crate) design: DesignArg,
    /// Also write the table to this file (replaced if it exists).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) display: ProgressDisplay,
}

/// The options of `firmware-sim report`.
#[derive(Args)]
pub(crate) struct ReportArgs {
    /// Output directory: report.md, CSV tables, the Figure 6 PNG.
    #[arg(long, default_value = "report-out")]
    pub(crate) out: PathBuf,
    /// Seeds, comma-separated (simulated necks, each with its own manufacturing offsets)
    /// [default: 1,2,3,4,5,6,7,8,9,10].
    #[arg(long, value_delimiter = ',', conflicts_with = "seed_count")]
    pub(crate) seeds: Option<Vec<u64>>,
    /// Run seeds 1..=N (instead of a list).
    #[arg(long)]
    pub(crate) seed_count: Option<u64>,
    /// Length of the dynamic test trajectory at 300 Hz (s).
    #[arg(long, default_value_t = 20.0)]
    pub(crate) dynamic_seconds: f64,
    /// Neck design
    #[arg(long, value_enum, default_value = "default")]
    pub(crate) design: DesignArg,
    #[command(flatten)]
    pub(crate) display: ProgressDisplay,
}

/// Which cases `firmware-sim sweep` runs (`--faults`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum FaultsArg {
    /// One fault at a time: steps, drifts, freezes and zeros on each sensor.
    Singles,
    /// Two sensors at once: steps of 0.5–8 mm (same and opposite signs), drifts of 1 mm/s,
    /// a 2 mm bias beside a zero, freeze or NaN.
    Pairs,
    /// Three sensors at once: steps of 0.5–8 mm, every sign pattern.
    Triples,
    /// Each converter group of the design: a common offset of 0.5–4 mm, a common gain error
    /// of 1–5 %.
    Groups,
}

impl From<FaultsArg> for Faults {
    fn from(f: FaultsArg) -> Faults {
        match f {
            FaultsArg::Singles => Faults::Singles,
            FaultsArg::Pairs => Faults::Pairs,
            FaultsArg::Triples => Faults::Triples,
            FaultsArg::Groups => Faults::Groups,
        }
    }
}

/// The options of `firmware-sim sweep`.
#[derive(Args)]
pub(crate) struct SweepArgs {
    /// Which cases: one fault at a time, or fault sets on several sensors at once
    /// (simulated necks only). The multi-fault sweep writes its own summary and CSV.
    #[arg(long, value_enum, default_value_t = FaultsArg::Singles, conflicts_with = "models")]
    pub(crate) faults: FaultsArg,
    /// Neck design
    #[arg(long, value_enum, default_value = "default", conflicts_with = "models")]
    pub(crate) design: DesignArg,
    /// Sample rate of the streams (Hz) [default: 300; a recording: from its `t` column,
    /// else 300].
    #[arg(long)]
    pub(crate) rate: Option<f64>,
    /// Sweep a recording instead of simulated necks: the blob fitted on its neck's
    /// calibration (with `--data`).
    #[arg(long, requires = "data", conflicts_with_all = ["seeds", "clean_seconds", "train_rows"])]
    pub(crate) models: Option<PathBuf>,
    /// The recording: a clean stream in the calibration CSV's columns (l1..l8 and the
    /// tracked pose x_mm..rz_deg, every value finite) with an optional `t` (s). Sizes are
    /// then standard deviations of each channel over the blob's calibration.
    #[arg(long, requires = "models")]
    pub(crate) data: Option<PathBuf>,
    /// Step sizes (both signs) [default: 0.25,0.5,1,2,4,8 mm; a recording:
    /// 0.05,0.1,0.25,0.5,1,2,3 sd; pairs and triples: 0.5,1,2,4,8 mm].
    #[arg(long, value_delimiter = ',')]
    pub(crate) steps: Option<Vec<f64>>,
    /// Seeds (each: a neck, a calibration set, a blob, a trajectory).
    #[arg(long, default_value = "1,2,3", value_delimiter = ',')]
    pub(crate) seeds: Vec<u64>,
    /// Onsets per seed during holds (and as many during moves) [default: 2; a
    /// recording: 4].
    #[arg(long)]
    pub(crate) onsets: Option<usize>,
    /// Seconds of extra clean motion per seed, counted for false flags.
    #[arg(long, default_value_t = 0.0)]
    pub(crate) clean_seconds: f64,
    #[command(flatten)]
    pub(crate) train_rows: TrainRows,
    /// A sensor (1..=8) that reads NaN throughout, as one resting at its rail: the
    /// faults go on the others.
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=8))]
    pub(crate) left_out: Option<u8>,
    /// Output directory: sweep.md (summary and goals), sweep.csv (every case) and
    /// sweep.csv.config.toml (the estimator's configuration, with `--data` the blob).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    #[command(flatten)]
    pub(crate) config: ConfigArgs,
    #[command(flatten)]
    pub(crate) display: ProgressDisplay,
}

/// The options of `firmware-sim demo`.
#[derive(Args)]
pub(crate) struct DemoArgs {
    /// Output directory (created; existing files in it are replaced).
    #[arg(long, default_value = "demo-out")]
    pub(crate) out: PathBuf,
    /// Seed of the simulated neck.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Calibration poses used for fitting (the rest are test poses).
    #[arg(long, default_value_t = 20)]
    pub(crate) train_rows: usize,
}

/// The estimator's run-time configuration ([`estimator_core::Config`]), as the firmware sets
/// it: each option left out keeps the core's default; the sample period comes from the rate.
/// Each value is checked once, by `Config`'s own setter.
#[derive(Args)]
pub(crate) struct ConfigArgs {
    /// How long a reading may repeat bit for bit while the others move before it is stale
    /// (s; > 0) [default: 0.5].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) stale_s: Option<f32>,
    /// How long a latched sensor must stay consistent before it is re-admitted (s; > 0)
    /// [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) readmit_s: Option<f32>,
    /// Other sensors that must be moving for a repeated reading to count as stuck (1..=7)
    /// [default: 3].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) moving_sensors: Option<i64>,
    /// How far a sensor must move to count as moving, as a fraction of its calibrated span
    /// (≥ 0) [default: 0.01].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) moving_fraction: Option<f32>,
    /// Largest test ratio of the re-admission check (in (0, 1]) [default: 0.5].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) readmit_ratio: Option<f32>,
    /// Margin around each sensor's calibrated range, as a fraction of it, outside which a
    /// reading is invalid (or, on a converter channel, out of calibration) (≥ 0) [default: 1].
    #[arg(long, allow_negative_numbers = true)]
    pub(crate) range_margin: Option<f32>,
    /// Multiplier of the blob's detection thresholds (a finite number > 0).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    pub(crate) threshold_scale: f32,
}

impl ConfigArgs {
    /// `base` (the default configuration at the run's rate) with every option given, each
    /// checked by its setter; a value out of its domain is a usage error naming the option.
    pub(crate) fn apply(
        &self,
        base: estimator_core::Config,
    ) -> Result<estimator_core::Config, neck_host::SimError> {
        fn set<T: std::fmt::Display + Copy>(
            c: estimator_core::Config,
            v: Option<T>,
            option: &str,
            domain: &str,
            f: impl FnOnce(estimator_core::Config, T) -> Option<estimator_core::Config>,
        ) -> Result<estimator_core::Config, neck_host::SimError> {
            match v {
                None => Ok(c),
                Some(v) => f(c, v).ok_or_else(|| {
                    neck_host::SimError::Usage(format!("--{option} must be {domain}, got {v}"))
                }),
            }
        }
        let c = set(
            base,
            self.stale_s,
            "stale-s",
            "a duration > 0 (s)",
            |c, v| c.with_stale_s(v).ok(),
        )?;
        let c = set(
            c,
            self.readmit_s,
            "readmit-s",
            "a duration > 0 (s)",
            |c, v| c.with_readmit_s(v).ok(),
        )?;
        let c = set(
            c,
            self.moving_sensors,
            "moving-sensors",
            "in 1..=7",
            |c, v| {
                u8::try_from(v)
                    .ok()
                    .and_then(|n| c.with_moving_sensors(n).ok())
            },
        )?;
        let c = set(
            c,
            self.moving_fraction,
            "moving-fraction",
            "a finite fraction ≥ 0",
            |c, v| c.with_moving_fraction(v).ok(),
        )?;
        let c = set(
            c,
            self.readmit_ratio,
            "readmit-ratio",
            "in (0, 1]",
            |c, v| c.with_readmit_ratio(v).ok(),
        )?;
        let c = set(
            c,
            self.range_margin,
            "range-margin",
            "a finite fraction ≥ 0",
            |c, v| c.with_range_margin(v).ok(),
        )?;
        set(
            c,
            Some(self.threshold_scale),
            "threshold-scale",
            "a finite number > 0",
            |c, v| c.with_threshold_scale(v).ok(),
        )
    }
}

/// Whether a long run shows its progress bar (on a terminal).
#[derive(Args)]
pub(crate) struct ProgressDisplay {
    /// No progress display.
    #[arg(long)]
    pub(crate) quiet: bool,
}

/// `--train-rows` of the evaluation tools that fit their own blobs on simulated necks.
#[derive(Args)]
pub(crate) struct TrainRows {
    /// Calibration poses (of 200 per seed) each blob is fitted on.
    #[arg(long = "train-rows", id = "train_rows", default_value_t = 20)]
    rows: usize,
}

impl TrainRows {
    /// The rows, checked: a blob needs 3 to fit and validate its models, and a simulated neck
    /// has 200 calibration poses.
    pub(crate) fn checked(&self) -> Result<usize, neck_host::SimError> {
        if (3..=200).contains(&self.rows) {
            Ok(self.rows)
        } else {
            Err(neck_host::SimError::Usage(format!(
                "--train-rows must be in 3..=200, got {}",
                self.rows
            )))
        }
    }
}
