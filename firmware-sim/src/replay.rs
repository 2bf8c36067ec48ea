//! Replay of a sensor stream through the core, sample by sample, as the firmware loop runs it.

use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use estimator_core::{Config, Estimate, Estimator, ModelSet, Status};
use host_trainer::csv::{header_names, DataError, Header, SENSOR_COLUMNS};

use crate::stream::Stream;

/// Sample rate assumed when a stream has no `t` column (and no `--rate`).
pub const DEFAULT_RATE_HZ: f64 = 300.0;

/// The default [`Config`] at `rate_hz` (which must be positive and finite).
pub fn config_at(rate_hz: f64) -> Result<Config, estimator_core::Error> {
    Config::default().with_sample_period_s((1.0 / rate_hz) as f32)
}

/// The default [`Config`] for the simulator's streams ([`crate::pipeline::RATE_HZ`]).
pub fn sim_config() -> Config {
    config_at(crate::pipeline::RATE_HZ).unwrap_or_default()
}

/// Header of the estimate CSV: the stable columns of DESIGN.md, then extensions.
pub const ESTIMATE_HEADER: &str = "t,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,faulty_mask,stage,status,\
std_x_mm,std_y_mm,std_z_mm,std_rx_deg,std_ry_deg,std_rz_deg,test_ratio,invalid_mask,stale_mask,reset_count,\
saturated_mask,influence_score,step_score";

/// The `status` word of the estimate CSV.
pub fn status_word(s: Status) -> &'static str {
    match s {
        Status::Nominal => "nominal",
        Status::Degraded => "degraded",
        Status::Unreliable => "unreliable",
    }
}

/// Writes one estimate row.
pub fn write_row(w: &mut impl Write, t: f64, e: &Estimate) -> std::io::Result<()> {
    let p = &e.pose;
    let s = &e.std;
    let ratio = e.test_ratio.iter().fold(0.0f32, |a, &b| a.max(b));
    writeln!(
        w,
        "{t:.6},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{},{:.4},{:.4}",
        p[0], p[1], p[2], p[3], p[4], p[5],
        e.faulty, e.stage, status_word(e.status),
        s[0], s[1], s[2], s[3], s[4], s[5],
        ratio, e.invalid, e.stale, e.reset_count, e.saturated, e.influence_score, e.step_score
    )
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
}

/// Rows of `t` whose first differences give the rate of a stream ([`stream_rate`]).
pub const RATE_ROWS: usize = 64;

/// A stream CSV read row by row, reusing one line buffer, as firmware would.
struct StreamReader<'p> {
    input: &'p Path,
    reader: BufReader<std::fs::File>,
    buf: Vec<u8>,
    line_no: usize,
    /// Column → sensor index, for the sensor columns.
    slot: Vec<Option<usize>>,
    t_col: Option<usize>,
}

impl<'p> StreamReader<'p> {
    /// Opens `input` and reads its header (`l1..l8` required, `t` optional).
    fn open(input: &'p Path) -> Result<Self, DataError> {
        if input.is_dir() {
            return Err(DataError::file(
                input,
                "is a directory, expected a CSV file",
            ));
        }
        let file = std::fs::File::open(input)
            .map_err(|e| DataError::file(input, format!("cannot read: {e}")))?;
        let mut r = StreamReader {
            input,
            reader: BufReader::new(file),
            buf: Vec::with_capacity(256),
            line_no: 0,
            slot: Vec::new(),
            t_col: None,
        };
        let header = loop {
            if !r.read_line()? {
                return Err(DataError::file(
                    input,
                    "empty file: expected a header row with l1..l8",
                ));
            }
            let s = r.text()?;
            if !s.trim().is_empty() {
                break s.to_string();
            }
        };
        let names = header_names(&header);
        let head = Header {
            file: input,
            line: r.line_no,
            names: &names,
        };
        r.slot = vec![None; names.len()];
        for (k, want) in SENSOR_COLUMNS.iter().enumerate() {
            if let Some(s) = r.slot.get_mut(head.require(want)?) {
                *s = Some(k);
            }
        }
        r.t_col = head.find("t")?;
        Ok(r)
    }

    fn read_line(&mut self) -> Result<bool, DataError> {
        self.buf.clear();
        let n = self
            .reader
            .read_until(b'\n', &mut self.buf)
            .map_err(|e| DataError::file(self.input, format!("cannot read: {e}")))?;
        self.line_no += 1;
        Ok(n > 0)
    }

    /// The current line without its line ending.
    fn text(&self) -> Result<&str, DataError> {
        std::str::from_utf8(&self.buf)
            .map(|s| s.trim_end_matches(['\r', '\n']))
            .map_err(|_| DataError::at(self.input, self.line_no, None, "not UTF-8 text"))
    }

    /// Reads the next data row into `readings`; `Ok(None)` at the end, else the row's `t`
    /// (`None` without a `t` column).
    fn next_row(&mut self, readings: &mut [f32; 8]) -> Result<Option<Option<f64>>, DataError> {
        loop {
            if !self.read_line()? {
                return Ok(None);
            }
            if !self.text()?.trim().is_empty() {
                break;
            }
        }
        let (input, line_no) = (self.input, self.line_no);
        let s = self.text()?;
        let not_a_number = |column: &str, cell: &str| {
            DataError::at(
                input,
                line_no,
                Some(column),
                format!(
                    "not a number: {:?}",
                    cell.chars().take(40).collect::<String>()
                ),
            )
        };
        let mut cells = 0usize;
        let mut t = None;
        for (ci, cell) in s.split(',').enumerate() {
            cells += 1;
            let cell = cell.trim().trim_matches('"');
            if let Some(Some(k)) = self.slot.get(ci) {
                readings[*k] = cell
                    .parse()
                    .map_err(|_| not_a_number(SENSOR_COLUMNS[*k], cell))?;
            } else if Some(ci) == self.t_col {
                let v: f64 = cell.parse().map_err(|_| not_a_number("t", cell))?;
                if !v.is_finite() {
                    return Err(DataError::at(
                        input,
                        line_no,
                        Some("t"),
                        "time must be a finite number",
                    ));
                }
                t = Some(v);
            }
        }
        if cells != self.slot.len() {
            return Err(DataError::at(
                input,
                line_no,
                None,
                format!("has {cells} cells, the header has {}", self.slot.len()),
            ));
        }
        Ok(Some(t))
    }
}

/// The sample rate of a stream file (Hz): one over the median of the first differences of
/// its `t` column over the first [`RATE_ROWS`] rows (refined as the mean of the differences
/// within 10 % of that median, gaps and repeats left out); `None` when it has no `t` column,
/// fewer than two rows, or times that do not increase.
pub fn stream_rate(input: &Path) -> Result<Option<f64>, DataError> {
    let mut r = StreamReader::open(input)?;
    if r.t_col.is_none() {
        return Ok(None);
    }
    let mut readings = [0f32; 8];
    let mut t = Vec::with_capacity(RATE_ROWS);
    while t.len() < RATE_ROWS {
        match r.next_row(&mut readings)? {
            Some(Some(v)) => t.push(v),
            _ => break,
        }
    }
    let mut dt: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    dt.sort_by(f64::total_cmp);
    let median = match dt.len() {
        0 => return Ok(None),
        n if n % 2 == 1 => dt[n / 2],
        n => 0.5 * (dt[n / 2 - 1] + dt[n / 2]),
    };
    if median <= 0.0 {
        return Ok(None);
    }
    // Refined as the mean of the differences near the median: times written to the
    // microsecond make single differences of a 300 Hz stream 3.333 or 3.334 ms.
    let near: Vec<f64> = dt
        .into_iter()
        .filter(|d| (d - median).abs() <= 0.1 * median)
        .collect();
    let period = near.iter().sum::<f64>() / near.len() as f64;
    Ok((1.0 / period).is_finite().then(|| 1.0 / period))
}

/// Replays `input` (CSV with `l1..l8`, optional `t`, other columns ignored) into `output`.
/// The loop reuses one line buffer and fixed-size arrays, as firmware would; `observe` sees
/// every estimate (e.g. to plot it).
///
/// The estimator runs at `rate_hz` when given, else at the stream's rate ([`stream_rate`]),
/// else at [`DEFAULT_RATE_HZ`]: that rate replaces the sample period of `config`, and gives
/// the output `t` of a stream without a `t` column (row / rate).
pub fn replay_file(
    models: &ModelSet<'_>,
    config: Config,
    rate_hz: Option<f64>,
    input: &Path,
    output: &Path,
    mut observe: impl FnMut(f64, &Estimate),
) -> Result<ReplaySummary, DataError> {
    let mut reader = StreamReader::open(input)?;
    let out = std::fs::File::create(output)
        .map_err(|e| DataError::file(output, format!("cannot write: {e}")))?;
    let mut w = BufWriter::new(out);
    let werr = |e: std::io::Error| DataError::file(output, format!("cannot write: {e}"));
    let rate = match rate_hz {
        Some(hz) => hz,
        None => stream_rate(input)?.unwrap_or(DEFAULT_RATE_HZ),
    };
    let config = config
        .with_sample_period_s((1.0 / rate) as f32)
        .map_err(|e| DataError::file(input, format!("sample rate {rate} Hz: {e}")))?;
    writeln!(w, "{ESTIMATE_HEADER}").map_err(werr)?;

    let mut estimator = Estimator::with_config(models, config);
    let mut summary = ReplaySummary {
        rate_hz: rate,
        ..ReplaySummary::default()
    };
    let mut readings = [0f32; 8];
    while let Some(t) = reader.next_row(&mut readings)? {
        let t = t.unwrap_or(summary.rows as f64 / rate);
        let e = estimator.step(&readings);
        write_row(&mut w, t, &e).map_err(werr)?;
        observe(t, &e);
        summary.rows += 1;
        summary.status[e.status as usize] += 1;
        summary.last_faulty = e.faulty;
    }
    w.flush().map_err(werr)?;
    if summary.rows == 0 {
        return Err(DataError::file(input, "no data rows after the header"));
    }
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
