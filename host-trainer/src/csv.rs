//! Reading the CSV files of DESIGN.md: header row, named columns in any order, numeric cells.
//! Every failure names the file, and where it applies the row (file line, 1-based) and column.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem with an input or output file, pointing at where it is.
#[derive(Debug, Clone, PartialEq)]
pub struct DataError {
    /// The file concerned.
    pub file: PathBuf,
    /// Line in the file (1 = header), where it applies.
    pub row: Option<usize>,
    /// Column name, where it applies.
    pub column: Option<String>,
    /// What is wrong.
    pub message: String,
}

impl DataError {
    /// An error about a whole file.
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        DataError {
            file: file.to_path_buf(),
            row: None,
            column: None,
            message: message.into(),
        }
    }
    /// An error at a row (and optionally column).
    pub fn at(file: &Path, row: usize, column: Option<&str>, message: impl Into<String>) -> Self {
        DataError {
            file: file.to_path_buf(),
            row: Some(row),
            column: column.map(str::to_string),
            message: message.into(),
        }
    }
}

impl fmt::Display for DataError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(r) = self.row {
            write!(f, ": row {r}")?;
        }
        if let Some(c) = &self.column {
            write!(f, ", column {c}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for DataError {}

/// Numeric columns read from a CSV file, in the order they were requested.
#[derive(Debug, Clone)]
pub struct Columns {
    /// The file they came from.
    pub file: PathBuf,
    /// One vector per requested column (`None` for an optional column that is absent).
    pub values: Vec<Option<Vec<f64>>>,
    /// File line of each data row.
    pub lines: Vec<usize>,
}

impl Columns {
    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.lines.len()
    }
    /// Whether there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }
}

/// The column names of a header line (trimmed, quotes removed).
pub fn header_names(line: &str) -> Vec<String> {
    line.split(',')
        .map(|c| c.trim().trim_matches('"').to_string())
        .collect()
}

/// A header row, for finding columns by name with errors pointing at it.
#[derive(Debug, Clone, Copy)]
pub struct Header<'a> {
    /// The file.
    pub file: &'a Path,
    /// Its line in the file.
    pub line: usize,
    /// The column names.
    pub names: &'a [String],
}

impl Header<'_> {
    /// Index of column `want`, if present once; an error if it appears more than once.
    pub fn find(&self, want: &str) -> Result<Option<usize>, DataError> {
        let mut hits = self
            .names
            .iter()
            .enumerate()
            .filter(|(_, n)| n.as_str() == want)
            .map(|(i, _)| i);
        match (hits.next(), hits.next()) {
            (None, _) => Ok(None),
            (Some(i), None) => Ok(Some(i)),
            _ => Err(DataError::at(
                self.file,
                self.line,
                Some(want),
                "column appears more than once",
            )),
        }
    }

    /// Index of column `want`, which must be present once.
    pub fn require(&self, want: &str) -> Result<usize, DataError> {
        self.find(want)?.ok_or_else(|| {
            DataError::at(
                self.file,
                self.line,
                Some(want),
                format!(
                    "missing required column (header has: {})",
                    self.names.join(",")
                ),
            )
        })
    }
}

/// Reads `required` and `optional` numeric columns from `path`. Extra columns are ignored.
/// `NaN` cells are accepted only in the columns listed in `nan_ok`.
pub fn read_columns(
    path: &Path,
    required: &[&str],
    optional: &[&str],
    nan_ok: &[&str],
) -> Result<Columns, DataError> {
    if path.is_dir() {
        return Err(DataError::file(path, "is a directory, expected a CSV file"));
    }
    let bytes =
        std::fs::read(path).map_err(|e| DataError::file(path, format!("cannot read: {e}")))?;
    let mut lines = bytes
        .split(|&b| b == b'\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l));
    let text = |no: usize, l: &[u8]| -> Result<String, DataError> {
        let s = std::str::from_utf8(l).map_err(|e| {
            DataError::at(
                path,
                no,
                None,
                format!("not UTF-8 text (byte {})", e.valid_up_to()),
            )
        })?;
        Ok(s.trim_end_matches('\r').to_string())
    };
    let (header_no, header) = loop {
        match lines.next() {
            None => return Err(DataError::file(path, "empty file: expected a header row")),
            Some((no, l)) => {
                let s = text(no, l)?;
                if !s.trim().is_empty() {
                    break (no, s);
                }
            }
        }
    };
    let names = header_names(&header);
    let header = Header {
        file: path,
        line: header_no,
        names: &names,
    };
    let mut idx = Vec::new();
    for &c in required {
        idx.push(Some(header.require(c)?));
    }
    for &c in optional {
        idx.push(header.find(c)?);
    }
    let all: Vec<&str> = required.iter().chain(optional).copied().collect();
    let mut values: Vec<Option<Vec<f64>>> = idx.iter().map(|i| i.map(|_| Vec::new())).collect();
    let mut rows = Vec::new();
    for (no, l) in lines {
        let s = text(no, l)?;
        if s.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = s.split(',').collect();
        if cells.len() != names.len() {
            return Err(DataError::at(
                path,
                no,
                None,
                format!("has {} cells, the header has {}", cells.len(), names.len()),
            ));
        }
        for ((col, name), out) in idx.iter().zip(&all).zip(values.iter_mut()) {
            let (Some(col), Some(out)) = (col, out) else {
                continue;
            };
            let cell = cells[*col].trim().trim_matches('"');
            let v: f64 = cell.parse().map_err(|_| {
                let shown: String = cell.chars().take(40).collect();
                DataError::at(path, no, Some(name), format!("not a number: {shown:?}"))
            })?;
            if v.is_nan() && !nan_ok.contains(name) {
                return Err(DataError::at(
                    path,
                    no,
                    Some(name),
                    "NaN is not allowed here",
                ));
            }
            if v.is_infinite() && !nan_ok.contains(name) {
                return Err(DataError::at(
                    path,
                    no,
                    Some(name),
                    "infinite value is not allowed here",
                ));
            }
            out.push(v);
        }
        rows.push(no);
    }
    if rows.is_empty() {
        return Err(DataError::file(path, "no data rows after the header"));
    }
    Ok(Columns {
        file: path.to_path_buf(),
        values,
        lines: rows,
    })
}

/// The sensor columns `l1`..`l8`.
pub const SENSOR_COLUMNS: [&str; 8] = ["l1", "l2", "l3", "l4", "l5", "l6", "l7", "l8"];
/// The pose columns of a calibration file.
pub const POSE_COLUMNS: [&str; 6] = ["x_mm", "y_mm", "z_mm", "rx_deg", "ry_deg", "rz_deg"];

/// Calibration data: readings and tracked poses, one static pose per row.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Readings `l1..l8` (mm).
    pub readings: Vec<[f64; 8]>,
    /// Poses (mm, deg).
    pub poses: Vec<[f64; 6]>,
    /// File line of each row, for messages.
    pub lines: Vec<usize>,
    /// Where it came from.
    pub file: PathBuf,
}

impl Calibration {
    /// Reads a calibration CSV (no NaN allowed anywhere).
    pub fn read(path: &Path) -> Result<Self, DataError> {
        let cols: Vec<&str> = SENSOR_COLUMNS
            .iter()
            .chain(&POSE_COLUMNS)
            .copied()
            .collect();
        let c = read_columns(path, &cols, &[], &[])?;
        let get = |k: usize, r: usize| c.values[k].as_ref().map_or(0.0, |v| v[r]);
        let n = c.len();
        Ok(Calibration {
            readings: (0..n).map(|r| std::array::from_fn(|k| get(k, r))).collect(),
            poses: (0..n)
                .map(|r| std::array::from_fn(|k| get(8 + k, r)))
                .collect(),
            lines: c.lines,
            file: path.to_path_buf(),
        })
    }

    /// Number of poses.
    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    /// The rows at `idx`.
    pub fn select(&self, idx: &[usize]) -> Calibration {
        Calibration {
            readings: idx.iter().map(|&i| self.readings[i]).collect(),
            poses: idx.iter().map(|&i| self.poses[i]).collect(),
            lines: idx.iter().map(|&i| self.lines[i]).collect(),
            file: self.file.clone(),
        }
    }

    /// Writes the calibration CSV format of DESIGN.md.
    pub fn write(&self, path: &Path) -> Result<(), DataError> {
        let mut s = String::from("l1,l2,l3,l4,l5,l6,l7,l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg\n");
        for (r, p) in self.readings.iter().zip(&self.poses) {
            let cells: Vec<String> = r.iter().chain(p).map(|v| format!("{v:.6}")).collect();
            s.push_str(&cells.join(","));
            s.push('\n');
        }
        write_file(path, s.as_bytes())
    }
}

/// Writes a file, with an error naming it.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<(), DataError> {
    std::fs::write(path, bytes).map_err(|e| DataError::file(path, format!("cannot write: {e}")))
}
