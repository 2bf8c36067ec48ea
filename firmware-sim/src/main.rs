//! `firmware-sim`: simulate the neck and its faults, replay streams through the core, demo.
//!
//! Exit codes: 0 success (also when standard output is a closed pipe), 1 runtime failure
//! (writing standard output or drawing a plot failed), 2 bad input or usage.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use estimator_core::Config;
use firmware_sim::error::SimError;
use firmware_sim::pipeline::{demo, simulate, write_simulation, DemoReport, STREAM_SECONDS};
use firmware_sim::plot::{fault_figure, stream_truth, EstimatePoint};
use firmware_sim::replay::{replay_files, ReplayFiles};
use indicatif::{ProgressBar, ProgressStyle};
use neck_io::read::{is_dash, ReadOptions};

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
            closed_stdout(&e)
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

/// A progress bar on stderr when it is a terminal and not `--quiet`; hidden otherwise.
fn progress(len: Option<u64>, quiet: bool, what: &str) -> ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let (bar, template) = match len {
        Some(n) => (
            ProgressBar::new(n),
            "{msg} [{bar:40}] {pos}/{len} {elapsed}",
        ),
        None => (
            ProgressBar::new_spinner(),
            "{spinner} {msg}: {pos} rows {elapsed}",
        ),
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar.set_message(what.to_string());
    bar
}
use host_trainer::train::mask_names;
use host_trainer::BlobBuf;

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
        /// nothing was tuned on.
        #[arg(long)]
        variant: bool,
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
        /// Neck design: default, variant, incremental-adc, weak-torsion.
        #[arg(long, default_value = "default")]
        design: String,
        /// Sample rate of the streams (Hz).
        #[arg(long, default_value_t = 300.0)]
        rate: f64,
        /// Seeds (each: a neck, a calibration set, a blob, a trajectory).
        #[arg(long, default_value = "1,2,3", value_delimiter = ',')]
        seeds: Vec<u64>,
        /// Onsets per seed during holds (and as many during moves).
        #[arg(long, default_value_t = 2)]
        onsets: usize,
        /// Seconds of extra clean motion per seed, counted for false flags.
        #[arg(long, default_value_t = 0.0)]
        clean_seconds: f64,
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
        } => {
            if poses < 3 || !(duration > 0.0 && duration <= 3600.0) {
                Err(usage(format!(
                    "--poses must be ≥ 3 and --duration in (0, 3600] s, got {poses} and {duration}"
                )))
            } else {
                let sim = simulate(seed, poses, duration);
                write_simulation(&sim, &out).map_err(SimError::from).map(|()| {
                    say!("wrote {}/calib.csv ({poses} static poses) and {} streams of {duration} s at 300 Hz:", out.display(), sim.streams.len());
                    for (sc, _) in &sim.streams {
                        say!("  {}/{}.csv", out.display(), sc.name);
                    }
                })
            }
        }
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
            out,
            quiet,
        } => matrix_cmd(
            &seeds,
            clean_seconds,
            train_rows,
            variant,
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
            seeds,
            onsets,
            clean_seconds,
            out,
            quiet,
        } => sweep_cmd(
            &design,
            rate,
            (seeds, onsets, clean_seconds),
            out.as_deref(),
            quiet,
        ),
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

/// A bad option value (exit code 2).
fn usage(msg: impl Into<String>) -> SimError {
    SimError::Usage(msg.into())
}

/// A progress bar fed by a library run's `(done, total)` reports.
fn bar_callback(bar: &ProgressBar) -> impl Fn(u64, u64) + Sync + '_ {
    move |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    }
}

fn replay_cmd(
    models: &Path,
    files: &ReplayFiles<'_>,
    (threshold_scale, rate, quiet): (f32, Option<f64>, bool),
    plot: Option<&Path>,
) -> Result<(), SimError> {
    if let Some(hz) = rate {
        if !(hz.is_finite() && hz > 0.0 && (1.0 / hz as f32).is_finite()) {
            return Err(usage(format!(
                "--rate must be a positive sample rate in Hz, got {hz}"
            )));
        }
    }
    if !(threshold_scale.is_finite() && threshold_scale > 0.0) {
        return Err(usage(format!(
            "--threshold-scale must be a finite number > 0, got {threshold_scale}"
        )));
    }
    if let Some(p) = plot {
        if is_dash(files.input) {
            return Err(usage("--plot needs the input as a file (it reads the stream's truth columns again), not `-`"));
        }
        firmware_sim::plot::Format::of(p)?;
        neck_io::check_not_input(p, &[files.input, models])?;
    }
    let buf = BlobBuf::read(models)?;
    let set = buf.models(models)?;
    let config = Config::default()
        .with_threshold_scale(threshold_scale)
        .map_err(|_| {
            usage(format!(
                "--threshold-scale must be a finite number > 0, got {threshold_scale}"
            ))
        })?;
    let mut points = Vec::new();
    let bar = progress(None, quiet, "replay");
    let s = match replay_files(&set, config, rate, files, |t, e| {
        bar.inc(1);
        if plot.is_some() {
            points.push(EstimatePoint::new(t, e));
        }
    }) {
        Ok(s) => s,
        // `--output -` into a pipe closed by its reader (`| head`): a quiet end.
        Err(e) if e.is_broken_pipe() => return Ok(()),
        Err(e) => return Err(e.into()),
    };
    bar.finish_and_clear();
    if let Some(fig) = plot {
        let (truth, injected) = stream_truth(files.input, &files.read);
        let title = format!("{}", files.input.display());
        fault_figure(fig, &title, &points, truth.as_deref(), injected.as_deref())?;
        eprintln!("plotted {}", fig.display());
    }
    let line = format!(
        "replayed {} rows of {} at {} Hz -> {}: {} nominal, {} degraded, {} unreliable; faulty at the end: {}",
        s.rows,
        files.input.display(),
        s.rate_hz,
        files.output.display(),
        s.status[0],
        s.status[1],
        s.status[2],
        mask_names(s.last_faulty)
    );
    if is_dash(files.output) {
        eprintln!("{line}");
    } else {
        say!("{line}");
    }
    Ok(())
}

fn matrix_cmd(
    seeds: &[u64],
    clean_seconds: f64,
    train_rows: usize,
    variant: bool,
    out: Option<&Path>,
    quiet: bool,
) -> Result<(), SimError> {
    if !(3..=200).contains(&train_rows) {
        return Err(usage(format!(
            "--train-rows must be in 3..=200, got {train_rows}"
        )));
    }
    use firmware_sim::matrix::{bench_with, clean_run_on, markdown, run_bench, summarize};
    use firmware_sim::neck::NeckParams;
    let params = if variant {
        NeckParams::variant()
    } else {
        NeckParams::default()
    };
    let mut results = Vec::new();
    let mut text = String::new();
    let bar = progress(Some(2 * seeds.len() as u64), quiet, "matrix");
    for &seed in seeds {
        results.extend(run_bench(
            &bench_with(params.clone(), seed, train_rows),
            seed,
        ));
        bar.inc(1);
    }
    for (_, sc, r) in &results {
        if r.agreement() < 0.99 || r.latency.iter().any(|(_, l)| l.is_none()) {
            text.push_str(&format!(
                "below 99% mask agreement or missed: {} agreement {:.2}% latency {:?}\n",
                sc.name,
                100.0 * r.agreement(),
                r.latency
            ));
        }
    }
    text.push_str(&format!(
        "{} neck design; blobs fitted on {train_rows} of 200 calibration poses.\n",
        if variant { "Variant" } else { "Default" }
    ));
    text.push_str(&markdown(&summarize(&results), seeds));
    let (mut samples, mut flagged) = (0, 0);
    for &seed in seeds {
        let (n, f) = clean_run_on(
            bench_with(params.clone(), seed, train_rows),
            seed,
            clean_seconds,
        );
        samples += n;
        flagged += f;
        bar.inc(1);
    }
    bar.finish_and_clear();
    text.push_str(&format!("\nClean streams: {samples} samples ({clean_seconds} s of motion per seed), {flagged} samples with a flag.\n"));
    say!("{}", text.trim_end());
    if let Some(p) = out {
        host_trainer::csv::write_file(p, text.as_bytes())?;
    }
    Ok(())
}

fn sweep_cmd(
    design: &str,
    rate: f64,
    (seeds, onsets, clean_seconds): (Vec<u64>, usize, f64),
    out: Option<&Path>,
    quiet: bool,
) -> Result<(), SimError> {
    use firmware_sim::design::Design;
    use firmware_sim::sweep::{run_with_progress, SweepOptions};
    let design = Design::from_name(design).ok_or_else(|| {
        let names: Vec<&str> = Design::ALL.iter().map(|d| d.name()).collect();
        usage(format!(
            "--design must be one of {}, got {design:?}",
            names.join(", ")
        ))
    })?;
    if !(rate.is_finite() && (1.0..=10_000.0).contains(&rate)) {
        return Err(usage(format!(
            "--rate must be in [1, 10000] Hz, got {rate}"
        )));
    }
    if seeds.is_empty() || onsets == 0 {
        return Err(usage("--seeds and --onsets must not be empty or zero"));
    }
    if !(clean_seconds.is_finite() && (0.0..=36_000.0).contains(&clean_seconds)) {
        return Err(usage(format!(
            "--clean-seconds must be in [0, 36000], got {clean_seconds}"
        )));
    }
    let opts = SweepOptions {
        seeds,
        onsets,
        clean_seconds,
        ..SweepOptions::full(design, rate)
    };
    let config =
        firmware_sim::replay::config_at(rate).map_err(|e| usage(format!("--rate {rate}: {e}")))?;
    let bar = progress(Some(opts.work()), quiet, "sweep");
    let sweep = run_with_progress(&opts, config, Some(&bar_callback(&bar)));
    bar.finish_and_clear();
    let md = sweep.markdown();
    say!("{}", md.trim_end());
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .map_err(|e| neck_io::DataError::io(dir, "create directory", &e))?;
        host_trainer::csv::write_file(&dir.join("sweep.md"), md.as_bytes())?;
        host_trainer::csv::write_file(&dir.join("sweep.csv"), sweep.csv().as_bytes())?;
    }
    Ok(())
}

fn print_demo(r: &DemoReport, out: &Path) {
    say!("neck-pose demo: simulated neck, quadratic ridge ensemble fitted on {} poses, blob {} bytes", r.rows.0, r.blob_len);
    say!("");
    say!(
        "Static accuracy on the other {} poses (as Table 1):",
        r.rows.1
    );
    say!("| position error (mm) | orientation error (deg) |");
    say!("|---|---|");
    say!(
        "| {:.3} | {:.3} |",
        r.static_nominal.position,
        r.static_nominal.orientation
    );
    say!("");
    say!("Fault scenarios ({STREAM_SECONDS} s at 300 Hz; latency in samples from onset to flag; mask agreement from 0.5 s after each change):");
    say!("| scenario | injected (onset s) | latency (samples) | isolated at end | mask agreement | false-flag samples | unreliable samples | pose error while isolated (mm / deg) |");
    say!("|---|---|---|---|---|---|---|---|");
    for (sc, res) in &r.scenarios {
        let injected = if sc.faults.is_empty() {
            "-".to_string()
        } else {
            sc.faults
                .iter()
                .map(|f| format!("l{} {} ({})", f.sensor + 1, f.kind.name(), f.start))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let lat = if res.latency.is_empty() {
            "-".to_string()
        } else {
            res.latency
                .iter()
                .map(|(s, l)| {
                    format!(
                        "l{}: {}",
                        s + 1,
                        l.map_or("missed".to_string(), |v| v.to_string())
                    )
                })
                .collect::<Vec<_>>()
                .join(", ")
        };
        let iso = if sc.faults.is_empty() {
            format!(
                "{:.3} / {:.3} (all samples)",
                res.pos_all.mean, res.ang_all.mean
            )
        } else {
            format!(
                "{:.3} / {:.3}",
                res.pos_isolated.mean, res.ang_isolated.mean
            )
        };
        say!(
            "| {} | {} | {} | {} | {:.1}% | {} | {} | {} |",
            sc.name,
            injected,
            lat,
            mask_names(res.final_mask),
            100.0 * res.agreement(),
            res.false_flags,
            res.unreliable,
            iso
        );
    }
    say!("");
    say!(
        "files in {}: calib.csv, models.bin, <scenario>.csv (streams), <scenario>.estimates.csv",
        out.display()
    );
}

fn report_cmd(
    out: PathBuf,
    seeds: u64,
    dynamic_seconds: f64,
    variant: bool,
    quiet: bool,
) -> Result<(), SimError> {
    use firmware_sim::neck::NeckParams;
    use firmware_sim::report::{run_with_progress, work, ReportOptions};
    if !((1..=100).contains(&seeds) && dynamic_seconds > 0.0 && dynamic_seconds <= 600.0) {
        return Err(usage(format!(
            "--seeds must be in 1..=100 and --dynamic-seconds in (0, 600], got {seeds} and {dynamic_seconds}"
        )));
    }
    let opts = ReportOptions {
        seeds,
        out,
        dynamic_seconds,
        params: if variant {
            NeckParams::variant()
        } else {
            Default::default()
        },
        ..ReportOptions::default()
    };
    let bar = progress(Some(work(&opts)), quiet, "report");
    let r = run_with_progress(&opts, Some(&bar_callback(&bar)));
    bar.finish_and_clear();
    let r = r?;
    say!("{}", r.markdown);
    say!("wrote:");
    for f in &r.files {
        say!("  {}", f.display());
    }
    Ok(())
}
