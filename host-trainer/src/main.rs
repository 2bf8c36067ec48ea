//! `host-trainer`: fit, evaluate and inspect model blobs. See DESIGN.md for the contracts.
//!
//! Exit codes: 0 success (also when standard output is a closed pipe), 1 runtime failure
//! (a fit that fails, standard output failing), 2 bad input or usage.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use estimator_core::{ModelKind, N_MODELS};
use host_trainer::fit::FitMethod;
use host_trainer::train::{train, TrainError, TrainOptions, Trained};
use neck_host::accuracy::static_accuracy;
use neck_host::{sensor_names, table, BlobBuf};
use neck_io::read::ReadOptions;
use neck_io::{Calibration, DataError, Output};
use rand::seq::SliceRandom;
use rand::SeedableRng;

const AFTER_HELP: &str = "Files: `-` reads a CSV from standard input. Existing outputs are \
replaced (written to a temporary file beside them and renamed into place when complete, so an \
error leaves the old file as it was); an output that is one of the inputs is refused.
Exit codes: 0 success, 1 runtime failure, 2 bad input or usage.";

#[derive(Parser)]
#[command(
    name = "host-trainer",
    version,
    about = "Fit, evaluate and inspect neck-pose model blobs",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Model {
    /// Second-order polynomial in the readings (the paper's best).
    Quadratic,
    /// Linear in the readings.
    Linear,
}

#[derive(Clone, Copy, ValueEnum)]
enum Method {
    /// Ridge with penalties chosen per model by leave-one-out error (default).
    #[value(name = "ridge")]
    PerOutputRidge,
    /// Plain (minimum-norm) least squares, as in the paper.
    Plain,
}

#[derive(Subcommand)]
enum Command {
    /// Fit the 210 models from a calibration CSV and write the blob.
    #[command(after_help = AFTER_HELP)]
    Fit(FitArgs),
    /// Static accuracy of a blob on test poses, nominal and with each sensor failed.
    Eval {
        /// Model blob written by `fit`.
        #[arg(long)]
        models: PathBuf,
        /// Test CSV in the calibration format (`-`: stdin).
        #[arg(long)]
        data: PathBuf,
        /// Cell separator of the CSV: one character (e.g. ';'), or `tab`.
        #[arg(long, default_value = ",", value_parser = neck_io::read::parse_delimiter)]
        delimiter: u8,
    },
    /// What a blob holds.
    Inspect {
        /// Model blob written by `fit`.
        #[arg(long)]
        models: PathBuf,
    },
}

// The options of `fit` (the variant's doc comment above is its help).
#[derive(clap::Args)]
struct FitArgs {
    /// Calibration CSV: l1..l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg (any order; `-`: stdin).
    #[arg(long)]
    data: PathBuf,
    /// Output blob (`-`: stdout); an existing file is replaced.
    #[arg(long)]
    out: PathBuf,
    /// Model of each ensemble member.
    #[arg(long, value_enum, default_value = "quadratic")]
    model: Model,
    /// Seed of the row selection (with --train-rows and --holdout).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Fit on this many calibration poses drawn at random (default: all rows; with
    /// --holdout, of the rows not held out). `--rows` is the same.
    #[arg(long = "train-rows", visible_alias = "rows")]
    rows: Option<usize>,
    /// Hold this share of the poses out of the fit, drawn at random with --seed, and write
    /// them to --test-out for `eval` (in (0, 1), e.g. 0.2).
    #[arg(long, requires = "test_out", allow_negative_numbers = true)]
    holdout: Option<f64>,
    /// Where the held-out poses are written, in the calibration format (with --holdout).
    #[arg(long, requires = "holdout")]
    test_out: Option<PathBuf>,
    /// How each model's least squares are penalised. `--fit` is the same.
    #[arg(
        long = "penalty",
        visible_alias = "fit",
        value_enum,
        default_value = "ridge"
    )]
    method: Method,
    /// Multiplier of the calibrated detection thresholds (> 0).
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    threshold_scale: f64,
    /// Per-test false-alarm rate the thresholds are calibrated for, in (0, 0.5).
    #[arg(long, default_value_t = 1e-6, allow_negative_numbers = true)]
    false_alarm_rate: f64,
    /// Detection level of the influence test, in leave-one-out standard deviations
    /// (docs/detection.md): lower detects smaller faults and flags clean data more often.
    #[arg(long, default_value_t = host_trainer::train::INFLUENCE_K, allow_negative_numbers = true)]
    influence_k: f64,
    /// Largest growth (squared) of the influence test's spread where the models
    /// extrapolate beyond the calibration poses (≥ 1; 1 = the same level everywhere).
    #[arg(long, default_value_t = host_trainer::train::MAX_EXTRAPOLATION, allow_negative_numbers = true)]
    max_extrapolation: f64,
    /// Cell separator of the CSV: one character (e.g. ';'), or `tab`.
    #[arg(long, default_value = ",", value_parser = neck_io::read::parse_delimiter)]
    delimiter: u8,
}

/// Why a command failed, and its exit code.
enum Failure {
    /// Bad input or usage: exit 2.
    Input(String),
    /// Runtime failure: exit 1.
    Runtime(String),
    /// Standard output was closed (e.g. `| head`): exit 0, quietly.
    ClosedPipe,
}

impl From<DataError> for Failure {
    fn from(e: DataError) -> Self {
        if e.is_broken_pipe() {
            Failure::ClosedPipe
        } else {
            Failure::Input(e.to_string())
        }
    }
}

impl From<std::io::Error> for Failure {
    fn from(e: std::io::Error) -> Self {
        match e.kind() {
            std::io::ErrorKind::BrokenPipe => Failure::ClosedPipe,
            _ => Failure::Runtime(format!("cannot write to standard output: {e}")),
        }
    }
}

impl From<TrainError> for Failure {
    fn from(e: TrainError) -> Self {
        match e {
            TrainError::Data(e) => e.into(),
            e => Failure::Runtime(e.to_string()),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fit(args) => fit(&args),
        Command::Eval {
            models,
            data,
            delimiter,
        } => eval(&models, &data, &ReadOptions { delimiter }),
        Command::Inspect { models } => inspect(&models),
    };
    match result {
        Ok(()) | Err(Failure::ClosedPipe) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("host-trainer: error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Runtime(msg)) => {
            eprintln!("host-trainer: error: {msg}");
            ExitCode::from(1)
        }
    }
}

fn fit(args: &FitArgs) -> Result<(), Failure> {
    let (data, out) = (args.data.as_path(), args.out.as_path());
    let opts = train_options(args)?;
    let mut output = Output::create(out, &[data])?;
    let (calib, held) = training_rows(args)?;
    if let (Some(test), Some(test_out)) = (&held, &args.test_out) {
        if neck_io::read::is_dash(test_out) || test_out == out {
            return Err(Failure::Input(format!(
                "--test-out must be a file other than --out, got {}",
                test_out.display()
            )));
        }
        neck_io::output::write_file(test_out, test.to_csv().as_bytes(), &[data, out])?;
        eprintln!(
            "host-trainer: held out {} of {} poses -> {} (evaluate the blob on them: host-trainer eval --models {} --data {})",
            test.len(),
            test.len() + calib.len(),
            test_out.display(),
            out.display(),
            test_out.display()
        );
    }
    let t0 = std::time::Instant::now();
    let sanity = host_trainer::sanity::check(&calib)?;
    let trained = train(&calib, &opts)?;
    let fit_time = t0.elapsed();
    let blob = trained.to_blob()?;
    output.write_all(&blob).map_err(|e| output.error(&e))?;
    output.commit()?;
    for w in sanity
        .warnings
        .iter()
        .map(|w| w as &dyn std::fmt::Display)
        .chain(trained.warnings.iter().map(|w| w as &dyn std::fmt::Display))
    {
        eprintln!("host-trainer: warning: {w}");
    }
    eprintln!("host-trainer: {}", sanity.summary);
    print_fit(args, &calib, &trained, blob.len(), fit_time)?;
    Ok(())
}

/// The training options of `fit`, each checked.
fn train_options(args: &FitArgs) -> Result<TrainOptions, Failure> {
    let &FitArgs {
        model,
        seed,
        method,
        threshold_scale,
        false_alarm_rate,
        influence_k,
        max_extrapolation,
        ..
    } = args;
    if !(influence_k.is_finite() && influence_k > 0.0) {
        return Err(Failure::Input(format!(
            "--influence-k must be a finite number > 0, got {influence_k}"
        )));
    }
    if !(max_extrapolation.is_finite() && max_extrapolation >= 1.0) {
        return Err(Failure::Input(format!(
            "--max-extrapolation must be a finite number >= 1, got {max_extrapolation}"
        )));
    }
    if !(threshold_scale.is_finite() && threshold_scale > 0.0) {
        return Err(Failure::Input(format!(
            "--threshold-scale must be a finite number > 0, got {threshold_scale}"
        )));
    }
    if !(false_alarm_rate > 0.0 && false_alarm_rate < 0.5) {
        return Err(Failure::Input(format!(
            "--false-alarm-rate must be in (0, 0.5), got {false_alarm_rate}"
        )));
    }
    Ok(TrainOptions {
        kind: match model {
            Model::Quadratic => ModelKind::Quadratic,
            Model::Linear => ModelKind::Linear,
        },
        method: match method {
            Method::PerOutputRidge => FitMethod::default(),
            Method::Plain => FitMethod::Plain,
        },
        false_alarm_rate,
        threshold_scale,
        seed,
        influence_k,
        max_extrapolation,
    })
}

/// Smallest number of poses `fit` keeps for training after `--holdout`.
const MIN_TRAIN_POSES: usize = 10;

/// The calibration rows `fit` trains on: all of `--data`, or `--rows` of them drawn with
/// `--seed`; with `--holdout`, the held-out rows too (drawn first, with `--seed`).
fn training_rows(args: &FitArgs) -> Result<(Calibration, Option<Calibration>), Failure> {
    let data = args.data.as_path();
    let read = &ReadOptions {
        delimiter: args.delimiter,
    };
    let mut all = Calibration::read_with(data, read)?;
    let mut held = None;
    if let Some(share) = args.holdout {
        if !(share > 0.0 && share < 1.0) {
            return Err(Failure::Input(format!(
                "--holdout must be a share of the poses in (0, 1), e.g. 0.2, got {share}"
            )));
        }
        let n = all.len();
        let k = ((share * n as f64).round() as usize).max(1);
        if n < k + MIN_TRAIN_POSES {
            return Err(DataError::file(
                data,
                format!(
                    "--holdout {share} holds {k} of {n} poses out and leaves fewer than {MIN_TRAIN_POSES} to fit on; record more poses or hold fewer out"
                ),
            )
            .into());
        }
        let mut idx: Vec<usize> = (0..n).collect();
        idx.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(args.seed));
        let (test, train) = idx.split_at_mut(k);
        test.sort_unstable();
        train.sort_unstable();
        held = Some(all.select(test));
        all = all.select(train);
    }
    Ok((
        match args.rows {
            Some(n) if n > all.len() => {
                return Err(DataError::file(
                    data,
                    format!("--train-rows {n} asked, the file has {} rows", all.len()),
                )
                .into())
            }
            Some(n) => {
                let mut idx: Vec<usize> = (0..all.len()).collect();
                idx.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(args.seed));
                idx.truncate(n);
                idx.sort_unstable();
                all.select(&idx)
            }
            None => all,
        },
        held,
    ))
}

/// What `fit` prints on standard output: the fit, its stages and thresholds, the blob.
fn print_fit(
    args: &FitArgs,
    calib: &Calibration,
    trained: &Trained,
    blob_len: usize,
    fit_time: std::time::Duration,
) -> std::io::Result<()> {
    let (data, out) = (args.data.as_path(), args.out.as_path());
    let (method, false_alarm_rate, threshold_scale) =
        (args.method, args.false_alarm_rate, args.threshold_scale);
    // Standard output carries the report unless the blob went there.
    let mut so: Box<dyn Write> = if neck_io::read::is_dash(out) {
        Box::new(std::io::sink())
    } else {
        Box::new(std::io::stdout().lock())
    };
    writeln!(
        so,
        "fitted {N_MODELS} {:?} models ({}) on {} rows of {} in {:.0} ms",
        trained.header.kind,
        match method {
            Method::PerOutputRidge => "ridge, penalties by leave-one-out",
            Method::Plain => "plain least squares",
        },
        calib.len(),
        data.display(),
        fit_time.as_secs_f64() * 1e3
    )?;
    writeln!(so, "stage  train RMSE (mm|deg)  LOO RMSE (mm|deg)  ensemble LOO (mm|deg)  var threshold (mm²|deg²)  λ_lin range  λ_quad range")?;
    for s in &trained.stages {
        let avg = |v: &[f64; 6], a: usize| (v[a] + v[a + 1] + v[a + 2]) / 3.0;
        writeln!(
            so,
            "  {}    {:.3} | {:.3}        {:.3} | {:.3}      {:.3} | {:.3}          {:.2e} | {:.2e}      {:.0e}..{:.0e}  {:.0e}..{:.0e}",
            s.stage,
            avg(&s.train_rmse, 0),
            avg(&s.train_rmse, 3),
            avg(&s.loo_rmse, 0),
            avg(&s.loo_rmse, 3),
            avg(&s.ensemble_loo_rmse, 0),
            avg(&s.ensemble_loo_rmse, 3),
            avg(&s.threshold, 0),
            avg(&s.threshold, 3),
            s.lambda_lin.0,
            s.lambda_lin.1,
            s.lambda_quad.0,
            s.lambda_quad.1,
        )?;
    }
    writeln!(
        so,
        "thresholds: log-normal fit of leave-one-out sub-ensemble variances, false-alarm rate {false_alarm_rate:e} per test, scale {threshold_scale}"
    )?;
    writeln!(
        so,
        "wrote {} ({} bytes, {} coefficients)",
        out.display(),
        blob_len,
        trained.coefficients.len()
    )?;
    Ok(())
}

fn eval(models: &Path, data: &Path, read: &ReadOptions) -> Result<(), Failure> {
    let buf = BlobBuf::read(models)?;
    let set = buf.models(models)?;
    let test = Calibration::read_with(data, read)?;
    let mut so = std::io::stdout().lock();
    writeln!(
        so,
        "static accuracy of {} on {} poses of {}",
        models.display(),
        test.len(),
        data.display()
    )?;
    writeln!(
        so,
        "{}",
        table::header([
            "failed sensor",
            "position error (mm)",
            "orientation error (deg)",
            "nominal / degraded / unreliable",
            "faulty mask right",
        ])
    )?;
    for masked in std::iter::once(0u8).chain((0..8).map(|i| 1u8 << i)) {
        let a = static_accuracy(&set, &test, masked);
        writeln!(
            so,
            "{}",
            table::row([
                if masked == 0 {
                    "none".to_string()
                } else {
                    sensor_names(masked)
                },
                format!("{:.3}", a.position),
                format!("{:.3}", a.orientation),
                format!("{} / {} / {}", a.status[0], a.status[1], a.status[2]),
                format!("{} / {}", a.mask_correct, test.len()),
            ])
        )?;
    }
    Ok(())
}

fn inspect(models: &Path) -> Result<(), Failure> {
    let buf = BlobBuf::read(models)?;
    let set = buf.models(models)?;
    let mut so = std::io::stdout().lock();
    let h = set.header();
    writeln!(
        so,
        "{}: neck-pose model blob, format version {}",
        models.display(),
        estimator_core::FORMAT_VERSION
    )?;
    writeln!(
        so,
        "  size            {} bytes ({} f32: the models' coefficients and {} of the influence test's tables for one sensor excluded; CRC-32 ok)",
        buf.bytes().len(),
        h.n_coefficients,
        estimator_core::influence::EXCLUSION_COEFFICIENTS
    )?;
    writeln!(
        so,
        "  models          {} {:?}, mask stages {}..={}, {} sensors",
        h.n_models, h.kind, h.first_stage, h.last_stage, h.n_sensors
    )?;
    writeln!(
        so,
        "  trained on      {} rows (seed {})",
        h.train_rows, h.seed
    )?;
    print_sensors(&mut so, h)?;
    print_thresholds(&mut so, h)?;
    print_influence(&mut so, &set)?;
    print_reliability(&mut so, &set)?;
    Ok(())
}

/// `inspect`: the minimal detectable bias of every sensor, pair and converter group of four
/// under the parity check, and the pose error it leaves (host_trainer::reliability): with
/// the pose free in its six components, then restricted to the neck's shapes.
fn print_reliability(
    so: &mut impl Write,
    set: &estimator_core::ModelSet<'_>,
) -> std::io::Result<()> {
    use host_trainer::reliability::{
        at_centre, on_shapes, parity_at, spread_poses, Linearised, SHAPE_PARAMETERS, Z_POWER_90,
    };
    let h = set.header();
    let c = match at_centre(set) {
        Ok(c) => c,
        Err(why) => return writeln!(so, "  minimal detectable bias: {why}"),
    };
    // at_centre found the forward model.
    let Some((parity, rows)) = set.parity() else {
        return Ok(());
    };
    let (centre, lin, sigma, level, delta) = (c.centre, &c.free, &c.sigma, c.level, c.delta);
    let alpha = f64::from(h.false_alarm_rate);
    let gauss = host_trainer::quantile::normal_quantile_upper(alpha / 2.0);
    writeln!(
        so,
        "  minimal detectable bias of the parity check (Baarda), linearised at the calibration centre: δ₀ = level {level:.2} σ (the check's own threshold, with its tail allowance; the Gaussian quantile at false-alarm rate {:e}, two-sided, is {gauss:.2}: the tails cost {:.2}x) + z_β {Z_POWER_90:.2} for 90 % power; σ = the residual spread of stage {}",
        h.false_alarm_rate,
        level / gauss,
        estimator_core::masks::FIRST_STAGE
    )?;
    let fmt = |v: &[f64]| {
        v.iter()
            .map(|v| format!("{v:.3}"))
            .collect::<Vec<_>>()
            .join(" ")
    };
    writeln!(
        so,
        "    pose free in its six components: the readings see {} directions (singular values of the whitened Jacobian, σ per mm|deg: {}), leaving {} redundant; a bias along them is absorbed",
        lin.rank(),
        fmt(&lin.singular_values),
        lin.sensors() - lin.rank()
    )?;
    mdb_table(so, h, lin, sigma, delta, &|p| p.to_vec(), &[])?;
    let Some(shapes) = on_shapes(set, &centre, lin) else {
        return Ok(());
    };
    // The same at ± one calibration sd of the readings along each shape direction.
    let spread: Vec<Linearised> = std::iter::once(shapes.lin.clone())
        .chain(
            spread_poses(&centre, &shapes)
                .iter()
                .filter_map(|q| on_shapes(set, q, &parity_at(parity, rows, q).0))
                .map(|s| s.lin),
        )
        .collect();
    let (shaped, b, agreement) = (&shapes.lin, &shapes.pose_directions, &shapes.agreement);
    writeln!(
        so,
        "    pose on the neck's {SHAPE_PARAMETERS} shape parameters (the reading directions where the {} stage-{} models agree; their disagreement's singular values, smallest first: {}): the readings see {} directions, leaving {} redundant; the last column: the worst over the centre and ± 1 calibration sd of the readings along each shape direction ({} poses)",
        shapes.models,
        estimator_core::masks::FIRST_STAGE,
        fmt(agreement),
        shaped.rank(),
        shaped.sensors() - shaped.rank(),
        spread.len()
    )?;
    mdb_table(
        so,
        h,
        shaped,
        sigma,
        delta,
        &|p| {
            (b * nalgebra::DVector::from_column_slice(p))
                .iter()
                .copied()
                .collect()
        },
        &spread,
    )?;
    writeln!(
        so,
        "    a set's MDB is its worst direction of bias (the one the pose absorbs most), per sensor; its pose effect is the pose change that absorbs it"
    )
}

/// One table of minimal detectable biases: every sensor, pair, group of four and the groups'
/// common offsets; `to_pose` turns a fit's pose change into mm and degrees.
fn mdb_table(
    so: &mut impl Write,
    h: &estimator_core::blob::Header,
    lin: &host_trainer::reliability::Linearised,
    sigma: &[f64; 8],
    delta: f64,
    to_pose: &dyn Fn(&[f64]) -> Vec<f64>,
    spread: &[host_trainer::reliability::Linearised],
) -> std::io::Result<()> {
    use host_trainer::reliability::{Linearised, Mdb};
    let mut head = vec![
        "sensor or set",
        "MDB (reading units)",
        "MDB (calibration sd)",
        "MDB (σ, largest)",
        "pose effect (mm / deg)",
    ];
    if !spread.is_empty() {
        head.push("worst over the spread (σ, largest)");
    }
    writeln!(so, "{}", table::header(head))?;
    // The worst MDB over the spread's linearisations ("undetectable" if any is).
    let worst = |f: &dyn Fn(&Linearised) -> Option<Mdb>| -> Option<String> {
        if spread.is_empty() {
            return None;
        }
        Some(
            spread
                .iter()
                .map(|l| f(l).map(|m| m.largest()))
                .try_fold(0.0f64, |w, m| m.map(|m| w.max(m)))
                .map_or("undetectable".to_string(), |w| format!("{w:.1}")),
        )
    };
    let reading = |j: usize, b: f64| b * sigma[j] * f64::from(h.scale[j]);
    let row = |name: String, set_bits: &[usize], m: Option<Mdb>, worst: Option<String>| {
        let Some(m) = m else {
            return table::row(
                [
                    name,
                    "undetectable".to_string(),
                    "undetectable".to_string(),
                    "undetectable".to_string(),
                    "-".to_string(),
                ]
                .into_iter()
                .chain(worst),
            );
        };
        let join = |f: &dyn Fn(usize) -> f64| {
            set_bits
                .iter()
                .map(|&j| format!("{:.3}", f(j)))
                .collect::<Vec<_>>()
                .join(" / ")
        };
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let pose = to_pose(&m.pose);
        table::row(
            [
                name,
                join(&|j| reading(j, m.bias[j])),
                join(&|j| m.bias[j] * sigma[j]),
                format!("{:.1}", m.largest()),
                format!("{:.3} / {:.3}", norm(&pose[..3]), norm(&pose[3..])),
            ]
            .into_iter()
            .chain(worst),
        )
    };
    let bits = |s: &[usize]| s.iter().fold(0u8, |m, &j| m | (1 << j));
    let n = estimator_core::masks::N_SENSORS;
    let mut sets: Vec<Vec<usize>> = (0..n).map(|j| vec![j]).collect();
    sets.extend((0..n).flat_map(|a| (a + 1..n).map(move |b| vec![a, b])));
    let groups: [Vec<usize>; 2] = [(0..4).collect(), (4..8).collect()];
    sets.extend(groups.iter().cloned());
    for s in &sets {
        writeln!(
            so,
            "{}",
            row(
                sensor_names(bits(s)),
                s,
                lin.mdb(s, delta),
                worst(&|l| l.mdb(s, delta))
            )
        )?;
    }
    // A converter's common-mode offset: the same shift in reading units on every sensor of
    // the group, i.e. 1 / (σ_j · scale_j) spreads per reading unit.
    for g in &groups {
        let d: Vec<f64> = (0..n)
            .map(|j| {
                if g.contains(&j) {
                    1.0 / (sigma[j] * f64::from(h.scale[j]))
                } else {
                    0.0
                }
            })
            .collect();
        writeln!(
            so,
            "{}",
            row(
                format!("{} common offset", sensor_names(bits(g))),
                g,
                lin.mdb_along(&d, delta),
                worst(&|l| l.mdb_along(&d, delta))
            )
        )?;
    }
    Ok(())
}

/// `inspect`: each sensor's standardisation, calibrated range and rails.
fn print_sensors(so: &mut impl Write, h: &estimator_core::blob::Header) -> std::io::Result<()> {
    writeln!(
        so,
        "  sensor  offset     scale    calibrated range        rails"
    )?;
    for s in 0..8 {
        let rail = |v: f32| {
            if v.is_finite() {
                format!("{v:.3}")
            } else {
                "-".to_string()
            }
        };
        writeln!(
            so,
            "  l{}     {:9.3}  {:7.3}  [{:.3}, {:.3}]  {} / {}",
            s + 1,
            h.offset[s],
            h.scale[s],
            h.range_lo[s],
            h.range_hi[s],
            rail(h.rail_lo[s]),
            rail(h.rail_hi[s])
        )?;
    }
    Ok(())
}

/// `inspect`: the thresholds and leave-one-out accuracy of each stage.
fn print_thresholds(so: &mut impl Write, h: &estimator_core::blob::Header) -> std::io::Result<()> {
    writeln!(
        so,
        "  thresholds (variance, per x y z mm² | θx θy θz deg²), false-alarm rate {:e}, scale {}",
        h.false_alarm_rate, h.threshold_scale
    )?;
    for (s, (t, a)) in h.threshold.iter().zip(&h.accuracy).enumerate() {
        let f = |v: &[f32]| {
            v.iter()
                .map(|x| format!("{x:.2e}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        writeln!(
            so,
            "  stage {}  threshold {}   LOO accuracy {}",
            s + 2,
            f(t),
            f(a)
        )?;
    }
    Ok(())
}

/// `inspect`: the influence test's calibration: K, the spreads, the look-alike sensors, the
/// directions the single faults span, the exclusion tables and the extrapolation reach.
fn print_influence(so: &mut impl Write, set: &estimator_core::ModelSet<'_>) -> std::io::Result<()> {
    let inf = &set.header().influence;
    let spreads = |sigma: &[f32], excluded: Option<usize>| {
        sigma
            .iter()
            .enumerate()
            .filter(|&(s, _)| Some(s) != excluded)
            .map(|(s, v)| format!("l{} {v:.3}", s + 1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(
        so,
        "  influence test: K = {:.1}; leave-one-out spread of each sensor's influence (reading units): {}",
        inf.threshold.sqrt(),
        spreads(&inf.table.sigma, None)
    )?;
    // The pairs within 45°, at least the closest one.
    let pairs: Vec<String> = host_trainer::influence::look_alikes(&inf.table)
        .iter()
        .enumerate()
        .take_while(|(i, p)| *i == 0 || p.2 < 45.0)
        .map(|(_, (f, h, deg))| format!("l{}–l{} {deg:.0}°", f + 1, h + 1))
        .collect();
    writeln!(
        so,
        "    look-alikes (angle between two sensors' fault signatures, pairs within 45°; at 0° the test cannot tell them apart and the paper's variances must): {}",
        pairs.join(", ")
    )?;
    let sv = host_trainer::influence::signature_spread(&inf.table);
    let top = sv.first().copied().unwrap_or(0.0);
    let shown: Vec<String> = sv.iter().map(|v| format!("{v:.1}")).collect();
    writeln!(
        so,
        "    the single faults span {} directions (singular values of the normalised signatures, counted above 10 % of the largest: {})",
        sv.iter().filter(|&&v| v > 0.1 * top).count(),
        shown.join(" ")
    )?;
    for e in 0..estimator_core::masks::N_SENSORS {
        if let Some(t) = set.exclusion_table(e) {
            writeln!(
                so,
                "    with l{} excluded (21 stage-3 models): {}",
                e + 1,
                spreads(&t.sigma, Some(e))
            )?;
        }
    }
    writeln!(
        so,
        "  extrapolation: reach d² = {:.1} (median over the calibration poses, each left out); spread grows as d²/reach, at most {:.2}x",
        inf.reach, inf.max_scale
    )?;
    Ok(())
}
