//! `host-trainer`: fit, evaluate and inspect model blobs. See DESIGN.md for the contracts.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};
use estimator_core::{ModelKind, N_MODELS};
use host_trainer::csv::{write_file, Calibration, DataError};
use host_trainer::eval::static_accuracy;
use host_trainer::fit::FitMethod;
use host_trainer::train::{mask_names, train, TrainOptions};
use host_trainer::BlobBuf;
use rand::seq::SliceRandom;
use rand::SeedableRng;

#[derive(Parser)]
#[command(
    name = "host-trainer",
    version,
    about = "Fit, evaluate and inspect neck-pose model blobs"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Model {
    Quadratic,
    Linear,
}

#[derive(Clone, Copy, ValueEnum)]
enum Method {
    /// Ridge with penalties chosen per model by leave-one-out error (default).
    Ridge,
    /// Plain (minimum-norm) least squares, as in the paper.
    Plain,
}

#[derive(Subcommand)]
enum Command {
    /// Fit the 210 models from a calibration CSV and write the blob.
    Fit {
        /// Calibration CSV: l1..l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg (any order).
        #[arg(long)]
        data: PathBuf,
        /// Output blob.
        #[arg(long)]
        out: PathBuf,
        #[arg(long, value_enum, default_value = "quadratic")]
        model: Model,
        /// Seed of the row selection (with --rows).
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Fit on this many rows drawn at random (default: all rows).
        #[arg(long)]
        rows: Option<usize>,
        #[arg(long = "fit", value_enum, default_value = "ridge")]
        method: Method,
        /// Multiplier of the calibrated detection thresholds.
        #[arg(long, default_value_t = 1.0)]
        threshold_scale: f64,
        /// Per-test false-alarm rate the thresholds are calibrated for.
        #[arg(long, default_value_t = 1e-6)]
        false_alarm_rate: f64,
        /// Detection level of the influence test, in leave-one-out standard deviations
        /// (docs/detection.md): lower detects smaller faults and flags clean data more often.
        #[arg(long, default_value_t = host_trainer::train::INFLUENCE_K)]
        influence_k: f64,
        /// Largest growth (squared) of the influence test's spread where the models
        /// extrapolate beyond the calibration poses (≥ 1; 1 = the same level everywhere).
        #[arg(long, default_value_t = host_trainer::train::MAX_EXTRAPOLATION)]
        max_extrapolation: f64,
    },
    /// Static accuracy of a blob on test poses, nominal and with each sensor failed.
    Eval {
        #[arg(long)]
        models: PathBuf,
        /// Test CSV in the calibration format.
        #[arg(long)]
        data: PathBuf,
    },
    /// What a blob holds.
    Inspect {
        #[arg(long)]
        models: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Fit {
            data,
            out,
            model,
            seed,
            rows,
            method,
            threshold_scale,
            false_alarm_rate,
            influence_k,
            max_extrapolation,
        } => fit(
            &data,
            &out,
            model,
            seed,
            rows,
            method,
            threshold_scale,
            false_alarm_rate,
            influence_k,
            max_extrapolation,
        ),
        Command::Eval { models, data } => eval(&models, &data),
        Command::Inspect { models } => inspect(&models),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(msg) => {
            eprintln!("host-trainer: error: {msg}");
            ExitCode::from(2)
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn fit(
    data: &Path,
    out: &Path,
    model: Model,
    seed: u64,
    rows: Option<usize>,
    method: Method,
    threshold_scale: f64,
    false_alarm_rate: f64,
    influence_k: f64,
    max_extrapolation: f64,
) -> Result<(), String> {
    if !(influence_k.is_finite() && influence_k > 0.0) {
        return Err(format!("--influence-k must be positive, got {influence_k}"));
    }
    if !(max_extrapolation.is_finite() && max_extrapolation >= 1.0) {
        return Err(format!(
            "--max-extrapolation must be at least 1, got {max_extrapolation}"
        ));
    }
    if !(threshold_scale.is_finite() && threshold_scale > 0.0) {
        return Err(format!(
            "--threshold-scale must be positive, got {threshold_scale}"
        ));
    }
    if !(false_alarm_rate > 0.0 && false_alarm_rate < 0.5) {
        return Err(format!(
            "--false-alarm-rate must be in (0, 0.5), got {false_alarm_rate}"
        ));
    }
    let all = Calibration::read(data).map_err(|e| e.to_string())?;
    let calib = match rows {
        Some(n) if n > all.len() => {
            return Err(DataError::file(
                data,
                format!("--rows {n} asked, the file has {} rows", all.len()),
            )
            .to_string())
        }
        Some(n) => {
            let mut idx: Vec<usize> = (0..all.len()).collect();
            idx.shuffle(&mut rand_chacha::ChaCha8Rng::seed_from_u64(seed));
            idx.truncate(n);
            idx.sort_unstable();
            all.select(&idx)
        }
        None => all,
    };
    let opts = TrainOptions {
        kind: match model {
            Model::Quadratic => ModelKind::Quadratic,
            Model::Linear => ModelKind::Linear,
        },
        method: match method {
            Method::Ridge => FitMethod::default(),
            Method::Plain => FitMethod::Plain,
        },
        false_alarm_rate,
        threshold_scale,
        seed,
        influence_k,
        max_extrapolation,
    };
    let t0 = std::time::Instant::now();
    let trained = train(&calib, &opts).map_err(|e| e.to_string())?;
    let fit_time = t0.elapsed();
    for w in &trained.warnings {
        eprintln!("host-trainer: warning: {w}");
    }
    let blob = trained.to_blob().map_err(|e| e.to_string())?;
    write_file(out, &blob).map_err(|e| e.to_string())?;
    println!(
        "fitted {N_MODELS} {:?} models ({}) on {} rows of {} in {:.0} ms",
        opts.kind,
        match method {
            Method::Ridge => "ridge, penalties by leave-one-out",
            Method::Plain => "plain least squares",
        },
        calib.len(),
        data.display(),
        fit_time.as_secs_f64() * 1e3
    );
    println!("stage  train RMSE (mm|deg)  LOO RMSE (mm|deg)  ensemble LOO (mm|deg)  var threshold (mm²|deg²)  λ_lin range  λ_quad range");
    for s in &trained.stages {
        let avg = |v: &[f64; 6], a: usize| (v[a] + v[a + 1] + v[a + 2]) / 3.0;
        println!(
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
        );
    }
    println!(
        "thresholds: log-normal fit of leave-one-out sub-ensemble variances, false-alarm rate {false_alarm_rate:e} per test, scale {threshold_scale}"
    );
    println!(
        "wrote {} ({} bytes, {} coefficients)",
        out.display(),
        blob.len(),
        trained.coefficients.len()
    );
    Ok(())
}

fn eval(models: &Path, data: &Path) -> Result<(), String> {
    let buf = BlobBuf::read(models).map_err(|e| e.to_string())?;
    let set = buf.models(models).map_err(|e| e.to_string())?;
    let test = Calibration::read(data).map_err(|e| e.to_string())?;
    println!(
        "static accuracy of {} on {} poses of {}",
        models.display(),
        test.len(),
        data.display()
    );
    println!("| failed sensor | position error (mm) | orientation error (deg) | nominal / degraded / unreliable | faulty mask right |");
    println!("|---|---|---|---|---|");
    for masked in std::iter::once(0u8).chain((0..8).map(|i| 1u8 << i)) {
        let a = static_accuracy(&set, &test, masked);
        println!(
            "| {} | {:.3} | {:.3} | {} / {} / {} | {} / {} |",
            if masked == 0 {
                "none".to_string()
            } else {
                mask_names(masked)
            },
            a.position,
            a.orientation,
            a.status[0],
            a.status[1],
            a.status[2],
            a.mask_correct,
            test.len()
        );
    }
    Ok(())
}

fn inspect(models: &Path) -> Result<(), String> {
    let buf = BlobBuf::read(models).map_err(|e| e.to_string())?;
    let set = buf.models(models).map_err(|e| e.to_string())?;
    let h = set.header();
    println!(
        "{}: neck-pose model blob, format version {}",
        models.display(),
        estimator_core::FORMAT_VERSION
    );
    println!(
        "  size            {} bytes ({} coefficients as f32, CRC-32 ok)",
        buf.bytes().len(),
        h.n_coefficients
    );
    println!(
        "  models          {} {:?}, mask stages {}..={}, {} sensors",
        h.n_models, h.kind, h.first_stage, h.last_stage, h.n_sensors
    );
    println!("  trained on      {} rows (seed {})", h.train_rows, h.seed);
    println!("  sensor  offset     scale    calibrated range        rails");
    for s in 0..8 {
        let rail = |v: f32| {
            if v.is_finite() {
                format!("{v:.3}")
            } else {
                "-".to_string()
            }
        };
        println!(
            "  l{}     {:9.3}  {:7.3}  [{:.3}, {:.3}]  {} / {}",
            s + 1,
            h.offset[s],
            h.scale[s],
            h.range_lo[s],
            h.range_hi[s],
            rail(h.rail_lo[s]),
            rail(h.rail_hi[s])
        );
    }
    println!(
        "  thresholds (variance, per x y z mm² | θx θy θz deg²), false-alarm rate {:e}, scale {}",
        h.false_alarm_rate, h.threshold_scale
    );
    for (s, (t, a)) in h.threshold.iter().zip(&h.accuracy).enumerate() {
        let f = |v: &[f32]| {
            v.iter()
                .map(|x| format!("{x:.2e}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "  stage {}  threshold {}   LOO accuracy {}",
            s + 2,
            f(t),
            f(a)
        );
    }
    let inf = &h.influence;
    println!(
        "  influence test: K = {:.1}; leave-one-out spread of each sensor's influence (reading units): {}",
        inf.threshold.sqrt(),
        inf.sigma
            .iter()
            .enumerate()
            .map(|(s, v)| format!("l{} {v:.3}", s + 1))
            .collect::<Vec<_>>()
            .join(", ")
    );
    println!(
        "  extrapolation: reach d² = {:.1} (median over the calibration poses, each left out); spread grows as d²/reach, at most {:.2}x",
        inf.reach, inf.max_scale
    );
    Ok(())
}
