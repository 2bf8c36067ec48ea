//! The subcommands of the `firmware-sim` binary that do more than call the library once:
//! option checks, progress bars, printing. Part of the binary, not of the library.

use std::io::Write;
use std::path::Path;

use estimator_core::Config;
use firmware_sim::demo::{DemoReport, STREAM_SECONDS};
use firmware_sim::plot::{fault_figure, stream_truth, EstimatePoint};
use firmware_sim::replay::{
    blob_crc, config_sidecar, config_toml, replay_files, sim_config, ReplayFiles,
};
use firmware_sim::sweep::{
    run_recorded, run_sets, run_simulated, Recording, SetOptions, Sweep, SweepOptions,
};
use neck_host::progress::{bar as progress, bar_callback};
use neck_host::table;
use neck_host::BlobBuf;
use neck_host::SimError;
use neck_host::{sensor_name, sensor_names};
use neck_io::read::{is_dash, ReadOptions};

use crate::args::{
    ConfigArgs, FaultsArg, MatrixArgs, ReplayArgs, ReportArgs, SimulateArgs, SweepArgs,
};

/// A bad option value (exit code 2).
pub(crate) fn usage(msg: impl Into<String>) -> SimError {
    SimError::Usage(msg.into())
}

pub(crate) fn replay_cmd(a: &ReplayArgs) -> Result<(), SimError> {
    let models = a.models.as_path();
    let files = &ReplayFiles {
        input: &a.input,
        output: &a.output,
        other_inputs: &[models],
        read: ReadOptions {
            delimiter: a.delimiter,
        },
    };
    let (rate, quiet, plot) = (a.rate, a.display.quiet, a.plot.as_deref());
    // Both checked once, by the core's own setters: any rate whose period it accepts.
    if let Some(hz) = rate {
        if firmware_sim::replay::config_at(hz).is_err() {
            return Err(usage(format!(
                "--rate must be a positive sample rate in Hz, got {hz}"
            )));
        }
    }
    let config = a.config.apply(Config::default())?;
    let sidecar = (!is_dash(files.output)).then(|| config_sidecar(files.output));
    if let Some(p) = &sidecar {
        neck_io::check_not_input(p, &[files.input, models])?;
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
    // The configuration it ran with, beside the estimates (the CSV's columns stay as they are).
    if let Some(p) = &sidecar {
        let ran = config
            .with_sample_period_s((1.0 / s.rate_hz) as f32)
            .unwrap_or(config);
        let toml = config_toml(
            "replay",
            &ran,
            s.rate_hz,
            Some((models, blob_crc(buf.bytes()))),
        );
        neck_io::write_file(p, toml.as_bytes(), &[files.input, models])?;
    }
    if s.rate_from == firmware_sim::replay::RateFrom::Assumed {
        eprintln!(
            "note: {} has no column `t` and no --rate was given: {} Hz is assumed (it sets the stale and re-admission times)",
            files.input.display(),
            firmware_sim::replay::shown_hz(s.rate_hz)
        );
    }
    let far = s.mostly_out_of_range();
    if far != 0 {
        // Most sensors off at once is a unit or a blob mistake; one or a few, failed sensors.
        let cause = if far.count_ones() >= 4 {
            "readings in other units than the calibration (metres instead of mm?) or a blob fitted on another neck"
        } else {
            "failed or disconnected sensors (flagged in the estimates), or sensors in other units than their calibration"
        };
        eprintln!(
            "warning: the readings of {} lie outside the blob's calibrated ranges on most rows ({}): {cause}",
            sensor_names(far),
            (0..8)
                .filter(|i| far & (1 << i) != 0)
                .map(|i| format!("{}: {} of {} rows", sensor_name(i), s.out_of_range[i], s.rows))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if let Some(fig) = plot {
        let (truth, injected) = stream_truth(files.input, &files.read);
        let title = format!(
            "{} through the blob {}",
            files.input.display(),
            models.display()
        );
        fault_figure(fig, &title, &points, truth.as_deref(), injected.as_deref())?;
        eprintln!("plotted {}", fig.display());
    }
    let line = format!(
        "replayed {} rows of {} at {} Hz -> {}: {} nominal, {} degraded, {} unreliable; faulty at the end: {}",
        s.rows,
        files.input.display(),
        firmware_sim::replay::shown_hz(s.rate_hz),
        files.output.display(),
        s.status[0],
        s.status[1],
        s.status[2],
        sensor_names(s.last_faulty)
    );
    if is_dash(files.output) {
        eprintln!("{line}");
    } else {
        say!("{line}");
    }
    Ok(())
}

pub(crate) fn matrix_cmd(a: &MatrixArgs) -> Result<(), SimError> {
    let train_rows = a.train_rows.checked()?;
    let (seeds, clean_seconds, out, quiet) =
        (&a.seeds, a.clean_seconds, a.out.as_deref(), a.display.quiet);
    use firmware_sim::matrix::fitted_neck_with;
    use firmware_sim::matrix::{clean_run_on, markdown, run_matrix_on, summarize};
    let design = a.design.0;
    let params = design.params();
    let mut results = Vec::new();
    let mut text = String::new();
    let bar = progress(Some(2 * seeds.len() as u64), quiet, "matrix");
    for &seed in seeds {
        results.extend(run_matrix_on(
            &fitted_neck_with(params.clone(), seed, train_rows),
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
        "Neck design `{design}`; blobs fitted on {train_rows} of 200 calibration poses.\n"
    ));
    text.push_str(&markdown(&summarize(&results), seeds));
    let (mut samples, mut flagged) = (0, 0);
    for &seed in seeds {
        let (n, f) = clean_run_on(
            fitted_neck_with(params.clone(), seed, train_rows),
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
        neck_io::write_file(p, text.as_bytes(), &[])?;
    }
    Ok(())
}

/// `simulate`: a calibration set and the demo's fault streams of a design at a rate.
pub(crate) fn simulate_cmd(a: &SimulateArgs) -> Result<(), SimError> {
    let (out, seed, poses, duration, design, rate) =
        (&a.out, a.seed, a.poses, a.duration, a.design, a.rate);
    use firmware_sim::simulation::{simulate_with, write_simulation};
    if poses < 3 || !(duration > 0.0 && duration <= 3600.0) {
        return Err(usage(format!(
            "--poses must be ≥ 3 and --duration in (0, 3600] s, got {poses} and {duration}"
        )));
    }
    checked_rate(rate)?;
    let d = design.0;
    let sim = simulate_with(d.params(), seed, poses, duration, rate);
    write_simulation(&sim, out)?;
    say!(
        "wrote {0}/calib.csv ({poses} static poses of the `{d}` neck), {0}/test.csv ({1} other static poses, for `host-trainer eval`) and {2} streams of {duration} s at {rate} Hz:",
        out.display(),
        sim.test.len(),
        sim.streams.len()
    );
    for (sc, _) in &sim.streams {
        say!("  {}/{}.csv", out.display(), sc.name);
    }
    Ok(())
}

/// A `--rate` the simulator and the sweep run at (in [1, 10000] Hz): the core's default
/// [`Config`] at that rate, or a usage error.
fn checked_rate(rate: f64) -> Result<Config, SimError> {
    if rate.is_finite() && (1.0..=10_000.0).contains(&rate) {
        config_for(rate)
    } else {
        Err(usage(format!(
            "--rate must be in [1, 10000] Hz, got {rate}"
        )))
    }
}

pub(crate) fn sweep_cmd(a: &SweepArgs) -> Result<(), SimError> {
    let (rate, out, quiet) = (a.rate, a.out.as_deref(), a.display.quiet);
    let (steps, onsets, left_out) = (&a.steps, a.onsets, a.left_out);
    let given = match rate {
        Some(r) => Some((r, checked_rate(r)?)),
        None => None,
    };
    if onsets == Some(0) {
        return Err(usage("--onsets must not be zero"));
    }
    if let Some(s) = &steps {
        if s.is_empty() || s.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(usage(format!("--steps must be sizes > 0, got {s:?}")));
        }
    }
    let finish = |mut opts: SweepOptions| {
        if let Some(s) = steps {
            opts.steps = s.clone();
        }
        if let Some(n) = onsets {
            opts.onsets = n;
        }
        opts.with_left_out(left_out.map(|s| usize::from(s) - 1))
    };
    // The configuration's options, checked once, before any work (the sample period comes
    // from the rate below).
    a.config.apply(Config::default())?;
    let (sweep, ran) = match (&a.models, &a.data) {
        (Some(models), Some(data)) => {
            let (sweep, config, rate, crc) =
                sweep_recording(models, data, given, &a.config, quiet, &finish)?;
            (sweep, (config, rate, Some((models.clone(), crc))))
        }
        _ => {
            let (seeds, clean_seconds) = (a.seeds.clone(), a.clean_seconds);
            let design = a.design.0;
            let (rate, config) = given.unwrap_or((neck_host::RATE_HZ, sim_config()));
            let config = a.config.apply(config)?;
            if seeds.is_empty() {
                return Err(usage("--seeds must not be empty"));
            }
            if !(clean_seconds.is_finite() && (0.0..=36_000.0).contains(&clean_seconds)) {
                return Err(usage(format!(
                    "--clean-seconds must be in [0, 36000], got {clean_seconds}"
                )));
            }
            let train_rows = a.train_rows.checked()?;
            let opts = finish(SweepOptions {
                seeds,
                clean_seconds,
                train_rows,
                ..SweepOptions::full(design, rate)
            });
            if a.faults != FaultsArg::Singles {
                return set_sweep(a, opts, config);
            }
            let bar = progress(Some(opts.work()), quiet, "sweep");
            let sweep = run_simulated(&opts, config, Some(&bar_callback(&bar)));
            bar.finish_and_clear();
            (sweep, (config, rate, None))
        }
    };
    let md = sweep.markdown();
    say!("{}", md.trim_end());
    if let Some(dir) = out {
        std::fs::create_dir_all(dir)
            .map_err(|e| neck_io::DataError::io(dir, "create directory", &e))?;
        neck_io::write_file(&dir.join("sweep.md"), md.as_bytes(), &[])?;
        neck_io::write_file(&dir.join("sweep.csv"), sweep.csv().as_bytes(), &[])?;
        {
            let (config, rate, blob) = &ran;
            let blob = blob.as_ref().map(|(p, crc)| (p.as_path(), *crc));
            let toml = config_toml("sweep", config, *rate, blob);
            neck_io::write_file(
                &config_sidecar(&dir.join("sweep.csv")),
                toml.as_bytes(),
                &[],
            )?;
        }
    }
    Ok(())
}

/// `sweep --faults pairs|triples|groups`: the multi-fault sweep of `opts`'s design, rate,
/// seeds and calibration size; `--steps` sets the sizes of the steps of pairs and triples.
fn set_sweep(a: &SweepArgs, sweep: SweepOptions, config: Config) -> Result<(), SimError> {
    let mut opts = SetOptions::new(
        neck_sim::design::Design::Default,
        sweep.rate_hz,
        a.faults.into(),
    );
    if let Some(s) = &a.steps {
        opts.sizes.steps = s.clone();
    }
    opts.sweep = sweep;
    let bar = progress(Some(opts.work()), a.display.quiet, "sweep");
    let sweep = run_sets(&opts, config, Some(&bar_callback(&bar)));
    bar.finish_and_clear();
    let md = sweep.markdown();
    say!("{}", md.trim_end());
    if let Some(dir) = a.out.as_deref() {
        std::fs::create_dir_all(dir)
            .map_err(|e| neck_io::DataError::io(dir, "create directory", &e))?;
        neck_io::write_file(&dir.join("sweep.md"), md.as_bytes(), &[])?;
        neck_io::write_file(&dir.join("sweep.csv"), sweep.csv().as_bytes(), &[])?;
    }
    Ok(())
}

/// `sweep --models --data`: the sweep on a recording and the blob fitted on its neck's
/// calibration; `given` is a checked `--rate` and its configuration, to which `options`
/// apply. Also the configuration it ran with, its rate and the blob's CRC.
fn sweep_recording(
    models: &Path,
    data: &Path,
    given: Option<(f64, Config)>,
    options: &ConfigArgs,
    quiet: bool,
    finish: &dyn Fn(SweepOptions) -> SweepOptions,
) -> Result<(Sweep, Config, f64, u32), SimError> {
    let buf = BlobBuf::read(models)?;
    let set = buf.models(models)?;
    let cal = neck_io::Calibration::read(data)?;
    if cal.is_empty() {
        return Err(usage(format!("{}: no rows to sweep", data.display())));
    }
    // A given `--rate` was checked with the other options; one found from `t` is
    // checked here.
    let (rate, config) = match given {
        Some(rc) => rc,
        None => {
            let r = firmware_sim::replay::stream_rate(data)?.unwrap_or(neck_host::RATE_HZ);
            (r, checked_rate(r)?)
        }
    };
    let config = options.apply(config)?;
    // 2 s of history before the first onset, the longest window after the last.
    let need = (2.0 + firmware_sim::sweep::SLOW_WINDOW_S) * rate;
    if (cal.len() as f64) < need + 2.0 {
        return Err(usage(format!(
                "{}: {} rows at {} Hz; the sweep needs more than {need:.0} (2 s before the first onset, {} s after the last)",
                data.display(),
                cal.len(),
                firmware_sim::replay::shown_hz(rate),
                firmware_sim::sweep::SLOW_WINDOW_S
            )));
    }
    let name = |p: &Path| p.display().to_string();
    let opts = finish(SweepOptions::recorded(
        name(data),
        name(models),
        set.train_rows() as usize,
        rate,
    ));
    let rec = Recording {
        readings: cal.readings,
        poses: cal.poses,
    };
    let bar = progress(Some(opts.work()), quiet, "sweep");
    let sweep = run_recorded(&opts, &set, &rec, config, Some(&bar_callback(&bar)));
    bar.finish_and_clear();
    Ok((sweep, config, rate, blob_crc(buf.bytes())))
}

/// The default [`Config`] at `rate` Hz, as a usage error if the rate is not one.
fn config_for(rate: f64) -> Result<Config, SimError> {
    firmware_sim::replay::config_at(rate).map_err(|e| usage(format!("--rate {rate}: {e}")))
}

pub(crate) fn print_demo(r: &DemoReport, out: &Path) {
    say!("neck-pose demo: simulated neck, quadratic ridge ensemble fitted on {} poses, blob {} bytes", r.rows.0, r.blob_len);
    say!("");
    say!(
        "Static accuracy on the other {} poses (as Table 1):",
        r.rows.1
    );
    say!(
        "{}",
        table::header(["position error (mm)", "orientation error (deg)"])
    );
    say!(
        "{}",
        table::row([
            format!("{:.3}", r.static_nominal.position),
            format!("{:.3}", r.static_nominal.orientation),
        ])
    );
    say!("");
    say!("Fault scenarios ({STREAM_SECONDS} s at 300 Hz; latency in samples from onset to flag; mask agreement from 0.5 s after each change):");
    say!(
        "{}",
        table::header([
            "scenario",
            "injected (onset s)",
            "latency (samples)",
            "isolated at end",
            "mask agreement",
            "false-flag samples",
            "unreliable samples",
            "pose error while isolated (mm / deg)",
        ])
    );
    for (sc, res) in &r.scenarios {
        say!("{}", scenario_row(sc, res));
    }
    say!("");
    say!(
        "files in {}: calib.csv, heldout.csv (the poses held out of the fit), test.csv, models.bin, <scenario>.csv (streams), <scenario>.estimates.csv",
        out.display()
    );
}

/// The demo's table row of one scenario.
fn scenario_row(
    sc: &firmware_sim::scenario::Scenario,
    res: &firmware_sim::scenario::ScenarioResult,
) -> String {
    let injected = if sc.faults.is_empty() {
        "-".to_string()
    } else {
        sc.faults
            .iter()
            .map(|f| format!("{} {} ({})", sensor_name(f.sensor), f.kind.name(), f.start))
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
                    "{}: {}",
                    sensor_name(*s),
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
    table::row([
        sc.name.clone(),
        injected,
        lat,
        sensor_names(res.final_mask),
        format!("{:.1}%", 100.0 * res.agreement()),
        res.false_flags.to_string(),
        res.unreliable.to_string(),
        iso,
    ])
}

pub(crate) fn report_cmd(a: &ReportArgs) -> Result<(), SimError> {
    let (out, dynamic_seconds, quiet) = (a.out.clone(), a.dynamic_seconds, a.display.quiet);
    use paper_report::options::ReportOptions;
    use paper_report::{run_counted, work};
    let seeds = match (&a.seeds, a.seed_count) {
        (Some(list), _) => list.clone(),
        (None, Some(n)) => (1..=n).collect(),
        (None, None) => ReportOptions::default().seeds,
    };
    if !(1..=100).contains(&seeds.len()) {
        return Err(usage(format!(
            "--seeds or --seed-count: the report runs 1 to 100 seeds, got {}",
            seeds.len()
        )));
    }
    if !(dynamic_seconds > 0.0 && dynamic_seconds <= 600.0) {
        return Err(usage(format!(
            "--dynamic-seconds must be in (0, 600], got {dynamic_seconds}"
        )));
    }
    let opts = ReportOptions {
        seeds,
        out,
        dynamic_seconds,
        params: a.design.0.params(),
        ..ReportOptions::default()
    };
    let bar = progress(Some(work(&opts)), quiet, "report");
    let r = run_counted(&opts, Some(&bar_callback(&bar)));
    bar.finish_and_clear();
    let r = r?;
    say!("{}", r.markdown);
    say!("wrote:");
    for f in &r.files {
        say!("  {}", f.display());
    }
    Ok(())
}
