//! `firmware-sim`: simulate the neck and its faults, replay streams through the core, demo.
//!
//! Exit codes: 0 success (also when standard output is a closed pipe), 1 runtime failure
//! (writing standard output or drawing a plot failed), 2 bad input or usage.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use firmware_sim::demo::{demo, STREAM_SECONDS};
use firmware_sim::replay::ReplayFiles;
use neck_io::read::ReadOptions;

const AFTER_HELP: &str = "Files: `-` reads the stream from standard input or writes the \
estimates to standard output. Existing outputs are replaced (written to a temporary file beside \
them and renamed into place when complete, so an error leaves the old file as it was); an \
output that is one of the inputs is refused.
Exit codes: 0 success, 1 runtime failure, 2 bad input or usage.";

/// Prints to standard output; a closed pipe (`| head`) ends the program quietly (exit 0),
/// another write error with exit 1.
macro_rules! say {
    ($($arg:tt)*) => {{
        let mut so = std::io::stdout().lock();
        if let Err(e) = writeln!(so, $($arg)*).and_then(|()| so.flush()) {
            $crate::closed_stdout(&e)
        }
    }};
}

fn closed_stdout(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0)
    }
    eprintln!("firmware-sim: error: cannot write to standard output: {e}");
    std::process::exit(1)
}

mod commands;

use commands::{matrix_cmd, print_demo, replay_cmd, report_cmd, simulate_cmd, sweep_cmd, SweepOn};

#[derive(Parser)]
#[command(
    name = "firmware-sim",
    version,
    about = "Neck simulator, fault injection and firmware-style replay of the estimator core",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write a calibration set (calib.csv, 200 static poses) and fault streams at 300 Hz.
    Simulate {
        /// Output directory (created; existing files in it are replaced).
        #[arg(long)]
        out: PathBuf,
        /// Seed of the simulated neck, poses and noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Static calibration poses.
        #[arg(long, default_value_t = 200)]
        poses: usize,
        /// Length of each stream (s).
        #[arg(long, default_value_t = STREAM_SECONDS)]
        duration: f64,
        /// Neck design: default, variant, incremental-adc, weak-torsion, hysteresis.
        #[arg(long, default_value = "default")]
        design: String,
        /// Sample rate of the streams (Hz).
        #[arg(long, default_value_t = 300.0)]
        rate: f64,
    },
    /// Run the estimator core on a sensor stream, sample by sample, as the firmware does.
    #[command(after_help = AFTER_HELP)]
    Replay {
        /// Model blob written by `host-trainer fit`.
        #[arg(long)]
        models: PathBuf,
        /// Stream CSV with l1..l8 (NaN, empty or NA: a missing reading) and optional t; other
        /// columns are ignored. `-`: standard input.
        #[arg(long)]
        input: PathBuf,
        /// Estimate CSV to write (`-`: standard output); an existing file is replaced.
        #[arg(long)]
        output: PathBuf,
        /// Multiplier of the blob's detection thresholds (a finite number > 0).
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        threshold_scale: f32,
        /// Cell separator of the stream CSV: one character (e.g. ';'), or `tab`.
        #[arg(long, default_value = ",", value_parser = neck_io::read::parse_delimiter)]
        delimiter: u8,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
        /// Sample rate of the stream (Hz). Default: from the stream's `t` column (median
        /// of its first differences over the first rows), else 300 Hz. Sets the estimator's
        /// sample period (stale and re-admission times) and the output `t` without `t`.
        #[arg(long)]
        rate: Option<f64>,
        /// Also draw estimate vs truth, test ratio and fault flags (as the paper's Figures 8
        /// and 9) into this PNG or SVG (by extension; replaced if it exists); truth and
        /// injected faults are taken from the input when it has the simulator's columns, so
        /// the input must be a file, not `-`.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// The fault scenario matrix (every sensor × fault kind, multiple and intermittent faults)
    /// and long clean streams, summarised as a markdown table.
    Matrix {
        /// Seeds (each: a new neck, calibration, blob and trajectory).
        #[arg(long, default_value = "1,2,3", value_delimiter = ',')]
        seeds: Vec<u64>,
        /// Seconds of clean motion per seed.
        #[arg(long, default_value_t = 600.0)]
        clean_seconds: f64,
        /// Calibration poses (of 200) each blob is fitted on.
        #[arg(long, default_value_t = 20)]
        train_rows: usize,
        /// Use the second neck design (taller, wider, less skew, heavier head, noisier) that
        /// nothing was tuned on: the same as `--design variant`.
        #[arg(long, conflicts_with = "design")]
        variant: bool,
        /// Neck design: default, variant, incremental-adc, weak-torsion, hysteresis.
        #[arg(long, default_value = "default")]
        design: String,
        /// Also write the table to this file (replaced if it exists).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
    },
    /// The paper's Tables 1 and 2, Figure 6 and eqs. 9–10 on the simulator (see docs/report.md).
    Report {
        /// Output directory: report.md, CSV tables, the Figure 6 PNG.
        #[arg(long, default_value = "report-out")]
        out: PathBuf,
        /// Number of seeds (simulated necks, each with its own manufacturing offsets).
        #[arg(long, default_value_t = 10)]
        seeds: u64,
        /// Length of the dynamic test trajectory at 300 Hz (s).
        #[arg(long, default_value_t = 20.0)]
        dynamic_seconds: f64,
        /// Use the variant neck design (taller, wider, less skew, heavier head, noisier).
        #[arg(long)]
        variant: bool,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
    },
    /// The fault-size sweep (how detection is judged): per sensor, step biases of 0.25 … 8 mm
    /// of both signs, drifts, freezes and zeros, onsets during holds and moves; isolation,
    /// latency and the worst pose error on samples reported nominal or degraded, next to the
    /// clean stream's worst.
    Sweep {
        /// Neck design: default, variant, incremental-adc, weak-torsion, hysteresis.
        #[arg(long, default_value = "default", conflicts_with = "models")]
        design: String,
        /// Sample rate of the streams (Hz) [default: 300; a recording: from its `t` column,
        /// else 300].
        #[arg(long)]
        rate: Option<f64>,
        /// Sweep a recording instead of simulated necks: the blob fitted on its neck's
        /// calibration (with `--data`).
        #[arg(long, requires = "data", conflicts_with_all = ["seeds", "clean_seconds", "train_rows"])]
        models: Option<PathBuf>,
        /// The recording: a clean stream in the calibration CSV's columns (l1..l8 and the
        /// tracked pose x_mm..rz_deg, every value finite) with an optional `t` (s). Sizes are
        /// then standard deviations of each channel over the blob's calibration.
        #[arg(long, requires = "models")]
        data: Option<PathBuf>,
        /// Step sizes (both signs) [default: 0.25,0.5,1,2,4,8 mm; a recording:
        /// 0.05,0.1,0.25,0.5,1,2,3 sd].
        #[arg(long, value_delimiter = ',')]
        steps: Option<Vec<f64>>,
        /// Seeds (each: a neck, a calibration set, a blob, a trajectory).
        #[arg(long, default_value = "1,2,3", value_delimiter = ',')]
        seeds: Vec<u64>,
        /// Onsets per seed during holds (and as many during moves) [default: 2; a
        /// recording: 4].
        #[arg(long)]
        onsets: Option<usize>,
        /// Seconds of extra clean motion per seed, counted for false flags.
        #[arg(long, default_value_t = 0.0)]
        clean_seconds: f64,
        /// Calibration poses (of 200 per seed) each blob is fitted on.
        #[arg(long, default_value_t = 20)]
        train_rows: usize,
        /// A sensor (1..=8) that reads NaN throughout, as one resting at its rail: the
        /// faults go on the others.
        #[arg(long, value_parser = clap::value_parser!(u8).range(1..=8))]
        left_out: Option<u8>,
        /// Output directory: sweep.md (summary and goals) and sweep.csv (every case).
        #[arg(long)]
        out: Option<PathBuf>,
        /// No progress display.
        #[arg(long)]
        quiet: bool,
    },
    /// The whole pipeline: simulate, fit on 20 poses, blob, core, replay fault scenarios.
    Demo {
        /// Output directory (created; existing files in it are replaced).
        #[arg(long, default_value = "demo-out")]
        out: PathBuf,
        /// Seed of the simulated neck.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Calibration poses used for fitting (the rest are test poses).
        #[arg(long, default_value_t = 20)]
        train_rows: usize,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate {
            out,
            seed,
            poses,
            duration,
            design,
            rate,
        } => simulate_cmd(&out, seed, poses, duration, &design, rate),
        Command::Replay {
            models,
            input,
            output,
            threshold_scale,
            delimiter,
            quiet,
            rate,
            plot,
        } => replay_cmd(
            &models,
            &ReplayFiles {
                input: &input,
                output: &output,
                other_inputs: &[&models],
                read: ReadOptions { delimiter },
            },
            (threshold_scale, rate, quiet),
            plot.as_deref(),
        ),
        Command::Matrix {
            seeds,
            clean_seconds,
            train_rows,
            variant,
            design,
            out,
            quiet,
        } => matrix_cmd(
            &seeds,
            clean_seconds,
            train_rows,
            if variant { "variant" } else { &design },
            out.as_deref(),
            quiet,
        ),
        Command::Report {
            out,
            seeds,
            dynamic_seconds,
            variant,
            quiet,
        } => report_cmd(out, seeds, dynamic_seconds, variant, quiet),
        Command::Sweep {
            design,
            rate,
            models,
            data,
            steps,
            seeds,
            onsets,
            clean_seconds,
            train_rows,
            left_out,
            out,
            quiet,
        } => {
            let on = match (models, data) {
                (Some(m), Some(d)) => SweepOn::Recording { models: m, data: d },
                _ => SweepOn::Design {
                    name: design,
                    seeds,
                    clean_seconds,
                    train_rows,
                },
            };
            sweep_cmd(on, rate, (steps, onsets, left_out), out.as_deref(), quiet)
        }
        Command::Demo {
            out,
            seed,
            train_rows,
        } => demo(&out, seed, train_rows).map(|r| print_demo(&r, &out)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // An output into a pipe closed by its reader (`| head`): a quiet end.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("firmware-sim: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
