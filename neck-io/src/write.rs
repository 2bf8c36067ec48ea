//! The one CSV writer of the data contracts, on the `csv` crate (which quotes a cell only when
//! it must). Numbers are formatted by the caller's precision, so files are identical from run
//! to run.

use std::fmt::{Display, Write as _};
use std::io::Write;

/// The I/O error inside a csv error, its kind kept (a closed pipe stays a closed pipe).
fn io_error(e: csv::Error) -> std::io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

/// One row being built, its buffers reused from row to row.
#[derive(Debug, Default, Clone)]
pub struct Record {
    rec: csv::ByteRecord,
    tmp: String,
}

impl Record {
    /// An empty row.
    pub fn new() -> Self {
        Self::default()
    }

    /// Empties the row, keeping its buffers.
    pub fn clear(&mut self) -> &mut Self {
        self.rec.clear();
        self
    }

    /// Appends `v` with `decimals` digits after the point (`{v:.decimals$}`).
    pub fn fixed(&mut self, v: impl Display, decimals: usize) -> &mut Self {
        self.tmp.clear();
        let _ = write!(self.tmp, "{v:.decimals$}");
        self.rec.push_field(self.tmp.as_bytes());
        self
    }

    /// Appends `v` as `Display` writes it (integers, words).
    pub fn cell(&mut self, v: impl Display) -> &mut Self {
        self.tmp.clear();
        let _ = write!(self.tmp, "{v}");
        self.rec.push_field(self.tmp.as_bytes());
        self
    }

    /// Number of cells so far.
    pub fn len(&self) -> usize {
        self.rec.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rec.is_empty()
    }
}

/// A CSV writer: LF line ends, `,` between cells.
pub struct CsvWriter<W: Write> {
    inner: csv::Writer<W>,
}

impl<W: Write> std::fmt::Debug for CsvWriter<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CsvWriter").finish_non_exhaustive()
    }
}

impl<W: Write> CsvWriter<W> {
    /// Writes CSV to `w`.
    pub fn new(w: W) -> Self {
        CsvWriter {
            inner: csv::WriterBuilder::new()
                .has_headers(false)
                .flexible(true)
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(w),
        }
    }

    /// Writes the header row.
    pub fn header<I, T>(&mut self, names: I) -> std::io::Result<()>
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        self.inner.write_record(names).map_err(io_error)
    }

    /// Writes a row.
    pub fn row(&mut self, r: &Record) -> std::io::Result<()> {
        self.inner.write_byte_record(&r.rec).map_err(io_error)
    }

    /// Flushes and returns the destination.
    pub fn into_inner(self) -> std::io::Result<W> {
        self.inner
            .into_inner()
            .map_err(|e| std::io::Error::new(e.error().kind(), e.error().to_string()))
    }
}

/// CSV text of rows written by `f`, as a string (for files written whole).
pub fn to_string(f: impl FnOnce(&mut CsvWriter<&mut Vec<u8>>) -> std::io::Result<()>) -> String {
    let mut buf = Vec::new();
    {
        let mut w = CsvWriter::new(&mut buf);
        // Writing to memory cannot fail.
        let _ = f(&mut w);
        let _ = w.into_inner();
    }
    String::from_utf8_lossy(&buf).into_owned()
}
