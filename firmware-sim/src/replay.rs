//! Replay of a sensor stream through the core, sample by sample, as the firmware loop runs it.

use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::Path;

use estimator_core::{Config, Estimate, Estimator, ModelSet, Status};
use host_trainer::csv::{header_names, DataError, Header, SENSOR_COLUMNS};

use crate::stream::Stream;

/// Sample rate assumed when a stream has no `t` column.
pub const DEFAULT_RATE_HZ: f64 = 300.0;

/// Header of the estimate CSV: the stable columns of DESIGN.md, then extensions.
pub const ESTIMATE_HEADER: &str = "t,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,faulty_mask,stage,status,\
std_x_mm,std_y_mm,std_z_mm,std_rx_deg,std_ry_deg,std_rz_deg,test_ratio,invalid_mask,stale_mask,reset_count";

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
        "{t:.6},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{},{},{}",
        p[0], p[1], p[2], p[3], p[4], p[5],
        e.faulty, e.stage, status_word(e.status),
        s[0], s[1], s[2], s[3], s[4], s[5],
        ratio, e.invalid, e.stale, e.reset_count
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
}

/// Replays `input` (CSV with `l1..l8`, optional `t`, other columns ignored) into `output`.
/// The loop reuses one line buffer and fixed-size arrays, as firmware would; `observe` sees
/// every estimate (e.g. to plot it).
pub fn replay_file(
    models: &ModelSet<'_>,
    config: Config,
    input: &Path,
    output: &Path,
    mut observe: impl FnMut(f64, &Estimate),
) -> Result<ReplaySummary, DataError> {
    if input.is_dir() {
        return Err(DataError::file(
            input,
            "is a directory, expected a CSV file",
        ));
    }
    let file = std::fs::File::open(input)
        .map_err(|e| DataError::file(input, format!("cannot read: {e}")))?;
    let mut reader = BufReader::new(file);
    let out = std::fs::File::create(output)
        .map_err(|e| DataError::file(output, format!("cannot write: {e}")))?;
    let mut w = BufWriter::new(out);
    let werr = |e: std::io::Error| DataError::file(output, format!("cannot write: {e}"));

    let mut buf = Vec::with_capacity(256);
    let mut line_no = 0usize;
    let read_line = |reader: &mut BufReader<std::fs::File>,
                     buf: &mut Vec<u8>,
                     line_no: &mut usize|
     -> Result<bool, DataError> {
        buf.clear();
        let n = reader
            .read_until(b'\n', buf)
            .map_err(|e| DataError::file(input, format!("cannot read: {e}")))?;
        *line_no += 1;
        Ok(n > 0)
    };
    // Header.
    let header = loop {
        if !read_line(&mut reader, &mut buf, &mut line_no)? {
            return Err(DataError::file(
                input,
                "empty file: expected a header row with l1..l8",
            ));
        }
        let s = std::str::from_utf8(&buf)
            .map_err(|_| DataError::at(input, line_no, None, "not UTF-8 text"))?;
        if !s.trim().is_empty() {
            break s.trim_end_matches(['\r', '\n']).to_string();
        }
    };
    let names = header_names(&header);
    let head = Header {
        file: input,
        line: line_no,
        names: &names,
    };
    let mut slot: Vec<Option<usize>> = vec![None; names.len()];
    for (k, want) in SENSOR_COLUMNS.iter().enumerate() {
        if let Some(s) = slot.get_mut(head.require(want)?) {
            *s = Some(k);
        }
    }
    let t_col = head.find("t")?;
    writeln!(w, "{ESTIMATE_HEADER}").map_err(werr)?;

    let mut estimator = Estimator::with_config(models, config);
    let mut summary = ReplaySummary::default();
    let mut readings = [0f32; 8];
    while read_line(&mut reader, &mut buf, &mut line_no)? {
        let s = std::str::from_utf8(&buf)
            .map_err(|_| DataError::at(input, line_no, None, "not UTF-8 text"))?;
        let s = s.trim_end_matches(['\r', '\n']);
        if s.trim().is_empty() {
            continue;
        }
        let mut cells = 0usize;
        let mut t = summary.rows as f64 / DEFAULT_RATE_HZ;
        for (ci, cell) in s.split(',').enumerate() {
            cells += 1;
            let cell = cell.trim().trim_matches('"');
            if let Some(Some(k)) = slot.get(ci) {
                readings[*k] = cell.parse().map_err(|_| {
                    DataError::at(
                        input,
                        line_no,
                        Some(SENSOR_COLUMNS[*k]),
                        format!(
                            "not a number: {:?}",
                            cell.chars().take(40).collect::<String>()
                        ),
                    )
                })?;
            } else if Some(ci) == t_col {
                t = cell.parse().map_err(|_| {
                    DataError::at(
                        input,
                        line_no,
                        Some("t"),
                        format!(
                            "not a number: {:?}",
                            cell.chars().take(40).collect::<String>()
                        ),
                    )
                })?;
                if !t.is_finite() {
                    return Err(DataError::at(
                        input,
                        line_no,
                        Some("t"),
                        "time must be a finite number",
                    ));
                }
            }
        }
        if cells != names.len() {
            return Err(DataError::at(
                input,
                line_no,
                None,
                format!("has {cells} cells, the header has {}", names.len()),
            ));
        }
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

/// Replays an in-memory stream; the estimates, one per sample.
pub fn replay(models: &ModelSet<'_>, config: Config, stream: &Stream) -> Vec<Estimate> {
    let mut estimator = Estimator::with_config(models, config);
    stream
        .readings
        .iter()
        .map(|r| estimator.step(&r.map(|v| v as f32)))
        .collect()
}
