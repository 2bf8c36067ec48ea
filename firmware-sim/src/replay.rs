//! Replay of a sensor stream through the core, sample by sample, as the firmware loop runs it.

use std::io::Write;
use std::path::Path;

use estimator_core::{Config, Estimate, Estimator, ModelSet};
use neck_io::read::ReadOptions;
use neck_io::{DataError, EstimateWriter, StreamReader};

use neck_host::RATE_HZ;

use crate::stream::Stream;

/// The default [`Config`] at `rate_hz` (which must be positive and finite).
pub fn config_at(rate_hz: f64) -> Result<Config, estimator_core::Error> {
    Config::default().with_sample_period_s((1.0 / rate_hz) as f32)
}

/// The default [`Config`] for the simulator's streams ([`RATE_HZ`]).
pub fn sim_config() -> Config {
    config_at(RATE_HZ).unwrap_or_default()
}

/// Writes one estimate row (the estimate CSV's one writer: [`neck_io::EstimateWriter`]).
pub fn write_row(w: &mut impl Write, t: f64, e: &Estimate) -> std::io::Result<()> {
    let mut rec = neck_io::Record::new();
    neck_io::estimate::estimate_record(&mut rec, t, e);
    let mut csv = neck_io::CsvWriter::new(w);
    csv.row(&rec)?;
    csv.into_inner().map(|_| ())
}

/// What a file replay did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReplaySummary {
    /// Rows replayed.
    pub rows: usize,
    /// Rows per status: nominal, degraded, unreliable.
    pub status: [usize; 3],
    /// Faulty mask of the last row.
    pub last_faulty: u8,
    /// Sample rate the estimator ran at (Hz): given, inferred from `t`, or the default.
    pub rate_hz: f64,
    /// Where the rate came from.
    pub rate_from: RateFrom,
    /// Rows per sensor whose reading lies outside the blob's calibrated range widened by the
    /// configured margin (a missing reading is not counted).
    pub out_of_range: [usize; 8],
}

/// Where a replay's sample rate came from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum RateFrom {
    /// `--rate`.
    #[default]
    Given,
    /// The stream's `t` column.
    Times,
    /// Neither: the simulator's rate ([`RATE_HZ`]) is assumed.
    Assumed,
}

/// The rates a rate inferred from `t` may take (Hz): outside, `t` is most likely not in
/// seconds (milliseconds give a thousandth of the rate).
pub const INFERRED_RATE_HZ: std::ops::RangeInclusive<f64> = 1.0..=10_000.0;

/// Share of the rows above which a sensor mostly outside its calibrated range is warned about.
pub const OUT_OF_RANGE_SHARE: f64 = 0.5;

impl ReplaySummary {
    /// The sensors whose readings lie outside the calibrated range on more than
    /// [`OUT_OF_RANGE_SHARE`] of the rows, as a mask (bit i: sensor i).
    pub fn mostly_out_of_range(&self) -> u8 {
        self.out_of_range
            .iter()
            .enumerate()
            .filter(|(_, &n)| self.rows > 0 && n as f64 > OUT_OF_RANGE_SHARE * self.rows as f64)
            .fold(0u8, |m, (i, _)| m | (1 << i))
    }
}

/// A rate as printed: rounded to a micro-hertz, so that a rate found from `t` reads 9, not
/// 8.999999999999998.
pub fn shown_hz(rate_hz: f64) -> f64 {
    (rate_hz * 1e6).round() / 1e6
}

/// Rows of `t` whose first differences give the rate of a stream ([`stream_rate`]).
pub const RATE_ROWS: usize = 64;

/// The sample rate of a stream file (Hz): one over the median of the first differences of
/// its `t` column over the first [`RATE_ROWS`] rows (refined as the mean of the differences
/// within 10 % of that median, gaps and repeats left out); `None` when it has no `t` column,
/// fewer than two rows, or times that do not increase.
pub fn stream_rate(input: &Path) -> Result<Option<f64>, DataError> {
    let mut r = StreamReader::open(input, &ReadOptions::default())?;
    let mut readings = [0f32; 8];
    let mut t = Vec::with_capacity(RATE_ROWS);
    while t.len() < RATE_ROWS {
        match r.next_row(&mut readings)? {
            Some(Some(v)) => t.push(v),
            _ => break,
        }
    }
    Ok(rate_of(&t))
}

/// The rate [`stream_rate`] infers from the first times `t` of a stream.
pub fn rate_of(t: &[f64]) -> Option<f64> {
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_by(f64::total_cmp);
    let median = match dt.len() {
        0 => return None,
        n if n % 2 == 1 => dt[n / 2],
        n => 0.5 * (dt[n / 2 - 1] + dt[n / 2]),
    };
    if median <= 0.0 {
        return None;
    }
    // Refined as the mean of the differences near the median: times written to the
    // microsecond make single differences of a 300 Hz stream 3.333 or 3.334 ms.
    let near: Vec<f64> = dt
        .into_iter()
        .filter(|d| (d - median).abs() <= 0.1 * median)
        .collect();
    let period = near.iter().sum::<f64>() / near.len() as f64;
    (1.0 / period).is_finite().then(|| 1.0 / period)
}

/// The files of a replay.
#[derive(Clone, Copy, Debug)]
pub struct ReplayFiles<'a> {
    /// Stream CSV (`-`: standard input).
    pub input: &'a Path,
    /// Estimate CSV (`-`: standard output), written all or nothing ([`neck_io::Output`]).
    pub output: &'a Path,
    /// Other inputs the output must not be (e.g. the blob).
    pub other_inputs: &'a [&'a Path],
    /// How to read the stream.
    pub read: ReadOptions,
}

/// Replays `input` (CSV with `l1..l8`, optional `t`, other columns ignored) into `output`.
/// The loop reuses one line buffer and fixed-size arrays, as firmware would; `observe` sees
/// every estimate (e.g. to plot it).
///
/// The estimator runs at `rate_hz` when given, else at the stream's rate ([`stream_rate`]),
/// else at [`RATE_HZ`]: that rate replaces the sample period of `config`, and gives
/// the output `t` of a stream without a `t` column (row / rate).
pub fn replay_file(
    models: &ModelSet<'_>,
    config: Config,
    rate_hz: Option<f64>,
    input: &Path,
    output: &Path,
    observe: impl FnMut(f64, &Estimate),
) -> Result<ReplaySummary, DataError> {
    let files = ReplayFiles {
        input,
        output,
        other_inputs: &[],
        read: ReadOptions::default(),
    };
    replay_files(models, config, rate_hz, &files, observe)
}

/// [`replay_file`] with the files of `files`. The stream is read once (it may be standard
/// input): its first [`RATE_ROWS`] rows give the rate, then every row is replayed. On an
/// error the output is left as it was (no partial file).
pub fn replay_files(
    models: &ModelSet<'_>,
    config: Config,
    rate_hz: Option<f64>,
    files: &ReplayFiles<'_>,
    mut observe: impl FnMut(f64, &Estimate),
) -> Result<ReplaySummary, DataError> {
    let mut inputs = vec![files.input];
    inputs.extend_from_slice(files.other_inputs);
    let mut out = neck_io::Output::create(files.output, &inputs)?;
    let mut reader = StreamReader::open(files.input, &files.read)?;
    let input = reader.file().to_path_buf();
    let mut head: Vec<([f32; 8], Option<f64>)> = Vec::with_capacity(RATE_ROWS);
    let mut readings = [0f32; 8];
    while head.len() < RATE_ROWS {
        match reader.next_row(&mut readings)? {
            Some(t) => head.push((readings, t)),
            None => break,
        }
    }
    let (rate, rate_from) = match rate_hz {
        Some(hz) => (hz, RateFrom::Given),
        None => {
            let t: Vec<f64> = head.iter().map_while(|(_, t)| *t).collect();
            match rate_of(&t) {
                Some(hz) if INFERRED_RATE_HZ.contains(&hz) => (hz, RateFrom::Times),
                Some(hz) => {
                    return Err(DataError::file(
                        &input,
                        format!(
                            "the sample rate found from column `t` is {} Hz, outside {}-{} Hz; \
                             hint: `t` must be in seconds (in milliseconds? divide by 1000), \
                             or give the rate with --rate",
                            shown_hz(hz),
                            INFERRED_RATE_HZ.start(),
                            INFERRED_RATE_HZ.end()
                        ),
                    ))
                }
                None => (RATE_HZ, RateFrom::Assumed),
            }
        }
    };
    let (lo, hi) = models.range();
    let margin = config.range_margin();
    let bounds: [(f32, f32); 8] = std::array::from_fn(|i| {
        let w = (hi[i] - lo[i]) * margin;
        (lo[i] - w, hi[i] + w)
    });
    let config = config
        .with_sample_period_s((1.0 / rate) as f32)
        .map_err(|e| DataError::file(&input, format!("sample rate {rate} Hz: {e}")))?;
    let out_name = out.name().to_path_buf();
    let werr = |e: std::io::Error| DataError::io(&out_name, "write", &e);
    let mut w = EstimateWriter::new(&mut out).map_err(werr)?;

    let mut estimator = Estimator::with_config(models, config);
    let mut summary = ReplaySummary {
        rate_hz: rate,
        rate_from,
        ..ReplaySummary::default()
    };
    let mut step = |readings: &[f32; 8], t: Option<f64>, w: &mut EstimateWriter<_>| {
        let t = t.unwrap_or(summary.rows as f64 / rate);
        let e = estimator.step(readings);
        for ((n, v), (lo, hi)) in summary.out_of_range.iter_mut().zip(readings).zip(bounds) {
            if v.is_finite() && !(lo..=hi).contains(v) || v.is_infinite() {
                *n += 1;
            }
        }
        w.row(t, &e).map_err(werr)?;
        observe(t, &e);
        summary.rows += 1;
        summary.status[e.status as usize] += 1;
        summary.last_faulty = e.faulty;
        Ok::<(), DataError>(())
    };
    for (r, t) in &head {
        step(r, *t, &mut w)?;
    }
    while let Some(t) = reader.next_row(&mut readings)? {
        step(&readings, t, &mut w)?;
    }
    if summary.rows == 0 {
        return Err(DataError::new(
            &input,
            None,
            None,
            neck_io::ErrorKind::NoRows,
        ));
    }
    w.into_inner().map_err(werr)?;
    out.commit()?;
    Ok(summary)
}

/// Replays an in-memory stream; the estimates, one per sample. The sample period comes from
/// `config` ([`Config::with_sample_period_s`]; the simulator's streams: [`sim_config`]).
pub fn replay(models: &ModelSet<'_>, config: Config, stream: &Stream) -> Vec<Estimate> {
    let mut estimator = Estimator::with_config(models, config);
    stream
        .readings
        .iter()
        .map(|r| estimator.step(&r.map(|v| v as f32)))
        .collect()
}

/// The sidecar file beside an output (the estimate CSV of `replay`, `sweep.csv` of `sweep`)
/// that records the configuration the run used: `<output>.config.toml`.
pub fn config_sidecar(output: &Path) -> std::path::PathBuf {
    let mut name = output.as_os_str().to_os_string();
    name.push(".config.toml");
    name.into()
}

/// The blob's CRC-32 as it stores it (its last four bytes, little-endian); 0 for fewer bytes.
pub fn blob_crc(bytes: &[u8]) -> u32 {
    bytes
        .len()
        .checked_sub(4)
        .and_then(|at| bytes.get(at..))
        .and_then(|b| b.try_into().ok())
        .map_or(0, u32::from_le_bytes)
}

/// The configuration a run of `command` used, as TOML: every [`Config`] field with its value
/// and unit (and the sample counts the durations became), the sample rate, and the blob
/// (`blob`: its path and CRC-32) when the run read one.
pub fn config_toml(
    command: &str,
    config: &Config,
    rate_hz: f64,
    blob: Option<(&Path, u32)>,
) -> String {
    let mut s = format!(
        "# The estimator configuration `firmware-sim {command}` ran with (estimator_core::Config).\n\n[config]\n"
    );
    let mut field = |name: &str, value: String, unit: &str| {
        s.push_str(&format!(
            "{name} = {{ value = {value}, unit = \"{unit}\" }}\n"
        ));
    };
    field(
        "sample_period_s",
        format!("{:?}", config.sample_period_s()),
        "s",
    );
    field("rate_hz", format!("{:?}", shown_hz(rate_hz)), "Hz");
    field("stale_s", format!("{:?}", config.stale_s()), "s");
    field(
        "stale_samples",
        config.stale_samples().to_string(),
        "samples",
    );
    field(
        "moving_sensors",
        config.moving_sensors().to_string(),
        "sensors",
    );
    field(
        "moving_fraction",
        format!("{:?}", config.moving_fraction()),
        "fraction of the calibrated span",
    );
    field("readmit_s", format!("{:?}", config.readmit_s()), "s");
    field(
        "readmit_samples",
        config.readmit_samples().to_string(),
        "samples",
    );
    field(
        "readmit_ratio",
        format!("{:?}", config.readmit_ratio()),
        "test ratio",
    );
    field(
        "range_margin",
        format!("{:?}", config.range_margin()),
        "fraction of the calibrated range",
    );
    field(
        "threshold_scale",
        format!("{:?}", config.threshold_scale()),
        "factor",
    );
    if let Some((path, crc)) = blob {
        let quoted: String = path
            .display()
            .to_string()
            .chars()
            .flat_map(|c| match c {
                '"' => vec!['\\', '"'],
                '\\' => vec!['\\', '\\'],
                c => vec![c],
            })
            .collect();
        s.push_str(&format!(
            "\n[blob]\npath = \"{quoted}\"\ncrc32 = \"{crc:08x}\"\n"
        ));
    }
    s
}
