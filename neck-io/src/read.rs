//! The one CSV reader of the data contracts, on the `csv` crate: a header row naming the
//! columns (any order, extra columns ignored), then data rows.
//!
//! Accepted: quoted fields (`"a, b"`, with `""` for a quote), a UTF-8 byte-order mark, CRLF or
//! LF line ends, whitespace around cells, blank lines, lines starting with `#` (comments),
//! a last line without a line end, and a delimiter other than `,` when asked
//! ([`ReadOptions::delimiter`]). `-` reads standard input. Every error names the file, the
//! row as its 1-based line number in the file, and the column.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::error::{DataError, ErrorKind};

/// The name standard input goes by in messages.
pub const STDIN_NAME: &str = "<stdin>";

/// Whether `path` is `-` (standard input or output).
pub fn is_dash(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// How to read a CSV file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadOptions {
    /// The separator of cells (default `,`).
    pub delimiter: u8,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { delimiter: b',' }
    }
}

/// A `--delimiter` value that is not one ASCII character (nor `tab`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected one ASCII character such as ';' or '|', or `tab`, got {0:?}")]
#[non_exhaustive]
pub struct BadDelimiter(pub String);

/// Parses a `--delimiter` value: one ASCII character (`;`, `|`, ...), or `tab` (also `\t`).
pub fn parse_delimiter(s: &str) -> Result<u8, BadDelimiter> {
    match s {
        "tab" | "\\t" | "\t" => Ok(b'\t'),
        _ if s.len() == 1 && s.is_ascii() && !matches!(s, "\"" | "#" | "\n" | "\r" | " ") => {
            Ok(s.as_bytes()[0])
        }
        _ => Err(BadDelimiter(s.to_string())),
    }
}

/// What an empty or `NA` cell means in a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Missing {
    /// An error: the value is required, finite (calibration files).
    Error,
    /// A missing reading, NaN; `NaN` and infinities are accepted too (sensor streams).
    NaN,
}

/// Opens `path` for reading (`-`: standard input), refusing a directory; also the name to use
/// in messages.
pub fn open(path: &Path, expected: &'static str) -> Result<(PathBuf, Box<dyn Read>), DataError> {
    if is_dash(path) {
        return Ok((PathBuf::from(STDIN_NAME), Box::new(std::io::stdin())));
    }
    if path.is_dir() {
        return Err(DataError::new(
            path,
            None,
            None,
            ErrorKind::IsDirectory { expected },
        ));
    }
    let f = std::fs::File::open(path).map_err(|e| DataError::io(path, "read", &e))?;
    Ok((path.to_path_buf(), Box::new(f)))
}

/// Reads a whole file (`-`: standard input) as bytes.
pub fn read_bytes(path: &Path, expected: &'static str) -> Result<Vec<u8>, DataError> {
    let (name, mut r) = open(path, expected)?;
    let mut v = Vec::new();
    r.read_to_end(&mut v)
        .map_err(|e| DataError::io(&name, "read", &e))?;
    Ok(v)
}

/// Where each passed line starts: (offset in the filtered text, line in the file).
type Starts = Rc<RefCell<VecDeque<(u64, usize)>>>;

/// The file's text less its blank and `#` comment lines (and byte-order mark), remembering
/// the file line each passed line starts at, so that rows are named by their line in the file.
/// Lines inside a quoted cell are passed as they are.
struct Filtered {
    inner: BufReader<Box<dyn Read>>,
    line: Vec<u8>,
    pos: usize,
    out: u64,
    file_line: usize,
    in_quote: bool,
    starts: Starts,
}

impl Read for Filtered {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        while self.pos == self.line.len() {
            self.line.clear();
            self.pos = 0;
            if self.inner.read_until(b'\n', &mut self.line)? == 0 {
                return Ok(0);
            }
            self.file_line += 1;
            if self.file_line == 1 && self.line.starts_with(b"\xef\xbb\xbf") {
                self.line.drain(..3);
            }
            let t = self.line.trim_ascii();
            if !self.in_quote && (t.is_empty() || t[0] == b'#') {
                self.line.clear();
                continue;
            }
            if !self.in_quote {
                self.starts
                    .borrow_mut()
                    .push_back((self.out, self.file_line));
            }
            if self.line.iter().filter(|&&b| b == b'"').count() % 2 == 1 {
                self.in_quote = !self.in_quote;
            }
        }
        let n = buf.len().min(self.line.len() - self.pos);
        buf[..n].copy_from_slice(&self.line[self.pos..self.pos + n]);
        self.pos += n;
        self.out += n as u64;
        Ok(n)
    }
}

/// A CSV file being read row by row, one record buffer reused.
pub struct CsvReader {
    file: PathBuf,
    inner: csv::Reader<Filtered>,
    starts: Starts,
    names: Vec<String>,
    header_line: usize,
    record: csv::StringRecord,
    delimiter: u8,
}

impl std::fmt::Debug for CsvReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvReader")
            .field("file", &self.file)
            .field("names", &self.names)
            .finish_non_exhaustive()
    }
}

/// The file line of the row that starts at (or, after a CR, just after) `byte` of the
/// filtered text; lines before it are forgotten.
fn line_of(starts: &Starts, byte: u64) -> usize {
    let mut s = starts.borrow_mut();
    while let Some(&(off, line)) = s.front() {
        if off < byte {
            s.pop_front();
        } else {
            return line;
        }
    }
    0
}

/// A cell quoted after whitespace (` "b" `), which the csv parser leaves quoted, unquoted.
fn unquote(s: &str) -> &str {
    s.strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .map_or(s, str::trim)
}

/// Whether a record is blank (a line of whitespace only).
fn blank(r: &csv::StringRecord) -> bool {
    r.len() == 1 && r[0].is_empty()
}

fn delimiter_name(d: u8) -> String {
    match d {
        b'\t' => "tab".into(),
        _ => format!("'{}'", d as char),
    }
}

impl CsvReader {
    /// Opens `path` (`-`: standard input) and reads its header row.
    pub fn open(path: &Path, opts: &ReadOptions) -> Result<Self, DataError> {
        let (name, r) = open(path, "a CSV file")?;
        Self::from_reader(&name, r, opts)
    }

    /// Reads the header of CSV text from `r`, called `name` in messages.
    pub fn from_reader(
        name: &Path,
        r: Box<dyn Read>,
        opts: &ReadOptions,
    ) -> Result<Self, DataError> {
        let starts = Starts::default();
        let filtered = Filtered {
            inner: BufReader::new(r),
            line: Vec::new(),
            pos: 0,
            out: 0,
            file_line: 0,
            in_quote: false,
            starts: starts.clone(),
        };
        let inner = csv::ReaderBuilder::new()
            .delimiter(opts.delimiter)
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(filtered);
        let mut c = CsvReader {
            file: name.to_path_buf(),
            inner,
            starts,
            names: Vec::new(),
            header_line: 0,
            record: csv::StringRecord::new(),
            delimiter: opts.delimiter,
        };
        loop {
            if !c.read_record()? {
                return Err(DataError::new(
                    name,
                    None,
                    None,
                    ErrorKind::Empty { expected: "" },
                ));
            }
            if !blank(&c.record) {
                break;
            }
        }
        c.header_line = c.line();
        c.names = c
            .record
            .iter()
            .map(|s| unquote(s).replace("\"\"", "\""))
            .collect();
        Ok(c)
    }

    fn read_record(&mut self) -> Result<bool, DataError> {
        self.inner
            .read_record(&mut self.record)
            .map_err(|e| match e.into_kind() {
                csv::ErrorKind::Io(e) => DataError::io(&self.file, "read", &e),
                csv::ErrorKind::Utf8 { pos, .. } => {
                    let line = pos.map(|p| line_of(&self.starts, p.byte()));
                    DataError::new(&self.file, line, None, ErrorKind::NotUtf8)
                }
                other => DataError::file(&self.file, format!("{other:?}")),
            })
    }

    fn line(&self) -> usize {
        self.record
            .position()
            .map_or(0, |p| line_of(&self.starts, p.byte()))
    }

    /// The file's name in messages.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// The column names of the header.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The header's line in the file.
    pub fn header_line(&self) -> usize {
        self.header_line
    }

    /// Index of column `want`, if present once; an error if it appears more than once.
    pub fn find(&self, want: &str) -> Result<Option<usize>, DataError> {
        let mut hits = self.names.iter().enumerate().filter(|(_, n)| *n == want);
        match (hits.next(), hits.next()) {
            (None, _) => Ok(None),
            (Some((i, _)), None) => Ok(Some(i)),
            _ => Err(DataError::new(
                &self.file,
                Some(self.header_line),
                Some(want),
                ErrorKind::DuplicateColumn,
            )),
        }
    }

    /// Index of column `want`, which must be present once.
    pub fn require(&self, want: &str) -> Result<usize, DataError> {
        self.find(want)?.ok_or_else(|| {
            DataError::new(
                &self.file,
                Some(self.header_line),
                Some(want),
                ErrorKind::MissingColumn {
                    header: self.names.clone(),
                    hint: self.separator_hint().or_else(|| self.case_hint(want)),
                },
            )
        })
    }

    /// A hint when the header has `want` in another case or with spaces around it (`L1`,
    /// ` l1`): column names are matched exactly.
    fn case_hint(&self, want: &str) -> Option<String> {
        self.names
            .iter()
            .find(|n| n.trim().eq_ignore_ascii_case(want))
            .map(|n| {
                format!(
                    "the header has `{n}`: column names are matched exactly (lower case, no spaces), rename it `{want}`"
                )
            })
    }

    /// A hint when the header looks like it was written with another separator.
    fn separator_hint(&self) -> Option<String> {
        let [only] = self.names.as_slice() else {
            return None;
        };
        [b',', b';', b'\t', b'|']
            .into_iter()
            .filter(|&d| d != self.delimiter)
            .find(|&d| only.as_bytes().contains(&d))
            .map(|d| {
                format!(
                    "the header is one column containing {0}: if the file is separated by {0} (a spreadsheet export), pass --delimiter {1}",
                    delimiter_name(d),
                    if d == b'\t' { "tab".to_string() } else { format!("'{}'", d as char) }
                )
            })
    }

    /// The next data row (blank and comment lines skipped); `None` at the end of the file.
    /// A row with another number of cells than the header is an error.
    pub fn next_row(&mut self) -> Result<Option<Row<'_>>, DataError> {
        loop {
            if !self.read_record()? {
                return Ok(None);
            }
            if !blank(&self.record) {
                break;
            }
        }
        let line = self.line();
        if self.record.len() != self.names.len() {
            let cells = self.record.len();
            // A short row that is the last one: a file cut off while written.
            let last = cells < self.names.len() && !self.read_record()?;
            return Err(DataError::new(
                &self.file,
                Some(line),
                None,
                ErrorKind::Ragged {
                    cells,
                    header: self.names.len(),
                    hint: last.then(|| "the last line of the file looks truncated".to_string()),
                },
            ));
        }
        Ok(Some(Row {
            file: &self.file,
            line,
            record: &self.record,
            names: &self.names,
            delimiter: self.delimiter,
        }))
    }
}

/// One data row of a [`CsvReader`].
#[derive(Debug)]
pub struct Row<'a> {
    file: &'a Path,
    line: usize,
    record: &'a csv::StringRecord,
    names: &'a [String],
    delimiter: u8,
}

impl Row<'_> {
    /// The row's line in the file (1-based).
    pub fn line(&self) -> usize {
        self.line
    }

    /// Cell `col` (trimmed, unquoted).
    pub fn cell(&self, col: usize) -> &str {
        unquote(self.record.get(col).unwrap_or(""))
    }

    fn error(&self, col: usize, kind: ErrorKind) -> DataError {
        DataError::new(
            self.file,
            Some(self.line),
            self.names.get(col).map(String::as_str),
            kind,
        )
    }

    fn not_a_number(&self, col: usize, cell: &str) -> DataError {
        let comma = cell.contains(',') && cell.replace(',', ".").parse::<f64>().is_ok();
        let other = [b',', b';', b'\t']
            .into_iter()
            .find(|&d| d != self.delimiter && cell.as_bytes().contains(&d));
        let hint = if comma {
            Some("a decimal comma? numbers must use '.' as the decimal separator".to_string())
        } else {
            other.map(|d| {
                format!(
                    "contains {}: is that the file's separator? (--delimiter)",
                    delimiter_name(d)
                )
            })
        };
        self.error(
            col,
            ErrorKind::NotANumber {
                cell: cell.chars().take(40).collect(),
                hint,
            },
        )
    }

    /// Whether a cell stands for a missing value: empty or `NA`.
    pub fn is_missing(cell: &str) -> bool {
        cell.is_empty() || cell == "NA"
    }

    /// Cell `col` as a number: with [`Missing::Error`], finite; with [`Missing::NaN`], an
    /// empty or `NA` cell is NaN.
    pub fn number(&self, col: usize, missing: Missing) -> Result<f64, DataError> {
        let cell = self.cell(col);
        if Self::is_missing(cell) {
            return match missing {
                Missing::NaN => Ok(f64::NAN),
                Missing::Error => Err(self.error(col, ErrorKind::Missing(cell.to_string()))),
            };
        }
        let v: f64 = cell.parse().map_err(|_| self.not_a_number(col, cell))?;
        match missing {
            Missing::Error if v.is_nan() => Err(self.error(col, ErrorKind::NaN)),
            Missing::Error if v.is_infinite() => Err(self.error(col, ErrorKind::Infinite)),
            _ => Ok(v),
        }
    }

    /// Cell `col` read directly as `f32` (as firmware reads a sensor), empty or `NA` = NaN.
    pub fn reading(&self, col: usize) -> Result<f32, DataError> {
        let cell = self.cell(col);
        if Self::is_missing(cell) {
            return Ok(f32::NAN);
        }
        cell.parse().map_err(|_| self.not_a_number(col, cell))
    }

    /// Cell `col` as a finite number; `what` says what it is (`time`) in the error.
    pub fn finite(&self, col: usize, what: &str) -> Result<f64, DataError> {
        let cell = self.cell(col);
        let v: f64 = cell.parse().map_err(|_| self.not_a_number(col, cell))?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.error(
                col,
                ErrorKind::Invalid(format!("{what} must be a finite number, got {cell:?}")),
            ))
        }
    }
}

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

/// Reads `required` and `optional` numeric columns from `path`; extra columns are ignored.
/// In the columns listed in `nan_ok`, empty and `NA` cells read as NaN and `NaN` and
/// infinities are accepted ([`Missing::NaN`]); elsewhere every value must be finite.
pub fn read_columns(
    path: &Path,
    required: &[&str],
    optional: &[&str],
    nan_ok: &[&str],
    opts: &ReadOptions,
) -> Result<Columns, DataError> {
    let mut r = CsvReader::open(path, opts)?;
    let mut idx = Vec::new();
    for &c in required {
        idx.push(Some(r.require(c)?));
    }
    for &c in optional {
        idx.push(r.find(c)?);
    }
    let all: Vec<&str> = required.iter().chain(optional).copied().collect();
    let mut values: Vec<Option<Vec<f64>>> = idx.iter().map(|i| i.map(|_| Vec::new())).collect();
    let mut lines = Vec::new();
    while let Some(row) = r.next_row()? {
        for ((col, name), out) in idx.iter().zip(&all).zip(values.iter_mut()) {
            let (Some(col), Some(out)) = (col, out) else {
                continue;
            };
            let missing = if nan_ok.contains(name) {
                Missing::NaN
            } else {
                Missing::Error
            };
            out.push(row.number(*col, missing)?);
        }
        lines.push(row.line());
    }
    if lines.is_empty() {
        return Err(DataError::new(r.file(), None, None, ErrorKind::NoRows));
    }
    Ok(Columns {
        file: r.file().to_path_buf(),
        values,
        lines,
    })
}
